//! `jointly.Solver` (one solver bound to a model, reused across solves)
//! and `jointly.Result` (the outcome of one solve).

use std::sync::{Arc, Mutex};
use std::time::Instant;

use numpy::{PyArray1, PyArrayMethods};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};

use jointly::Model;
use jointly::solver::{Report, Solver, Target, TaskError};

use crate::arrays::{self, array1};
use crate::errors;
use crate::model::PyModel;
use crate::settings::{self, Cfg, Family};

struct State {
    solver: Box<dyn Solver>,
    report: Report,
    target: Target,
    q: Vec<f64>,
}

/// An IK solver bound to one model, built by `Model.solver(kind,
/// **settings)`. Build it once and reuse it: `solve_into` allocates nothing
/// in Rust. Not for concurrent use from several threads at once (calls
/// wait for each other); build one per thread.
#[pyclass(frozen, name = "Solver", module = "jointly")]
pub struct PySolver {
    model: Arc<Model>,
    py_model: Py<PyModel>,
    family: Family,
    cfg: Cfg,
    state: Mutex<State>,
}

impl PySolver {
    /// Builds the solver (settings validated here).
    pub fn new(model: &Bound<'_, PyModel>, family: Family, cfg: Cfg) -> PyResult<Self> {
        let Some(kind) = family.kind() else {
            return Err(PyValueError::new_err("'global' has no Solver object"));
        };
        let m = Arc::clone(&model.get().model);
        let solver = kind
            .build_with(Arc::clone(&m), &cfg.config)
            .map_err(|e| errors::model_error(&e))?;
        let first = m.link_tasks().first().map(|t| t.kind()).unwrap_or_default();
        let goal = match first {
            jointly::TaskKind::Pose => jointly::solver::Goal::pose([0.0; 3], [1.0, 0.0, 0.0, 0.0]),
            _ => jointly::solver::Goal::position([0.0; 3]),
        };
        let state = State {
            report: Report::for_model(&m),
            target: Target::single(goal),
            q: m.home().to_vec(),
            solver,
        };
        Ok(Self {
            model: m,
            py_model: model.clone().unbind(),
            family,
            cfg,
            state: Mutex::new(state),
        })
    }
}

fn check_seed(seed: &[f64]) -> PyResult<()> {
    match seed.iter().position(|x| !x.is_finite()) {
        Some(i) => Err(PyValueError::new_err(format!(
            "seed has a non-finite value at index {i}"
        ))),
        None => Ok(()),
    }
}

impl PySolver {
    /// `q` as the float64 (n,) array that `method` writes into.
    fn q_in_place<'a, 'py>(
        &self,
        q: &'a Bound<'py, PyAny>,
        method: &str,
    ) -> PyResult<&'a Bound<'py, PyArray1<f64>>> {
        q.cast::<PyArray1<f64>>().map_err(|_| {
            PyTypeError::new_err(format!(
                "q must be a float64 numpy array of shape ({},) ({method} writes into it)",
                self.model.dof()
            ))
        })
    }
}

