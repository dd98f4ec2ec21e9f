//! Solver properties on random coupled chains (issue 4): J-IK, PG, CPG,
//! priority and QP through the common API.
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests may panic on broken fixtures

use std::sync::Arc;

use jointly::core::constraint::{Input, JointEquality, Linear, Polynomial, Units};
use jointly::core::solver::{
    DiffIk, DiffMethod, DiffSettings, Method, MethodSettings, PgMode, PriorityIk, PrioritySettings,
    RowMatrix, Settings, Solver, Status, Target,
};
use jointly::core::{ConstraintSet, Frame, Joint, JointKind, MimicMode, Model, Robot};
use jointly::qp::{QpSettings, qp_solver};
use nalgebra::DMatrix;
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
    Model::builder(chain)
        .name("random")
        .constraint_set(set)
        .build()
        .expect("model")
}

/// The model of `n` joints, the goal posture (`q` projected onto the
/// constraints), the seed (goal + `noise`, projected) and the target (FK of
/// the goal).
fn setup(n: usize, params: &[f64], q: &[f64], noise: &[f64]) -> Case {
    let model = Arc::new(random_model(n, params));
    let mut goal = q[..n].to_vec();
    model
        .constraints()
        .project(model.chain(), &mut goal, 1e-13)
        .expect("project");
    let target = Target::position(model.chain().fk(&goal).expect("fk").translation.into());
    let mut seed: Vec<f64> = goal.iter().zip(noise).map(|(g, e)| g + e).collect();
    model
        .constraints()
        .project(model.chain(), &mut seed, 1e-13)
        .expect("project");
    Case {
        model,
        goal,
        seed,
        target,
    }
}

/// One random draw of [`setup`].
struct Case {
    model: Arc<Model>,
    goal: Vec<f64>,
    seed: Vec<f64>,
    target: Target,
}

/// The position rows J_p of the tip Jacobian and the constraint rows C at q.
fn task_and_constraint_rows(model: &Model, q: &[f64]) -> (DMatrix<f64>, DMatrix<f64>) {
    let n = model.dof();
    let j = model.chain().jacobian(q).expect("jacobian");
    let jp = DMatrix::from_fn(3, n, |r, c| j[(r, c)]);
    let mut state = model.chain().state();
    model.chain().update(&mut state, q).expect("fk");
    let p = model.constraints().len();
    let mut res = vec![0.0; p];
    let mut rows = RowMatrix::zeros(p, n);
    model
        .constraints()
        .jacobian_into(model.chain(), &state, &mut res, &mut rows);
    (jp, DMatrix::from_row_slice(p, n, rows.view().as_slice()))
}

/// Smallest singular value of `a` restricted to the null space of `b`.
fn sigma_min_in_null_space(a: DMatrix<f64>, b: DMatrix<f64>) -> f64 {
    let n = b.ncols();
    let bp = b.clone().pseudo_inverse(1e-12).expect("pinv");
    let nb = DMatrix::identity(n, n) - bp * b;
    let sv = (a * nb).singular_values();
    sv.iter().copied().fold(f64::INFINITY, f64::min)
}

/// Smallest singular value of J·N_C (position rows) at q.
fn projected_sigma_min(model: &Model, q: &[f64]) -> f64 {
    let (jp, c) = task_and_constraint_rows(model, q);
    sigma_min_in_null_space(jp, c)
}

