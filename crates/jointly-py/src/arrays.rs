//! Python arguments to Rust values: float64 arrays (or sequences of
//! numbers) with their shapes checked, and targets in every accepted form.
//! Every error names the argument.

use std::fmt::{self, Display};

use numpy::ndarray::IxDyn;
use numpy::{
    PyArray1, PyArrayDyn, PyArrayMethods, PyReadonlyArrayDyn, PyUntypedArray, PyUntypedArrayMethods,
};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyDict, PyList, PyTuple};

use jointly::Model;
use jointly::solver::{Goal, Target};

/// `name[i]` in error messages, formatted only when an error is raised.
#[derive(Debug, Clone, Copy)]
pub struct Indexed<'a>(pub &'a str, pub usize);

impl Display for Indexed<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}[{}]", self.0, self.1)
    }
}

/// `name['key']` in error messages.
#[derive(Debug, Clone, Copy)]
pub struct Keyed<'a>(pub &'a str, pub &'a str);

impl Display for Keyed<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}['{}']", self.0, self.1)
    }
}

/// `(2, 4)` for error messages.
pub fn shape_str(shape: &[usize]) -> String {
    match shape {
        [n] => format!("({n},)"),
        _ => format!(
            "({})",
            shape
                .iter()
                .map(usize::to_string)
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

fn numpy(py: Python<'_>) -> PyResult<&Bound<'_, PyModule>> {
    static NUMPY: PyOnceLock<Py<PyModule>> = PyOnceLock::new();
    NUMPY
        .get_or_try_init(py, || py.import("numpy").map(Bound::unbind))
        .map(|m| m.bind(py))
}

/// `obj` as a float64 ndarray: a float64 ndarray as it is (any strides),
/// another sequence of numbers through `numpy.asarray`. An ndarray of
/// another dtype is a `TypeError` naming `arg`.
pub fn as_f64<'py>(
    obj: &Bound<'py, PyAny>,
    arg: impl Display,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    if let Ok(a) = obj.cast::<PyArrayDyn<f64>>() {
        return Ok(a.clone());
    }
    if let Ok(a) = obj.cast::<PyUntypedArray>() {
        return Err(PyTypeError::new_err(format!(
            "{arg} must be a float64 array, got dtype {}",
            a.dtype()
        )));
    }
    let py = obj.py();
    let converted = numpy(py)?
        .call_method1("asarray", (obj, "float64"))
        .map_err(|e| {
            PyTypeError::new_err(format!(
                "{arg} must be a float64 array or a sequence of numbers ({})",
                e.value(py)
            ))
        })?;
    converted.cast_into::<PyArrayDyn<f64>>().map_err(|_| {
        PyTypeError::new_err(format!(
            "{arg} must be a float64 array or a sequence of numbers"
        ))
    })
}

/// `obj` as a read-only float64 array (see [`as_f64`]), borrowed through
/// numpy's borrow checking (which allocates: not for the loop path).
pub fn floats<'py>(
    obj: &Bound<'py, PyAny>,
    arg: impl Display + Copy,
) -> PyResult<PyReadonlyArrayDyn<'py, f64>> {
    as_f64(obj, arg)?
        .try_readonly()
        .map_err(|e| PyValueError::new_err(format!("{arg}: {e}")))
}

/// Copies the numbers of a small float64 array into `buf` element by
/// element (no borrow, no allocation); returns its shape as (rows, cols),
/// rows = 0 for a 1-D array.
fn read_small(
    a: &Bound<'_, PyArrayDyn<f64>>,
    arg: impl Display,
    buf: &mut [f64; 7],
) -> PyResult<usize> {
    let shape = a.shape();
    let [n] = shape else {
        return Err(PyValueError::new_err(format!(
            "{arg}: a goal has 3 (x, y, z), 7 (x, y, z, qw, qx, qy, qz) or 4 (qw, qx, qy, qz) numbers, got shape {}",
            shape_str(shape)
        )));
    };
    let n = *n;
    if n > 7 {
        return Err(PyValueError::new_err(format!(
            "{arg}: a goal has 3 (x, y, z), 7 (x, y, z, qw, qx, qy, qz) or 4 (qw, qx, qy, qz) numbers, got {n}"
        )));
    }
    for (i, b) in buf.iter_mut().enumerate().take(n) {
        *b = a.get_owned(IxDyn(&[i])).unwrap_or(f64::NAN);
    }
    Ok(n)
}

/// Reads a 1-D float64 array-like of length `out.len()` into `out`
/// element by element (no borrow, no allocation for float64 ndarrays).
pub fn read_vector(
    obj: &Bound<'_, PyAny>,
    arg: impl Display + Copy,
    out: &mut [f64],
) -> PyResult<()> {
    let a = as_f64(obj, arg)?;
    if a.shape() != [out.len()] {
        return Err(PyValueError::new_err(format!(
            "{arg} must have shape ({},), got {}",
            out.len(),
            shape_str(a.shape())
        )));
    }
    for (i, o) in out.iter_mut().enumerate() {
        *o = a.get_owned(IxDyn(&[i])).unwrap_or(f64::NAN);
    }
    Ok(())
}

/// A 1-D float64 vector of length `n` (copied).
pub fn vector(obj: &Bound<'_, PyAny>, arg: &str, n: usize) -> PyResult<Vec<f64>> {
    let a = floats(obj, arg)?;
    let v = a.as_array();
    if v.shape() != [n] {
        return Err(PyValueError::new_err(format!(
            "{arg} must have shape ({n},), got {}",
            shape_str(v.shape())
        )));
    }
    Ok(v.iter().copied().collect())
}

/// Reads a 1-D vector of length `out.len()` into `out`.
pub fn vector_into(obj: &Bound<'_, PyAny>, arg: &str, out: &mut [f64]) -> PyResult<()> {
    read_vector(obj, arg, out)
}

/// A goal from its numbers: 3 (x, y, z), 7 (x, y, z, qw, qx, qy, qz) or 4
/// (qw, qx, qy, qz, for an orientation task).
pub fn goal(values: &[f64], arg: impl Display + Copy) -> PyResult<Goal> {
    let quaternion = |q: &[f64]| -> PyResult<[f64; 4]> {
        let q = [q[0], q[1], q[2], q[3]];
        let norm = q.iter().map(|x| x * x).sum::<f64>();
        if norm.is_finite() && norm < 1e-24 {
            return Err(PyValueError::new_err(format!(
                "{arg}: the quaternion (qw, qx, qy, qz) is zero"
            )));
        }
        Ok(q)
    };
    match values.len() {
        3 => Ok(Goal::position([values[0], values[1], values[2]])),
        7 => Ok(Goal::pose(
            [values[0], values[1], values[2]],
            quaternion(&values[3..])?,
        )),
        4 => Ok(Goal::orientation(quaternion(values)?)),
        n => Err(PyValueError::new_err(format!(
            "{arg}: a goal has 3 (x, y, z), 7 (x, y, z, qw, qx, qy, qz) or 4 (qw, qx, qy, qz) numbers, got {n}"
        ))),
    }
}

/// One goal from a 1-D array-like, without heap allocation for float64
/// ndarrays.
fn goal_of(obj: &Bound<'_, PyAny>, arg: impl Display + Copy) -> PyResult<Goal> {
    let a = as_f64(obj, arg)?;
    let mut buf = [0.0; 7];
    let n = read_small(&a, arg, &mut buf)?;
    goal(&buf[..n], arg)
}

/// Puts `k` goals into `target`, in place when it already has `k` (the
/// loop case: no allocation).
fn set_goals(
    target: &mut Target,
    k: usize,
    mut goal_at: impl FnMut(usize) -> PyResult<Goal>,
) -> PyResult<()> {
    if target.len() == k {
        for i in 0..k {
            let g = goal_at(i)?;
            if let Some(slot) = target.goal_mut(i) {
                *slot = g;
            }
        }
        return Ok(());
    }
    let goals = (0..k).map(goal_at).collect::<PyResult<Vec<Goal>>>()?;
    match Target::from_goals(goals) {
        Some(t) => {
            *target = t;
            Ok(())
        }
        None => Err(PyValueError::new_err("target has no goal")),
    }
}

fn is_sequence(obj: &Bound<'_, PyAny>) -> bool {
    obj.is_instance_of::<PyList>()
        || obj.is_instance_of::<PyTuple>()
        || obj.cast::<PyUntypedArray>().is_ok()
}

/// Reads a target for `model` into `target` (reused). Accepted forms: one
/// goal (3, 7 or 4 numbers) for a model with one link task; a `(k, 3|7)`
/// array or a list of `k` goals (one per link task, in `Model.tasks`
/// order); a dict from link task name to goal.
pub fn fill_target(obj: &Bound<'_, PyAny>, model: &Model, target: &mut Target) -> PyResult<()> {
    if let Ok(d) = obj.cast::<PyDict>() {
        let tasks = model.link_tasks();
        for key in d.keys() {
            let name: String = key.extract().map_err(|_| {
                PyTypeError::new_err("target: the keys of a target dict are link task names (str)")
            })?;
            if !tasks.iter().any(|t| t.name() == name) {
                let names: Vec<&str> = tasks.iter().map(|t| t.name()).collect();
                return Err(PyValueError::new_err(format!(
                    "target: '{name}' is not a link task of the model (tasks: {})",
                    names.join(", ")
                )));
            }
        }
        return set_goals(target, tasks.len(), |i| {
            let name = tasks[i].name();
            match d.get_item(name)? {
                Some(v) => goal_of(&v, Keyed("target", name)),
                None => Err(PyValueError::new_err(format!(
                    "target: no goal for link task '{name}'"
                ))),
            }
        });
    }
    if obj.is_instance_of::<PyList>() || obj.is_instance_of::<PyTuple>() {
        let first = obj.get_item(0).ok();
        if first.as_ref().is_some_and(is_sequence) {
            let n = obj.len()?;
            return set_goals(target, n, |i| {
                goal_of(&obj.get_item(i)?, Indexed("target", i))
            });
        }
    }
    let a = as_f64(obj, "target")?;
    match a.ndim() {
        1 => {
            let mut buf = [0.0; 7];
            let n = read_small(&a, "target", &mut buf)?;
            let g = goal(&buf[..n], "target")?;
            set_goals(target, 1, |_| Ok(g))
        }
        2 => {
            let (rows, cols) = (a.shape()[0], a.shape()[1]);
            if cols > 7 {
                return Err(PyValueError::new_err(format!(
                    "target: a goal has 3 (x, y, z), 7 (x, y, z, qw, qx, qy, qz) or 4 (qw, qx, qy, qz) numbers, got {cols}"
                )));
            }
            set_goals(target, rows, |i| {
                let mut buf = [0.0; 7];
                for (j, b) in buf.iter_mut().enumerate().take(cols) {
                    *b = a.get_owned(IxDyn(&[i, j])).unwrap_or(f64::NAN);
                }
                goal(&buf[..cols], Indexed("target", i))
            })
        }
        _ => Err(PyValueError::new_err(format!(
            "target must be one goal (3 or 7 numbers), a (k, 3|7) array, a list of goals or a dict, got shape {}",
            shape_str(a.shape())
        ))),
    }
}

/// A batch of targets for `model`: `(N, d)` for one link task, `(N, k, d)`
/// for `k` (d = 3 position, 7 pose, 4 orientation). Each is checked against
/// the model here, so errors name the row.
pub fn batch_targets(obj: &Bound<'_, PyAny>, model: &Model) -> PyResult<Vec<Target>> {
    let a = floats(obj, "targets")?;
    let v = a.as_array();
    let k = model.link_task_indices().len();
    let shape = v.shape().to_vec();
    let (n, per, d) = match shape.as_slice() {
        [n, d] if k == 1 => (*n, 1, *d),
        [n, kk, d] => (*n, *kk, *d),
        _ => {
            return Err(PyValueError::new_err(format!(
                "targets must have shape (N, 3) or (N, 7){}, got {}",
                if k == 1 {
                    String::new()
                } else {
                    format!(" per link task, i.e. (N, {k}, 3|7) for this model's {k} link tasks")
                },
                shape_str(&shape)
            )));
        }
    };
    if !matches!(d, 3 | 4 | 7) {
        return Err(PyValueError::new_err(format!(
            "targets: a goal has 3 (x, y, z), 7 (x, y, z, qw, qx, qy, qz) or 4 (qw, qx, qy, qz) numbers, got shape {}",
            shape_str(&shape)
        )));
    }
    if per != k {
        return Err(PyValueError::new_err(format!(
            "targets: this model has {k} link task(s), got shape {}",
            shape_str(&shape)
        )));
    }
    let mut out = Vec::new();
    out.try_reserve_exact(n).map_err(|_| {
        pyo3::exceptions::PyMemoryError::new_err(format!("cannot allocate {n} targets"))
    })?;
    // No capacity from the shape: a zero-size array may claim any extent.
    let mut buf = Vec::new();
    for i in 0..n {
        let row = v.index_axis(numpy::ndarray::Axis(0), i);
        let mut goals = Vec::new();
        for j in 0..per {
            buf.clear();
            if per == 1 && shape.len() == 2 {
                buf.extend(row.iter().copied());
            } else {
                buf.extend(row.index_axis(numpy::ndarray::Axis(0), j).iter().copied());
            }
            if let Some(index) = buf.iter().position(|x| !x.is_finite()) {
                return Err(PyValueError::new_err(format!(
                    "targets[{i}] has a non-finite value at index {index}"
                )));
            }
            goals.push(goal(&buf, Indexed("targets", i))?);
        }
        let t = Target::from_goals(goals)
            .ok_or_else(|| PyValueError::new_err("targets: a target has no goal"))?;
        t.check(model)
            .map_err(|e| PyValueError::new_err(format!("targets[{i}]: {e}")))?;
        out.push(t);
    }
    Ok(out)
}

/// A float64 vector as a new numpy array.
pub fn array1<'py>(py: Python<'py>, v: &[f64]) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_slice(py, v)
}

/// A row-major `rows × cols` buffer as a new 2-D numpy array.
pub fn array2(
    py: Python<'_>,
    data: Vec<f64>,
    rows: usize,
    cols: usize,
) -> PyResult<Bound<'_, PyAny>> {
    let a = numpy::ndarray::Array2::from_shape_vec((rows, cols), data)
        .map_err(|e| PyValueError::new_err(e.to_string()))?;
    Ok(numpy::IntoPyArray::into_pyarray(a, py).into_any())
}
