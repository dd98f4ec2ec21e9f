//! Settings keywords: one table maps each keyword to a field of the Rust
//! settings structs (the loop's `Settings`, `DiffSettings`,
//! `PrioritySettings`, `QpSettings` through `jointly::SolverConfig`, and
//! `GlobalSettings` for `solve_batch(kind="global")`). The same table parses
//! keywords, lists them with their defaults (`jointly.settings(kind)`) and
//! names them in errors. Ranges are checked by the Rust `validate`
//! methods when the solver is built.

use std::str::FromStr;

use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyString};

use jointly::solver::{Budget, GlobalSettings, LimitHandling, Method, PgMode, Pinv};
use jointly::{SolverConfig, SolverKind};

/// Which settings structs a solver reads besides the loop's.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Family {
    /// J-IK, PG, CPG: `DiffSettings`.
    Diff(SolverKind),
    /// Task priority: `PrioritySettings`.
    Priority(SolverKind),
    /// The QP formulations: `QpSettings`.
    Qp(SolverKind),
    /// Global IK with restarts (`solve_batch` only): `GlobalSettings`.
    Global,
}

impl Family {
    /// The family of a solver name (a `jointly.solvers()` name or
    /// `global`).
    pub fn of(kind: &str) -> PyResult<Self> {
        if kind.eq_ignore_ascii_case("global") {
            return Ok(Self::Global);
        }
        let k = SolverKind::from_str(kind).map_err(|e| PyValueError::new_err(e.to_string()))?;
        Ok(match k {
            SolverKind::Core(Method::Priority) => Self::Priority(k),
            SolverKind::Core(_) => Self::Diff(k),
            SolverKind::Qp(_) => Self::Qp(k),
        })
    }

    /// The solver kind (None for global).
    pub fn kind(self) -> Option<SolverKind> {
        match self {
            Self::Diff(k) | Self::Priority(k) | Self::Qp(k) => Some(k),
            Self::Global => None,
        }
    }

    /// The name.
    pub fn name(self) -> &'static str {
        self.kind().map_or("global", SolverKind::as_str)
    }
}

