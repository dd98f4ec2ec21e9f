//! Solver properties on random coupled chains (issue 4): J-IK, PG, CPG,
//! priority and QP through the common API.
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests may panic on broken fixtures

use std::sync::Arc;

use jointly::core::constraint::{Input, JointEquality, Linear, Polynomial, Units};
use jointly::core::solver::{DiffIk, Method, Settings, Solver, Status, Target};
use jointly::core::{ConstraintSet, Frame, Joint, JointKind, MimicMode, Model, Robot, TaskKind};
use proptest::prelude::*;

/// A random revolute chain of `n` joints with random axes and link offsets,
/// plus one linear and one polynomial coupling.
fn random_model(n: usize, params: &[f64]) -> Model {
    let mut r = Robot::new("random").with_link("l0");
    for i in 0..n {
        let p = &params[i * 6..i * 6 + 6];
        let axis = [p[0], p[1], p[2] + 0.1]; // never zero
        r = r.with_link(&format!("l{}", i + 1)).with_joint(
            Joint::new(
                &format!("j{i}"),
                JointKind::Revolute,
                &format!("l{i}"),
                &format!("l{}", i + 1),
            )
            .with_origin(Frame::from_xyz_rpy(
                [0.05, 0.1 * p[3], 0.15 + 0.05 * p[4]],
                [p[5], 0.3, -0.2],
            ))
            .with_axis(axis),
        );
    }
    r = r.with_link("tip").with_joint(
        Joint::new("tip_fixed", JointKind::Fixed, &format!("l{n}"), "tip")
            .with_origin(Frame::from_xyz_rpy([0.1, 0.0, 0.05], [0.0; 3])),
    );
    let chain = r.chain(None, "tip", MimicMode::Constraint).expect("chain");
    let lin = Linear::new(&chain, "j1", &[("j0", -0.5), ("j3", 0.3)], 0.05).expect("linear");
    let poly = Polynomial::new(
        &chain,
        &format!("j{}", n - 2),
        &[0.02, 0.4, 0.1],
        Units::Radians,
        Input::joint(&chain, "j2").expect("input"),
    )
    .expect("poly");
    let items: Vec<Box<dyn JointEquality>> = vec![Box::new(lin), Box::new(poly)];
    let set = ConstraintSet::new(&chain, items).expect("set");
    Model::new("random", chain, set, TaskKind::Position, None).expect("model")
}

fn setup(n: usize, params: &[f64], q: &[f64], noise: &[f64]) -> (Arc<Model>, Vec<f64>, Target) {
    let model = Arc::new(random_model(n, params));
    let mut goal = q[..n].to_vec();
    model
        .constraints
        .project(&model.chain, &mut goal, 1e-13)
        .expect("project");
    let target = Target::position(model.chain.fk(&goal).expect("fk").translation.into());
    let mut seed: Vec<f64> = goal.iter().zip(noise).map(|(g, e)| g + e).collect();
    model
        .constraints
        .project(&model.chain, &mut seed, 1e-13)
        .expect("project");
    (model, seed, target)
}

/// Smallest singular value of J·N_C (position rows) at q.
fn projected_sigma_min(model: &Model, q: &[f64]) -> f64 {
    use nalgebra::DMatrix;
    let n = model.dof();
    let j = model.chain.jacobian(q).expect("jacobian");
    let jp = DMatrix::from_fn(3, n, |r, c| j[(r, c)]);
    let mut state = model.chain.state();
    model.chain.update(&mut state, q).expect("fk");
    let p = model.constraints.len();
    let mut res = vec![0.0; p];
    let mut rows = vec![0.0; p * n];
    model
        .constraints
        .jacobian_into(&model.chain, &state, &mut res, &mut rows);
    let c = DMatrix::from_row_slice(p, n, &rows);
    let cp = c.clone().pseudo_inverse(1e-12).expect("pinv");
    let nc = DMatrix::identity(n, n) - cp * c;
    let sv = (jp * nc).singular_values();
    sv.iter().copied().fold(f64::INFINITY, f64::min)
}

