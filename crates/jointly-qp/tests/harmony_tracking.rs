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
use jointly_eval::runner::{Run, SolverName, time_step, track_with};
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

// Chord steps (module docs of `jointly_qp::solver`, "Chord steps"): the second step of a
// tracking point reuses the first step's factor. On all of Table I's Harmony trajectories
// they must converge at every point where full steps do, in no more iterations, to the
// same answers within the tolerances, with the couplings held; and they must actually be
// taken (a chord that always declines would pass the rest).

/// One tracking run and its number of chord steps.
fn run(
    model: &Arc<Model>,
    kind: QpKind,
    chord: bool,
    experiment: Experiment,
    plane: Plane,
) -> (Run, u64) {
    let traj = trajectory(model, experiment, plane, &ExperimentSpec::default()).unwrap();
    let settings = Settings::default().with_dt(time_step(&traj));
    let rule = QpSettings::default().with_chord_steps(chord);
    let mut solver = qp_solver_of(kind, Arc::clone(model), rule, settings).unwrap();
    let name = SolverName::new(kind.as_str(), kind.label());
    let run = track_with(model, &mut solver, name, &traj, &mut || {}).unwrap();
    let chords = solver.rule().paths().chord;
    (run, chords)
}

#[test]
fn chord_steps_converge_where_full_steps_do_in_no_more_iterations() {
    let model = harmony();
    let tol = QpSettings::default();
    for kind in QpKind::ALL {
        let coupling_tol = match kind {
            QpKind::QpSoft => tol.soft_tolerance,
            _ => tol.constraint_tolerance,
        };
        let mut chords_total = 0;
        for experiment in Experiment::ALL {
            for plane in Plane::ALL {
                let (with, chords) = run(&model, kind, true, experiment, plane);
                let (without, none) = run(&model, kind, false, experiment, plane);
                let what = format!("{kind} {} {plane:?}", experiment.as_str());
                assert_eq!(none, 0, "{what}: chord steps taken while disabled");
                chords_total += chords;
                assert_eq!(
                    with.failed_points(),
                    0,
                    "{what}: {:?}",
                    with.data.status_counts()
                );
                assert_eq!(without.failed_points(), 0, "{what}");
                let (a, b): (usize, usize) = (
                    with.data.iterations.iter().sum(),
                    without.data.iterations.iter().sum(),
                );
                assert!(
                    a <= b,
                    "{what}: {a} iterations with chord steps, {b} without"
                );
                // Converged answers: the task within its tolerance (the runner's own
                // check), the couplings within theirs, and the same postures as the full
                // steps give within what the tolerances leave free.
                let task = with.data.first_task().unwrap();
                for (t, r) in task.targets.iter().zip(&task.reached) {
                    let e = (0..3).map(|k| (t[k] - r[k]).powi(2)).sum::<f64>().sqrt();
                    assert!(e < 1e-5, "{what}: position error {e:e} m");
                }
                // (the runner records the residuals in degrees: Harmony's are angular)
                let to_rad = std::f64::consts::PI / 180.0;
                for (name, residuals) in &with.data.constraint_residuals {
                    let worst = residuals.iter().fold(0.0_f64, |m, r| m.max(r.abs())) * to_rad;
                    assert!(worst <= coupling_tol, "{what}: {name} |c| = {worst:e} rad");
                }
                let mut far = 0.0_f64;
                for (qa, qb) in with.joints.iter().zip(without.joints.iter()) {
                    for (x, y) in qa.iter().zip(qb) {
                        far = far.max((x - y).abs());
                    }
                }
                assert!(far < 1e-3, "{what}: postures {far:e} rad apart");
                eprintln!(
                    "{what}: {chords} chord steps, iterations {a} (full steps {b}), postures \
                     within {far:.1e} rad"
                );
            }
        }
        assert!(
            chords_total > 300,
            "{kind}: only {chords_total} chord steps"
        );
    }
}
