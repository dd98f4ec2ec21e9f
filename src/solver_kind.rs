//! Every built-in solver by name: the core ones and, with the `qp`
//! feature, the QP formulations.

use std::fmt;
use std::str::FromStr;
use std::sync::Arc;

use jointly_core::solver::{Method, MethodSettings, Settings, Solver};
use jointly_core::{Model, ModelError};

/// The settings of every built-in solver, for building one by name.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SolverConfig {
    /// The loop settings every solver shares.
    pub settings: Settings,
    /// J-IK, PG, CPG and priority.
    pub methods: MethodSettings,
    /// The QP formulations.
    #[cfg(feature = "qp")]
    pub qp: jointly_qp::QpSettings,
}

impl SolverConfig {
    /// The default rule settings with these loop settings.
    pub fn with_settings(settings: Settings) -> Self {
        Self {
            settings,
            ..Self::default()
        }
    }
}

/// The built-in solvers.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum SolverKind {
    /// A core method: J-IK, PG, CPG or priority.
    Core(Method),
    /// A QP formulation.
    #[cfg(feature = "qp")]
    Qp(jointly_qp::QpKind),
}

#[allow(non_upper_case_globals)]
impl SolverKind {
    /// J-IK (paper Eq. 2-3): ignores the constraints.
    pub const Jik: SolverKind = SolverKind::Core(Method::Jik);
    /// PG-IK (paper Algorithm 1).
    pub const Pg: SolverKind = SolverKind::Core(Method::Pg);
    /// CPG-IK (paper Algorithm 2).
    pub const Cpg: SolverKind = SolverKind::Core(Method::Cpg);
    /// Task priority with saturation in the null space.
    pub const Priority: SolverKind = SolverKind::Core(Method::Priority);

    /// Every built-in solver, in Table I order (the paper's rows first).
    pub fn all() -> Vec<SolverKind> {
        let mut v: Vec<SolverKind> = Method::ALL.into_iter().map(SolverKind::Core).collect();
        #[cfg(feature = "qp")]
        v.extend(jointly_qp::QpKind::ALL.into_iter().map(SolverKind::Qp));
        v
    }

    /// Short name (`jik`, `pg`, `cpg`, `priority`, `qp`, …).
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Core(m) => m.as_str(),
            #[cfg(feature = "qp")]
            Self::Qp(k) => k.as_str(),
        }
    }

    /// The name used in the paper's Table I (or ours).
    pub fn label(self) -> &'static str {
        match self {
            Self::Core(m) => m.label(),
            #[cfg(feature = "qp")]
            Self::Qp(k) => k.label(),
        }
    }

    /// Builds the solver for `model` with default rule settings.
    ///
    /// # Errors
    /// Invalid settings, or a model this solver cannot solve (several task
    /// levels for J-IK/PG/CPG/QP).
    pub fn build(
        self,
        model: Arc<Model>,
        settings: Settings,
    ) -> Result<Box<dyn Solver>, ModelError> {
        self.build_with(model, &SolverConfig::with_settings(settings))
    }

    /// Builds the solver for `model` with `config`.
    ///
    /// # Errors
    /// As [`SolverKind::build`].
    pub fn build_with(
        self,
        model: Arc<Model>,
        config: &SolverConfig,
    ) -> Result<Box<dyn Solver>, ModelError> {
        match self {
            Self::Core(m) => m.build(model, &config.methods, config.settings),
            #[cfg(feature = "qp")]
            Self::Qp(k) => k.build(model, &config.qp, config.settings),
        }
    }

    /// A spec for the experiments of `jointly-eval` (each trajectory gets
    /// its own solver, with the trajectory's time step).
    #[cfg(feature = "eval")]
    pub fn spec(self, config: &SolverConfig) -> jointly_eval::SolverSpec<'static> {
        let config = config.clone();
        jointly_eval::SolverSpec::new(self.as_str(), self.label(), move |model, settings| {
            let config = SolverConfig {
                settings,
                ..config.clone()
            };
            self.build_with(model, &config)
        })
    }

    /// Parses a comma-separated list (`jik,pg,qp`).
    ///
    /// # Errors
    /// An unknown name (the message lists the known ones).
    pub fn parse_list(s: &str) -> Result<Vec<SolverKind>, UnknownSolver> {
        s.split(',')
            .map(str::trim)
            .filter(|x| !x.is_empty())
            .map(str::parse)
            .collect()
    }
}

impl fmt::Display for SolverKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// An unknown solver name.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown solver '{name}' (expected one of {known})")]
pub struct UnknownSolver {
    /// The name given.
    pub name: String,
    /// The known names, comma separated.
    pub known: String,
}

impl FromStr for SolverKind {
    type Err = UnknownSolver;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let all = Self::all();
        all.iter()
            .copied()
            .find(|k| k.as_str().eq_ignore_ascii_case(s))
            .ok_or_else(|| UnknownSolver {
                name: s.to_string(),
                known: all
                    .iter()
                    .map(|k| k.as_str())
                    .collect::<Vec<_>>()
                    .join(", "),
            })
    }
}
