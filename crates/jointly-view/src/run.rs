//! A run directory (what `jointly track` and `compare` write) read and
//! checked against a model, with each sample's errors evaluated in Rust.
//!
//! Files: `target.csv` (`t,x,y,z` or `t,x,y,z,qw,qx,qy,qz`), one
//! `<solver>.csv` per solver (`t,<joint names…>` in rad or m, optionally a
//! last column `status`), and `metrics.json`, whose `runs[].solver` gives the
//! solvers' order (without it, every other `*.csv` is a solver, by name).

use std::path::Path;

use crate::error::ViewError;
use crate::scene::{Evaluator, Scene};

/// One solver's run over the samples.
#[derive(Debug, Clone, PartialEq)]
pub struct SolverRun {
    /// Solver name (the CSV's file stem).
    pub name: String,
    /// q at each sample, in [`Scene::variables`] order.
    pub q: Vec<Vec<f64>>,
    /// Per-sample solve status when the CSV has a `status` column.
    pub status: Option<Vec<String>>,
    /// `constraint_errors[c][k]`: residual of constraint `c` at sample `k`
    /// (display units: degrees for angular dependent joints, else metres).
    pub constraint_errors: Vec<Vec<f64>>,
    /// Distance from the tip to the target at each sample (mm).
    pub task_error_mm: Vec<f64>,
    /// Angle between the tip and target orientations (degrees), when the
    /// target has an orientation.
    pub orientation_error_deg: Option<Vec<f64>>,
}

/// A run: the target path and every solver's postures, sample by sample.
#[derive(Debug, Clone, PartialEq)]
pub struct Run {
    /// Label shown in the page (the directory's name).
    pub label: String,
    /// Time stamps (s), from `target.csv`.
    pub t: Vec<f64>,
    /// Target positions.
    pub target: Vec<[f64; 3]>,
    /// Target orientations (`w, x, y, z`), when given.
    pub target_quat: Option<Vec<[f64; 4]>>,
    /// The solvers, in the run's order.
    pub solvers: Vec<SolverRun>,
}

impl Run {
    /// Number of samples.
    pub fn samples(&self) -> usize {
        self.t.len()
    }
}

/// A CSV table: header, numeric rows and, when the last column is named
/// `status` and is not one of `keep_as_number`, that column as text.
struct Table {
    header: Vec<String>,
    rows: Vec<Vec<f64>>,
    /// 1-based line of each row.
    lines: Vec<usize>,
    status: Option<Vec<String>>,
}

fn read_text(path: &Path) -> Result<String, ViewError> {
    std::fs::read_to_string(path).map_err(|e| ViewError::Io {
        path: path.display().to_string(),
        message: e.to_string(),
    })
}

fn parse_table(file: &str, text: &str, status_column: bool) -> Result<Table, ViewError> {
    let csv = |line: usize, message: String| ViewError::Csv {
        file: file.to_string(),
        line,
        message,
    };
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim()))
        .filter(|(_, l)| !l.is_empty() && !l.starts_with('#'));
    let Some((_, head)) = lines.next() else {
        return Err(csv(1, "empty file (no header)".into()));
    };
    let mut header: Vec<String> = head.split(',').map(|s| s.trim().to_string()).collect();
    let has_status = status_column && header.last().is_some_and(|h| h == "status");
    if has_status {
        header.pop();
    }
    let width = header.len();
    let mut rows = Vec::new();
    let mut line_numbers = Vec::new();
    let mut status = has_status.then(Vec::new);
    for (n, line) in lines {
        let cells: Vec<&str> = line.split(',').map(str::trim).collect();
        let expected = width + usize::from(has_status);
        if cells.len() != expected {
            return Err(csv(
                n,
                format!("{} values, the header has {expected} columns", cells.len()),
            ));
        }
        let mut row = Vec::with_capacity(width);
        for (c, cell) in cells[..width].iter().enumerate() {
            let v: f64 = cell.parse().map_err(|_| {
                csv(
                    n,
                    format!("column {} '{}': '{cell}' is not a number", c + 1, header[c]),
                )
            })?;
            if !v.is_finite() {
                return Err(csv(
                    n,
                    format!("column {} '{}': '{cell}' is not finite", c + 1, header[c]),
                ));
            }
            row.push(v);
        }
        if let (Some(s), Some(cell)) = (status.as_mut(), cells.last()) {
            s.push((*cell).to_string());
        }
        rows.push(row);
        line_numbers.push(n);
    }
    if rows.is_empty() {
        return Err(csv(1, "no data rows".into()));
    }
    Ok(Table {
        header,
        rows,
        lines: line_numbers,
        status,
    })
}

