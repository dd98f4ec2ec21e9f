//! `jointly.Model`: a loaded model (chain or tree, couplings, tasks, home).

use std::sync::Arc;

use numpy::PyArray1;
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use jointly::core::chain::LinkId;
use jointly::nalgebra::{Matrix6xX, Vector3};
use jointly::{LoadOptions, MimicMode, Model, TaskKind};

use crate::arrays::{self, array1, array2};
use crate::errors;
use crate::settings::{self, Family};
use crate::solver::PySolver;

/// A robot model: a kinematic chain (or tree), its joint couplings, its
/// tasks and a home posture. Load one with `jointly.load`. Read-only and
/// safe to share between threads; build one `Solver` per thread.
#[pyclass(frozen, name = "Model", module = "jointly")]
pub struct PyModel {
    pub(crate) model: Arc<Model>,
    source: String,
    /// The model file's `[experiment] size`, if any.
    pub(crate) experiment_size: Option<f64>,
}

/// A position (3,) and a quaternion (4,) [w, x, y, z].
type Pose<'py> = (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>);

fn spec_str(spec: &Bound<'_, PyAny>) -> PyResult<String> {
    if let Ok(s) = spec.extract::<String>() {
        return Ok(s);
    }
    let py = spec.py();
    let os = py.import("os")?;
    os.call_method1("fspath", (spec,))
        .and_then(|p| p.extract::<String>())
        .map_err(|_| {
            PyTypeError::new_err(format!(
                "spec must be a str or a path (a model TOML, a URDF or a shipped name), got {}",
                spec.get_type()
                    .name()
                    .map_or_else(|_| "?".to_string(), |n| n.to_string())
            ))
        })
}

/// `jointly.load` (see `lib.rs`).
pub fn load(
    spec: &Bound<'_, PyAny>,
    base: Option<String>,
    tip: Option<String>,
    mimic: Option<&str>,
    task: Option<&str>,
) -> PyResult<PyModel> {
    let py = spec.py();
    let spec = spec_str(spec)?;
    let mimic = match mimic {
        None => None,
        Some(m) if m.eq_ignore_ascii_case("constraint") => Some(MimicMode::Constraint),
        Some(m) if m.eq_ignore_ascii_case("eliminate") => Some(MimicMode::Eliminate),
        Some(m) => {
            return Err(PyValueError::new_err(format!(
                "mimic is '{m}', expected 'constraint' or 'eliminate'"
            )));
        }
    };
    let task = match task {
        None => None,
        Some(t) => Some(
            t.parse::<TaskKind>()
                .map_err(|e| PyValueError::new_err(format!("task: {e}")))?,
        ),
    };
    let options = LoadOptions {
        base,
        tip,
        mimic,
        task,
    };
    let loaded = py
        .detach(|| jointly::load(&spec, &options))
        .map_err(|e| errors::load_error(py, &e))?;
    Ok(PyModel {
        model: Arc::new(loaded.model),
        source: loaded.source,
        experiment_size: loaded.experiment.size,
    })
}

impl PyModel {
    /// The link of the `link` argument: a link name, or the first link
    /// task's link when None.
    fn link(&self, link: Option<&str>) -> PyResult<LinkId> {
        let chain = self.model.chain();
        match link {
            Some(name) => chain.link_id(name).ok_or_else(|| {
                PyValueError::new_err(format!(
                    "link '{name}' is not on the chain (links: {})",
                    chain
                        .links()
                        .iter()
                        .map(|l| l.name.as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                ))
            }),
            None => self
                .model
                .link_tasks()
                .first()
                .and_then(|t| t.link_id())
                .or_else(|| chain.link_id(chain.tip()))
                .ok_or_else(|| PyValueError::new_err("the model has no link task; give link=")),
        }
    }

    fn state(&self, q: &Bound<'_, PyAny>) -> PyResult<jointly::KinematicState> {
        let chain = self.model.chain();
        let q = arrays::vector(q, "q", chain.dof())?;
        let mut state = chain.state();
        chain
            .update(&mut state, &q)
            .map_err(|e| errors::solve_error(&e))?;
        Ok(state)
    }
}

#[pymethods]
impl PyModel {
    /// The model's name.
    #[getter]
    fn name(&self) -> &str {
        self.model.name()
    }

    /// Where the model came from (a file, or `<name> (shipped)`).
    #[getter]
    fn source(&self) -> &str {
        &self.source
    }

    /// Number of variables (the length of q).
    #[getter]
    fn dof(&self) -> usize {
        self.model.dof()
    }

