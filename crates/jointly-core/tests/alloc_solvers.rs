//! `step` and `solve_into` of J-IK, PG, CPG and priority allocate nothing
//! after construction (a counting global allocator).
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests may panic on broken fixtures

use std::sync::Arc;

use jointly_core::constraint::{Input, JointEquality, Linear, Polynomial, Units};
use jointly_core::solver::{DiffIk, Method, PgMode, Report, Settings, Solver, Target};
use jointly_core::{ConstraintSet, Frame, Joint, JointKind, MimicMode, Model, Robot, TaskKind};

#[path = "common/counting_alloc.rs"]
mod counting_alloc;

#[global_allocator]
static GLOBAL: counting_alloc::Counting = counting_alloc::Counting;

fn model() -> Arc<Model> {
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
    Arc::new(Model::new("arm", chain, set, TaskKind::Position, Some(vec![0.1; 8])).expect("model"))
}

#[test]
fn regression_flaky_count_steps_and_solves_allocate_nothing_after_construction() {
    let model = model();
    for m in [Method::Jik, Method::Pg, Method::Cpg, Method::Priority] {
        for mode in [PgMode::Paper, PgMode::ExactGradient] {
            let mut s = DiffIk::new(
                Arc::clone(&model),
                m,
                Settings::default().with_pg_mode(mode),
            );
            let mut q = model.home.clone();
            let mut report = Report::for_model(&model);
            let t = Target::position([0.05, 0.05, 1.0]);
            let pose = Target::frame(&model.chain.fk(&model.home).expect("fk"));
            let before = counting_alloc::allocations();
            for _ in 0..10 {
                let info = s.step(&mut q, &t).expect("step");
                assert!(q.iter().all(|v| v.is_finite()), "{m:?} step {info:?} {q:?}");
                s.solve_into(&mut q, &t, &mut report).expect("solve");
                assert!(
                    q.iter().all(|v| v.is_finite()),
                    "{m:?} solve {report:?} {q:?}"
                );
                s.solve_into(&mut q, &pose, &mut report)
                    .expect("solve pose");
            }
            let after = counting_alloc::allocations();
            assert_eq!(
                after - before,
                0,
                "{m:?}/{mode:?} allocated {} times",
                after - before
            );
        }
    }
}

/// The global solver (restarts included) allocates nothing per solve once
/// its report is sized.
#[test]
fn global_solver_allocates_nothing_after_construction() {
    use jointly_core::solver::{GlobalReport, GlobalSolver};
    let model = model();
    let mut s = GlobalSolver::new(Arc::clone(&model), Settings::default());
    let mut report = GlobalReport::default();
    let seed = model.home.clone();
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
