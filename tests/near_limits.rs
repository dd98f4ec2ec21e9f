//! Tracking within 0.5° of a joint limit (issue #11, "stuck near a limit").
//!
//! Harmony's clavicle (right_scapular_elevation) follows the humeral elevation through the
//! SHR and is limited to 60°. The home posture here raises the arm until the clavicle sits
//! at 59.8°. The trajectory is the tip path of a joint-space motion that keeps the
//! clavicle between 59.5° and 60° (so every target is reachable within the limits), and a
//! 5 cm circle around the home tip that asks for more elevation than the limit allows on
//! one side (reachable too, by the redundancy, with the clavicle held at its limit). With
//! the limits clamped after the step the couplings break at the limit and the solver
//! stalls there (168 of 201 points); planned within the box (SNS in priority and CPG,
//! bounds in the QPs) every point converges.
#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]

use std::sync::Arc;

use jointly::qp::QpKind;
use jointly::solver::{
    DiffIk, DiffMethod, DiffSettings, LimitHandling, PgMode, PriorityIk, PrioritySettings, Report,
    Settings, Solver, Target,
};
use jointly::{LoadOptions, Model, SolverKind};

const LIMIT_DEG: f64 = 60.0;

fn clavicle(model: &Model) -> usize {
    model
        .chain()
        .variable_index("right_scapular_elevation")
        .unwrap()
}

/// The raised arm Harmony's clavicle limit is approached along: abduction 1 rad, flexion
/// 0.04 rad, rotation 0.5 rad.
const RAISED: [(&str, f64); 3] = [
    ("right_shoulder_abduction", 1.0),
    ("right_shoulder_flexion", 0.04),
    ("right_shoulder_rotation", 0.5),
];

/// `base` moved the fraction `s` of the way to [`RAISED`], plus `extra` (joint, offset)
/// pairs, projected onto the couplings (`None` where the projection fails).
fn raise(model: &Model, base: &[f64], s: f64, extra: &[(usize, f64)]) -> Option<Vec<f64>> {
    let chain = model.chain();
    let mut q = base.to_vec();
    for (name, v) in RAISED {
        let j = chain.variable_index(name).unwrap();
        q[j] += s * (v - q[j]);
    }
    for &(j, v) in extra {
        q[j] += v;
    }
    model.constraints().project(chain, &mut q, 1e-13).ok()?;
    Some(q)
}

/// The fraction s ∈ [0, 1] of [`raise`] that puts the clavicle at `deg` (bisection).
fn raise_to(model: &Model, base: &[f64], deg: f64, extra: &[(usize, f64)]) -> Vec<f64> {
    let c = clavicle(model);
    let (mut lo, mut hi) = (0.0, 1.0);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        match raise(model, base, mid, extra) {
            Some(q) if q[c].to_degrees() < deg => lo = mid,
            _ => hi = mid,
        }
    }
    raise(model, base, 0.5 * (lo + hi), extra).unwrap()
}

/// Harmony with its home posture raised until the clavicle is at `deg` degrees.
fn harmony_at(deg: f64) -> Arc<Model> {
    let base = jointly::load("harmony", &LoadOptions::default())
        .unwrap()
        .model;
    let home = raise_to(&base, base.home(), deg, &[]);
    let model = Model::builder(base.chain().clone())
        .name("harmony-near-limit")
        .constraint_set(base.constraints().clone())
        .home(home)
        .build()
        .unwrap();
    assert!((model.home()[clavicle(&model)].to_degrees() - deg).abs() < 1e-6);
    Arc::new(model)
}

/// The tip positions of a joint-space motion around the home posture: shoulder
/// rotation, elbow and wrist on sinusoids, and the arm raised so that the clavicle follows
/// 59.75° + 0.24°·sin: always within half a degree of its 60° limit; 201 points.
fn joint_space_path(model: &Model) -> Vec<[f64; 3]> {
    let chain = model.chain();
    let c = clavicle(model);
    let base = jointly::load("harmony", &LoadOptions::default())
        .unwrap()
        .model;
    let j = |n: &str| chain.variable_index(n).unwrap();
    let (rot, elbow, wrist) = (
        j("right_shoulder_rotation"),
        j("right_elbow_flexion"),
        j("right_wrist_pronation"),
    );
    (0..201)
        .map(|k| {
            let t = k as f64 / 200.0 * std::f64::consts::TAU;
            let extra = [
                (rot, 0.15 * t.sin()),
                (elbow, 0.2 * (2.0 * t).sin()),
                (wrist, 0.3 * t.cos()),
            ];
            let deg = 59.75 + 0.24 * (3.0 * t).sin();
            let q = raise_to(model, base.home(), deg, &extra);
            assert!((q[c].to_degrees() - deg).abs() < 1e-6);
            chain.fk(&q).unwrap().translation.into()
        })
        .collect()
}