    /// The variable joints, in q order.
    #[getter]
    fn joints(&self) -> Vec<String> {
        self.model
            .chain()
            .variable_names()
            .map(str::to_string)
            .collect()
    }

    /// The links of the chain (or tree), base first.
    #[getter]
    fn links(&self) -> Vec<String> {
        self.model
            .chain()
            .links()
            .iter()
            .map(|l| l.name.clone())
            .collect()
    }

    /// Position limits, an (n, 2) array of [lower, upper] (rad or m; ±inf
    /// when unlimited).
    #[getter]
    fn limits<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let l = self.model.chain().limits();
        let data: Vec<f64> = l.iter().flat_map(|l| [l.lower, l.upper]).collect();
        array2(py, data, l.len(), 2)
    }

    /// Velocity limits, an (n,) array (rad/s or m/s; inf when unlimited).
    #[getter]
    fn velocity_limits<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let v: Vec<f64> = self
            .model
            .chain()
            .limits()
            .iter()
            .map(|l| l.velocity)
            .collect();
        array1(py, &v)
    }

    /// The home posture (projected onto the couplings), an (n,) array.
    #[getter]
    fn home<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, self.model.home())
    }

    /// The joint couplings, in residual order: a list of dicts with `name`,
    /// `kind`, `joint` (the dependent joint) and `equation` (readable, e.g.
    /// `j4 = -1·j2 - 1·j3 + 0`).
    #[getter]
    fn constraints<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let chain = self.model.chain();
        let out = PyList::empty(py);
        for c in self.model.constraints().iter() {
            let d = PyDict::new(py);
            d.set_item("name", c.name())?;
            d.set_item("kind", c.kind())?;
            d.set_item("joint", chain.variable_joint(c.dependent()).name.as_str())?;
            d.set_item("equation", c.describe(chain))?;
            out.append(d)?;
        }
        Ok(out)
    }

    /// Every task: a list of dicts with `name`, `kind`, `link` (None for
    /// joint-space tasks), `priority`, `weight` and `goal` (True for link
    /// tasks, which take one goal each in a target, in this order).
    #[getter]
    fn tasks<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let out = PyList::empty(py);
        for t in self.model.tasks() {
            let d = PyDict::new(py);
            d.set_item("name", t.name())?;
            d.set_item("kind", t.kind().as_str())?;
            d.set_item("link", t.link())?;
            d.set_item("priority", t.priority())?;
            d.set_item("weight", t.weight())?;
            d.set_item("goal", t.kind().is_link_task())?;
            out.append(d)?;
        }
        Ok(out)
    }

    /// The names of the link tasks, in target order.
    #[getter]
    fn link_tasks(&self) -> Vec<String> {
        self.model
            .link_tasks()
            .iter()
            .map(|t| t.name().to_string())
            .collect()
    }

    /// Warnings found while loading (one line each).
    #[getter]
    fn warnings(&self) -> Vec<String> {
        self.model
            .warnings()
            .iter()
            .map(ToString::to_string)
            .collect()
    }

    /// Forward kinematics at q: `(position (3,), quaternion (4,) [w, x, y,
    /// z])` of `link` (default: the first link task's link).
    #[pyo3(signature = (q, link = None))]
    fn fk<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        link: Option<&str>,
    ) -> PyResult<Pose<'py>> {
        let id = self.link(link)?;
        let state = self.state(q)?;
        let f = self.model.chain().link_frame(&state, id);
        let p = f.translation;
        let r = f.quaternion();
        Ok((
            array1(py, &[p.x, p.y, p.z]),
            array1(py, &[r.w, r.i, r.j, r.k]),
        ))
    }

    /// Geometric Jacobian at q, a (6, n) array: rows vx vy vz wx wy wz of
    /// the origin of `link` (default: the first link task's link), base
    /// axes.
    #[pyo3(signature = (q, link = None))]
    fn jacobian<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        link: Option<&str>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let id = self.link(link)?;
        let state = self.state(q)?;
        let chain = self.model.chain();
        let n = chain.dof();
        let mut j = Matrix6xX::zeros(n);
        chain.link_jacobian_into(&state, id, &Vector3::zeros(), &mut j);
        let mut data = Vec::with_capacity(6 * n);
        for r in 0..6 {
            for c in 0..n {
                data.push(j[(r, c)]);
            }
        }
        array2(py, data, 6, n)
    }

    /// The coupling residuals c(q) = θ_dependent − f(inputs), an (m,) array
    /// in `constraints` order (rad for angular joints).
    fn residuals<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let state = self.state(q)?;
        let mut out = vec![0.0; self.model.constraints().len()];
        self.model
            .constraints()
            .residuals_into(self.model.chain(), &state, &mut out);
        Ok(array1(py, &out))
    }

    /// q moved onto the couplings (only the dependent joints move), a new
    /// (n,) array.
    #[pyo3(signature = (q, tolerance = 1e-12))]
    fn project<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        tolerance: f64,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        if !(tolerance.is_finite() && tolerance > 0.0) {
            return Err(PyValueError::new_err(format!(
                "tolerance must be a finite number > 0, got {tolerance}"
            )));
        }
        let mut q = arrays::vector(q, "q", self.model.dof())?;
        self.model
            .constraints()
            .project(self.model.chain(), &mut q, tolerance)
            .map_err(|e| errors::core_error(&e))?;
        Ok(array1(py, &q))
    }

    /// A solver of `kind` (a name of `jointly.solvers()`) for this model.
    /// Keywords set its settings (see `jointly.settings(kind)`); an unknown
    /// keyword is a TypeError naming it.
    #[pyo3(signature = (kind = "priority", **settings))]
    fn solver(
        slf: &Bound<'_, Self>,
        kind: &str,
        settings: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<PySolver> {
        let family = Family::of(kind)?;
        if family == Family::Global {
            return Err(PyValueError::new_err(
                "'global' runs in Model.solve_batch only; Model.solver takes one of jointly.solvers()",
            ));
        }
        let cfg = settings::parse(family, settings, "Model.solver()")?;
        PySolver::new(slf, family, cfg)
    }

    /// Solves many targets in parallel on rayon with the GIL released.
    ///
    /// `targets`: (N, 3) positions or (N, 7) poses [x, y, z, qw, qx, qy, qz]
    /// ((N, k, 3|7) for k link tasks). `kind`: "global" (restarts from
    /// random postures until success or the budget; the default) or a name
    /// of `jointly.solvers()` (one local solve from the seed). `seed`: None
    /// (the home posture), "mid_range", an (n,) posture for every target or
    /// an (N, n) array. `threads`: None = every core.
    ///
    /// Returns `(Q (N, n), status (N,) str, info)` with `info` a dict of
    /// (N,) arrays: `converged`, `iterations`, `position_error`,
    /// `orientation_error`, `constraint_error`, `time_us` (and `restarts`
    /// for global), and `wall_s`, the wall time of the solves in Rust
    /// (without converting the arguments and results). `first_index`: the index of `targets[0]` in a larger
    /// set this call is a shard of (Ray, several machines): the shards then
    /// give exactly the answers of one call over the whole set (for the QP,
    /// which keeps state within a solver, when the shards start at
    /// multiples of 64). Results are
    /// in input order and do not depend on `threads`: global restarts draw
    /// from the RNG stream of the target's index in the set; local kinds
    /// build one solver at every index of the set that is a multiple of 64
    /// (equal to sequential solves with a solver built at those indices;
    /// for the stateless J-IK, PG, CPG and priority, equal to one solver
    /// over all targets).
    #[pyo3(signature = (targets, kind = "global", threads = None, seed = None, first_index = 0, **settings))]
    #[allow(clippy::too_many_arguments)]
    fn solve_batch<'py>(
        &self,
        py: Python<'py>,
        targets: &Bound<'py, PyAny>,
        kind: &str,
        threads: Option<&Bound<'py, PyAny>>,
        seed: Option<&Bound<'py, PyAny>>,
        first_index: u64,
        settings: Option<&Bound<'py, PyDict>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        crate::batch::solve_batch(
            self,
            py,
            targets,
            kind,
            threads,
            seed,
            first_index,
            settings,
        )
    }

    /// `n` random reachable targets (q uniform within the limits, projected
    /// onto the couplings, FK): an (n, 3) or (n, 7) array ((n, k, 3|7) for k
    /// link tasks), deterministic in `seed`.
    #[pyo3(signature = (n, seed = 0))]
    fn random_targets<'py>(
        &self,
        py: Python<'py>,
        n: &Bound<'py, PyAny>,
        seed: u64,
    ) -> PyResult<Bound<'py, PyAny>> {
        crate::batch::random_targets(self, py, n, seed)
    }

    fn __repr__(&self) -> String {
        format!(
            "<jointly.Model '{}': {} joints, {} constraints, link tasks [{}]>",
            self.model.name(),
            self.model.dof(),
            self.model.constraints().len(),
            self.model
                .link_tasks()
                .iter()
                .map(|t| format!("{} ({})", t.name(), t.kind()))
                .collect::<Vec<_>>()
                .join(", ")
        )
    }
}
