//! Solvers on a programmatic Harmony-like chain (8 joints, SHR polynomial on
//! an elevation input + mirror), tracking a circle.
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests may panic on broken fixtures

use std::sync::Arc;

use jointly_core::constraint::{Elevation, Input, JointEquality, Mirror, Polynomial, Units};
use jointly_core::solver::{Method, MethodSettings, Settings, Solver, Target};
use jointly_core::{ConstraintSet, Frame, Joint, JointKind, Limits, MimicMode, Model, Robot};

fn deg(lo: f64, hi: f64) -> Limits {
    Limits::position(lo.to_radians(), hi.to_radians())
}

fn harmony_like() -> Model {
    let o = |x: f64, y: f64, z: f64| Frame::from_xyz_rpy([x, y, z], [0.0; 3]);
    let mut r = Robot::new("harmony-like");
    for l in [
        "base",
        "scapula",
        "protraction",
        "gh",
        "abd",
        "rot",
        "upper_arm",
        "elbow",
        "wrist",
        "hand",
    ] {
        r = r.with_link(l);
    }
    let j = |n: &str, p: &str, c: &str| Joint::new(n, JointKind::Revolute, p, c);
    r = r
        .with_joint(
            j("elev", "base", "scapula")
                .with_origin(o(0.0, -0.03, 0.0))
                .with_axis([-1.0, 0.0, 0.0])
                .with_limits(deg(-10.0, 60.0)),
        )
        .with_joint(
            j("prot", "scapula", "protraction")
                .with_axis([0.0, 0.0, 1.0])
                .with_limits(deg(-20.0, 20.0)),
        )
        .with_joint(
            j("prot_v", "protraction", "gh")
                .with_origin(o(0.0, -0.17, 0.0))
                .with_axis([0.0, 0.0, 1.0])
                .with_limits(deg(-20.0, 20.0)),
        )
        .with_joint(
            j("abd", "gh", "abd")
                .with_axis([1.0, 0.0, 0.0])
                .with_limits(deg(-30.0, 100.0)),
        )
        .with_joint(
            j("rot", "abd", "rot")
                .with_axis([0.0, 0.0, -1.0])
                .with_limits(deg(-90.0, 90.0)),
        )
        .with_joint(
            j("flex", "rot", "upper_arm")
                .with_axis([0.0, -1.0, 0.0])
                .with_limits(deg(-30.0, 150.0)),
        )
        .with_joint(
            j("elbow", "upper_arm", "elbow")
                .with_origin(o(0.0, 0.0, -0.30))
                .with_axis([0.0, 1.0, 0.0])
                .with_limits(deg(-135.0, 0.0)),
        )
        .with_joint(
            j("wrist", "elbow", "wrist")
                .with_origin(o(0.0, 0.0, -0.25))
                .with_axis([0.0, 0.0, 1.0])
                .with_limits(deg(-90.0, 90.0)),
        )
        .with_joint(
            Joint::new("hand_fixed", JointKind::Fixed, "wrist", "hand")
                .with_origin(o(0.0, 0.0, -0.08)),
        );
    let chain = r.chain(None, "hand", MimicMode::Constraint).expect("chain");
    let shr = Polynomial::new(
        &chain,
        "elev",
        &[0.0, 0.085, 0.0036],
        Units::Degrees,
        Input::Elevation(Elevation::new(&chain, "gh", "elbow", [0.0, 0.0, -1.0]).expect("elev")),
    )
    .expect("shr");
    let mirror = Mirror::new(&chain, "prot_v", "prot").expect("mirror");
    let items: Vec<Box<dyn JointEquality>> = vec![Box::new(shr), Box::new(mirror)];
    let set = ConstraintSet::new(&chain, items).expect("set");
    let home = vec![0.0, 0.0, 0.0, 0.3, 0.0, 0.5, -1.4, 0.0];
    Model::builder(chain)
        .name("harmony-like")
        .constraint_set(set)
        .home(home)
        .build()
        .expect("model")
}

/// `method` with default settings on `model`.
fn solver(model: &Arc<Model>, method: Method) -> Box<dyn Solver> {
    method
        .build(
            Arc::clone(model),
            &MethodSettings::default(),
            Settings::default(),
        )
        .expect("solver")
}

fn track(method: Method) -> (Vec<usize>, f64, f64) {
    let model = Arc::new(harmony_like());
    let mut solver = solver(&model, method);
    let mut q = model.home().to_vec();
    let start = model.chain().fk(&q).expect("fk").translation;
    let n = 200;
    let r = 0.075;
    let mut iters = Vec::new();
    let mut max_e: f64 = 0.0;
    let mut max_c: f64 = 0.0;
    for k in 1..=n {
        let s = k as f64 / n as f64 * std::f64::consts::TAU;
        // frontal plane (y, z), starting at the home hand position
        let p = [start.x, start.y + r - r * s.cos(), start.z - r * s.sin()];
        let rep = solver.solve(&mut q, &Target::position(p)).expect("solve");
        iters.push(rep.iterations);
        max_e = max_e.max(rep.position_error);
        max_c = max_c.max(rep.constraint_errors.max_abs());
    }
    (iters, max_e, max_c)
}

