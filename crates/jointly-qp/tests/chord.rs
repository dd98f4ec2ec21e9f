//! Chord steps (module docs of `jointly_qp::solver`, "Chord steps"): the second step of a
//! tracking point reuses the first step's factor. On all of Table I's Harmony trajectories
//! they must converge at every point where full steps do, in no more iterations, to the
//! same answers within the tolerances, with the couplings held; and they must actually be
//! taken (a chord that always declines would pass the rest).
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
