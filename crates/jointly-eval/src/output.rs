//! Tables, JSON rows, CSV files and plots of experiment results (what
//! `jointly track`, `compare` and `reproduce` write).
//!
//! Every file goes through [`OutDir`] (atomic, inside the output
//! directory, no symlink followed) and every name derived from model data
//! through [`slug`]. JSON written here never holds `null`, NaN or an
//! infinity: [`to_json`] refuses them.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

use jointly_core::Model;
use serde::Serialize;

use crate::csv::write_trajectory;
use crate::experiment::{Experiment, ExperimentError, ExperimentRuns, paper_row};
use crate::files::{FileError, OutDir, slug};
use crate::metrics::RunMetrics;
use crate::runner::Run;
use crate::trajectory::Trajectory;

impl From<FileError> for ExperimentError {
    fn from(e: FileError) -> Self {
        ExperimentError::Io {
            path: e.path,
            message: e.message,
        }
    }
}

/// One row of `--json` output of `jointly track` and of `metrics.json`.
#[derive(Debug, Clone, Serialize)]
pub struct RunRow {
    /// Solver name.
    pub solver: String,
    /// Trajectory points.
    pub points: usize,
    /// Points whose solve did not converge.
    pub failed_points: usize,
    /// Points per status (`converged`, `max_iterations`, `unreachable`, …).
    pub statuses: BTreeMap<String, usize>,
    /// Median iterations per point.
    pub iterations_median: f64,
    /// IQR of iterations per point.
    pub iterations_iqr: f64,
    /// Max task error (mm).
    pub e3d_mm: f64,
    /// Max orientation error (degrees; pose targets only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub orientation_error_max_deg: Option<f64>,
    /// RMS orientation error (degrees; pose targets only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub orientation_error_rms_deg: Option<f64>,
    /// Max |residual| per constraint (deg for angular joints, m for
    /// prismatic ones).
    pub constraint_errors_deg: BTreeMap<String, f64>,
    /// S_M (rad/s² summed over the joints).
    pub smoothness: f64,
    /// Each link task's errors, keyed by task name (only for models with
    /// several link tasks; `e3d_mm` and the orientation errors above are
    /// the maxima over the tasks).
    #[serde(skip_serializing_if = "BTreeMap::is_empty")]
    pub tasks: BTreeMap<String, crate::metrics::TaskMetrics>,
}

impl RunRow {
    /// A row from a solver name and its metrics.
    pub fn new(solver: &str, m: &RunMetrics) -> Self {
        Self {
            solver: solver.to_string(),
            points: m.points,
            failed_points: m.failed_points,
            statuses: m.statuses.clone(),
            iterations_median: m.iterations_median,
            iterations_iqr: m.iterations_iqr,
            e3d_mm: m.e3d_mm,
            orientation_error_max_deg: m.orientation_error_max_deg,
            orientation_error_rms_deg: m.orientation_error_rms_deg,
            constraint_errors_deg: m.constraint_errors_deg.clone(),
            smoothness: m.smoothness,
            tasks: if m.tasks.len() > 1 {
                m.tasks.clone()
            } else {
                BTreeMap::new()
            },
        }
    }
}

/// `metrics.json` of a run directory and `jointly track --json`.
#[derive(Debug, Clone, Serialize)]
pub struct TrackMetrics<'a> {
    /// Trajectory points.
    pub points: usize,
    /// One row per solver.
    pub runs: &'a [RunRow],
}

/// One entry of the top-level `metrics.json` of `compare` / `reproduce`.
#[derive(Debug, Clone, Serialize)]
pub struct ExperimentRow<'a> {
    /// `circle-constant` | `circle-variable` | `square-constant`.
    pub trajectory: &'a str,
    /// The solver's metrics aggregated over the three planes.
    pub metrics: RunRow,
}

