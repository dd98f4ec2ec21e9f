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

/// A two-arm tree on a shared 2-joint trunk: right hand (pose) at level 1,
/// left hand (position) at level 2, a posture objective below, a coupling
/// across the branches (left shoulder mirrors the right one).
fn two_arm_tree() -> Arc<Model> {
    let z = [0.0, 0.0, 1.0];
    let y = [0.0, 1.0, 0.0];
    let j = |name: &str, parent: &str, child: &str, xyz: [f64; 3], axis: [f64; 3]| {
        Joint::new(name, JointKind::Revolute, parent, child)
            .with_origin(Frame::from_xyz_rpy(xyz, [0.0; 3]))
            .with_axis(axis)
            .with_limits(jointly_core::Limits {
                lower: -2.5,
                upper: 2.5,
                velocity: f64::INFINITY,
            })
    };
    let mut r = Robot::new("two-arm")
        .with_link("base")
        .with_link("t1")
        .with_link("t2")
        .with_joint(j("trunk_yaw", "base", "t1", [0.0, 0.0, 0.2], z))
        .with_joint(j("trunk_pitch", "t1", "t2", [0.0, 0.0, 0.2], y));
    for (side, dy) in [("r", -0.2), ("l", 0.2)] {
        let mut parent = "t2".to_string();
        for (i, axis) in [z, y, z, y, z].iter().enumerate() {
            let child = format!("{side}{i}");
            let xyz = if i == 0 {
                [0.0, dy, 0.1]
            } else {
                [0.0, 0.0, 0.15]
            };
            r = r.with_link(&child).with_joint(j(
                &format!("{side}_j{i}"),
                &parent,
                &child,
                xyz,
                *axis,
            ));
            parent = child;
        }
    }
    let chain = r
        .tree(Some("base"), &["r4", "l4"], MimicMode::Constraint)
        .expect("tree");
    let mirror = Linear::new(&chain, "l_j1", &[("r_j1", 1.0)], 0.0).expect("mirror");
    let items: Vec<Box<dyn JointEquality>> = vec![Box::new(mirror)];
    let set = ConstraintSet::new(&chain, items).expect("set");
    let n = chain.dof();
    Arc::new(
        Model::builder(chain)
            .name("two-arm")
            .constraint_set(set)
            .task(Task::pose("r4").with_priority(1))
            .task(Task::position("l4").with_priority(2))
            .task(
                Task::posture()
                    .with_priority(3)
                    .with_reference(vec![0.2; n]),
            )
            .home(vec![0.2; n])
            .build()
            .expect("model"),
    )
}

/// Issue #17: solves on a kinematic tree with k priority levels, a posture
/// objective and a coupling across branches allocate nothing, and give
/// bitwise the same answer twice (deterministic).
#[test]
fn tree_stack_of_tasks_solves_allocate_nothing_and_are_deterministic() {
    let model = two_arm_tree();
    let chain = model.chain();
    let mut state = chain.state();
    let mut q0 = model.home().to_vec();
    for (k, v) in q0.iter_mut().enumerate() {
        *v += 0.05 * (k as f64 * 0.7).sin();
    }
    model
        .constraints()
        .project(chain, &mut q0, 1e-12)
        .expect("project");
    chain.update(&mut state, &q0).expect("fk");
    let right = chain.link_frame(&state, chain.link_id("r4").expect("r4"));
    let left = chain.link_frame(&state, chain.link_id("l4").expect("l4"));
    let target = Target::from_goals(vec![
        Goal::frame(&right),
        Goal::position(left.translation.into()),
    ])
    .expect("two goals");
    let far = Target::from_goals(vec![Goal::frame(&right), Goal::position([5.0, 0.0, 0.0])])
        .expect("two goals");
    let mut s = Method::Priority
        .build(
            Arc::clone(&model),
            &MethodSettings::default(),
            Settings::default(),
        )
        .expect("priority");
    let mut report = Report::for_model(&model);
    let mut q = model.home().to_vec();
    s.solve_into(&mut q, &target, &mut report).expect("warm-up");
    assert!(report.status.is_converged(), "{:?}", report.status);
    let mut answers = [model.home().to_vec(), model.home().to_vec()];
    let before = counting_alloc::allocations();
    for q in &mut answers {
        for _ in 0..5 {
            s.solve_into(q, &target, &mut report).expect("solve");
            s.solve_into(q, &far, &mut report).expect("far");
            assert!(
                !report.status.is_converged(),
                "the far left hand is out of reach"
            );
            s.step(q, &target).expect("step");
        }
        s.solve_into(q, &target, &mut report).expect("solve");
        assert!(report.status.is_converged(), "{:?}", report.status);
    }
    let after = counting_alloc::allocations();
    assert_eq!(
        after - before,
        0,
        "tree solves allocated {}",
        after - before
    );
    assert_eq!(
        answers[0].iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
        answers[1].iter().map(|v| v.to_bits()).collect::<Vec<_>>()
    );
}

/// Issue #17: J-IK, PG and CPG keep the paper's single-task semantics and
/// refuse a model with several priority levels, naming the way out.
#[test]
fn paper_methods_refuse_several_task_levels_with_a_clear_error() {
    let model = two_arm_tree();
    for m in [Method::Jik, Method::Pg, Method::Cpg] {
        let e = m
            .build(
                Arc::clone(&model),
                &MethodSettings::default(),
                Settings::default(),
            )
            .err()
            .unwrap_or_else(|| panic!("{m:?} accepted 3 levels"));
        let text = e.to_string();
        assert!(
            text.contains("one task level")
                && text.contains("3 priority levels")
                && text.contains("priority"),
            "{m:?}: {text}"
        );
    }
}