/// Everything a solver (or a global batch) is built from.
#[derive(Debug, Clone, Default)]
pub struct Cfg {
    /// The loop and rule settings of the built-in solvers.
    pub config: SolverConfig,
    /// The global solver's settings.
    pub global: GlobalSettings,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Group {
    Loop,
    Diff,
    Priority,
    Qp,
    Global,
}

impl Group {
    fn applies(self, f: Family) -> bool {
        matches!(
            (self, f),
            (Self::Loop, _)
                | (Self::Diff, Family::Diff(_))
                | (Self::Priority, Family::Priority(_))
                | (Self::Qp, Family::Qp(_))
                | (Self::Global, Family::Global)
        )
    }
}

enum Value {
    F(f64),
    U(u64),
    B(bool),
    OptF(Option<f64>),
    OptU(Option<u64>),
    S(&'static str),
    Pinv(Pinv),
}

type Getter = fn(&Cfg) -> Value;
type Setter = fn(&mut Cfg, &Bound<'_, PyAny>) -> PyResult<()>;

struct Key {
    name: &'static str,
    group: Group,
    get: Getter,
    set: Setter,
}

fn type_name(v: &Bound<'_, PyAny>) -> String {
    v.get_type()
        .name()
        .map_or_else(|_| "?".to_string(), |n| n.to_string())
}

fn float(name: &str, v: &Bound<'_, PyAny>) -> PyResult<f64> {
    let bad = || {
        PyTypeError::new_err(format!(
            "setting '{name}' must be a number, got {}",
            type_name(v)
        ))
    };
    if v.is_instance_of::<PyBool>() || v.is_instance_of::<PyString>() {
        return Err(bad());
    }
    v.extract::<f64>().map_err(|_| bad())
}

fn count(name: &str, v: &Bound<'_, PyAny>) -> PyResult<u64> {
    if v.is_instance_of::<PyBool>() || !v.is_instance_of::<PyInt>() {
        return Err(PyTypeError::new_err(format!(
            "setting '{name}' must be an integer, got {}",
            type_name(v)
        )));
    }
    let i: i128 = v
        .extract()
        .map_err(|_| PyValueError::new_err(format!("setting '{name}' is out of range")))?;
    u64::try_from(i).map_err(|_| {
        PyValueError::new_err(format!(
            "setting '{name}' is {i}, expected an integer from 0 to {}",
            u64::MAX
        ))
    })
}

fn usize_of(name: &str, v: &Bound<'_, PyAny>) -> PyResult<usize> {
    let c = count(name, v)?;
    usize::try_from(c).map_err(|_| PyValueError::new_err(format!("setting '{name}' is too large")))
}

fn u32_of(name: &str, v: &Bound<'_, PyAny>) -> PyResult<u32> {
    let c = count(name, v)?;
    u32::try_from(c).map_err(|_| {
        PyValueError::new_err(format!(
            "setting '{name}' is {c}, expected at most {}",
            u32::MAX
        ))
    })
}

fn boolean(name: &str, v: &Bound<'_, PyAny>) -> PyResult<bool> {
    if !v.is_instance_of::<PyBool>() {
        return Err(PyTypeError::new_err(format!(
            "setting '{name}' must be True or False, got {}",
            type_name(v)
        )));
    }
    v.extract()
}

fn opt_float(name: &str, v: &Bound<'_, PyAny>) -> PyResult<Option<f64>> {
    if v.is_none() {
        Ok(None)
    } else {
        float(name, v).map(Some)
    }
}

fn opt_count(name: &str, v: &Bound<'_, PyAny>) -> PyResult<Option<u64>> {
    if v.is_none() {
        Ok(None)
    } else {
        count(name, v).map(Some)
    }
}

fn choice(name: &str, v: &Bound<'_, PyAny>, allowed: &[&'static str]) -> PyResult<&'static str> {
    let s: String = v.extract().map_err(|_| {
        PyTypeError::new_err(format!(
            "setting '{name}' must be a str ({}), got {}",
            allowed.join(" | "),
            type_name(v)
        ))
    })?;
    allowed
        .iter()
        .copied()
        .find(|a| a.eq_ignore_ascii_case(&s))
        .ok_or_else(|| {
            PyValueError::new_err(format!(
                "setting '{name}' is '{s}', expected one of {}",
                allowed.join(", ")
            ))
        })
}

/// `pinv`: "dls" | "svd" | "fixed" (default parameters) or a dict
/// `{"kind": "dls", "max_damping": 0.05, "threshold": 0.02}`,
/// `{"kind": "svd", "threshold": 1e-9}`, `{"kind": "fixed", "damping": 0.01}`.
fn pinv(v: &Bound<'_, PyAny>) -> PyResult<Pinv> {
    let (kind, params) = match v.cast::<PyDict>() {
        Ok(d) => {
            let kind = d.get_item("kind")?.ok_or_else(|| {
                PyValueError::new_err("setting 'pinv': the dict needs a 'kind' (dls, svd or fixed)")
            })?;
            (choice("pinv", &kind, &["dls", "svd", "fixed"])?, Some(d))
        }
        Err(_) => (choice("pinv", v, &["dls", "svd", "fixed"])?, None),
    };
    let get = |key: &str, default: f64| -> PyResult<f64> {
        match params {
            Some(d) => match d.get_item(key)? {
                Some(x) => float(&format!("pinv.{key}"), &x),
                None => Ok(default),
            },
            None => Ok(default),
        }
    };
    let allowed: &[&str] = match kind {
        "dls" => &["kind", "max_damping", "threshold"],
        "svd" => &["kind", "threshold"],
        _ => &["kind", "damping"],
    };
    if let Some(d) = params {
        for k in d.keys() {
            let k: String = k.extract()?;
            if !allowed.contains(&k.as_str()) {
                return Err(PyTypeError::new_err(format!(
                    "setting 'pinv': unexpected key '{k}' for kind '{kind}' (accepted: {})",
                    allowed.join(", ")
                )));
            }
        }
    }
    let (dls_damping, dls_threshold) = match Pinv::default() {
        Pinv::Dls {
            max_damping,
            threshold,
        } => (max_damping, threshold),
        _ => (0.05, 0.02),
    };
    Ok(match kind {
        "dls" => Pinv::Dls {
            max_damping: get("max_damping", dls_damping)?,
            threshold: get("threshold", dls_threshold)?,
        },
        "svd" => Pinv::Svd {
            threshold: get("threshold", 1e-9)?,
        },
        _ => Pinv::Fixed {
            damping: get("damping", 0.01)?,
        },
    })
}

macro_rules! key {
    ($name:literal, $group:ident, f64, |$c:ident| $place:expr) => {
        Key {
            name: $name,
            group: Group::$group,
            get: |$c| Value::F($place),
            set: |$c, v| {
                $place = float($name, v)?;
                Ok(())
            },
        }
    };
    ($name:literal, $group:ident, usize, |$c:ident| $place:expr) => {
        Key {
            name: $name,
            group: Group::$group,
            get: |$c| Value::U($place as u64),
            set: |$c, v| {
                $place = usize_of($name, v)?;
                Ok(())
            },
        }
    };
    ($name:literal, $group:ident, u32, |$c:ident| $place:expr) => {
        Key {
            name: $name,
            group: Group::$group,
            get: |$c| Value::U(u64::from($place)),
            set: |$c, v| {
                $place = u32_of($name, v)?;
                Ok(())
            },
        }
    };
    ($name:literal, $group:ident, u64, |$c:ident| $place:expr) => {
        Key {
            name: $name,
            group: Group::$group,
            get: |$c| Value::U($place),
            set: |$c, v| {
                $place = count($name, v)?;
                Ok(())
            },
        }
    };
    ($name:literal, $group:ident, bool, |$c:ident| $place:expr) => {
        Key {
            name: $name,
            group: Group::$group,
            get: |$c| Value::B($place),
            set: |$c, v| {
                $place = boolean($name, v)?;
                Ok(())
            },
        }
    };
    ($name:literal, $group:ident, pinv, |$c:ident| $place:expr) => {
        Key {
            name: $name,
            group: Group::$group,
            get: |$c| Value::Pinv($place),
            set: |$c, v| {
                $place = pinv(v)?;
                Ok(())
            },
        }
    };
}

fn pg_mode_name(m: PgMode) -> &'static str {
    match m {
        PgMode::Paper => "paper",
        PgMode::ExactGradient => "exact_gradient",
    }
}

