//! One-shot solves (no time step, so no velocity bounds): the QP formulations take no
//! more iterations than `priority` + 2 on the same targets from the same seed, on the
//! public UR5 URDF (tip `ee_link`, position and pose) and the shipped Panda (pose):
//! target by target for goals within ±0.3 rad and ±1 rad of the UR5's ready posture and
//! of the Panda's home per joint; on average (+1) from the UR5's singular zero posture,
//! where the two take different paths and single targets differ either way (printed with
//! `--nocapture`).
#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]

use std::sync::Arc;

use jointly_core::solver::{
    PriorityIk, PrioritySettings, Settings, Solver, SplitMix64, Target, sample_within_limits,
};
use jointly_core::{Model, TaskKind};
use jointly_qp::{QpKind, QpSettings, qp_solver_of};
use jointly_urdf::LoadOptions;

/// The UR5 with its usual ready posture as home, or (`singular`) the URDF's zero posture:
/// the arm stretched out horizontally, a singularity from which both solvers wander.
fn ur5(task: TaskKind, singular: bool) -> Arc<Model> {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../tests/data/ur5.urdf");
    let options = LoadOptions {
        tip: Some("ee_link".into()),
        task: Some(task),
        ..LoadOptions::default()
    };
    let loaded = jointly_urdf::load(path, &options).unwrap().model;
    if singular {
        return Arc::new(loaded);
    }
    let ready = vec![0.0, -1.2, 1.5, -1.9, -1.57, 0.0];
    let model = Model::builder(loaded.chain().clone())
        .name("ur5")
        .task(loaded.tasks()[0].clone())
        .home(ready)
        .build()
        .unwrap();
    Arc::new(model)
}

fn panda() -> Arc<Model> {
    Arc::new(
        jointly_urdf::load("panda", &LoadOptions::default())
            .unwrap()
            .model,
    )
}

/// 100 targets: the tip pose at the home posture moved by up to ±`spread` rad per joint
/// (uniform), within the limits.
fn targets(model: &Model, spread: f64, seed: u64) -> Vec<Target> {
    let chain = model.chain();
    let mut rng = SplitMix64::new(seed);
    let mut q = model.home().to_vec();
    let mut d = vec![0.0; q.len()];
    let box_: Vec<jointly_core::Limits> = chain
        .limits()
        .iter()
        .map(|_| jointly_core::Limits {
            lower: -spread,
            upper: spread,
            velocity: f64::INFINITY,
        })
        .collect();
    (0..100)
        .map(|_| {
            sample_within_limits(&box_, &mut rng, &mut d);
            for ((qi, h), (di, l)) in q
                .iter_mut()
                .zip(model.home())
                .zip(d.iter().zip(chain.limits()))
            {
                *qi = (h + di).max(l.lower).min(l.upper);
            }
            let f = chain.fk(&q).unwrap();
            match model.task_kind() {
                TaskKind::Pose => Target::frame(&f),
                _ => Target::position(f.translation.into()),
            }
        })
        .collect()
}

/// Solves the 100 targets with priority and each QP formulation from the home posture.
/// Every target priority converges on, the QP converges on too; with `per_target`, in at
/// most priority's iterations + 2 each, else in at most priority's + 1 on average.
/// Returns on how many of the 100 targets priority converged.
fn compare(name: &str, model: &Arc<Model>, spread: f64, per_target: bool) -> usize {
    compare_with(name, model, spread, per_target, Settings::default())
}

/// [`compare`] with `settings` (a time step: velocity bounds for both solvers).
fn compare_with(
    name: &str,
    model: &Arc<Model>,
    spread: f64,
    per_target: bool,
    settings: Settings,
) -> usize {
    let mut converged = 0;
    let mut priority =
        PriorityIk::new(Arc::clone(model), PrioritySettings::default(), settings).unwrap();
    for kind in QpKind::ALL {
        let mut qp =
            qp_solver_of(kind, Arc::clone(model), QpSettings::default(), settings).unwrap();
        let (mut sum_p, mut sum_q, mut both, mut only_qp, mut worst) = (0, 0, 0, 0, i64::MIN);
        for (k, t) in targets(model, spread, 7).iter().enumerate() {
            let mut qa = model.home().to_vec();
            let mut qb = model.home().to_vec();
            let a = priority.solve(&mut qa, t).unwrap();
            let b = qp.solve(&mut qb, t).unwrap();
            if !a.status.is_converged() {
                only_qp += usize::from(b.status.is_converged());
                continue;
            }
            assert!(
                b.status.is_converged(),
                "{name} {kind} target {k}: {}",
                b.status
            );
            let extra = b.iterations as i64 - a.iterations as i64;
            worst = worst.max(extra);
            if per_target {
                assert!(
                    extra <= 2,
                    "{name} {kind} target {k}: {} iterations, priority {}",
                    b.iterations,
                    a.iterations
                );
            }
            sum_p += a.iterations;
            sum_q += b.iterations;
            both += 1;
        }
        let (mean_q, mean_p) = (sum_q as f64 / both as f64, sum_p as f64 / both as f64);
        eprintln!(
            "{name} ±{spread} rad, {kind}: priority converged on {both}/100, the QP on those and {only_qp} more; mean iterations {mean_q:.2} (priority {mean_p:.2}), largest excess {worst}"
        );
        assert!(both >= 50, "{name}: priority converged on {both} of 100");
        assert!(
            mean_q <= mean_p + 1.0,
            "{name} {kind}: mean {mean_q} vs {mean_p}"
        );
        converged = both;
    }
    converged
}