fn strict() -> Settings {
    Settings::default()
        .with_task_tolerance(1e-7)
        .with_respect_limits(false)
        .with_max_iterations(200)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]

    #[test]
    fn priority_and_cpg_reach_reachable_targets(
        n in 6usize..12,
        params in prop::collection::vec(-1.0f64..1.0, 72),
        q in prop::collection::vec(-1.0f64..1.0, 12),
        noise in prop::collection::vec(-0.15f64..0.15, 12),
    ) {
        let (model, seed, target) = setup(n, &params, &q, &noise);
        // Reachable and away from singularities: the task Jacobian restricted
        // to the constraint manifold is well conditioned at the goal.
        prop_assume!(projected_sigma_min(&model, &seed) > 0.03);
        // priority: task < 1e-6, |c| < 1e-9
        let mut s = DiffIk::new(Arc::clone(&model), Method::Priority, strict());
        let mut qp = seed.clone();
        let rep = s.solve(&mut qp, &target).expect("solve");
        prop_assume!(rep.status != Status::Unreachable); // a rare singular draw
        prop_assert!(rep.status.is_converged(), "{:?}", rep);
        prop_assert!(rep.position_error < 1e-6);
        prop_assert!(rep.constraint_errors.max_abs() < 1e-9);
        // qp: the same, with hard equalities (limits off: the random chain has none)
        let mut s = jointly::qp::qp_solver(Arc::clone(&model), strict());
        let mut qq = seed.clone();
        let rep = s.solve(&mut qq, &target).expect("solve");
        prop_assert!(rep.status.is_converged(), "{:?}", rep);
        prop_assert!(rep.position_error < 1e-6);
        prop_assert!(rep.constraint_errors.max_abs() < 1e-9);
        // cpg: both thresholds. The paper's perturbation Δq_i = −k(θ_i − θ̄_i)
        // treats θ̄ as constant, which is not a descent direction of H when θ̄
        // depends on other joints: on random chains it can stall at |c| > 0
        // (README, limitations). The exact-gradient mode descends H inside
        // the task's null space and must meet both thresholds.
        prop_assume!(n >= 8);
        let settings = strict().with_pg_mode(jointly::core::solver::PgMode::ExactGradient);
        let mut s = DiffIk::new(Arc::clone(&model), Method::Cpg, settings);
        let mut qc = seed.clone();
        let rep = s.solve(&mut qc, &target).expect("solve");
        prop_assert!(rep.status.is_converged(), "{:?}", rep);
        prop_assert!(rep.position_error < 1e-7);
        prop_assert!(rep.constraint_errors.max_abs() < 0.05f64.to_radians());
        prop_assert!(qc.iter().all(|v| v.is_finite()));
    }

    #[test]
    fn pg_lowers_constraint_error_versus_jik(
        n in 6usize..12,
        params in prop::collection::vec(-1.0f64..1.0, 72),
        q in prop::collection::vec(-1.0f64..1.0, 12),
        noise in prop::collection::vec(-0.15f64..0.15, 12),
    ) {
        let (model, seed, target) = setup(n, &params, &q, &noise);
        // Track 20 intermediate targets so the drift of J-IK accumulates.
        let start = model.chain.fk(&seed).expect("fk").translation;
        let mut errs = [0.0f64; 2];
        // Exact-gradient PG descends H = ½Σc² inside the task's null space,
        // so it must end below J-IK. (The paper's perturbation treats θ̄ as
        // constant and is not a descent direction on every chain; it is
        // checked on the Harmony model, where the paper used it.)
        let pg = strict().with_pg_mode(jointly::core::solver::PgMode::ExactGradient);
        for (k, (m, settings)) in [(Method::Jik, strict()), (Method::Pg, pg)].into_iter().enumerate() {
            let mut s = DiffIk::new(Arc::clone(&model), m, settings);
            let mut qq = seed.clone();
            for i in 1..=20 {
                let a = i as f64 / 20.0;
                let p = start * (1.0 - a) + target.position * a;
                let rep = s.solve(&mut qq, &Target::position(p.into())).expect("solve");
                errs[k] = errs[k].max(rep.constraint_errors.max_abs());
            }
        }
        prop_assume!(errs[0] > 1e-6); // J-IK happened to keep the constraints
        prop_assert!(errs[1] < errs[0], "pg {} vs jik {}", errs[1], errs[0]);
    }
}