#[pymethods]
impl PySolver {
    /// The solver's name (`priority`, `cpg`, `qp`, …).
    #[getter]
    fn name(&self) -> &'static str {
        self.family.name()
    }

    /// The model this solver is bound to.
    #[getter]
    fn model(&self, py: Python<'_>) -> Py<PyModel> {
        self.py_model.clone_ref(py)
    }

    /// The settings in use (keyword → value, as `jointly.settings(kind)`).
    #[getter]
    fn settings<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        settings::to_dict(py, self.family, &self.cfg)
    }

    /// Solves `target` from `seed` (default: the model's home posture) and
    /// returns a `Result` (q is a new array). `target`: 3 numbers (x, y, z)
    /// for a position task, 7 (x, y, z, qw, qx, qy, qz) for a pose task; for
    /// k link tasks a (k, 3|7) array, a list of k goals or a dict from task
    /// name to goal.
    #[pyo3(signature = (target, seed = None))]
    fn solve(
        &self,
        py: Python<'_>,
        target: &Bound<'_, PyAny>,
        seed: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<PySolveResult> {
        let mut guard = self.state.lock().map_err(|_| errors::poisoned())?;
        let st = &mut *guard;
        arrays::fill_target(target, &self.model, &mut st.target)?;
        match seed {
            None => st.q.copy_from_slice(self.model.home()),
            Some(s) => {
                arrays::vector_into(s, "seed", &mut st.q)?;
                check_seed(&st.q)?;
            }
        }
        st.solver
            .solve_into(&mut st.q, &st.target, &mut st.report)
            .map_err(|e| errors::solve_error(&e))?;
        Ok(PySolveResult::new(py, &st.report, &st.q))
    }

    /// Solves `target` from `q` and writes the answer into `q` in place (a
    /// float64, contiguous, writable (n,) array). Returns the status name.
    /// Allocates nothing in Rust after the first call: for control loops.
    /// `Solver.last` gives the full result of the last solve.
    fn solve_into<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        target: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyString>> {
        let arr = self.q_in_place(q, "solve_into")?;
        let mut guard = self.state.lock().map_err(|_| errors::poisoned())?;
        let st = &mut *guard;
        // Element-wise copies in and out (no numpy borrow tracking, which
        // allocates): any strides work, and nothing is allocated in Rust.
        arrays::read_vector(arr.as_any(), "q", &mut st.q)?;
        arrays::fill_target(target, &self.model, &mut st.target)?;
        st.solver
            .solve_into(&mut st.q, &st.target, &mut st.report)
            .map_err(|e| errors::solve_error(&e))?;
        array1(py, &st.q)
            .copy_to(arr)
            .map_err(|e| PyValueError::new_err(format!("q: {}", e.value(py))))?;
        Ok(PyString::intern(py, st.report.status.as_str()))
    }

    /// One iteration from `q` towards `target`, applied to `q` in place (a
    /// float64 (n,) array): for a control loop that steps once per tick.
    /// Returns the errors measured at `q` before the step: a dict with
    /// `position_error` (m), `orientation_error` (rad), `constraint_error`
    /// (largest |c|) and `step_norm` (∞-norm of the step applied).
    fn step<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        target: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let arr = self.q_in_place(q, "step")?;
        let mut guard = self.state.lock().map_err(|_| errors::poisoned())?;
        let st = &mut *guard;
        arrays::read_vector(arr.as_any(), "q", &mut st.q)?;
        arrays::fill_target(target, &self.model, &mut st.target)?;
        let info = st
            .solver
            .step(&mut st.q, &st.target)
            .map_err(|e| errors::solve_error(&e))?;
        array1(py, &st.q)
            .copy_to(arr)
            .map_err(|e| PyValueError::new_err(format!("q: {}", e.value(py))))?;
        let d = PyDict::new(py);
        d.set_item("position_error", info.position_error)?;
        d.set_item("orientation_error", info.orientation_error)?;
        d.set_item("constraint_error", info.constraint_error)?;
        d.set_item("step_norm", info.step_norm)?;
        Ok(d)
    }

    /// The `Result` of the last `solve` or `solve_into`.
    #[getter]
    fn last(&self, py: Python<'_>) -> PyResult<PySolveResult> {
        let st = self.state.lock().map_err(|_| errors::poisoned())?;
        Ok(PySolveResult::new(py, &st.report, &st.q))
    }

    /// Mean time of one solve measured inside Rust (µs): `repeat` solves of
    /// `target` from `seed` (default home), no Python in the loop. Compare
    /// with `timeit` of `solve` to see the binding's overhead.
    #[pyo3(signature = (target, seed = None, repeat = 1000))]
    fn time_solve(
        &self,
        target: &Bound<'_, PyAny>,
        seed: Option<&Bound<'_, PyAny>>,
        repeat: usize,
    ) -> PyResult<f64> {
        if repeat == 0 {
            return Err(PyValueError::new_err("repeat must be at least 1"));
        }
        let mut guard = self.state.lock().map_err(|_| errors::poisoned())?;
        let st = &mut *guard;
        arrays::fill_target(target, &self.model, &mut st.target)?;
        let mut start = self.model.home().to_vec();
        if let Some(s) = seed {
            arrays::vector_into(s, "seed", &mut start)?;
            check_seed(&start)?;
        }
        let t0 = Instant::now();
        for _ in 0..repeat {
            st.q.copy_from_slice(&start);
            st.solver
                .solve_into(&mut st.q, &st.target, &mut st.report)
                .map_err(|e| errors::solve_error(&e))?;
        }
        Ok(t0.elapsed().as_secs_f64() * 1e6 / repeat as f64)
    }

    fn __repr__(&self) -> String {
        format!(
            "<jointly.Solver '{}' for model '{}'>",
            self.family.name(),
            self.model.name()
        )
    }
}

