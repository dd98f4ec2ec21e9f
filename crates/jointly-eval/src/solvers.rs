//! Solvers by name: one factory for the CLI, the experiments and users.

use std::fmt;
use std::str::FromStr;
use std::sync::Arc;

use jointly_core::Model;
use jointly_core::solver::{DiffIk, Method, Settings, Solver};

/// The built-in solvers.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum SolverKind {
    /// J-IK (paper Eq. 2-3): ignores the constraints.
    Jik,
    /// PG-IK (paper Algorithm 1).
    Pg,
    /// CPG-IK (paper Algorithm 2).
    Cpg,
    /// Task priority: constraints first, task in their null space.
    Priority,
    /// QP on Clarabel with hard constraints and joint limits.
    Qp,
}

impl SolverKind {
    /// Every solver, in Table I order (paper's rows first).
    pub const ALL: [SolverKind; 5] = [Self::Jik, Self::Pg, Self::Cpg, Self::Priority, Self::Qp];

    /// Short name.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Jik => "jik",
            Self::Pg => "pg",
            Self::Cpg => "cpg",
            Self::Priority => "priority",
            Self::Qp => "qp",
        }
    }

    /// The name used in the paper's Table I (or ours).
    pub fn label(self) -> &'static str {
        match self {
            Self::Jik => "J-IK",
            Self::Pg => "PG-IK",
            Self::Cpg => "CPG-IK",
            Self::Priority => "Priority",
            Self::Qp => "QP",
        }
    }

    /// Builds the solver for `model`.
    ///
    /// # Examples
    /// ```
    /// # use std::sync::Arc;
    /// # use jointly_core::{ConstraintSet, Frame, Joint, JointKind, MimicMode, Model, Robot, TaskKind};
    /// use jointly_core::solver::{Settings, Solver, Target};
    /// use jointly_eval::SolverKind;
    /// # let robot = Robot::new("r").with_link("a").with_link("b").with_link("c")
    /// #   .with_joint(Joint::new("j1", JointKind::Revolute, "a", "b"))
    /// #   .with_joint(Joint::new("j2", JointKind::Revolute, "b", "c")
    /// #       .with_origin(Frame::from_xyz_rpy([1.0, 0.0, 0.0], [0.0; 3])));
    /// # let chain = robot.chain(None, "c", MimicMode::Constraint)?;
    /// # let model = Arc::new(Model::new("r", chain, ConstraintSet::empty(), TaskKind::Position, None)?);
    /// let mut solver = "pg".parse::<SolverKind>().expect("known").build(model, Settings::default());
    /// let mut q = vec![0.2, 0.2];
    /// let report = solver.solve(&mut q, &Target::position([0.0, 1.0, 0.0]))?;
    /// assert!(report.status.is_converged());
    /// # Ok::<(), jointly_core::Error>(())
    /// ```
    pub fn build(self, model: Arc<Model>, settings: Settings) -> Box<dyn Solver> {
        let method = match self {
            Self::Jik => Method::Jik,
            Self::Pg => Method::Pg,
            Self::Cpg => Method::Cpg,
            Self::Priority => Method::Priority,
            Self::Qp => return Box::new(jointly_qp::qp_solver(model, settings)),
        };
        Box::new(DiffIk::new(model, method, settings))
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
#[error("unknown solver '{0}' (expected one of jik, pg, cpg, priority, qp)")]
pub struct UnknownSolver(pub String);

impl FromStr for SolverKind {
    type Err = UnknownSolver;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Self::ALL
            .into_iter()
            .find(|k| k.as_str().eq_ignore_ascii_case(s))
            .ok_or_else(|| UnknownSolver(s.to_string()))
    }
}