/// Smallest singular value of C·N_J at q: how well the constraints can be
/// corrected inside the task's null space. Exact-gradient PG/CPG descend H
/// there at a linear rate of about 1 − k·σ² per iteration.
fn constraint_sigma_min_in_task_null_space(model: &Model, q: &[f64]) -> f64 {
    let (jp, c) = task_and_constraint_rows(model, q);
    sigma_min_in_null_space(c, jp)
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
        let Case { model, goal, seed, target } = setup(n, &params, &q, &noise);
        // Reachable and away from singularities: the task Jacobian restricted
        // to the constraint manifold is well conditioned at the goal and at
        // the seed (regression
        // `priority_is_linear_near_a_singular_goal_with_a_regular_seed`).
        prop_assume!(projected_sigma_min(&model, &goal) > 0.03);
        prop_assume!(projected_sigma_min(&model, &seed) > 0.03);
        // priority: task < 1e-6, |c| < 1e-9
        let mut s = PriorityIk::new(Arc::clone(&model), PrioritySettings::default(), strict())
            .expect("solver");
        let mut qp = seed.clone();
        let rep = s.solve(&mut qp, &target).expect("solve");
        prop_assume!(rep.status != Status::Unreachable); // a rare singular draw
        prop_assert!(rep.status.is_converged(), "{:?}", rep);
        prop_assert!(rep.position_error < 1e-6);
        prop_assert!(rep.constraint_errors.max_abs() < 1e-9);
        // qp: the same, with hard equalities (limits off: the random chain has none)
        let mut s = qp_solver(Arc::clone(&model), QpSettings::default(), strict()).expect("solver");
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
        // ... and only where the constraints are well conditioned inside the
        // task's null space: σ_min(C·N_J) ≥ 0.3 bounds the linear rate by
        // 0.91 per iteration (regression
        // `cpg_exact_gradient_needs_c_well_conditioned_in_the_task_null_space`).
        prop_assume!(constraint_sigma_min_in_task_null_space(&model, &seed) >= 0.3);
        let exact = DiffSettings::default().with_pg_mode(PgMode::ExactGradient);
        let mut s = DiffIk::new(Arc::clone(&model), DiffMethod::Cpg, exact, strict()).expect("solver");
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
        let Case { model, seed, target, .. } = setup(n, &params, &q, &noise);
        // PG can only correct the constraints inside the task's null space;
        // where C·N_J is nearly singular its correction is noise against the
        // drift both solvers share (regression
        // `pg_has_no_leverage_where_c_is_ill_conditioned_in_the_task_null_space`).
        prop_assume!(constraint_sigma_min_in_task_null_space(&model, &seed) >= 0.3);
        // Track 20 intermediate targets so the drift of J-IK accumulates.
        let start = model.chain().fk(&seed).expect("fk").translation;
        let mut errs = [0.0f64; 2];
        // Exact-gradient PG descends H = ½Σc² inside the task's null space,
        // so it must end below J-IK in ‖c‖₂ = √(2H), the quantity it
        // descends. (Not in max|c_j|: lowering the sum of squares may raise
        // one component; regression
        // `pg_lowers_the_norm_of_c_not_necessarily_its_largest_component`.
        // The paper's perturbation treats θ̄ as constant and is not a
        // descent direction on every chain; it is checked on the Harmony
        // model, where the paper used it.)
        let exact = DiffSettings::default().with_pg_mode(PgMode::ExactGradient);
        for (k, (m, rule)) in [(DiffMethod::Jik, DiffSettings::default()), (DiffMethod::Pg, exact)].into_iter().enumerate() {
            let mut s = DiffIk::new(Arc::clone(&model), m, rule, strict()).expect("solver");
            let mut qq = seed.clone();
            for i in 1..=20 {
                let a = i as f64 / 20.0;
                let p = start * (1.0 - a) + target.first().position * a;
                let rep = s.solve(&mut qq, &Target::position(p.into())).expect("solve");
                errs[k] = errs[k].max(norm(rep.constraint_errors.values()));
            }
        }
        prop_assume!(errs[0] > 1e-6); // J-IK happened to keep the constraints
        prop_assert!(errs[1] < errs[0], "pg {} vs jik {}", errs[1], errs[0]);
    }
}

/// ‖c‖₂ of the constraint residuals.
fn norm(c: &[f64]) -> f64 {
    c.iter().map(|x| x * x).sum::<f64>().sqrt()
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
    Arc::new(
        Model::builder(chain)
            .name("planar")
            .constraint_set(set)
            .build()
            .expect("model"),
    )
}

