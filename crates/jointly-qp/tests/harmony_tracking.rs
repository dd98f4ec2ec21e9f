//! Every QP formulation tracks all of Table I's trajectories on Harmony (3 shapes/speeds ×
//! 3 planes, 201 points each) and converges at every point: task within 1e-5 m, couplings
//! within their tolerance. Before the exact path and the polish, `qp` drifted near the
//! joint limits in the sagittal circle (7e-5 rad per iteration with the task solved, the
//! couplings ~3e-10 off) and returned the seed: E3D 78 mm.
#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]

use std::sync::Arc;

use jointly_core::Model;
use jointly_core::solver::Settings;
use jointly_eval::experiment::{Experiment, ExperimentSpec, trajectory};
use jointly_eval::runner::{SolverName, time_step, track_with};
use jointly_eval::trajectory::Plane;
use jointly_qp::{QpKind, QpSettings, qp_solver_of};

fn harmony() -> Arc<Model> {
    Arc::new(
        jointly_urdf::load("harmony", &Default::default())
            .unwrap()
            .model,
    )
}

fn track_all(kind: QpKind, rule: &QpSettings) {
    let model = harmony();
    for experiment in Experiment::ALL {
        for plane in Plane::ALL {
            let traj = trajectory(&model, experiment, plane, &ExperimentSpec::default()).unwrap();
            let settings = Settings::default().with_dt(time_step(&traj));
            let mut solver =
                qp_solver_of(kind, Arc::clone(&model), rule.clone(), settings).unwrap();
            let name = SolverName::new(kind.as_str(), kind.label());
            let run = track_with(&model, &mut solver, name, &traj, &mut || {}).unwrap();
            let metrics = run.metrics();
            let failed: Vec<(usize, &str)> = run
                .statuses()
                .iter()
                .enumerate()
                .filter(|(_, s)| *s != "converged")
                .map(|(i, s)| (i, s.as_ref()))
                .collect();
            let paths = solver.rule().paths();
            eprintln!(
                "{kind} {} {plane:?}: E3D {:.2e} mm, I# {}, paths {paths:?}",
                experiment.as_str(),
                metrics.e3d_mm,
                metrics.iterations_median
            );
            assert!(
                failed.is_empty(),
                "{kind} {} {plane:?}: {} points did not converge: {:?}",
                experiment.as_str(),
                failed.len(),
                &failed[..failed.len().min(10)]
            );
            assert!(metrics.e3d_mm < 0.01, "{kind}: E3D {} mm", metrics.e3d_mm);
        }
    }
}

#[test]
fn qp_converges_at_every_point() {
    track_all(QpKind::Qp, &QpSettings::default());
}

#[test]
fn qp_soft_converges_at_every_point() {
    track_all(QpKind::QpSoft, &QpSettings::default());
}

#[test]
fn hqp_converges_at_every_point() {
    track_all(QpKind::Hqp, &QpSettings::default());
}

/// Clarabel on every step (no closed-form path): the polish alone fixes the drift.
#[test]
fn qp_through_clarabel_only_converges_at_every_point() {
    track_all(QpKind::Qp, &QpSettings::default().with_exact_first(false));
}

/// With a fixed damping μ₀ = 1e-4 a tracking point a few millimetres from the last kept
/// about μ₀/σ² of its error after the first step, and 67 and 69 of the 201 points of Table
/// I's sagittal and horizontal constant-speed circles took a second step that priority
/// (whose damping is capped at ‖e‖) did not take. Error-scaled damping, min(μ₀, ‖e‖²): every point of those circles
/// converges in the steps priority takes.
#[test]
fn regression_a_fixed_damping_gave_tracking_points_a_second_step() {
    use jointly_core::solver::{PriorityIk, PrioritySettings};
    let model = harmony();
    for plane in Plane::ALL {
        let traj = trajectory(
            &model,
            Experiment::CircleConstant,
            plane,
            &ExperimentSpec::default(),
        )
        .unwrap();
        let settings = Settings::default().with_dt(time_step(&traj));
        let mut priority =
            PriorityIk::new(Arc::clone(&model), PrioritySettings::default(), settings).unwrap();
        let name = SolverName::new("priority", "Priority");
        let reference = track_with(&model, &mut priority, name, &traj, &mut || {}).unwrap();
        let expected: usize = reference.data.iterations.iter().sum();
        for kind in [QpKind::Qp, QpKind::Hqp] {
            let mut solver =
                qp_solver_of(kind, Arc::clone(&model), QpSettings::default(), settings).unwrap();
            let name = SolverName::new(kind.as_str(), kind.label());
            let run = track_with(&model, &mut solver, name, &traj, &mut || {}).unwrap();
            let got: usize = run.data.iterations.iter().sum();
            eprintln!("{kind} {plane:?}: {got} iterations, priority {expected}");
            assert_eq!(run.failed_points(), 0, "{kind} {plane:?}");
            assert!(
                got <= expected,
                "{kind} {plane:?}: {got} iterations, priority {expected}"
            );
        }
    }
}