/// One row of `jointly reproduce harmony --json`.
#[derive(Debug, Clone, Serialize)]
pub struct TableRow {
    /// `circle-constant` | `circle-variable` | `square-constant`.
    pub trajectory: String,
    /// Solver name.
    pub solver: String,
    /// Solver label (`CPG-IK`).
    pub label: String,
    /// Points over the three planes.
    pub points: usize,
    /// Points whose solve did not converge.
    pub failed_points: usize,
    /// Median iterations per point (pooled over planes).
    pub iterations_median: f64,
    /// IQR of iterations per point.
    pub iterations_iqr: f64,
    /// Max task error over the planes (mm).
    pub e3d_mm: f64,
    /// Max |θ1 − SHR(β_h)| (deg): the polynomial constraint; NaN for a
    /// model without one (then absent from the JSON, `—` in tables).
    #[serde(skip_serializing_if = "is_nan")]
    pub e_theta1_deg: f64,
    /// Max |θ2' + θ2| (deg): the mirror constraint; NaN for a model without
    /// one (then absent from the JSON, `—` in tables).
    #[serde(skip_serializing_if = "is_nan")]
    pub e_theta2_deg: f64,
    /// S_M, mean over planes.
    pub smoothness: f64,
}

fn is_nan(v: &f64) -> bool {
    v.is_nan()
}

/// The constraints reported as Eθ1 and Eθ2: the first `polynomial` and the
/// first `mirror` constraint of the model (Harmony's SHR and parallelogram).
pub fn theta_constraints(model: &Model) -> (Option<String>, Option<String>) {
    let find = |kind: &str| {
        model
            .constraints()
            .iter()
            .find(|c| c.kind() == kind)
            .map(|c| c.name().to_string())
    };
    (find("polynomial"), find("mirror"))
}

/// Table I rows (θ1 = SHR, θ2 = parallelogram) from experiment results.
pub fn table_rows(model: &Model, results: &[ExperimentRuns]) -> Vec<TableRow> {
    let (t1, t2) = theta_constraints(model);
    let get = |m: &RunMetrics, name: &Option<String>| {
        name.as_ref()
            .and_then(|n| m.constraint_errors_deg.get(n).copied())
            .unwrap_or(f64::NAN)
    };
    results
        .iter()
        .map(|r| {
            let m = r.metrics();
            TableRow {
                trajectory: r.experiment.as_str().to_string(),
                solver: r.solver.as_str().to_string(),
                label: r.solver.label().to_string(),
                points: m.points,
                failed_points: m.failed_points,
                iterations_median: m.iterations_median,
                iterations_iqr: m.iterations_iqr,
                e3d_mm: m.e3d_mm,
                e_theta1_deg: get(&m, &t1),
                e_theta2_deg: get(&m, &t2),
                smoothness: m.smoothness,
            }
        })
        .collect()
}

/// A table cell: 4 significant decimals under 10, 2 above, scientific
/// notation under 1e-3, integers as integers, `—` for a missing value.
/// (Tables only; messages use `jointly_core::constraint::fmt_num`.)
pub fn cell(v: f64) -> String {
    if !v.is_finite() {
        "—".into()
    } else if v == 0.0 {
        "0".into()
    } else if v.fract() == 0.0 && v.abs() < 1e6 {
        format!("{v:.0}")
    } else if v.abs() < 1e-3 {
        format!("{v:.1e}")
    } else if v.abs() < 10.0 {
        format!("{v:.4}")
    } else {
        format!("{v:.2}")
    }
}

fn opt_cell(v: Option<f64>) -> String {
    v.map_or_else(|| "—".into(), cell)
}

fn iters(median: f64, iqr: f64) -> String {
    format!("{} ({})", cell(median), cell(iqr))
}

/// Markdown Table I with the paper's numbers beside ours, and under each
/// block the rows with points that did not converge.
pub fn table_markdown(rows: &[TableRow]) -> String {
    let mut s = String::new();
    for e in Experiment::ALL {
        let block: Vec<&TableRow> = rows.iter().filter(|r| r.trajectory == e.as_str()).collect();
        if block.is_empty() {
            continue;
        }
        let _ = write!(s, "\n### {}\n\n", e.title());
        s.push_str("| Algorithm | I# | E3D mm | Eθ1 ° | Eθ2 ° | S_M | paper I# | paper E3D | paper Eθ1 | paper Eθ2 | paper S_M |\n");
        s.push_str("|---|---|---|---|---|---|---|---|---|---|---|\n");
        for r in &block {
            let paper = paper_row(e, &r.solver);
            let label = r.label.as_str();
            let p = match paper {
                Some(p) => format!(
                    "{} | {} | {} | {} | {}",
                    iters(p[0], p[1]),
                    cell(p[2]),
                    cell(p[3]),
                    cell(p[4]),
                    cell(p[5])
                ),
                None => "— | — | — | — | —".into(),
            };
            let _ = writeln!(
                s,
                "| {label} | {} | {} | {} | {} | {} | {p} |",
                iters(r.iterations_median, r.iterations_iqr),
                cell(r.e3d_mm),
                cell(r.e_theta1_deg),
                cell(r.e_theta2_deg),
                cell(r.smoothness),
            );
        }
        for r in block.iter().filter(|r| r.failed_points > 0) {
            let _ = write!(
                s,
                "\n{}: {} of {} points did not converge.\n",
                r.label, r.failed_points, r.points
            );
        }
    }
    s
}