/// A 3-joint planar arm of total length 1.5 m.
fn planar() -> Arc<Model> {
    let o = |x: f64| Frame::from_xyz_rpy([x, 0.0, 0.0], [0.0; 3]);
    let r = Robot::new("planar")
        .with_link("base")
        .with_link("a")
        .with_link("b")
        .with_link("c")
        .with_link("tip")
        .with_joint(Joint::new("j1", JointKind::Revolute, "base", "a"))
        .with_joint(Joint::new("j2", JointKind::Revolute, "a", "b").with_origin(o(0.5)))
        .with_joint(Joint::new("j3", JointKind::Revolute, "b", "c").with_origin(o(0.5)))
        .with_joint(Joint::new("t", JointKind::Fixed, "c", "tip").with_origin(o(0.5)));
    let chain = r.chain(None, "tip", MimicMode::Constraint).expect("chain");
    let lin = Linear::new(&chain, "j3", &[("j2", 1.0)], 0.0).expect("lin");
    let set = ConstraintSet::new(&chain, vec![Box::new(lin)]).expect("set");
    Arc::new(Model::new("planar", chain, set, TaskKind::Position, None).expect("model"))
}

#[test]
fn unreachable_target_ten_metres_away_is_reported_without_nan() {
    let model = planar();
    for m in [Method::Jik, Method::Pg, Method::Cpg, Method::Priority] {
        let mut s = DiffIk::new(Arc::clone(&model), m, Settings::default());
        let mut q = vec![0.1, 0.2, 0.2];
        let rep = s
            .solve(&mut q, &Target::position([10.0, 1.0, 0.0]))
            .expect("solve");
        assert!(q.iter().all(|v| v.is_finite()), "{m:?} NaN");
        assert!(
            matches!(rep.status, Status::Unreachable | Status::MaxIterations),
            "{m:?} {:?}",
            rep.status
        );
        // best q: the arm points at the target, error ≈ |target| − reach
        let reach = (10.0f64.powi(2) + 1.0).sqrt() - 1.5;
        assert!(
            rep.position_error < reach * 1.01,
            "{m:?} {}",
            rep.position_error
        );
        assert!(rep.position_error.is_finite());
    }
}

#[test]
fn singular_stretched_arm_target_on_the_boundary_stays_finite() {
    let model = planar();
    for m in [Method::Jik, Method::Pg, Method::Cpg, Method::Priority] {
        let mut s = DiffIk::new(Arc::clone(&model), m, Settings::default());
        // start fully stretched (singular), target exactly at full reach in
        // another direction and one just beyond it
        for target in [[0.0, 1.5, 0.0], [0.0, 1.5001, 0.0], [1.5, 0.0, 0.0]] {
            let mut q = vec![0.0, 0.0, 0.0];
            let rep = s.solve(&mut q, &Target::position(target)).expect("solve");
            assert!(q.iter().all(|v| v.is_finite()), "{m:?} NaN at {target:?}");
            assert!(rep.position_error.is_finite());
            assert!(
                rep.position_error < 0.05,
                "{m:?} {target:?}: {}",
                rep.position_error
            );
        }
    }
}

#[test]
fn non_finite_inputs_are_errors_not_nan() {
    let model = planar();
    let mut s = DiffIk::new(Arc::clone(&model), Method::Pg, Settings::default());
    let mut q = vec![f64::NAN, 0.0, 0.0];
    assert!(s.solve(&mut q, &Target::position([1.0, 0.0, 0.0])).is_err());
    let mut q = vec![0.0, 0.0];
    assert!(s.step(&mut q, &Target::position([1.0, 0.0, 0.0])).is_err());
    let mut q = vec![0.0, 0.0, 0.0];
    assert!(
        s.solve(&mut q, &Target::position([f64::INFINITY, 0.0, 0.0]))
            .is_err()
    );
}

#[test]
fn exact_gradient_mode_also_converges() {
    let model = planar();
    let settings = Settings::default().with_pg_mode(jointly::core::solver::PgMode::ExactGradient);
    let mut s = DiffIk::new(Arc::clone(&model), Method::Cpg, settings);
    let mut q = vec![0.3, 0.4, 0.4];
    let rep = s
        .solve(&mut q, &Target::position([0.9, 0.7, 0.0]))
        .expect("solve");
    assert!(rep.status.is_converged(), "{rep:?}");
    assert!((q[2] - q[1]).abs() < 0.05f64.to_radians());
}