#[test]
fn unreachable_target_ten_metres_away_is_reported_without_nan() {
    let model = planar();
    for m in [Method::Jik, Method::Pg, Method::Cpg, Method::Priority] {
        let mut s = m
            .build(
                Arc::clone(&model),
                &MethodSettings::default(),
                Settings::default(),
            )
            .expect("solver");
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
        let mut s = m
            .build(
                Arc::clone(&model),
                &MethodSettings::default(),
                Settings::default(),
            )
            .expect("solver");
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
    let mut s = DiffIk::new(
        Arc::clone(&model),
        DiffMethod::Pg,
        DiffSettings::default(),
        Settings::default(),
    )
    .expect("solver");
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
    let exact = DiffSettings::default().with_pg_mode(PgMode::ExactGradient);
    let mut s = DiffIk::new(
        Arc::clone(&model),
        DiffMethod::Cpg,
        exact,
        Settings::default(),
    )
    .expect("solver");
    let mut q = vec![0.3, 0.4, 0.4];
    let rep = s
        .solve(&mut q, &Target::position([0.9, 0.7, 0.0]))
        .expect("solve");
    assert!(rep.status.is_converged(), "{rep:?}");
    assert!((q[2] - q[1]).abs() < 0.05f64.to_radians());
}

// Shrunk proptest draws pinned by the regression tests below.
#[rustfmt::skip]
const CPG_SLOW_PARAMS: [f64; 72] = [
    0.8280299290830783, -0.7663758073736777, 0.8936292449144535, 0.0, 0.0, 0.0, 0.9495963627944688,
    -0.8544385345721489, -0.18795178017396758, 0.7338050280295052, -0.30386901954913986,
    -0.3937382770824058, 0.0, 0.9088559981551958, 0.0, 0.7585027101641303, 0.0, -0.943868655445561,
    -0.1681831140176172, -0.29314840848852136, -0.16711403324540652, 0.0, 0.0, -0.9066330949560577,
    -0.5804115144263081, -0.47640578958699664, 0.0, 0.0, 0.15386739845448485, -0.35957527455554517,
    -0.39764735493391934, -0.667778134971012, -0.6546353539674895, -0.16176959688633913, 0.0,
    -0.559447029942212, 0.0, 0.14540862672006694, 0.0, 0.0, 0.0, 0.0, 0.0, -0.16062944879446786,
    0.6011190903165464, 0.0, 0.0, 0.15210135923881948, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
    0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
];

#[rustfmt::skip]
const CPG_SLOW_Q: [f64; 12] = [
    0.0, 0.0, 0.0, 0.6060782372502815, 0.0, 0.8883598866335247, 0.0, -0.31528144027065846, 0.0,
    0.0, 0.0, 0.0,
];

#[rustfmt::skip]
const CPG_SLOW_NOISE: [f64; 12] = [
    0.03488906080257573, 0.0, 0.0, -0.13342743965927348, 0.0, 0.0, 0.0, 0.14545835124832518, 0.0,
    0.0, 0.0, 0.0,
];

#[rustfmt::skip]
const PRIORITY_SINGULAR_GOAL_PARAMS: [f64; 72] = [
    0.8841835188778283, -0.14443651105217342, 0.14499045231633634, 0.0, 0.0, 0.0,
    -0.6542888440162359, -0.37852631785352064, -0.4023161545283679, 0.0, 0.0, 0.40948992782549615,
    -0.9489010270507126, -0.32816290960734396, -0.08227704110074896, -0.6847383132035717,
    0.9061500006684404, -0.11721557384715586, 0.821638614517943, 0.6929001808847042, 0.0,
    0.33975067513666724, 0.0, -0.07335016196495792, 0.07905264688845072, 0.28408701720001184,
    -0.7223447615178986, 0.0, 0.8687140590963169, 0.0, 0.0, -0.42942816640106724,
    -0.8021101247705251, -0.08968529184483033, 0.0, -0.9611578138966497, 0.0, 0.0, 0.0, 0.0, 0.0,
    0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
    0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
];

#[rustfmt::skip]
const PRIORITY_SINGULAR_GOAL_Q: [f64; 12] = [
    0.0, 0.0, 0.41166638057513855, -0.5403792065739997, 0.0, 0.7554553451631397, 0.0, 0.0, 0.0,
    0.0, 0.0, 0.0,
];

#[rustfmt::skip]
const PRIORITY_SINGULAR_GOAL_NOISE: [f64; 12] = [
    0.0, 0.0, -0.07459790029739369, 0.10941794951233882, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
];

#[rustfmt::skip]
const PG_NORM_PARAMS: [f64; 72] = [
    -0.26732862698610194, 0.5920383120921769, -0.3419216969098724, 0.0, 0.0, 0.0,
    0.04768997448101438, 0.17153694994630195, -0.1546724620889215, -0.777028425261025,
    0.277401228796639, 0.7668247197907073, 0.056407888053058325, -0.6485069027018326,
    0.08590345739171894, -0.8524674264959428, -0.3623614005077981, -0.9991057517438638,
    -0.9568492189948452, -0.652359097107062, 0.0, 0.48804817360038266, 0.5091492891795072,
    0.5294389622510935, 0.08403130610044882, -0.08025963084443581, 0.44606907941014856,
    -0.31622700058007536, 0.40824028178398997, -0.09850790045238117, 0.9415203046034308, 0.0,
    0.6788843325833206, -0.5999509443102348, 0.0, 0.7884668313227926, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
    0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
    0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
];

#[rustfmt::skip]
const PG_NORM_Q: [f64; 12] = [
    0.3807829679798243, 0.0, 0.5436894081219782, -0.4404032008280872, 0.0, -0.3333052381070618,
    0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
];

#[rustfmt::skip]
const PG_NORM_NOISE: [f64; 12] = [
    -0.0715695503645195, 0.0, 0.0, 0.08835096097645358, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
];

/// A shrunk proptest draw (CI, 2026-12-14): exact-gradient CPG was still at
/// |c| = 0.064° after 200 iterations. σ_min(C·N_J) = 0.18 there, so the
/// descent of H runs at ≈ 0.97 per iteration: it converges, but needs ~220
/// iterations. The property now requires σ_min(C·N_J) ≥ 0.3; this pins the
/// slow case and that it does converge given the iterations.
#[test]
fn cpg_exact_gradient_needs_c_well_conditioned_in_the_task_null_space() {
    let Case {
        model,
        seed,
        target,
        ..
    } = setup(8, &CPG_SLOW_PARAMS, &CPG_SLOW_Q, &CPG_SLOW_NOISE);
    let sigma = constraint_sigma_min_in_task_null_space(&model, &seed);
    assert!(sigma > 0.1 && sigma < 0.3, "σ_min(C·N_J) = {sigma}");
    let exact = DiffSettings::default().with_pg_mode(PgMode::ExactGradient);
    let settings = strict().with_max_iterations(400);
    let mut s = DiffIk::new(Arc::clone(&model), DiffMethod::Cpg, exact, settings).expect("solver");
    let mut qc = seed.clone();
    let rep = s.solve(&mut qc, &target).expect("solve");
    assert!(rep.status.is_converged(), "{rep:?}");
    assert!(rep.iterations > 100, "{rep:?}"); // the slow linear rate
    assert!(rep.constraint_errors.max_abs() < 0.05f64.to_radians());
}

/// A shrunk proptest draw (2026-12-14): tracking 20 targets, exact-gradient
/// PG ended with max|c_j| = 4.84e-3 against J-IK's 4.38e-3, yet with the
/// lower ‖c‖₂ (5.11e-3 against 6.18e-3): it descends H = ½‖c‖², which may
/// raise one component while lowering the sum. The property compares ‖c‖₂.
#[test]
fn pg_lowers_the_norm_of_c_not_necessarily_its_largest_component() {
    let Case {
        model,
        seed,
        target,
        ..
    } = setup(6, &PG_NORM_PARAMS, &PG_NORM_Q, &PG_NORM_NOISE);
    let start = model.chain().fk(&seed).expect("fk").translation;
    let exact = DiffSettings::default().with_pg_mode(PgMode::ExactGradient);
    let mut last = Vec::new();
    for (m, rule) in [
        (DiffMethod::Jik, DiffSettings::default()),
        (DiffMethod::Pg, exact),
    ] {
        let mut s = DiffIk::new(Arc::clone(&model), m, rule, strict()).expect("solver");
        let mut qq = seed.clone();
        let mut rep = None;
        for i in 1..=20 {
            let a = i as f64 / 20.0;
            let p = start * (1.0 - a) + target.first().position * a;
            rep = Some(
                s.solve(&mut qq, &Target::position(p.into()))
                    .expect("solve"),
            );
        }
        last.push(rep.expect("20 points").constraint_errors);
    }
    let (jik, pg) = (&last[0], &last[1]);
    assert!(pg.max_abs() > jik.max_abs(), "{pg:?} vs {jik:?}");
    assert!(norm(pg.values()) < norm(jik.values()), "{pg:?} vs {jik:?}");
}

/// A shrunk proptest draw (2026-12-14): priority stopped at 6.5e-7 m after
/// 200 iterations. The seed was regular (σ_min(J·N_C) = 0.048) but the goal
/// is nearly singular (0.0086), and near it the adaptive damping of the
/// pseudo-inverse makes the convergence linear (≈ 0.98 per iteration). The
/// property now requires a regular goal too; this pins that the solver still
/// gets there, slowly, and that σ_min at the goal is what explains it.
#[test]
fn priority_is_linear_near_a_singular_goal_with_a_regular_seed() {
    let Case {
        model,
        goal,
        seed,
        target,
    } = setup(
        6,
        &PRIORITY_SINGULAR_GOAL_PARAMS,
        &PRIORITY_SINGULAR_GOAL_Q,
        &PRIORITY_SINGULAR_GOAL_NOISE,
    );
    assert!(projected_sigma_min(&model, &seed) > 0.03);
    assert!(projected_sigma_min(&model, &goal) < 0.01);
    // the adaptive damping alone, as it was when this draw was found (the
    // default now caps it at the task error: `error_scaled_damping`)
    let adaptive = PrioritySettings {
        error_scaled_damping: false,
        ..PrioritySettings::default()
    };
    let mut s = PriorityIk::new(Arc::clone(&model), adaptive, strict()).expect("solver");
    let mut qp = seed.clone();
    let rep = s.solve(&mut qp, &target).expect("solve");
    assert_eq!(rep.status, Status::MaxIterations, "{rep:?}");
    assert!(rep.position_error < 1e-6, "{rep:?}");
    let mut s =
        PriorityIk::new(model, adaptive, strict().with_max_iterations(1000)).expect("solver");
    let mut qp = seed;
    let rep = s.solve(&mut qp, &target).expect("solve");
    assert!(rep.status.is_converged(), "{rep:?}");
    assert!(rep.constraint_errors.max_abs() < 1e-9);
}