fn limits_name(l: LimitHandling) -> &'static str {
    match l {
        LimitHandling::Sns => "sns",
        LimitHandling::Clamp => "clamp",
    }
}

static KEYS: &[Key] = &[
    // the loop (every solver)
    key!("task_tolerance", Loop, f64, |c| c
        .config
        .settings
        .task_tolerance),
    key!("orientation_tolerance", Loop, f64, |c| c
        .config
        .settings
        .orientation_tolerance),
    key!("max_iterations", Loop, usize, |c| c
        .config
        .settings
        .max_iterations),
    key!("stall_iterations", Loop, usize, |c| c
        .config
        .settings
        .stall_iterations),
    key!("max_step", Loop, f64, |c| c.config.settings.max_step),
    key!("respect_limits", Loop, bool, |c| c
        .config
        .settings
        .respect_limits),
    Key {
        name: "dt",
        group: Group::Loop,
        get: |c| Value::OptF(c.config.settings.dt),
        set: |c, v| {
            c.config.settings.dt = opt_float("dt", v)?;
            Ok(())
        },
    },
    Key {
        name: "deadline_us",
        group: Group::Loop,
        get: |c| Value::OptU(c.config.settings.deadline_us),
        set: |c, v| {
            c.config.settings.deadline_us = opt_count("deadline_us", v)?;
            Ok(())
        },
    },
    // J-IK, PG, CPG
    key!("pinv", Diff, pinv, |c| c.config.methods.differential.pinv),
    key!("gain", Diff, f64, |c| c.config.methods.differential.gain),
    Key {
        name: "pg_mode",
        group: Group::Diff,
        get: |c| Value::S(pg_mode_name(c.config.methods.differential.pg_mode)),
        set: |c, v| {
            c.config.methods.differential.pg_mode =
                match choice("pg_mode", v, &["paper", "exact_gradient"])? {
                    "paper" => PgMode::Paper,
                    _ => PgMode::ExactGradient,
                };
            Ok(())
        },
    },
    key!("joint_tolerance", Diff, f64, |c| c
        .config
        .methods
        .differential
        .joint_tolerance),
    key!("limit_aware", Diff, bool, |c| c
        .config
        .methods
        .differential
        .limit_aware),
    // priority
    key!("pinv", Priority, pinv, |c| c.config.methods.priority.pinv),
    key!("constraint_tolerance", Priority, f64, |c| c
        .config
        .methods
        .priority
        .constraint_tolerance),
    key!("regularization", Priority, f64, |c| c
        .config
        .methods
        .priority
        .regularization),
    Key {
        name: "limits",
        group: Group::Priority,
        get: |c| Value::S(limits_name(c.config.methods.priority.limits)),
        set: |c, v| {
            c.config.methods.priority.limits = match choice("limits", v, &["sns", "clamp"])? {
                "sns" => LimitHandling::Sns,
                _ => LimitHandling::Clamp,
            };
            Ok(())
        },
    },
    key!("error_scaled_damping", Priority, bool, |c| c
        .config
        .methods
        .priority
        .error_scaled_damping),
    key!("objective_step", Priority, f64, |c| c
        .config
        .methods
        .priority
        .objective_step),
    // the QP formulations
    key!("damping", Qp, f64, |c| c.config.qp.damping),
    key!("constraint_tolerance", Qp, f64, |c| c
        .config
        .qp
        .constraint_tolerance),
    key!("qp_tolerance", Qp, f64, |c| c.config.qp.options.tolerance),
    key!("qp_max_iter", Qp, u32, |c| c.config.qp.options.max_iter),
    key!("qp_equilibrate", Qp, bool, |c| c
        .config
        .qp
        .options
        .equilibrate),
    key!("qp_reuse_solver", Qp, bool, |c| c
        .config
        .qp
        .options
        .reuse_solver),
    // global IK (solve_batch)
    key!("constraint_tolerance", Global, f64, |c| c
        .global
        .levenberg
        .constraint_tolerance),
    key!("error_damping", Global, f64, |c| c
        .global
        .levenberg
        .error_damping),
    key!("damping", Global, f64, |c| c.global.levenberg.damping),
    key!("attempt_iterations", Global, usize, |c| c
        .global
        .attempt_iterations),
    key!("restart_stall_iterations", Global, usize, |c| c
        .global
        .restart_stall_iterations),
    key!("max_restarts", Global, usize, |c| c.global.max_restarts),
    Key {
        name: "budget_us",
        group: Group::Global,
        get: |c| {
            Value::OptU(match c.global.budget {
                Budget::Time(us) => Some(us),
                Budget::Iterations(_) => None,
            })
        },
        set: |c, v| {
            if let Some(us) = opt_count("budget_us", v)? {
                c.global.budget = Budget::Time(us);
            }
            Ok(())
        },
    },
    Key {
        name: "budget_iterations",
        group: Group::Global,
        get: |c| {
            Value::OptU(match c.global.budget {
                Budget::Iterations(n) => Some(n as u64),
                Budget::Time(_) => None,
            })
        },
        set: |c, v| {
            if let Some(n) = opt_count("budget_iterations", v)? {
                let n = usize::try_from(n).map_err(|_| {
                    PyValueError::new_err("setting 'budget_iterations' is too large")
                })?;
                c.global.budget = Budget::Iterations(n);
            }
            Ok(())
        },
    },
    key!("rng_seed", Global, u64, |c| c.global.rng_seed),
];