/// Reads `target.csv`: times, positions and optional orientations.
type Target = (Vec<f64>, Vec<[f64; 3]>, Option<Vec<[f64; 4]>>);

fn read_target(path: &Path) -> Result<Target, ViewError> {
    let file = path.display().to_string();
    let table = parse_table(&file, &read_text(path)?, false)?;
    const POSITION: [&str; 4] = ["t", "x", "y", "z"];
    const POSE: [&str; 8] = ["t", "x", "y", "z", "qw", "qx", "qy", "qz"];
    let expected: &[&str] = if table.header.len() > 4 {
        &POSE
    } else {
        &POSITION
    };
    for (i, h) in table.header.iter().enumerate() {
        if expected.get(i) != Some(&h.as_str()) {
            return Err(ViewError::Csv {
                file,
                line: 1,
                message: format!(
                    "column {} '{h}' is unexpected: a target is t,x,y,z or t,x,y,z,qw,qx,qy,qz",
                    i + 1
                ),
            });
        }
    }
    if table.header.len() != expected.len() {
        return Err(ViewError::Csv {
            file,
            line: 1,
            message: format!(
                "header '{}' is incomplete: a target is t,x,y,z or t,x,y,z,qw,qx,qy,qz",
                table.header.join(",")
            ),
        });
    }
    let t = table.rows.iter().map(|r| r[0]).collect();
    let p = table.rows.iter().map(|r| [r[1], r[2], r[3]]).collect();
    let q = (table.header.len() == 8).then(|| {
        table
            .rows
            .iter()
            .map(|r| [r[4], r[5], r[6], r[7]])
            .collect()
    });
    Ok((t, p, q))
}

/// The solvers of a run directory, in order: `metrics.json`'s `runs[].solver`
/// when it lists them, else every `*.csv` but `target.csv`, by name.
fn solver_names(dir: &Path, warnings: &mut Vec<String>) -> Result<Vec<String>, ViewError> {
    let metrics = dir.join("metrics.json");
    if metrics.is_file() {
        let listed = read_text(&metrics).ok().and_then(|text| {
            let v: serde_json::Value = serde_json::from_str(&text).ok()?;
            let runs = v.get("runs")?.as_array()?;
            runs.iter()
                .map(|r| r.get("solver").and_then(|s| s.as_str()).map(str::to_string))
                .collect::<Option<Vec<String>>>()
        });
        match listed {
            Some(names) if !names.is_empty() => {
                let mut found = Vec::new();
                for n in names {
                    if dir.join(format!("{n}.csv")).is_file() {
                        found.push(n);
                    } else {
                        warnings.push(format!(
                            "{}: solver '{n}' has no {n}.csv; left out",
                            metrics.display()
                        ));
                    }
                }
                if !found.is_empty() {
                    return Ok(found);
                }
            }
            _ => warnings.push(format!(
                "{}: no runs[].solver list; taking every CSV but target.csv",
                metrics.display()
            )),
        }
    }
    let entries = std::fs::read_dir(dir).map_err(|e| ViewError::Io {
        path: dir.display().to_string(),
        message: e.to_string(),
    })?;
    let mut names: Vec<String> = entries
        .filter_map(Result::ok)
        .filter_map(|e| {
            let name = e.file_name().to_string_lossy().to_string();
            let stem = name.strip_suffix(".csv")?;
            (stem != "target" && !stem.is_empty()).then(|| stem.to_string())
        })
        .collect();
    names.sort();
    Ok(names)
}