/// A generic comparison table (any model): I#, E3D, the orientation error
/// (pose models), max |c| over all constraints, S_M and the points that did
/// not converge, per experiment and solver.
pub fn compare_markdown(results: &[ExperimentRuns]) -> String {
    let mut s = String::new();
    let pose = results
        .iter()
        .any(|r| r.metrics().orientation_error_max_deg.is_some());
    for e in Experiment::ALL {
        let block: Vec<&ExperimentRuns> = results.iter().filter(|r| r.experiment == e).collect();
        if block.is_empty() {
            continue;
        }
        let _ = write!(
            s,
            "\n### {} (aggregated over frontal, sagittal, horizontal)\n\n",
            e.title()
        );
        if pose {
            s.push_str("| Solver | I# | E3D mm | orientation max ° | orientation RMS ° | max constraint error (° or m) | S_M | not converged |\n|---|---|---|---|---|---|---|---|\n");
        } else {
            s.push_str("| Solver | I# | E3D mm | max constraint error (° or m) | S_M | not converged |\n|---|---|---|---|---|---|\n");
        }
        for r in block {
            let m = r.metrics();
            let worst = m
                .constraint_errors_deg
                .values()
                .fold(0.0_f64, |a, &b| a.max(b));
            let orientation = if pose {
                format!(
                    " {} | {} |",
                    opt_cell(m.orientation_error_max_deg),
                    opt_cell(m.orientation_error_rms_deg)
                )
            } else {
                String::new()
            };
            let _ = writeln!(
                s,
                "| {} | {} | {} |{orientation} {} | {} | {} of {} |",
                r.solver.label(),
                iters(m.iterations_median, m.iterations_iqr),
                cell(m.e3d_mm),
                cell(worst),
                cell(m.smoothness),
                m.failed_points,
                m.points
            );
        }
        let per_task: Vec<String> = results
            .iter()
            .filter(|r| r.experiment == e)
            .filter_map(|r| {
                let m = r.metrics();
                (m.tasks.len() > 1).then(|| {
                    let cells: Vec<String> = m
                        .tasks
                        .iter()
                        .map(|(t, tm)| format!("{t} {}", cell(tm.e3d_mm)))
                        .collect();
                    format!("{}: {}", r.solver.label(), cells.join(", "))
                })
            })
            .collect();
        if !per_task.is_empty() {
            let _ = writeln!(s, "\nE3D per link task (mm): {}", per_task.join("; "));
        }
    }
    s
}

/// Serialises `value` as JSON, refusing any `null` (serde writes NaN and
/// infinities as `null`): the outputs of jointly hold finite numbers only,
/// and a missing value is an absent key.
///
/// # Errors
/// [`ExperimentError::NonFinite`] naming the key path of the first `null`.
pub fn to_json(value: &impl Serialize, pretty: bool) -> Result<String, ExperimentError> {
    let serialised = if pretty {
        serde_json::to_string_pretty(value)
    } else {
        serde_json::to_string(value)
    };
    let text = serialised.map_err(|e| ExperimentError::NonFinite {
        key: format!("(serialisation: {e})"),
    })?;
    // Checked on the written text, so that the keys keep their order.
    let v: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| ExperimentError::NonFinite {
            key: format!("(serialisation: {e})"),
        })?;
    if let Some(key) = first_null(&v, "") {
        return Err(ExperimentError::NonFinite { key });
    }
    Ok(text)
}