fn value_to_py<'py>(py: Python<'py>, v: Value) -> PyResult<Bound<'py, PyAny>> {
    Ok(match v {
        Value::F(x) => PyFloat::new(py, x).into_any(),
        Value::U(x) => x.into_pyobject(py)?.into_any(),
        Value::B(x) => PyBool::new(py, x).to_owned().into_any(),
        Value::OptF(x) => x.into_pyobject(py)?.into_any(),
        Value::OptU(x) => x.into_pyobject(py)?.into_any(),
        Value::S(s) => PyString::new(py, s).into_any(),
        Value::Pinv(p) => {
            let d = PyDict::new(py);
            match p {
                Pinv::Dls {
                    max_damping,
                    threshold,
                } => {
                    d.set_item("kind", "dls")?;
                    d.set_item("max_damping", max_damping)?;
                    d.set_item("threshold", threshold)?;
                }
                Pinv::Svd { threshold } => {
                    d.set_item("kind", "svd")?;
                    d.set_item("threshold", threshold)?;
                }
                Pinv::Fixed { damping } => {
                    d.set_item("kind", "fixed")?;
                    d.set_item("damping", damping)?;
                }
            }
            d.into_any()
        }
    })
}

/// The keywords of `family`, in table order.
pub fn names(family: Family) -> Vec<&'static str> {
    KEYS.iter()
        .filter(|k| k.group.applies(family))
        .map(|k| k.name)
        .collect()
}