/// Reads and checks a run directory against `scene` and evaluates every
/// sample with `eval` (the same model). Problems that do not make the run
/// unusable (a stale `metrics.json`) are appended to `warnings`.
///
/// # Errors
/// A missing or malformed file; a solver CSV whose columns are not the
/// model's joints ([`ViewError::UnknownColumn`] names the first column that
/// is not a joint, [`ViewError::MissingColumn`] the first joint without a
/// column); row counts or time stamps that differ from `target.csv`.
pub fn read_run(
    dir: &Path,
    scene: &Scene,
    eval: &mut Evaluator<'_>,
    warnings: &mut Vec<String>,
) -> Result<Run, ViewError> {
    let run_err = |message: String| ViewError::Run {
        dir: dir.display().to_string(),
        message,
    };
    if !dir.is_dir() {
        return Err(run_err("not a directory".into()));
    }
    let target_path = dir.join("target.csv");
    if !target_path.is_file() {
        return Err(run_err(
            "no target.csv (a run directory is what `jointly track --out` writes)".into(),
        ));
    }
    let (t, target, target_quat) = read_target(&target_path)?;
    let names = solver_names(dir, warnings)?;
    if names.is_empty() {
        return Err(run_err("no solver CSV beside target.csv".into()));
    }
    let joints = scene.variables.join(", ");
    let mut solvers = Vec::with_capacity(names.len());
    for name in names {
        let path = dir.join(format!("{name}.csv"));
        let file = path.display().to_string();
        let table = parse_table(&file, &read_text(&path)?, true)?;
        if table.header.first().map(String::as_str) != Some("t") {
            return Err(ViewError::Csv {
                file,
                line: 1,
                message: format!(
                    "the first column is '{}', expected 't'",
                    table.header.first().map_or("", String::as_str)
                ),
            });
        }
        // Column c + 1 of the CSV holds variable columns[c].
        let mut columns = Vec::with_capacity(table.header.len() - 1);
        for (i, h) in table.header.iter().enumerate().skip(1) {
            let Some(v) = scene.variables.iter().position(|n| n == h) else {
                return Err(ViewError::UnknownColumn {
                    file,
                    index: i + 1,
                    column: h.clone(),
                    model: scene.name.clone(),
                    joints,
                });
            };
            if columns.contains(&v) {
                return Err(ViewError::Csv {
                    file,
                    line: 1,
                    message: format!("column {} '{h}' appears twice", i + 1),
                });
            }
            columns.push(v);
        }
        if let Some(missing) = (0..scene.variables.len()).find(|v| !columns.contains(v)) {
            return Err(ViewError::MissingColumn {
                file,
                joint: scene.variables[missing].clone(),
                model: scene.name.clone(),
            });
        }
        if table.rows.len() != t.len() {
            return Err(run_err(format!(
                "{name}.csv has {} rows, target.csv has {}",
                table.rows.len(),
                t.len()
            )));
        }
        let mut q = Vec::with_capacity(t.len());
        for (k, row) in table.rows.iter().enumerate() {
            if (row[0] - t[k]).abs() > 1e-9 * t[k].abs().max(1.0) {
                return Err(ViewError::Csv {
                    file,
                    line: table.lines[k],
                    message: format!(
                        "t = {} but target.csv has t = {} at this sample",
                        row[0], t[k]
                    ),
                });
            }
            let mut qk = vec![0.0; scene.variables.len()];
            for (c, &v) in columns.iter().enumerate() {
                qk[v] = row[c + 1];
            }
            q.push(qk);
        }
        let mut constraint_errors = vec![Vec::with_capacity(t.len()); scene.constraints.len()];
        let mut task_error_mm = Vec::with_capacity(t.len());
        let mut orientation_error_deg = target_quat.as_ref().map(|_| Vec::with_capacity(t.len()));
        for (k, qk) in q.iter().enumerate() {
            let e = eval.evaluate(qk)?;
            for (series, r) in constraint_errors.iter_mut().zip(e.residuals) {
                series.push(*r);
            }
            let d: f64 = (0..3)
                .map(|i| (e.tip[i] - target[k][i]).powi(2))
                .sum::<f64>()
                .sqrt();
            task_error_mm.push(1000.0 * d);
            if let (Some(out), Some(tq)) = (orientation_error_deg.as_mut(), target_quat.as_ref()) {
                out.push(quaternion_angle_deg(&e.quaternion, &tq[k]));
            }
        }
        solvers.push(SolverRun {
            name,
            q,
            status: table.status,
            constraint_errors,
            task_error_mm,
            orientation_error_deg,
        });
    }
    let label = dir.file_name().map_or_else(
        || dir.display().to_string(),
        |n| n.to_string_lossy().to_string(),
    );
    Ok(Run {
        label,
        t,
        target,
        target_quat,
        solvers,
    })
}

