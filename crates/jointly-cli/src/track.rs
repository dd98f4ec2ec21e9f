//! `jointly track <model> --trajectory [link=]circle|square|FILE.csv … --solver a,b
//! --out DIR`: writes `DIR/target.csv` (`DIR/target-<task>.csv` per task for
//! several link tasks), `DIR/<solver>.csv` (every joint and a last column
//! `status`) and `DIR/metrics.json` (per-task errors under `tasks` for
//! several link tasks); exit 3 when some point did not converge. One
//! `--trajectory link=…` per link task.
//!
//! The built-in shapes start at the home tip position and, for a pose task,
//! hold the home tip orientation; a CSV trajectory may carry an orientation
//! per row. Each solver gets the trajectory's own time step (its velocity
//! bounds then apply).

use std::fmt::Write;
use std::path::Path;
use std::sync::Arc;

use jointly::core::TaskKind;
use jointly::eval::experiment::home_frames;
use jointly::eval::output::{RunRow, TrackMetrics, cell, to_json, write_tasks};
use jointly::eval::runner::track_tasks;
use jointly::eval::trajectory::{Shape, Trajectory, TrajectorySpec, generate};

use crate::args::{DEFAULT_SIZE, TrackArgs};
use crate::progress::Progress;
use crate::report::{self, CliError, Outcome};
use crate::summary;

/// The trajectory of one link task: a built-in shape from the task link's
/// home frame, or a CSV file.
fn trajectory_of(
    args: &TrackArgs,
    which: &str,
    size: f64,
    home: jointly::eval::experiment::HomeFrame,
    pose: bool,
) -> Result<Trajectory, CliError> {
    let builtin = match which {
        "circle" => Some(Shape::Circle),
        "square" => Some(Shape::Square),
        _ => None,
    };
    if let Some(shape) = builtin {
        let mut spec = TrajectorySpec::new(shape, args.plane, home.0)
            .with_speed(args.speed)
            .with_seed(args.rng_seed);
        spec.size = size;
        if let Some(p) = args.points {
            spec.points = p;
        }
        if let Some(d) = args.duration {
            spec.duration = d;
        }
        spec.center = args.center;
        if pose {
            spec = spec.with_orientation(home.1);
        }
        return generate(&spec).map_err(|e| CliError::new(e.to_string()));
    }
    if which.trim().is_empty() {
        return Err(CliError::usage(
            "--trajectory is empty: give circle, square or a CSV file",
        ));
    }
    if args.points.is_some() || args.duration.is_some() || args.center.is_some() {
        crate::report::eprint_line(
            "warning: --points, --duration and --center shape the built-in trajectories only; the CSV file's samples are used as given",
        );
    }
    jointly::eval::csv::read_trajectory(Path::new(which)).map_err(|e| CliError::new(e.to_string()))
}

/// Runs `jointly track`.
pub fn run(args: &TrackArgs) -> Result<Outcome, CliError> {
    let loaded = args.model.load()?;
    let model = Arc::new(loaded.model);
    report::warn_all(model.warnings());
    let which = report::per_task(&model, "--trajectory", &args.trajectory)?;
    let size = args.size.or(loaded.experiment.size).unwrap_or(DEFAULT_SIZE);
    let homes = home_frames(&model)?;
    let mut trajectories = Vec::with_capacity(which.len());
    for ((w, home), task) in which.iter().zip(&homes).zip(model.link_tasks()) {
        let pose = matches!(task.kind(), TaskKind::Pose | TaskKind::Orientation);
        trajectories.push(trajectory_of(args, w, size, *home, pose)?);
    }
    let builtin = match which.first().map(String::as_str) {
        Some("circle") if which.len() == 1 => Some(Shape::Circle),
        Some("square") if which.len() == 1 => Some(Shape::Square),
        _ => None,
    };
    let points = trajectories.first().map_or(0, Trajectory::len);
    let config = args.settings.config();
    let solvers = &args.solver.0;
    let bar = Progress::new((points * solvers.len()) as u64, "track");
    let mut runs = Vec::new();
    for &k in solvers {
        runs.push(track_tasks(
            &model,
            &k.spec(&config),
            config.settings,
            &trajectories,
            &mut || bar.inc(),
        )?);
    }
    bar.finish();
    let written = report::before_writing(Path::new(&args.out));
    write_tasks(Path::new(&args.out), &model, &trajectories, &runs)?;
    report::warn_stale(Path::new(&args.out), written);
    let failed: usize = runs.iter().map(|r| r.failed_points()).sum();
    let outcome = Outcome::from_failures(failed);
    let rows: Vec<RunRow> = runs
        .iter()
        .map(|r| RunRow::new(r.solver.as_str(), &r.metrics()))
        .collect();
    if args.json {
        let text = to_json(
            &TrackMetrics {
                points,
                runs: &rows,
            },
            false,
        )?;
        report::print(&format!("{text}\n"))?;
        return Ok(outcome);
    }
    let mut s = format!("{points} points, results in {}\n", args.out);
    for (r, run) in rows.iter().zip(&runs) {
        let worst = r
            .constraint_errors_deg
            .values()
            .fold(0.0_f64, |a, &b| a.max(b));
        let _ = write!(
            s,
            "{:9} I# {} ({})  E3D {} mm",
            r.solver,
            cell(r.iterations_median),
            cell(r.iterations_iqr),
            cell(r.e3d_mm)
        );
        if let (Some(max), Some(rms)) = (r.orientation_error_max_deg, r.orientation_error_rms_deg) {
            let _ = write!(s, "  orientation max {}° RMS {}°", cell(max), cell(rms));
        }
        let _ = writeln!(
            s,
            "  max constraint error {} (° or m)  S_M {} rad/s²",
            cell(worst),
            cell(r.smoothness)
        );
        for (task, m) in &r.tasks {
            let _ = write!(s, "          task {task}: E3D {} mm", cell(m.e3d_mm));
            if let (Some(max), Some(rms)) =
                (m.orientation_error_max_deg, m.orientation_error_rms_deg)
            {
                let _ = write!(s, "  orientation max {}° RMS {}°", cell(max), cell(rms));
            }
            s.push('\n');
        }
        let _ = writeln!(s, "          {}", summary::convergence(&model, &run.data));
    }
    let per_run: Vec<(&str, usize)> = runs
        .iter()
        .map(|r| (r.solver.as_str(), r.failed_points()))
        .collect();
    if let Some(shape) = builtin
        && let Some(note) = summary::shape_note(&model, shape.as_str(), size, args.center, &per_run)
    {
        s.push_str(&note);
        s.push('\n');
    }
    report::print(&s)?;
    Ok(outcome)
}
