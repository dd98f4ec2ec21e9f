//! `step` and `solve_into` of J-IK, PG, CPG and priority allocate nothing
//! after construction (a counting global allocator).
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests may panic on broken fixtures

use std::sync::Arc;

use jointly_core::constraint::{Input, JointEquality, Linear, Polynomial, Units};
use jointly_core::solver::{
    DiffSettings, GlobalSettings, Goal, Method, MethodSettings, PgMode, Report, Settings, Target,
};
use jointly_core::{
    ConstraintSet, Frame, Joint, JointKind, MimicMode, Model, Robot, Task, TaskKind,
};

#[path = "common/counting_alloc.rs"]
mod counting_alloc;

#[global_allocator]
static GLOBAL: counting_alloc::Counting = counting_alloc::Counting;

/// The 8-joint coupled arm with a link task of `task` on its tip.
fn model(task: TaskKind) -> Arc<Model> {
    let mut r = Robot::new("arm").with_link("l0");
    for i in 0..8 {
        let axis = if i % 2 == 0 {
            [0.0, 0.0, 1.0]
        } else {
            [0.0, 1.0, 0.0]
        };
        r = r.with_link(&format!("l{}", i + 1)).with_joint(
            Joint::new(
                &format!("j{i}"),
                JointKind::Revolute,
                &format!("l{i}"),
                &format!("l{}", i + 1),
            )
            .with_origin(Frame::from_xyz_rpy([0.0, 0.0, 0.15], [0.0; 3]))
            .with_axis(axis),
        );
    }
    let chain = r.chain(None, "l8", MimicMode::Constraint).expect("chain");
    let lin = Linear::new(&chain, "j1", &[("j3", -1.0)], 0.0).expect("lin");
    let poly = Polynomial::new(
        &chain,
        "j5",
        &[0.0, 0.5, 0.1],
        Units::Degrees,
        Input::joint(&chain, "j2").expect("in"),
    )
    .expect("poly");
    let items: Vec<Box<dyn JointEquality>> = vec![Box::new(lin), Box::new(poly)];
    let set = ConstraintSet::new(&chain, items).expect("set");
    Arc::new(
        Model::builder(chain)
            .name("arm")
            .constraint_set(set)
            .task(Task::link_task(task, "l8").expect("task"))
            .home(vec![0.1; 8])
            .build()
            .expect("model"),
    )
}

#[test]
fn regression_flaky_count_steps_and_solves_allocate_nothing_after_construction() {
    // A position task (a position target and the home position), and a
    // pose task (position rows only, then the full home pose): one solver
    // switches between 3 and 6 task rows.
    for task in [TaskKind::Position, TaskKind::Pose] {
        let model = model(task);
        let home = model.chain().fk(model.home()).expect("fk");
        let (t, other) = match task {
            TaskKind::Position => (
                Target::position([0.05, 0.05, 1.0]),
                Target::position(home.translation.into()),
            ),
            _ => (
                Target::single(
                    Goal::pose([0.05, 0.05, 1.0], [1.0, 0.0, 0.0, 0.0])
                        .with_mask([true, true, true, false, false, false]),
                ),
                Target::frame(&home),
            ),
        };
        for m in Method::ALL {
            for mode in [PgMode::Paper, PgMode::ExactGradient] {
                let rules = MethodSettings {
                    differential: DiffSettings::default().with_pg_mode(mode),
                    ..MethodSettings::default()
                };
                let mut s = m
                    .build(Arc::clone(&model), &rules, Settings::default())
                    .expect("solver");
                let mut q = model.home().to_vec();
                let mut report = Report::for_model(&model);
                let before = counting_alloc::allocations();
                for _ in 0..10 {
                    let info = s.step(&mut q, &t).expect("step");
                    assert!(q.iter().all(|v| v.is_finite()), "{m:?} step {info:?} {q:?}");
                    s.solve_into(&mut q, &t, &mut report).expect("solve");
                    assert!(
                        q.iter().all(|v| v.is_finite()),
                        "{m:?} solve {report:?} {q:?}"
                    );
                    s.solve_into(&mut q, &other, &mut report)
                        .expect("solve home");
                }
                let after = counting_alloc::allocations();
                assert_eq!(
                    after - before,
                    0,
                    "{m:?}/{mode:?}/{task} allocated {} times",
                    after - before
                );
            }
        }
    }
}

/// The global solver (restarts included) allocates nothing per solve once
/// its report is sized.
#[test]
fn global_solver_allocates_nothing_after_construction() {
    use jointly_core::solver::{GlobalReport, GlobalSolver};
    let model = model(TaskKind::Position);
    let mut s = GlobalSolver::new(
        Arc::clone(&model),
        GlobalSettings::default(),
        Settings::default(),
    )
    .expect("solver");
    let mut report = GlobalReport::default();
    let seed = model.home().to_vec();
    // a reachable target and an unreachable one (forces restarts)
    let reachable = Target::position([0.2, 0.1, 0.9]);
    let unreachable = Target::position([5.0, 0.0, 0.0]);
    s.solve_into(&seed, &reachable, 1, &mut report)
        .expect("warm-up");
    let before = counting_alloc::allocations();
    for k in 0..5 {
        s.solve_into(&seed, &reachable, k, &mut report)
            .expect("solve");
        s.solve_into(&seed, &unreachable, k, &mut report)
            .expect("solve");
    }
    let after = counting_alloc::allocations();
    assert!(report.restarts > 0, "the unreachable target restarts");
    assert_eq!(
        after - before,
        0,
        "global solver allocated {} times",
        after - before
    );
}
