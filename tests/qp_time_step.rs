//! Velocity bounds only when there is time (issue #11, item 4), for every QP formulation:
//! `track` (and so `compare` and `reproduce`, which run through `runner::track`) builds
//! the solver with the trajectory's own time step, and the QP then keeps every joint
//! within velocity × dt of the previous point over the whole solve of a point, however
//! many iterations it takes (until 2026-12-16 the bound was per iteration, and a fast
//! circle came back converged at several times the velocity limits); without a time step
//! (a one-shot `solve` without `--dt`) no velocity bound applies.
#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]

use std::sync::{Arc, Mutex};

use jointly::eval::experiment::{Experiment, ExperimentSpec, trajectory};
use jointly::eval::metrics::Samples;
use jointly::eval::runner::{SolverName, SolverSpec, time_step, track, track_with};
use jointly::eval::trajectory::{Plane, Trajectory};
use jointly::qp::QpKind;
use jointly::solver::Settings;
use jointly::{LoadOptions, Model, SolverConfig, SolverKind};

fn harmony() -> Arc<Model> {
    Arc::new(
        jointly::urdf::load("harmony", &LoadOptions::default())
            .unwrap()
            .model,
    )
}

/// Harmony's frontal circle (constant speed, 201 points) played `speedup` times faster.
fn fast_circle(model: &Model, speedup: f64) -> Trajectory {
    let mut traj = trajectory(
        model,
        Experiment::CircleConstant,
        Plane::Frontal,
        &ExperimentSpec::default(),
    )
    .unwrap();
    for t in &mut traj.t {
        *t /= speedup;
    }
    traj
}

/// The largest ratio, over points and variables, of a variable's move between two
/// consecutive points to what its velocity limit allows in one time step
/// (`velocity × dt`): at most 1 when the bound holds.
fn worst_speed_ratio(model: &Model, q: &Samples, dt: f64) -> f64 {
    let limits = model.chain().limits();
    let mut worst: f64 = 0.0;
    for k in 1..q.len() {
        for (i, l) in limits.iter().enumerate() {
            let allowed = l.velocity * dt;
            worst = worst.max((q[k][i] - q[k - 1][i]).abs() / allowed);
        }
    }
    worst
}

#[test]
fn track_builds_every_qp_formulation_with_the_trajectorys_time_step() {
    let model = harmony();
    // 1000× faster than Table I's circle (dt = 50 µs): the steps need more than velocity × dt.
    let traj = fast_circle(&model, 1000.0);
    let dt = time_step(&traj).unwrap();
    let config = SolverConfig::default();
    for kind in QpKind::ALL {
        let inner = SolverKind::Qp(kind).spec(&config);
        let seen: Arc<Mutex<Vec<Option<f64>>>> = Arc::default();
        let record = Arc::clone(&seen);
        let spec = SolverSpec::new(kind.as_str(), kind.label(), move |m, s: Settings| {
            record.lock().unwrap().push(s.dt);
            (inner.build)(m, s)
        });
        let run = track(&model, &spec, Settings::default(), &traj, &mut || {}).unwrap();
        assert_eq!(*seen.lock().unwrap(), vec![Some(dt)], "{kind}");
        let bounded = worst_speed_ratio(&model, &run.data.q, dt);
        assert!(
            bounded <= 1.0 + 1e-9,
            "{kind}: a joint moved {bounded}× its velocity bound"
        );
        // The same trajectory without a time step: nothing bounds the velocity, and the
        // solver moves faster than the bound at some point (so the bound above was active).
        let mut free = SolverKind::Qp(kind)
            .build(Arc::clone(&model), Settings::default())
            .unwrap();
        let name = SolverName::new(kind.as_str(), kind.label());
        let unbounded = track_with(&model, free.as_mut(), name, &traj, &mut || {}).unwrap();
        let ratio = worst_speed_ratio(&model, &unbounded.data.q, dt);
        eprintln!(
            "{kind}: worst move / (velocity × dt) {bounded:.3} with the trajectory's dt = {dt} s, {ratio:.3} without"
        );
        // the points the joints cannot reach in time are said not converged
        assert!(run.failed_points() > 0, "{kind}");
        assert!(
            ratio > 1.0 + 1e-6,
            "{kind}: without dt the fastest move is only {ratio}× the bound"
        );
    }
}

