//! Counts heap allocations per `QpStep::solve` with a counting global allocator.
//!
//! Run with `cargo test -p jointly-qp --release --test alloc_count -- --nocapture` to see
//! the numbers. Clarabel allocates internally; this only measures and reports (and guards
//! against this crate adding allocations: the count must not grow with the solve count).

#![allow(clippy::unwrap_used, clippy::expect_used)]

use jointly_qp::{QpProblem, QpStep};

// The counting allocator of jointly-core's allocation tests (per-thread counts).
#[path = "../../jointly-core/tests/common/counting_alloc.rs"]
mod counting_alloc;

#[global_allocator]
static GLOBAL: counting_alloc::Counting = counting_alloc::Counting;

/// Allocations of `QpStep` (counted on this test's thread only).
#[test]
fn allocations_per_solve() {
    let (n, m, p) = (8, 3, 2);
    let mut seed = 0x9e37_79b9_7f4a_7c15_u64;
    let mut next = move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    let mut j = vec![0.0; m * n];
    let mut dx = vec![0.0; m];
    let mut c_mat = vec![0.0; p * n];
    let mut c = vec![0.0; p];
    let lo = vec![-0.1; n];
    let hi = vec![0.1; n];
    let mut refill = |j: &mut [f64], dx: &mut [f64], c_mat: &mut [f64], c: &mut [f64]| {
        j.iter_mut().for_each(|x| *x = next());
        dx.iter_mut().for_each(|x| *x = 0.1 * next());
        c_mat.iter_mut().for_each(|x| *x = next());
        c.iter_mut().for_each(|x| *x = 0.01 * next());
    };

    refill(&mut j, &mut dx, &mut c_mat, &mut c);
    let before_new = counting_alloc::allocations();
    let mut step = QpStep::new(n, m, p).unwrap();
    let after_new = counting_alloc::allocations();

    let first = {
        let pr = QpProblem {
            jacobian: &j,
            task_error: &dx,
            weights: None,
            eq_jacobian: &c_mat,
            eq_residual: &c,
            lower: &lo,
            upper: &hi,
            damping: 1e-3,
        };
        let a = counting_alloc::allocations();
        step.solve(&pr).unwrap();
        counting_alloc::allocations() - a
    };

    let solves = 200;
    let mut total = 0;
    let mut per_solve = Vec::with_capacity(solves);
    for _ in 0..solves {
        refill(&mut j, &mut dx, &mut c_mat, &mut c);
        let pr = QpProblem {
            jacobian: &j,
            task_error: &dx,
            weights: None,
            eq_jacobian: &c_mat,
            eq_residual: &c,
            lower: &lo,
            upper: &hi,
            damping: 1e-3,
        };
        let a = counting_alloc::allocations();
        step.solve(&pr).unwrap();
        let used = counting_alloc::allocations() - a;
        per_solve.push(used);
        total += used;
    }
    per_solve.sort_unstable();
    let stats = step.stats();
    println!(
        "QpStep::new: {} allocations; first solve (builds Clarabel): {first}; \
         in-place solves: {:.1} allocations/solve on average (min {}, median {}, max {}); \
         {:.1} IPM iterations/solve",
        after_new - before_new,
        total as f64 / solves as f64,
        per_solve[0],
        per_solve[solves / 2],
        per_solve[solves - 1],
        stats.total_iterations as f64 / stats.solves as f64,
    );
    assert_eq!(stats.solver_builds, 1);
    // Measured, not a contract of Clarabel: a generous guard against regressions.
    assert!(
        per_solve[solves - 1] < 1000,
        "allocations per solve exploded"
    );
}

/// The QP solver's `step` through the common API: allocations per step are
/// measured and bounded (Clarabel allocates internally; jointly adds none).
#[test]
fn regression_parallel_tests_qp_solver_step_allocations_are_measured() {
    use jointly_core::solver::{Settings, Solver, Target};
    use jointly_core::{ConstraintSet, Frame, Joint, JointKind, MimicMode, Model, Robot};
    use std::sync::Arc;
    let o = |x: f64| Frame::from_xyz_rpy([x, 0.0, 0.0], [0.0; 3]);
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
            .with_origin(o(0.12))
            .with_axis(axis),
        );
    }
    let chain = r.chain(None, "l8", MimicMode::Constraint).expect("chain");
    let lin =
        jointly_core::constraint::Linear::new(&chain, "j1", &[("j3", -1.0)], 0.0).expect("lin");
    let set = ConstraintSet::new(&chain, vec![Box::new(lin)]).expect("set");
    let model = Arc::new(
        Model::builder(chain)
            .name("arm")
            .constraint_set(set)
            .home(vec![0.1; 8])
            .build()
            .expect("model"),
    );
    let mut s = jointly_qp::qp_solver(
        Arc::clone(&model),
        jointly_qp::QpSettings::default(),
        Settings::default().with_dt(Some(0.05)),
    )
    .expect("solver");
    let mut q = model.home().to_vec();
    let t = Target::position([0.5, 0.3, 0.4]);
    s.step(&mut q, &t).expect("first step builds the solver");
    let steps = 50;
    let a = counting_alloc::allocations();
    for _ in 0..steps {
        s.step(&mut q, &t).expect("step");
    }
    let per_step = (counting_alloc::allocations() - a) as f64 / steps as f64;
    println!("QP solver: {per_step} allocations per step (all inside Clarabel)");
    assert!(per_step <= 2.0, "{per_step} allocations per step");
}