/// The rotation angle between two quaternions (`w, x, y, z`; need not be
/// normalised), in degrees: `2·atan2(|v|, |w|)` of `conj(a)·b`, accurate
/// for small angles too (an `acos` of the dot product loses everything
/// below ~1e-8 rad).
fn quaternion_angle_deg(a: &[f64; 4], b: &[f64; 4]) -> f64 {
    let [aw, ax, ay, az] = *a;
    let [bw, bx, by, bz] = *b;
    let w = aw * bw + ax * bx + ay * by + az * bz;
    // a.w·b.v − b.w·a.v − a.v × b.v
    let v = [
        aw * bx - bw * ax - (ay * bz - az * by),
        aw * by - bw * ay - (az * bx - ax * bz),
        aw * bz - bw * az - (ax * by - ay * bx),
    ];
    let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    if n == 0.0 && w == 0.0 {
        return f64::NAN;
    }
    (2.0 * n.atan2(w.abs())).to_degrees()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tables_with_and_without_status() {
        let t = parse_table(
            "a.csv",
            "# c\nt,j1,status\n0,1,converged\n\n1,2,max_iterations\n",
            true,
        )
        .unwrap();
        assert_eq!(t.header, ["t", "j1"]);
        assert_eq!(t.rows, [vec![0.0, 1.0], vec![1.0, 2.0]]);
        assert_eq!(t.lines, [3, 5]);
        assert_eq!(t.status.unwrap(), ["converged", "max_iterations"]);
        let e = parse_table("a.csv", "t,j1\n0,x\n", true).err().unwrap();
        assert_eq!(e.to_string(), "a.csv:2: column 2 'j1': 'x' is not a number");
        let e = parse_table("a.csv", "t,j1\n0,1,2\n", true).err().unwrap();
        assert!(e.to_string().starts_with("a.csv:2:"), "{e}");
        assert!(parse_table("a.csv", "t,j1\n", true).is_err());
        assert!(parse_table("a.csv", "", true).is_err());
        assert!(parse_table("a.csv", "t,j1\n0,inf\n", true).is_err());
    }

    #[test]
    fn quaternion_angle() {
        let id = [1.0, 0.0, 0.0, 0.0];
        assert!(quaternion_angle_deg(&id, &[-1.0, 0.0, 0.0, 0.0]).abs() < 1e-12);
        let h = std::f64::consts::FRAC_PI_4;
        let z90 = [h.cos(), 0.0, 0.0, h.sin()];
        assert!((quaternion_angle_deg(&id, &z90) - 90.0).abs() < 1e-9);
        // Small angles survive (1e-9 rad about x), and scale does not matter.
        let e = 1e-9_f64;
        let small = [2.0 * (e / 2.0).cos(), 2.0 * (e / 2.0).sin(), 0.0, 0.0];
        let got = quaternion_angle_deg(&z90, &mul(&z90, &small)).to_radians();
        assert!((got - e).abs() < 1e-15, "{got}");
        assert!(quaternion_angle_deg(&id, &[0.0; 4]).is_nan());
    }

    fn mul(a: &[f64; 4], b: &[f64; 4]) -> [f64; 4] {
        [
            a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3],
            a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
            a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1],
            a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0],
        ]
    }
}