/// A 5 cm circle around the home tip in the frontal plane, 201 points.
fn circle(model: &Model) -> Vec<[f64; 3]> {
    let home = model.chain().fk(model.home()).unwrap().translation;
    (0..201)
        .map(|k| {
            let t = k as f64 / 200.0 * std::f64::consts::TAU;
            [
                home.x,
                home.y + 0.05 * t.sin(),
                home.z + 0.05 * (1.0 - t.cos()),
            ]
        })
        .collect()
}

/// Priority (SNS), CPG with the limit-aware step and the exact-gradient perturbation, and
/// every QP formulation.
fn solvers(model: &Arc<Model>, settings: Settings) -> Vec<(String, Box<dyn Solver>)> {
    let mut v: Vec<(String, Box<dyn Solver>)> = vec![
        (
            "priority".into(),
            SolverKind::Priority
                .build(Arc::clone(model), settings)
                .unwrap(),
        ),
        (
            "cpg-limit-aware".into(),
            Box::new(
                DiffIk::new(
                    Arc::clone(model),
                    DiffMethod::Cpg,
                    DiffSettings::default()
                        .with_limit_aware(true)
                        .with_pg_mode(PgMode::ExactGradient),
                    settings,
                )
                .unwrap(),
            ),
        ),
    ];
    for kind in [
        SolverKind::Qp(QpKind::Qp),
        SolverKind::Qp(QpKind::QpSoft),
        SolverKind::Qp(QpKind::Hqp),
    ] {
        v.push((
            kind.to_string(),
            kind.build(Arc::clone(model), settings).unwrap(),
        ));
    }
    v
}

/// Tracks `targets` from home; returns the points that did not converge and the largest
/// clavicle angle (°).
fn track(
    model: &Model,
    solver: &mut dyn Solver,
    targets: &[[f64; 3]],
) -> (Vec<(usize, String)>, f64) {
    let c = clavicle(model);
    let mut q = model.home().to_vec();
    let mut report = Report::for_model(model);
    let mut failed = Vec::new();
    let mut top = f64::NEG_INFINITY;
    for (k, p) in targets.iter().enumerate() {
        solver
            .solve_into(&mut q, &Target::position(*p), &mut report)
            .unwrap();
        if !report.status.is_converged() {
            failed.push((k, report.status.to_string()));
        }
        top = top.max(q[c].to_degrees());
        for (v, l) in q.iter().zip(model.chain().limits()) {
            assert!(*v >= l.lower && *v <= l.upper, "{} outside its limits", v);
        }
    }
    (failed, top)
}

fn run(targets: fn(&Model) -> Vec<[f64; 3]>) {
    let model = harmony_at(59.8);
    let targets = targets(&model);
    let settings = Settings::default().with_dt(Some(10.0 / 200.0));
    for (name, mut solver) in solvers(&model, settings) {
        let (failed, top) = track(&model, solver.as_mut(), &targets);
        eprintln!(
            "{name}: {} of 201 points not converged, clavicle up to {top:.4}°",
            failed.len()
        );
        assert!(
            failed.is_empty(),
            "{name}: {:?}",
            &failed[..failed.len().min(8)]
        );
        assert!(top <= LIMIT_DEG + 1e-9);
    }
}

#[test]
fn every_solver_tracks_a_path_within_half_a_degree_of_the_clavicle_limit() {
    run(joint_space_path);
}

#[test]
fn every_solver_tracks_a_circle_that_pushes_the_clavicle_into_its_limit() {
    run(circle);
}

/// The paper's PG perturbation moves only the dependent joint (Δq_i = −k c_i on the
/// clavicle): with the clavicle saturated at its limit nothing lowers the humerus, the SHR
/// residual settles at ~0.14° (CPG's threshold is 0.05°) and the solve returns its seed.
/// The exact-gradient mode (−k∇½Σc², all joints) used above holds it.
#[test]
fn cpg_in_paper_mode_cannot_hold_the_shr_with_the_clavicle_at_its_limit() {
    let model = harmony_at(59.8);
    let targets = circle(&model);
    let settings = Settings::default().with_dt(Some(10.0 / 200.0));
    let mut cpg = DiffIk::new(
        Arc::clone(&model),
        DiffMethod::Cpg,
        DiffSettings::default().with_limit_aware(true),
        settings,
    )
    .unwrap();
    let (failed, _) = track(&model, &mut cpg, &targets);
    eprintln!(
        "cpg limit-aware, paper mode: {} of 201 points not converged",
        failed.len()
    );
    assert!(failed.len() > 100);
}

/// The same with the pre-SNS limit handling (step, then clamp): the tests above can fail.
#[test]
fn clamping_after_the_step_stalls_at_the_limit() {
    let model = harmony_at(59.8);
    let targets = circle(&model);
    let settings = Settings::default().with_dt(Some(10.0 / 200.0));
    let mut clamp = PriorityIk::new(
        Arc::clone(&model),
        PrioritySettings::default().with_limits(LimitHandling::Clamp),
        settings,
    )
    .unwrap();
    let (failed, _) = track(&model, &mut clamp, &targets);
    eprintln!(
        "priority with clamping: {} of 201 points not converged",
        failed.len()
    );
    assert!(!failed.is_empty());
}