/// The outcome of one solve.
#[pyclass(frozen, name = "Result", module = "jointly")]
pub struct PySolveResult {
    status: &'static str,
    message: String,
    q: Py<PyArray1<f64>>,
    iterations: usize,
    task_error: f64,
    orientation_error: f64,
    constraint_errors: Vec<(String, f64)>,
    tasks: Vec<(String, TaskError)>,
    time_us: f64,
}

impl PySolveResult {
    fn new(py: Python<'_>, r: &Report, q: &[f64]) -> Self {
        Self {
            status: r.status.as_str(),
            message: r.status.to_string(),
            q: array1(py, q).unbind(),
            iterations: r.iterations,
            task_error: r.position_error,
            orientation_error: r.orientation_error,
            constraint_errors: r
                .constraint_errors
                .iter()
                .map(|(n, v)| (n.to_string(), v))
                .collect(),
            tasks: r.tasks.iter().map(|(n, t)| (n.to_string(), *t)).collect(),
            time_us: r.time.as_secs_f64() * 1e6,
        }
    }
}

#[pymethods]
impl PySolveResult {
    /// How the solve ended: `converged`, `max_iterations`, `unreachable`,
    /// `infeasible`, `deadline` or `failed` (see `jointly.STATUS_NAMES`).
    #[getter]
    fn status(&self) -> &'static str {
        self.status
    }

    /// The status with its details (the rows of an infeasible step, the
    /// inner solver's reason of a failure).
    #[getter]
    fn message(&self) -> &str {
        &self.message
    }

    /// True when converged.
    #[getter]
    fn converged(&self) -> bool {
        self.status == "converged"
    }

    /// The answer (the best iterate when not converged), an (n,) array.
    #[getter]
    fn q(&self, py: Python<'_>) -> Py<PyArray1<f64>> {
        self.q.clone_ref(py)
    }

    /// Iterations taken.
    #[getter]
    fn iterations(&self) -> usize {
        self.iterations
    }

    /// Largest position error over the link tasks at q (m).
    #[getter]
    fn task_error(&self) -> f64 {
        self.task_error
    }

    /// Largest orientation error over the link tasks at q (rad).
    #[getter]
    fn orientation_error(&self) -> f64 {
        self.orientation_error
    }

    /// Residual of each coupling at q, by name (rad for angular joints).
    #[getter]
    fn constraint_errors<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (n, v) in &self.constraint_errors {
            d.set_item(n, v)?;
        }
        Ok(d)
    }

    /// Errors of each link task, by name: dicts with `position` (m),
    /// `orientation` (rad), `level` and `converged`.
    #[getter]
    fn tasks<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (n, t) in &self.tasks {
            let e = PyDict::new(py);
            e.set_item("position", t.position)?;
            e.set_item("orientation", t.orientation)?;
            e.set_item("level", t.level)?;
            e.set_item("converged", t.converged)?;
            d.set_item(n, e)?;
        }
        Ok(d)
    }

    /// Wall-clock time of the solve inside Rust (µs).
    #[getter]
    fn time_us(&self) -> f64 {
        self.time_us
    }

    fn __repr__(&self) -> String {
        format!(
            "<jointly.Result {} after {} iterations, task error {:.3e} m, max |c| {:.3e}>",
            self.message,
            self.iterations,
            self.task_error,
            self.constraint_errors
                .iter()
                .fold(0.0_f64, |m, (_, v)| m.max(v.abs()))
        )
    }
}
