//! Rust errors as Python exceptions: `jointly.LoadError` (with `file`,
//! `line`, `item`), `ValueError` for inputs and settings, `MemoryError`
//! for sizes that cannot be allocated.

use pyo3::exceptions::{PyException, PyMemoryError, PyOSError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;

use jointly::eval::experiment::ExperimentError;
use jointly::urdf::LoadErrorKind;
use jointly::{ModelError, SolveError};

pyo3::create_exception!(
    jointly,
    LoadError,
    PyException,
    "A model could not be loaded. Attributes: `file` (the file or shipped \
     model at fault), `line` (1-based, or None when unknown), `item` (the \
     joint, link, key or value named by the error, or None), `closest` (for \
     an unknown joint or link name, the closest known names)."
);

/// The first `'quoted'` word of a message.
fn first_quoted(message: &str) -> Option<String> {
    let start = message.find('\'')? + 1;
    let len = message[start..].find('\'')?;
    Some(message[start..start + len].to_string())
}

/// The item a core model error names.
fn model_item(e: &ModelError) -> Option<String> {
    use ModelError as E;
    let s = match e {
        E::DuplicateLink(s)
        | E::DuplicateJoint(s)
        | E::LinkCycle(s)
        | E::ZeroAxis(s)
        | E::MimicCycle(s)
        | E::NonFiniteMimic(s)
        | E::LinkNotOnChain(s)
        | E::SelfCoupling(s) => s.clone(),
        E::UnknownLink { link, .. }
        | E::TwoParents { link, .. }
        | E::UnknownChainLink { link, .. } => link.clone(),
        E::TipNotBelowBase { tip, .. } => tip.clone(),
        E::UnsupportedJoint { joint, .. }
        | E::NonFiniteJoint { joint, .. }
        | E::InvertedLimits { joint, .. }
        | E::UnknownMimicSource { joint, .. }
        | E::NotOnChain { joint, .. }
        | E::DependentTwice { joint, .. }
        | E::BadConstraint { joint, .. } => joint.clone(),
        E::ConstraintCycle(v) => v.first()?.clone(),
        E::BadTask { task, .. } => task.clone(),
        E::InvalidSetting { field, .. } => (*field).to_string(),
        _ => return first_quoted(&e.to_string()),
    };
    Some(s)
}

/// The item a load error names (a joint, link, key or value).
fn load_item(kind: &LoadErrorKind) -> Option<String> {
    use LoadErrorKind as K;
    match kind {
        K::UnknownJointType { joint, .. } => Some(joint.clone()),
        K::NonFinite { item, .. } => first_quoted(item).or_else(|| Some(item.clone())),
        K::MissingKey { key, .. } | K::KeyNotAllowed { key, .. } => Some(key.clone()),
        K::UnknownValue { value, .. } => Some(value.clone()),
        K::UnknownName { name, .. } => Some(name.clone()),
        K::Element { element, .. } => first_quoted(element).or_else(|| Some(element.clone())),
        K::NotFound { spec, .. } => Some(spec.clone()),
        K::Core(e) => match e.as_ref() {
            jointly::Error::Model(m) => model_item(m),
            other => first_quoted(&other.to_string()),
        },
        other => first_quoted(&other.to_string()),
    }
}

/// A `jointly.LoadError` with its attributes set.
pub fn load_error(py: Python<'_>, e: &jointly::LoadError) -> PyErr {
    let err = LoadError::new_err(e.to_string());
    let value = err.value(py);
    let set = || -> PyResult<()> {
        value.setattr("file", e.file.as_str())?;
        value.setattr("line", e.line)?;
        value.setattr("item", load_item(&e.kind))?;
        let closest: Vec<String> = match &e.kind {
            LoadErrorKind::UnknownName { closest, .. } => closest.to_vec(),
            _ => Vec::new(),
        };
        value.setattr("closest", closest)?;
        Ok(())
    };
    match set() {
        Ok(()) => err,
        Err(other) => other,
    }
}

/// A model error (building a solver, a task, settings) as `ValueError`.
pub fn model_error(e: &ModelError) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// A run-time input error as `ValueError` (`MemoryError` for capacity).
pub fn solve_error(e: &SolveError) -> PyErr {
    match e {
        SolveError::Capacity { .. } => PyMemoryError::new_err(e.to_string()),
        _ => PyValueError::new_err(e.to_string()),
    }
}

/// Either core error family.
pub fn core_error(e: &jointly::Error) -> PyErr {
    match e {
        jointly::Error::Model(m) => model_error(m),
        jointly::Error::Solve(s) => solve_error(s),
        other => PyValueError::new_err(other.to_string()),
    }
}

/// An error of jointly-eval's experiment runner (`track`): bad trajectory
/// parameters and model or solve errors as `ValueError` (or the core
/// mapping), a non-finite result (or an internal sample-width error) as
/// `RuntimeError`, a file as `OSError`.
pub fn experiment_error(e: &ExperimentError) -> PyErr {
    match e {
        ExperimentError::Core(c) => core_error(c),
        ExperimentError::Solve(s) => solve_error(s),
        ExperimentError::Trajectory(t) => PyValueError::new_err(t.to_string()),
        ExperimentError::Trajectories { .. } => PyValueError::new_err(e.to_string()),
        ExperimentError::NonFinite { .. } | ExperimentError::Samples(_) => {
            PyRuntimeError::new_err(e.to_string())
        }
        ExperimentError::Io { .. } => PyOSError::new_err(e.to_string()),
    }
}

/// A poisoned lock (a panic while the solver was in use, which the checks
/// are there to prevent) as `RuntimeError`.
pub fn poisoned() -> PyErr {
    PyRuntimeError::new_err("the solver is unusable after an internal error; build a new one")
}
