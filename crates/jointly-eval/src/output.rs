//! Tables, JSON rows, CSV files and plots of experiment results (what
//! `jointly track`, `compare` and `reproduce` write).

use std::collections::BTreeMap;
use std::fs;
use std::path::Path;

use jointly_core::Model;
use serde::Serialize;

use crate::csv::{write_joint_table, write_trajectory};
use crate::experiment::{Experiment, ExperimentError, ExperimentRuns, paper_row};
use crate::metrics::RunMetrics;
#[cfg(feature = "plots")]
use crate::plot::{plot_paths, plot_series};
use crate::runner::Run;
use crate::trajectory::Trajectory;

/// One row of `--json` output of `jointly track`.
#[derive(Debug, Clone, Serialize)]
pub struct RunRow {
    /// Solver name.
    pub solver: String,
    /// Median iterations per point.
    pub iterations_median: f64,
    /// IQR of iterations per point.
    pub iterations_iqr: f64,
    /// Max task error (mm).
    pub e3d_mm: f64,
    /// Max |residual| per constraint (deg for angular joints).
    pub constraint_errors_deg: BTreeMap<String, f64>,
    /// S_M.
    pub smoothness: f64,
}

impl RunRow {
    /// A row from a solver name and its metrics.
    pub fn new(solver: &str, m: &RunMetrics) -> Self {
        Self {
            solver: solver.to_string(),
            iterations_median: m.iterations_median,
            iterations_iqr: m.iterations_iqr,
            e3d_mm: m.e3d_mm,
            constraint_errors_deg: m.constraint_errors_deg.clone(),
            smoothness: m.smoothness,
        }
    }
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
    /// Median iterations per point (pooled over planes).
    pub iterations_median: f64,
    /// IQR of iterations per point.
    pub iterations_iqr: f64,
    /// Max task error over the planes (mm).
    pub e3d_mm: f64,
    /// Max |θ1 − SHR(β_h)| (deg): the polynomial constraint.
    pub e_theta1_deg: f64,
    /// Max |θ2' + θ2| (deg): the mirror constraint.
    pub e_theta2_deg: f64,
    /// S_M, mean over planes.
    pub smoothness: f64,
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

fn num(v: f64) -> String {
    if v.is_nan() {
        "n/a".into()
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

fn iters(median: f64, iqr: f64) -> String {
    format!("{} ({})", num(median), num(iqr))
}

/// Markdown Table I with the paper's numbers beside ours.
pub fn table_markdown(rows: &[TableRow]) -> String {
    let mut s = String::new();
    for e in Experiment::ALL {
        let block: Vec<&TableRow> = rows.iter().filter(|r| r.trajectory == e.as_str()).collect();
        if block.is_empty() {
            continue;
        }
        s.push_str(&format!("\n### {}\n\n", e.title()));
        s.push_str("| Algorithm | I# | E3D mm | Eθ1 ° | Eθ2 ° | S_M | paper I# | paper E3D | paper Eθ1 | paper Eθ2 | paper S_M |\n");
        s.push_str("|---|---|---|---|---|---|---|---|---|---|---|\n");
        for r in block {
            let paper = paper_row(e, &r.solver);
            let label = r.label.as_str();
            let p = match paper {
                Some(p) => format!(
                    "{} | {} | {} | {} | {}",
                    iters(p[0], p[1]),
                    num(p[2]),
                    num(p[3]),
                    num(p[4]),
                    num(p[5])
                ),
                None => "— | — | — | — | —".into(),
            };
            s.push_str(&format!(
                "| {label} | {} | {} | {} | {} | {} | {p} |\n",
                iters(r.iterations_median, r.iterations_iqr),
                num(r.e3d_mm),
                num(r.e_theta1_deg),
                num(r.e_theta2_deg),
                num(r.smoothness),
            ));
        }
    }
    s
}

/// A generic comparison table (any model): I#, E3D, max |c| over all
/// constraints, S_M, per experiment and solver.
pub fn compare_markdown(results: &[ExperimentRuns]) -> String {
    let mut s = String::new();
    for e in Experiment::ALL {
        let block: Vec<&ExperimentRuns> = results.iter().filter(|r| r.experiment == e).collect();
        if block.is_empty() {
            continue;
        }
        s.push_str(&format!(
            "\n### {} (aggregated over frontal, sagittal, horizontal)\n\n",
            e.title()
        ));
        s.push_str("| Solver | I# | E3D mm | max constraint error (° or m) | S_M |\n|---|---|---|---|---|\n");
        for r in block {
            let m = r.metrics();
            let worst = m
                .constraint_errors_deg
                .values()
                .fold(0.0_f64, |a, &b| a.max(b));
            s.push_str(&format!(
                "| {} | {} | {} | {} | {} |\n",
                r.solver.label(),
                iters(m.iterations_median, m.iterations_iqr),
                num(m.e3d_mm),
                num(worst),
                num(m.smoothness)
            ));
        }
    }
    s
}

fn io(path: &Path, e: impl std::fmt::Display) -> ExperimentError {
    ExperimentError::Io {
        path: path.display().to_string(),
        message: e.to_string(),
    }
}

/// Writes a file, creating its directory.
///
/// # Errors
/// [`ExperimentError::Io`] naming the file.
pub fn write_file(path: &Path, text: &str) -> Result<(), ExperimentError> {
    if let Some(dir) = path.parent() {
        fs::create_dir_all(dir).map_err(|e| io(dir, e))?;
    }
    fs::write(path, text).map_err(|e| io(path, e))
}

/// Writes `dir/target.csv`, `dir/<solver>.csv` per run and `dir/metrics.json`
/// (what `jointly track --out` writes).
///
/// # Errors
/// [`ExperimentError::Io`] naming the file.
pub fn write_track(
    dir: &Path,
    model: &Model,
    trajectory: &Trajectory,
    runs: &[Run],
) -> Result<(), ExperimentError> {
    write_file(&dir.join("target.csv"), &write_trajectory(trajectory))?;
    let names: Vec<String> = model.chain().variable_names().map(String::from).collect();
    for r in runs {
        let table = write_joint_table(&names, &r.data.t, &r.data.q);
        write_file(&dir.join(format!("{}.csv", r.solver.as_str())), &table)?;
    }
    let rows: Vec<RunRow> = runs
        .iter()
        .map(|r| RunRow::new(r.solver.as_str(), &r.metrics()))
        .collect();
    let json = serde_json::to_string_pretty(&serde_json::json!({ "runs": rows }))
        .map_err(|e| io(dir, e))?;
    write_file(&dir.join("metrics.json"), &json)
}

/// Writes every run's CSVs under `dir/<experiment>/<plane>/`, the plots
/// (constraint error vs time like the paper's Fig. 4, on a log10 scale so
/// that all solvers show; task path against the target; iterations per
/// point) and `dir/table.md` / `dir/metrics.json`.
///
/// # Errors
/// [`ExperimentError::Io`] naming the file.
pub fn write_compare(
    dir: &Path,
    model: &Model,
    results: &[ExperimentRuns],
    table: &str,
) -> Result<(), ExperimentError> {
    for e in Experiment::ALL {
        let block: Vec<&ExperimentRuns> = results.iter().filter(|r| r.experiment == e).collect();
        let Some(first) = block.first() else { continue };
        for (k, (plane, traj, _)) in first.runs.iter().enumerate() {
            let sub = dir.join(e.as_str()).join(plane.as_str());
            let runs: Vec<Run> = block
                .iter()
                .filter_map(|b| b.runs.get(k).map(|x| x.2.clone()))
                .collect();
            write_track(&sub, model, traj, &runs)?;
            #[cfg(feature = "plots")]
            write_plots(&sub, model, e, *plane, traj, &runs)?;
        }
    }
    write_file(&dir.join("table.md"), table)?;
    let metrics: Vec<serde_json::Value> = results
        .iter()
        .map(|r| {
            serde_json::json!({
                "trajectory": r.experiment.as_str(),
                "metrics": RunRow::new(r.solver.as_str(), &r.metrics()),
            })
        })
        .collect();
    let json = serde_json::to_string_pretty(&metrics).map_err(|e| io(dir, e))?;
    write_file(&dir.join("metrics.json"), &json)
}

/// The plots of one run directory: the path against the target, the
/// iterations per point and each constraint's error against time.
#[cfg(feature = "plots")]
fn write_plots(
    sub: &Path,
    model: &Model,
    e: Experiment,
    plane: crate::trajectory::Plane,
    traj: &Trajectory,
    runs: &[Run],
) -> Result<(), ExperimentError> {
    let plane = &plane;
    // path against target
    let mut paths = vec![("target".to_string(), traj.positions.clone())];
    for r in runs {
        paths.push((r.solver.label().to_string(), r.data.reached.clone()));
    }
    plot_paths(
        &sub.join("path"),
        &format!("{} — {} plane", e.title(), plane.as_str()),
        *plane,
        &paths,
    )
    .map_err(|er| io(sub, er))?;
    // iterations per point
    let series: Vec<(String, Vec<(f64, f64)>)> = runs
        .iter()
        .map(|r| {
            let pts = r
                .data
                .t
                .iter()
                .zip(&r.data.iterations)
                .map(|(t, i)| (*t, *i as f64))
                .collect();
            (r.solver.label().to_string(), pts)
        })
        .collect();
    plot_series(
        &sub.join("iterations"),
        &format!("Iterations per point — {} {}", e.as_str(), plane.as_str()),
        "t [s]",
        "iterations",
        &series,
    )
    .map_err(|er| io(sub, er))?;
    // constraint errors vs time (Fig. 4)
    for name in model.constraints().names().iter() {
        let series: Vec<(String, Vec<(f64, f64)>)> = runs
            .iter()
            .filter_map(|r| {
                r.data.constraint_residuals.get(name).map(|v| {
                    // log scale: the solvers span 1e-10° to 10°
                    let pts = r
                        .data
                        .t
                        .iter()
                        .zip(v)
                        .map(|(t, c)| (*t, c.abs().max(1e-12).log10()))
                        .collect();
                    (r.solver.label().to_string(), pts)
                })
            })
            .collect();
        plot_series(
            &sub.join(format!("constraint-{name}")),
            &format!(
                "|{name}| constraint error — {} {}",
                e.as_str(),
                plane.as_str()
            ),
            "t [s]",
            "log10 |error| [deg] (floor 1e-12)",
            &series,
        )
        .map_err(|er| io(sub, er))?;
    }
    Ok(())
}