fn first_null(v: &serde_json::Value, at: &str) -> Option<String> {
    match v {
        serde_json::Value::Null => Some(if at.is_empty() {
            "(root)".into()
        } else {
            at.into()
        }),
        serde_json::Value::Array(a) => a
            .iter()
            .enumerate()
            .find_map(|(i, x)| first_null(x, &format!("{at}[{i}]"))),
        serde_json::Value::Object(o) => o.iter().find_map(|(k, x)| {
            let path = if at.is_empty() {
                k.clone()
            } else {
                format!("{at}.{k}")
            };
            first_null(x, &path)
        }),
        _ => None,
    }
}

/// A CSV field: quoted (with `"` doubled) when it holds a comma, a quote, a
/// line break or surrounding spaces.
pub fn csv_field(text: &str) -> String {
    if text.contains([',', '"', '\n', '\r']) || text.trim() != text {
        format!("\"{}\"", text.replace('"', "\"\""))
    } else {
        text.to_string()
    }
}

/// The joint table of a run: header `t,<every movable joint of the chain>,status`
/// (eliminated mimic joints included), one row per point with the
/// shortest round-trip numbers and the point's status
/// (`converged`, `max_iterations`, …).
pub fn run_table(model: &Model, run: &Run) -> String {
    let mut out = String::from("t");
    for j in model.chain().joints() {
        out.push(',');
        out.push_str(&csv_field(&j.name));
    }
    out.push_str(",status\n");
    for ((t, row), status) in run.data.t.iter().zip(&run.joints).zip(run.statuses()) {
        let _ = write!(out, "{t}");
        for v in row {
            let _ = write!(out, ",{v}");
        }
        let _ = writeln!(out, ",{status}");
    }
    out
}

/// The file name of a solver's joint table (`<slug of its name>.csv`).
pub fn run_file_name(run: &Run) -> String {
    format!("{}.csv", slug(run.solver.as_str()))
}

/// Writes `target.csv` (`t,x,y,z` or, for pose targets,
/// `t,x,y,z,qw,qx,qy,qz`), `<solver>.csv` per run ([`run_table`]) and
/// `metrics.json` (`{"points", "runs": [RunRow…]}`) into `dir` (what
/// `jointly track --out` writes).
///
/// # Errors
/// [`ExperimentError::Io`] naming the file, [`ExperimentError::NonFinite`].
pub fn write_track_into(
    dir: &OutDir,
    model: &Model,
    trajectory: &Trajectory,
    runs: &[Run],
) -> Result<(), ExperimentError> {
    write_tasks_into(dir, model, std::slice::from_ref(trajectory), runs)
}

/// [`write_track_into`] for one trajectory per link task: `target.csv` is
/// the first task's (what the viewer draws); with several tasks each is
/// also written to `target-<task>.csv`, and `metrics.json` has each task's
/// errors under `tasks`.
///
/// # Errors
/// [`ExperimentError::Io`] naming the file, [`ExperimentError::NonFinite`].
pub fn write_tasks_into(
    dir: &OutDir,
    model: &Model,
    trajectories: &[Trajectory],
    runs: &[Run],
) -> Result<(), ExperimentError> {
    let rows: Vec<RunRow> = runs
        .iter()
        .map(|r| RunRow::new(r.solver.as_str(), &r.metrics()))
        .collect();
    let json = to_json(
        &TrackMetrics {
            points: trajectories.first().map_or(0, Trajectory::len),
            runs: &rows,
        },
        true,
    )?;
    if let Some(first) = trajectories.first() {
        dir.write("target.csv", write_trajectory(first).as_bytes())?;
    }
    if trajectories.len() > 1 {
        for (task, tr) in model.link_tasks().iter().zip(trajectories) {
            dir.write(
                &format!("target-{}.csv", slug(task.name())),
                write_trajectory(tr).as_bytes(),
            )?;
        }
    }
    for r in runs {
        dir.write(&run_file_name(r), run_table(model, r).as_bytes())?;
    }
    dir.write("metrics.json", json.as_bytes())?;
    Ok(())
}

/// [`write_track_into`] the directory `dir` (created if missing).
///
/// # Errors
/// As [`write_track_into`]; an empty `dir`.
pub fn write_track(
    dir: &Path,
    model: &Model,
    trajectory: &Trajectory,
    runs: &[Run],
) -> Result<(), ExperimentError> {
    write_track_into(&OutDir::create(dir)?, model, trajectory, runs)
}