/// The settings of `cfg` for `family` as a dict (keyword → value).
pub fn to_dict<'py>(py: Python<'py>, family: Family, cfg: &Cfg) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for k in KEYS.iter().filter(|k| k.group.applies(family)) {
        d.set_item(k.name, value_to_py(py, (k.get)(cfg))?)?;
    }
    Ok(d)
}

/// The defaults of `family` as a dict.
pub fn defaults(py: Python<'_>, family: Family) -> PyResult<Bound<'_, PyDict>> {
    to_dict(py, family, &Cfg::default())
}

/// Parses keyword settings for `family`; `context` names the call in
/// errors (`Model.solver()`). Unknown keywords are a `TypeError` naming
/// them and listing the accepted ones.
pub fn parse(family: Family, kwargs: Option<&Bound<'_, PyDict>>, context: &str) -> PyResult<Cfg> {
    let mut cfg = Cfg::default();
    let Some(kwargs) = kwargs else {
        return Ok(cfg);
    };
    let mut unknown = Vec::new();
    let mut budgets = 0;
    for (k, v) in kwargs.iter() {
        let name: String = k.extract()?;
        match KEYS
            .iter()
            .find(|key| key.name == name && key.group.applies(family))
        {
            Some(key) => {
                if (name == "budget_us" || name == "budget_iterations") && !v.is_none() {
                    budgets += 1;
                }
                (key.set)(&mut cfg, &v)?;
            }
            None => unknown.push(format!("'{name}'")),
        }
    }
    if !unknown.is_empty() {
        return Err(PyTypeError::new_err(format!(
            "{context} got unexpected keyword argument{} {} for solver '{}' (accepted: {})",
            if unknown.len() > 1 { "s" } else { "" },
            unknown.join(", "),
            family.name(),
            names(family).join(", ")
        )));
    }
    if budgets > 1 {
        return Err(PyValueError::new_err(
            "give budget_us or budget_iterations, not both",
        ));
    }
    Ok(cfg)
}
