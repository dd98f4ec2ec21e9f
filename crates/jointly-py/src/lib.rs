//! # jointly-py
//!
//! The Python module `jointly` (PyO3 + numpy, stable ABI): load a model
//! (model TOML, URDF or shipped name), forward kinematics and Jacobians,
//! every built-in solver by name with its settings as keywords, batches on
//! rayon with the GIL released, and trajectory tracking with the paper's
//! metrics.
//!
//! Built by maturin from this directory (`maturin build --release`); the
//! Python side (`python/jointly/`) re-exports the extension `jointly._jointly`
//! and ships its typing stubs. Tests: `tests/*.py` (pytest).
//!
//! Errors never cross as panics: every input is checked and turned into a
//! Python `ValueError`/`TypeError` naming the argument, or a
//! `jointly.LoadError` carrying `file`, `line` and `item`.

#[cfg(feature = "count-allocations")]
mod alloc;
mod arrays;
mod batch;
mod errors;
mod model;
mod settings;
mod solver;
mod track;

use pyo3::prelude::*;
use pyo3::types::PyDict;

use jointly::SolverKind;

/// The names `Model.solver` and `Model.solve_batch` accept: every built-in
/// solver (`jik`, `pg`, `cpg`, `priority`, the QP formulations, …) in
/// Table I order. `solve_batch` also takes `"global"`.
#[pyfunction]
fn solvers() -> Vec<&'static str> {
    SolverKind::all()
        .into_iter()
        .map(SolverKind::as_str)
        .collect()
}

/// The settings keywords a solver kind accepts, with their default values
/// (a dict). `kind` is a name of `jointly.solvers()` or `"global"`.
#[pyfunction]
#[pyo3(name = "settings", signature = (kind = "priority"))]
fn settings_of<'py>(py: Python<'py>, kind: &str) -> PyResult<Bound<'py, PyDict>> {
    let family = settings::Family::of(kind)?;
    settings::defaults(py, family)
}

/// Load a model: `spec` is a model TOML, a URDF (then `tip` is required) or
/// a shipped name (`harmony`, `panda`, …; see `jointly.shipped()`).
#[pyfunction]
#[pyo3(signature = (spec, base = None, tip = None, mimic = None, task = None))]
fn load(
    spec: &Bound<'_, PyAny>,
    base: Option<String>,
    tip: Option<String>,
    mimic: Option<&str>,
    task: Option<&str>,
) -> PyResult<model::PyModel> {
    model::load(spec, base, tip, mimic, task)
}

/// The names of the shipped models.
#[pyfunction]
fn shipped() -> Vec<&'static str> {
    jointly::models::names()
}

/// The Python module `jointly._jointly`, re-exported by `jointly`.
#[pymodule]
#[pyo3(name = "_jointly")]
fn jointly_module(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("LoadError", py.get_type::<errors::LoadError>())?;
    m.add("STATUS_NAMES", jointly::solver::Status::NAMES.to_vec())?;
    m.add_function(wrap_pyfunction!(load, m)?)?;
    m.add_function(wrap_pyfunction!(solvers, m)?)?;
    m.add_function(wrap_pyfunction!(settings_of, m)?)?;
    m.add_function(wrap_pyfunction!(shipped, m)?)?;
    m.add_function(wrap_pyfunction!(track::track, m)?)?;
    m.add_class::<model::PyModel>()?;
    m.add_class::<solver::PySolver>()?;
    m.add_class::<solver::PySolveResult>()?;
    #[cfg(feature = "count-allocations")]
    m.add_function(wrap_pyfunction!(alloc::_rust_allocations, m)?)?;
    Ok(())
}