#[test]
fn all_methods_track_a_frontal_circle() {
    let mut worst = Vec::new();
    for m in Method::ALL {
        let (it, e, c) = track(m);
        worst.push(c);
        let mut sorted = it.clone();
        sorted.sort_unstable();
        println!(
            "{:9} median iters {} max {} e3d {:.4} mm  max|c| {:.6} deg",
            m.as_str(),
            sorted[sorted.len() / 2],
            sorted[sorted.len() - 1],
            e * 1e3,
            c.to_degrees()
        );
        assert!(e < 2e-5, "{m:?} task error {e}");
    }
    let [jik, pg, cpg, priority] = [worst[0], worst[1], worst[2], worst[3]];
    assert!(jik.to_degrees() > 1.0, "J-IK drifts by degrees: {jik}");
    assert!(pg * 10.0 < jik, "PG at least 10x below J-IK: {pg} vs {jik}");
    assert!(cpg <= 0.05f64.to_radians(), "CPG within 0.05°: {cpg}");
    assert!(
        priority.to_degrees() <= 1e-4,
        "priority holds the constraints: {priority}"
    );
}

/// Before the loop restored the couplings, a priority step from a posture on the
/// couplings left the SHR polynomial's second-order residual (~1e-6 rad for a few
/// millimetres of hand motion), and a tracking point took a second full iteration to
/// remove it.
#[test]
fn regression_a_tracking_point_spent_a_second_iteration_on_the_shr_residual() {
    let model = Arc::new(harmony_like());
    let mut solver = solver(&model, Method::Priority);
    let mut q = model.home().to_vec();
    model
        .constraints()
        .project(model.chain(), &mut q, 1e-14)
        .expect("project");
    let start = model.chain().fk(&q).expect("fk").translation;
    // One step towards a target 4 mm away: the couplings held after it, and only
    // they were corrected (the independent joints are the step's).
    let target = Target::position([start.x, start.y + 0.003, start.z - 0.003]);
    solver.step(&mut q, &target).expect("step");
    let mut state = model.chain().state();
    model.chain().update(&mut state, &q).unwrap();
    let c = model.constraints().max_abs_residual(model.chain(), &state);
    // (without the restoration: ~1e-6; one Newton step leaves its square)
    assert!(c < 1e-10, "after the restoration |c| = {c}");
    // A 200-point circle: every point converges in one iteration, couplings held.
    let (iters, e, c) = track(Method::Priority);
    let ones = iters.iter().filter(|&&i| i == 1).count();
    assert!(
        ones >= 190,
        "{ones} of 200 points in one iteration: {iters:?}"
    );
    assert!(e < 1e-5 && c < 1e-10, "task {e}, couplings {c}");
}

/// An evaluation without the Jacobian rows (a chord step's), then one with them at the same
/// q, keeps the kinematic state and computes only the rows: every row, error and residual
/// is bit for bit a fresh evaluation's; and at another q, or for another target, nothing
/// stale is read.
#[test]
fn rows_computed_after_an_evaluation_without_them_equal_a_fresh_evaluation() {
    use jointly_core::solver::Workspace;
    let model = harmony_like();
    let q: Vec<f64> = model.home().iter().map(|v| v + 0.05).collect();
    let q2: Vec<f64> = q.iter().map(|v| v + 0.01).collect();
    let (t1, t2) = (
        Target::position([0.1, -0.3, -0.2]),
        Target::position([0.12, -0.28, -0.21]),
    );
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    let snapshot = |ws: &Workspace| {
        (
            bits(ws.task_rows().as_slice()),
            bits(ws.task_error()),
            bits(ws.constraint_rows().as_slice()),
            bits(&ws.residuals),
        )
    };
    let fresh = |q: &[f64], t: &Target| {
        let mut ws = Workspace::new(&model);
        ws.evaluate(&model, q, t).unwrap();
        snapshot(&ws)
    };
    let mut ws = Workspace::new(&model);
    // Rows at q, then errors only at q2 (rows stale), then rows at q2.
    ws.evaluate(&model, &q, &t1).unwrap();
    ws.evaluate_with(&model, &q2, &t2, false, false).unwrap();
    assert_eq!(bits(ws.task_error()), fresh(&q2, &t2).1);
    ws.evaluate(&model, &q2, &t2).unwrap();
    assert_eq!(snapshot(&ws), fresh(&q2, &t2));
    // Errors only, then rows, at the same q for another target.
    ws.evaluate_with(&model, &q, &t1, false, false).unwrap();
    ws.evaluate(&model, &q, &t2).unwrap();
    assert_eq!(snapshot(&ws), fresh(&q, &t2));
}