/// [`write_tasks_into`] the directory `dir` (created if missing).
///
/// # Errors
/// As [`write_tasks_into`]; an empty `dir`.
pub fn write_tasks(
    dir: &Path,
    model: &Model,
    trajectories: &[Trajectory],
    runs: &[Run],
) -> Result<(), ExperimentError> {
    write_tasks_into(&OutDir::create(dir)?, model, trajectories, runs)
}

/// Writes every run's CSVs under `dir/<experiment>/<plane>/` (as
/// [`write_track_into`]), the plots of each run directory (with feature
/// `plots`: the path against the target, the iterations per point, the
/// task error, the orientation error of pose targets and each constraint's
/// error against time, like the paper's Fig. 4, on log scales), and
/// `dir/table.md` / `dir/metrics.json`.
///
/// # Errors
/// [`ExperimentError::Io`] naming the file, [`ExperimentError::NonFinite`].
pub fn write_compare(
    dir: &Path,
    model: &Model,
    results: &[ExperimentRuns],
    table: &str,
) -> Result<(), ExperimentError> {
    let root = OutDir::create(dir)?;
    let metrics: Vec<ExperimentRow<'_>> = results
        .iter()
        .map(|r| ExperimentRow {
            trajectory: r.experiment.as_str(),
            metrics: RunRow::new(r.solver.as_str(), &r.metrics()),
        })
        .collect();
    let json = to_json(&metrics, true)?;
    for e in Experiment::ALL {
        let block: Vec<&ExperimentRuns> = results.iter().filter(|r| r.experiment == e).collect();
        let Some(first) = block.first() else { continue };
        let edir = root.subdir(e.as_str())?;
        for (k, (plane, trajs, _)) in first.runs.iter().enumerate() {
            let sub = edir.subdir(plane.as_str())?;
            let runs: Vec<Run> = block
                .iter()
                .filter_map(|b| b.runs.get(k).map(|x| x.2.clone()))
                .collect();
            write_tasks_into(&sub, model, trajs, &runs)?;
            #[cfg(feature = "plots")]
            if let Some(traj) = trajs.first() {
                write_plots(&sub, model, e, *plane, traj, &runs)?;
            }
        }
    }
    root.write("table.md", table.as_bytes())?;
    root.write("metrics.json", json.as_bytes())?;
    Ok(())
}

/// The file stem of constraint `k`'s error plot: `constraint-<k+1>-<slug>`.
pub fn constraint_plot_name(k: usize, name: &str) -> String {
    format!("constraint-{}-{}", k + 1, slug(name))
}