#[test]
fn without_a_time_step_no_velocity_bound_applies() {
    let model = harmony();
    // A far target: without dt it converges; with dt = 1 ms the solve is one time step,
    // every joint within 2 rad/s × 1 ms of the seed, and the target is not reached.
    let target = jointly::solver::Target::position([0.35, -0.3, 1.0]);
    for kind in QpKind::ALL {
        let build = |dt: Option<f64>| {
            SolverKind::Qp(kind)
                .build(Arc::clone(&model), Settings::default().with_dt(dt))
                .unwrap()
        };
        let mut q_free = model.home().to_vec();
        let free = build(None).solve(&mut q_free, &target).unwrap();
        let mut q_bounded = model.home().to_vec();
        let bounded = build(Some(0.001)).solve(&mut q_bounded, &target).unwrap();
        eprintln!(
            "{kind}: {} iterations without dt, {} with dt = 1 ms ({})",
            free.iterations, bounded.iterations, bounded.status
        );
        assert!(free.status.is_converged(), "{kind}: {}", free.status);
        assert!(!bounded.status.is_converged(), "{kind}: {}", bounded.status);
        let moved = |q: &[f64]| {
            q.iter()
                .zip(model.home())
                .fold(0.0_f64, |m, (a, b)| m.max((a - b).abs()))
        };
        assert!(moved(&q_free) > 0.01, "{kind}");
        assert!(
            moved(&q_bounded) <= 0.002 + 1e-12,
            "{kind}: {}",
            moved(&q_bounded)
        );
    }
}

/// The stall test weighed a coupling's residual by the method's tolerance (1e-10), so the
/// second-order residual that velocity-bounded steps leave on Harmony's nonlinear SHR
/// coupling drowned the task's progress: the solve was called `unreachable` after the
/// stall limit and the seed came back unmoved. Progress now weighs the residual by the
/// holding band (≥ 1e-6). Since the velocity box is per solve (one time step of 10 ms),
/// this far target is out of reach of one step: the answer must be the best posture
/// within the box (moved, nearer the target, couplings held), not the seed. (A loop of
/// 400 such one-step solves, the way a controller runs, stops 0.46-0.53 m short: the
/// small-step path ends in a local optimum that the unbounded solve's long first steps
/// jump past, converging in 8 iterations.)
#[test]
fn regression_a_velocity_bounded_solve_returned_the_seed_unmoved() {
    let model = harmony();
    let target = jointly::solver::Target::position([0.02, -0.2, 0.58]);
    let home_error = {
        let f = model.chain().fk(model.home()).unwrap();
        (f.translation - nalgebra::Vector3::new(0.02, -0.2, 0.58)).norm()
    };
    let mut kinds = vec![SolverKind::Priority];
    kinds.extend(QpKind::ALL.into_iter().map(SolverKind::Qp));
    for kind in kinds {
        let mut solver = kind
            .build(Arc::clone(&model), Settings::default().with_dt(Some(0.01)))
            .unwrap();
        let mut q = model.home().to_vec();
        let one = solver.solve(&mut q, &target).unwrap();
        assert!(!one.status.is_converged(), "{kind:?}");
        assert!(
            one.position_error < home_error - 1e-3,
            "{kind:?}: {}",
            one.position_error
        );
        let moved = q
            .iter()
            .zip(model.home())
            .zip(model.chain().limits())
            .map(|((a, b), l)| (a - b).abs() / (l.velocity * 0.01))
            .fold(0.0_f64, f64::max);
        assert!(moved > 0.5 && moved <= 1.0 + 1e-9, "{kind:?}: {moved}");
        // qp-soft lets the couplings give way (its weights)
        let held = if matches!(kind, SolverKind::Qp(QpKind::QpSoft)) {
            1e-3
        } else {
            1e-6
        };
        for (name, c) in one.constraint_errors.iter() {
            assert!(c.abs() < held, "{kind:?}: {name} {c}");
        }
    }
}
