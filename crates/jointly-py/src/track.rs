//! `jointly.track`: a trajectory tracked point by point by several solvers
//! (jointly-eval's runner), with the paper's metrics.

use std::str::FromStr;
use std::sync::Arc;

use numpy::PyArray1;
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyString};

use jointly::SolverKind;
use jointly::eval::experiment::{ExperimentError, home_position};
use jointly::eval::runner;
use jointly::eval::trajectory::{
    DEFAULT_SIZE, Plane, Shape, Speed, Trajectory, TrajectorySpec, generate,
};

use crate::arrays::{self, array1, array2};
use crate::errors;
use crate::model::PyModel;
use crate::settings::{self, Family};

fn solver_list(solvers: Option<&Bound<'_, PyAny>>) -> PyResult<Vec<SolverKind>> {
    let Some(s) = solvers else {
        return Ok(SolverKind::all());
    };
    if s.is_none() {
        return Ok(SolverKind::all());
    }
    let names: Vec<String> = if let Ok(s) = s.cast::<PyString>() {
        s.to_str()?
            .split(',')
            .map(|x| x.trim().to_string())
            .collect()
    } else {
        s.extract()
            .map_err(|_| PyTypeError::new_err("solvers must be a list of solver names or a str"))?
    };
    let kinds = names
        .iter()
        .filter(|n| !n.is_empty())
        .map(|n| SolverKind::from_str(n).map_err(|e| PyValueError::new_err(e.to_string())))
        .collect::<PyResult<Vec<_>>>()?;
    if kinds.is_empty() {
        return Err(PyValueError::new_err("solvers is empty"));
    }
    Ok(kinds)
}

/// A trajectory from an (N, 4) array `t, x, y, z` or (N, 8) `t, x, y, z,
/// qw, qx, qy, qz`.
fn trajectory_from_array(obj: &Bound<'_, PyAny>) -> PyResult<Trajectory> {
    let a = arrays::floats(obj, "trajectory")?;
    let v = a.as_array();
    let shape = v.shape().to_vec();
    let (n, cols) = match shape.as_slice() {
        [n, c] if *c == 4 || *c == 8 => (*n, *c),
        _ => {
            return Err(PyValueError::new_err(format!(
                "trajectory must be 'circle', 'square' or an (N, 4) array t,x,y,z (or (N, 8) with qw,qx,qy,qz), got shape {}",
                arrays::shape_str(&shape)
            )));
        }
    };
    if n == 0 {
        return Err(PyValueError::new_err("trajectory has no samples"));
    }
    let mut t = Vec::with_capacity(n);
    let mut positions = Vec::with_capacity(n);
    let mut orientations = Vec::with_capacity(if cols == 8 { n } else { 0 });
    for (i, row) in v.outer_iter().enumerate() {
        let r: Vec<f64> = row.iter().copied().collect();
        if let Some(j) = r.iter().position(|x| !x.is_finite()) {
            return Err(PyValueError::new_err(format!(
                "trajectory[{i}] has a non-finite value at column {j}"
            )));
        }
        if let Some(&prev) = t.last()
            && r[0] <= prev
        {
            return Err(PyValueError::new_err(format!(
                "trajectory: the times must increase strictly, but t[{i}] = {} follows {prev}",
                r[0]
            )));
        }
        t.push(r[0]);
        positions.push([r[1], r[2], r[3]]);
        if cols == 8 {
            let q = [r[4], r[5], r[6], r[7]];
            if q.iter().map(|x| x * x).sum::<f64>() < 1e-24 {
                return Err(PyValueError::new_err(format!(
                    "trajectory[{i}]: the quaternion (qw, qx, qy, qz) is zero"
                )));
            }
            orientations.push(q);
        }
    }
    Ok(Trajectory {
        t,
        positions,
        orientations: (cols == 8).then_some(orientations),
    })
}