/// The plots of one run directory: the path against the target, the
/// iterations per point, the task (and orientation) error and each
/// constraint's error against time.
#[cfg(feature = "plots")]
fn write_plots(
    sub: &OutDir,
    model: &Model,
    e: Experiment,
    plane: crate::trajectory::Plane,
    traj: &Trajectory,
    runs: &[Run],
) -> Result<(), ExperimentError> {
    use crate::plot::{plot_iterations, plot_log_series, plot_tracking};
    let io = |er: crate::plot::PlotError| ExperimentError::Io {
        path: sub.path().display().to_string(),
        message: er.to_string(),
    };
    let at = |name: &str| sub.path().join(name);
    let what = format!("{} — {} plane", e.title(), plane.as_str());
    let paths: Vec<(String, Vec<[f64; 3]>)> = runs
        .iter()
        .map(|r| {
            let reached = r.data.first_task().map(|s| s.reached.clone());
            (r.solver.label().to_string(), reached.unwrap_or_default())
        })
        .collect();
    plot_tracking(
        &at("path"),
        &format!("Tip path — {what}"),
        plane,
        Some(&traj.positions),
        &paths,
    )
    .map_err(io)?;
    let panels: Vec<crate::plot::IterationPanel> = runs
        .iter()
        .map(|r| {
            let pts = r
                .data
                .t
                .iter()
                .zip(&r.data.iterations)
                .zip(r.statuses())
                .map(|((t, i), s)| (*t, *i, s == "converged"))
                .collect();
            (r.solver.label().to_string(), pts)
        })
        .collect();
    plot_iterations(
        &at("iterations"),
        &format!("Iterations per point — {what}"),
        &panels,
    )
    .map_err(io)?;
    let task: Vec<(String, Vec<(f64, f64)>)> = runs
        .iter()
        .filter_map(|r| r.data.first_task().map(|s| (r, s)))
        .map(|(r, s)| {
            let pts = r
                .data
                .t
                .iter()
                .zip(s.targets.iter().zip(&s.reached))
                .map(|(t, (a, b))| {
                    let d = (0..3).map(|i| (a[i] - b[i]).powi(2)).sum::<f64>().sqrt();
                    (*t, 1000.0 * d)
                })
                .collect();
            (r.solver.label().to_string(), pts)
        })
        .collect();
    plot_log_series(
        &at("task-error"),
        &format!("Position error — {what}"),
        "t [s]",
        "|target − reached| [mm]",
        &task,
        1e-9,
    )
    .map_err(io)?;
    if traj.orientations.is_some() {
        let series: Vec<(String, Vec<(f64, f64)>)> = runs
            .iter()
            .filter_map(|r| r.data.first_task().map(|s| (r, s)))
            .map(|(r, s)| {
                let pts = r
                    .data
                    .t
                    .iter()
                    .zip(&s.orientation_errors)
                    .map(|(t, v)| (*t, *v))
                    .collect();
                (r.solver.label().to_string(), pts)
            })
            .collect();
        plot_log_series(
            &at("orientation-error"),
            &format!("Orientation error — {what}"),
            "t [s]",
            "angle to the target orientation [deg]",
            &series,
            1e-12,
        )
        .map_err(io)?;
    }
    for (k, name) in model.constraints().names().iter().enumerate() {
        let unit = if crate::runner::residual_scale(model, k) == 1.0 {
            "m"
        } else {
            "deg"
        };
        let series: Vec<(String, Vec<(f64, f64)>)> = runs
            .iter()
            .filter_map(|r| {
                r.data.constraint_residuals.get(name).map(|v| {
                    let pts = r.data.t.iter().zip(v).map(|(t, c)| (*t, *c)).collect();
                    (r.solver.label().to_string(), pts)
                })
            })
            .collect();
        plot_log_series(
            &at(&constraint_plot_name(k, name)),
            &format!("Constraint '{name}' error — {what}"),
            "t [s]",
            &format!("|error| [{unit}]"),
            &series,
            1e-16,
        )
        .map_err(io)?;
    }
    Ok(())
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;

    #[test]
    fn json_refuses_non_finite_numbers() {
        let e = to_json(&serde_json::json!({"a": [1.0, f64::NAN]}), false).unwrap_err();
        assert!(e.to_string().contains("a[1]"), "{e}");
        let e = to_json(&serde_json::json!({"b": {"c": f64::INFINITY}}), false).unwrap_err();
        assert!(e.to_string().contains("b.c"), "{e}");
        assert_eq!(
            to_json(&serde_json::json!({"a": 1.5}), false).unwrap(),
            "{\"a\":1.5}"
        );
    }

    #[test]
    fn csv_fields_are_quoted_when_needed() {
        assert_eq!(csv_field("j1"), "j1");
        assert_eq!(csv_field("a,b"), "\"a,b\"");
        assert_eq!(csv_field("say \"hi\""), "\"say \"\"hi\"\"\"");
        assert_eq!(csv_field(" pad"), "\" pad\"");
    }

    #[test]
    fn cells() {
        assert_eq!(cell(f64::NAN), "—");
        assert_eq!(cell(0.0), "0");
        assert_eq!(cell(4.0), "4");
        assert_eq!(cell(7.1e-5), "7.1e-5");
        assert_eq!(cell(0.00993), "0.0099");
        assert_eq!(cell(42.594), "42.59");
    }

    #[test]
    fn constraint_plot_names_are_safe() {
        assert_eq!(
            constraint_plot_name(0, "right_scapular_elevation"),
            "constraint-1-right_scapular_elevation"
        );
        assert_eq!(
            constraint_plot_name(4, "../../../../../../ESCAPED"),
            "constraint-5-ESCAPED"
        );
    }
}
