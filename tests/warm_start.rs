//! The workspace's warm start (`Workspace` module docs): an evaluation at the q of the
//! previous one reuses its FK, task rows and constraint rows and computes only the
//! errors for the new target. It must be invisible: bit-identical to a fresh
//! evaluation, rows recomputed when the target asks for other rows, and a tracking run
//! with one solver identical to one with a new solver (no cache) per point.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::sync::Arc;

use jointly::core::rng::SplitMix64;
use jointly::solver::{Report, Settings, Target, Workspace};
use jointly::{LoadOptions, Model, SolverKind, TaskKind};

fn load(name: &str, task: TaskKind) -> Arc<Model> {
    let options = LoadOptions {
        task: Some(task),
        ..Default::default()
    };
    Arc::new(jointly::load(name, &options).expect("shipped").model)
}

fn random_q(model: &Model, rng: &mut SplitMix64) -> Vec<f64> {
    model
        .chain()
        .limits()
        .iter()
        .map(|l| rng.range(l.lower.max(-3.0), l.upper.min(3.0)))
        .collect()
}

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

/// Everything an evaluation leaves for a step rule, as bits.
fn snapshot(ws: &Workspace) -> Vec<Vec<u64>> {
    let mut out = vec![
        bits(ws.task_rows().as_slice()),
        bits(ws.task_error()),
        bits(&ws.residuals),
        bits(ws.constraint_rows().as_slice()),
        bits(&[ws.position_error, ws.orientation_error]),
        vec![ws.task_rows().rows() as u64],
    ];
    for e in &ws.link_errors {
        out.push(bits(&[e.position, e.orientation]));
    }
    out
}

/// A target near the tip at `q`, as a position or a pose goal.
fn target_near(model: &Model, q: &[f64], shift: f64, pose: bool) -> Target {
    let f = model.chain().fk(q).unwrap();
    let p = [
        f.translation.x + shift,
        f.translation.y - shift,
        f.translation.z,
    ];
    if pose {
        Target::pose(p, f.wxyz())
    } else {
        Target::position(p)
    }
}

#[test]
fn an_evaluation_at_the_same_q_is_bit_identical_to_a_fresh_one() {
    let mut rng = SplitMix64::new(11);
    for (name, task) in [
        ("harmony", TaskKind::Position),
        ("panda", TaskKind::Pose),
        ("human-arm", TaskKind::Position),
    ] {
        let model = load(name, task);
        let pose = task == TaskKind::Pose;
        let mut warm = Workspace::new(&model);
        for _ in 0..50 {
            let q = random_q(&model, &mut rng);
            let first = target_near(&model, &q, 0.01, pose);
            let second = target_near(&model, &q, 0.03, pose);
            // Position goals on a pose task ask for three rows instead of six.
            let third = target_near(&model, &q, 0.02, false);
            warm.evaluate(&model, &q, &first).unwrap();
            for target in [&second, &third, &second] {
                warm.evaluate(&model, &q, target).unwrap();
                let mut fresh = Workspace::new(&model);
                fresh.evaluate(&model, &q, target).unwrap();
                assert_eq!(snapshot(&warm), snapshot(&fresh), "{name} at {q:?}");
            }
            // Errors only, then rows again at the same q: still a fresh evaluation's.
            warm.evaluate_errors(&model, &q, &first).unwrap();
            warm.evaluate(&model, &q, &first).unwrap();
            let mut fresh = Workspace::new(&model);
            fresh.evaluate(&model, &q, &first).unwrap();
            assert_eq!(snapshot(&warm), snapshot(&fresh), "{name} at {q:?}");
        }
    }
}

#[test]
fn a_masked_goal_at_the_same_q_gets_its_own_rows() {
    let model = load("panda", TaskKind::Pose);
    let q = model.home().to_vec();
    let full = target_near(&model, &q, 0.01, true);
    let goal = *full.first();
    let masked = Target::from_goals(vec![
        goal.with_mask([true, false, true, false, true, false]),
    ])
    .unwrap();
    let mut ws = Workspace::new(&model);
    ws.evaluate(&model, &q, &full).unwrap();
    assert_eq!(ws.task_rows().rows(), 6);
    ws.evaluate(&model, &q, &masked).unwrap();
    assert_eq!(ws.task_rows().rows(), 3);
    let mut fresh = Workspace::new(&model);
    fresh.evaluate(&model, &q, &masked).unwrap();
    assert_eq!(snapshot(&ws), snapshot(&fresh));
}

#[test]
fn tracking_with_one_solver_equals_a_new_solver_per_point() {
    for (name, kind) in [
        ("harmony", "priority"),
        ("harmony", "qp"),
        ("harmony", "cpg"),
        ("panda", "priority"),
    ] {
        let model = load(name, TaskKind::Position);
        let kind: SolverKind = kind.parse().unwrap();
        let settings = Settings::default().with_dt(Some(0.05));
        let mut reused = kind.build(Arc::clone(&model), settings).unwrap();
        let home = model.chain().fk(model.home()).unwrap().translation;
        let mut q_reused = model.home().to_vec();
        let mut q_fresh = q_reused.clone();
        let mut report = Report::for_model(&model);
        let mut fresh_report = Report::for_model(&model);
        for k in 0..40 {
            let a = k as f64 * 0.05;
            let target = Target::position([
                home.x + 0.05 * a.sin(),
                home.y + 0.05 * (1.0 - a.cos()),
                home.z + 0.01 * a,
            ]);
            reused
                .solve_into(&mut q_reused, &target, &mut report)
                .unwrap();
            let mut fresh = kind.build(Arc::clone(&model), settings).unwrap();
            fresh
                .solve_into(&mut q_fresh, &target, &mut fresh_report)
                .unwrap();
            assert_eq!(bits(&q_reused), bits(&q_fresh), "{name} {kind:?} point {k}");
            assert_eq!(report.iterations, fresh_report.iterations);
            assert_eq!(report.status, fresh_report.status);
        }
    }
}