#[test]
fn ur5_position() {
    let model = ur5(TaskKind::Position, false);
    compare("ur5 position", &model, 0.3, true);
    compare("ur5 position", &model, 1.0, true);
}

#[test]
fn ur5_pose() {
    let model = ur5(TaskKind::Pose, false);
    compare("ur5 pose", &model, 0.3, true);
    compare("ur5 pose", &model, 1.0, true);
}

/// From the singular zero posture the paths of the two solvers differ a lot: on average
/// only. One target (85) takes priority's 6 + 3: near the wrist singularity (σ_min of the
/// task rows 5e-4 to 9e-4) the QP creeps in steps of ~0.02 rad with μ = 1.6e-6, 2 to 7
/// times σ_min², where priority's damping is capped at ‖e‖² ≈ 1e-8. Capping the QP's μ the
/// same way converges on it in 6 but sends target 69 across the elbow singularity (4 + 3),
/// and over six seeds leaves as many targets above + 2 (10 of 600), so it is not done.
#[test]
fn ur5_pose_from_its_singular_zero_posture() {
    let model = ur5(TaskKind::Pose, true);
    compare("ur5 pose from zero", &model, 0.3, false);
}

/// Priority's globalisation judged its steps from the first iteration at first: from the
/// UR5's singular zero posture Gauss-Newton's first long steps pass through worse postures
/// on their way, and rejecting them lost 4 of these 100 reachable targets (96/100, mean 6.2
/// iterations; 100/100 and 4.98 before and since: judging starts at the fifth iteration).
#[test]
fn regression_judging_from_the_first_iteration_lost_ur5_targets_from_its_zero_posture() {
    let model = ur5(TaskKind::Pose, true);
    let converged = compare("ur5 pose from zero", &model, 0.3, false);
    assert_eq!(converged, 100, "priority converged on {converged} of 100");
}

/// Target by target at ±0.3 rad and ±1 rad on the Panda (see the regression test below).
#[test]
fn panda_pose() {
    let model = panda();
    compare("panda pose", &model, 0.3, true);
    compare("panda pose", &model, 1.0, true);
}

/// With a time step both solvers plan within the same velocity box around the seed (UR5:
/// 3.15 rad/s × 80 ms = 0.25 rad for the whole solve, against goals up to 0.3 rad per
/// joint away: the box binds on the way), and the QP still takes at most priority's
/// iterations + 2. (Until 2026-12-16 the box was per iteration, 10 ms, ±1 rad.) Before
/// the NL2SOL switch asked Gauss-Newton to predict poorly first, the QP went second order
/// on far reachable targets (both models near exact, a tiny difference) and its direction
/// scaled into the box made a quarter of the progress: 100 iterations against 26.
#[test]
fn ur5_position_with_a_velocity_bound() {
    let model = ur5(TaskKind::Position, false);
    let settings = Settings::default().with_dt(Some(0.08));
    compare_with("ur5 position, dt 80 ms", &model, 0.3, true, settings);
}

/// The QP's Levenberg-Marquardt control judged its steps from the first, where the loop
/// judges priority's only from the fifth iteration: on the Panda at ±1 rad, target 30's
/// second step (0.5 rad, held by the box) made the pose error slightly worse (0.337 to
/// 0.357), was rejected, the trust box shrank to 0.125 rad and the QP took 8 iterations
/// against priority's 5, which had taken a similar step and kept it. The first five
/// steps of a solve now stand: none is rejected on any of these targets.
#[test]
fn regression_the_qp_judging_its_first_steps_took_priority_plus_3_on_the_panda() {
    let model = panda();
    let first_five = Settings::default().with_max_iterations(5);
    for kind in QpKind::ALL {
        let mut qp =
            qp_solver_of(kind, Arc::clone(&model), QpSettings::default(), first_five).unwrap();
        for t in &targets(&model, 1.0, 7) {
            let mut q = model.home().to_vec();
            qp.solve(&mut q, t).unwrap();
        }
        assert_eq!(qp.rule().rejections(), 0, "{kind}");
    }
}