/// Tracks a trajectory with each solver, point by point from the previous
/// point's answer, starting at the model's home posture.
///
/// `trajectory`: "circle" or "square" (starting at the home tip position,
/// in `plane` "frontal" | "sagittal" | "horizontal", `speed` "constant" |
/// "variable", `size` m (default: the model file's, else 0.15), `points`
/// samples over `duration` s, `seed` of the variable speed), or an (N, 4)
/// array t,x,y,z ((N, 8) with qw,qx,qy,qz for pose tasks). `solvers`: a
/// list of names (default: every `jointly.solvers()`). `settings`: a dict
/// from solver name to its settings keywords.
///
/// Returns a dict: `t` (N,), `targets` (N, 3), `orientations` (N, 4) for
/// pose trajectories, `joints`, `constraints`, and `runs`, a dict by
/// solver name of dicts with `label`, `q` (N, n), `reached` (N, 3),
/// `iterations` (N,), `status` (N,) str, `converged` (N,) bool,
/// `constraint_errors` (a dict of (N,) arrays in degrees, m for prismatic
/// joints) and `metrics` (Table I: `iterations_median`, `iterations_iqr`,
/// `e3d_mm`, `constraint_errors_deg`, `smoothness`, `points`,
/// `failed_points`).
#[pyfunction]
#[pyo3(signature = (
    model, trajectory = None, solvers = None, plane = "frontal", speed = "constant",
    size = None, points = 201, duration = 10.0, seed = 42, settings = None
))]
#[allow(clippy::too_many_arguments)]
pub fn track<'py>(
    py: Python<'py>,
    model: &Bound<'py, PyModel>,
    trajectory: Option<&Bound<'py, PyAny>>,
    solvers: Option<&Bound<'py, PyAny>>,
    plane: &str,
    speed: &str,
    size: Option<f64>,
    points: usize,
    duration: f64,
    seed: u64,
    settings: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyDict>> {
    let pm = model.get();
    let m = Arc::clone(&pm.model);
    let kinds = solver_list(solvers)?;
    let traj = match trajectory {
        Some(obj) if !obj.is_none() && obj.cast::<PyString>().is_err() => {
            trajectory_from_array(obj)?
        }
        _ => {
            let shape_name: String = match trajectory {
                Some(obj) if !obj.is_none() => obj.extract()?,
                _ => "circle".to_string(),
            };
            let shape = Shape::from_str(&shape_name)
                .map_err(|e| PyValueError::new_err(format!("trajectory: {e}")))?;
            let plane =
                Plane::from_str(plane).map_err(|e| PyValueError::new_err(format!("plane: {e}")))?;
            let speed =
                Speed::from_str(speed).map_err(|e| PyValueError::new_err(format!("speed: {e}")))?;
            let start = home_position(&m).map_err(|e| errors::solve_error(&e))?;
            let mut spec = TrajectorySpec::new(shape, plane, start)
                .with_speed(speed)
                .with_seed(seed);
            spec.size = size.or(pm.experiment_size).unwrap_or(DEFAULT_SIZE);
            spec.points = points;
            spec.duration = duration;
            generate(&spec).map_err(|e| PyValueError::new_err(e.to_string()))?
        }
    };
    // per-solver settings
    let mut configs = Vec::with_capacity(kinds.len());
    if let Some(s) = settings {
        for key in s.keys() {
            let name: String = key
                .extract()
                .map_err(|_| PyTypeError::new_err("settings: keys are solver names"))?;
            if !kinds.iter().any(|k| k.as_str() == name) {
                return Err(PyValueError::new_err(format!(
                    "settings: '{name}' is not one of the solvers tracked"
                )));
            }
        }
    }
    for k in &kinds {
        let family = Family::of(k.as_str())?;
        let kw = match settings {
            Some(s) => match s.get_item(k.as_str())? {
                Some(d) => Some(d.cast_into::<PyDict>().map_err(|_| {
                    PyTypeError::new_err(format!("settings['{k}'] must be a dict of keywords"))
                })?),
                None => None,
            },
            None => None,
        };
        configs.push(settings::parse(
            family,
            kw.as_ref(),
            &format!("track() settings['{k}']"),
        )?);
    }

    let runs = py.detach(|| {
        kinds
            .iter()
            .zip(&configs)
            .map(|(k, cfg)| {
                let spec = k.spec(&cfg.config);
                runner::track(&m, &spec, cfg.config.settings, &traj, &mut || {})
            })
            .collect::<Result<Vec<_>, ExperimentError>>()
    });
    let runs = runs.map_err(|e| errors::experiment_error(&e))?;

    let n = traj.len();
    let dof = m.dof();
    let out = PyDict::new(py);
    out.set_item("t", array1(py, &traj.t))?;
    out.set_item(
        "targets",
        array2(py, traj.positions.iter().flatten().copied().collect(), n, 3)?,
    )?;
    if let Some(o) = &traj.orientations {
        out.set_item(
            "orientations",
            array2(py, o.iter().flatten().copied().collect(), n, 4)?,
        )?;
    }
    out.set_item(
        "joints",
        m.chain()
            .variable_names()
            .map(str::to_string)
            .collect::<Vec<_>>(),
    )?;
    out.set_item("constraints", m.constraints().names().to_vec())?;
    let np = py.import("numpy")?;
    let by_solver = PyDict::new(py);
    for (k, run) in kinds.iter().zip(&runs) {
        let r = PyDict::new(py);
        r.set_item("label", k.label())?;
        let rows = run.data.q.len();
        r.set_item(
            "q",
            array2(
                py,
                run.data.q.iter().flatten().copied().collect(),
                rows,
                dof,
            )?,
        )?;
        // the tracked link task's reached positions (the first link task)
        let reached = run
            .data
            .first_task()
            .map_or(&[][..], |t| t.reached.as_slice());
        r.set_item(
            "reached",
            array2(
                py,
                reached.iter().flatten().copied().collect(),
                reached.len(),
                3,
            )?,
        )?;
        r.set_item(
            "iterations",
            PyArray1::from_vec(
                py,
                run.data
                    .iterations
                    .iter()
                    .map(|&i| i as i64)
                    .collect::<Vec<i64>>(),
            ),
        )?;
        r.set_item(
            "status",
            np.call_method1("asarray", (PyList::new(py, run.statuses())?,))?,
        )?;
        r.set_item(
            "converged",
            PyArray1::from_vec(
                py,
                run.statuses()
                    .iter()
                    .map(|s| *s == "converged")
                    .collect::<Vec<bool>>(),
            ),
        )?;
        let ce = PyDict::new(py);
        for (name, series) in &run.data.constraint_residuals {
            ce.set_item(name, array1(py, series))?;
        }
        r.set_item("constraint_errors", ce)?;
        let metrics = run.metrics();
        let md = PyDict::new(py);
        md.set_item("points", metrics.points)?;
        md.set_item("iterations_median", metrics.iterations_median)?;
        md.set_item("iterations_iqr", metrics.iterations_iqr)?;
        md.set_item("e3d_mm", metrics.e3d_mm)?;
        let cd = PyDict::new(py);
        for (name, v) in &metrics.constraint_errors_deg {
            cd.set_item(name, v)?;
        }
        md.set_item("constraint_errors_deg", cd)?;
        md.set_item("smoothness", metrics.smoothness)?;
        md.set_item("failed_points", run.failed_points())?;
        r.set_item("metrics", md)?;
        by_solver.set_item(k.as_str(), r)?;
    }
    out.set_item("runs", by_solver)?;
    Ok(out)
}
