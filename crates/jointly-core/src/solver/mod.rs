//! Inverse kinematics behind one API: the [`Solver`] trait, [`Target`],
//! [`Settings`] and [`Report`].
//!
//! Every solver is one loop, [`IkSolver`], around a [`StepRule`] that turns
//! the evaluated [`Workspace`] (FK, the stacked task rows and errors, the
//! coupling residuals and their Jacobian, the step's box) into a joint
//! step. The paper's J-IK, PG-IK and CPG-IK are the rule [`Differential`]
//! ([`DiffIk`]); the task-priority solver with saturation in the null
//! space is [`Priority`] ([`PriorityIk`]); global IK with restarts is
//! [`GlobalSolver`] on the rule [`Levenberg`]; the QP rules live in
//! `jointly-qp`. [`Method`] builds the core ones by name.

mod diff;
mod driver;
mod global;
pub mod linalg;
pub mod newton;
mod priority;
mod report;
mod settings;
mod sns;
mod target;
mod workspace;

use std::sync::Arc;

pub use diff::{DiffIk, DiffMethod, DiffSettings, Differential, PgMode};
pub use driver::{IkSolver, Restoration, StepRule};
pub use global::{
    Budget, GlobalReport, GlobalSettings, GlobalSolver, Levenberg, LevenbergSettings, Neighbours,
    PostureTable, Seeds, SplitMix64, mid_range, random_reachable_targets, sample_within_limits,
    solve_sequential, stream_seed,
};
#[cfg(feature = "parallel")]
pub use global::{solve_batch, solve_batch_on_threads};
pub use linalg::{Pinv, RowMatrix, Rows};
pub use priority::{LimitHandling, Priority, PrioritySettings};
pub use report::{
    ConstraintErrors, Infeasibility, Report, Status, StepInfo, TaskError, TaskErrors,
};
pub use settings::Settings;
pub use target::{Goal, Target};
pub use workspace::{LIMIT_MARGIN, LinkTaskError, Workspace};

use crate::error::{ModelError, SolveError};
use crate::model::Model;

/// An IK solver bound to one model. Build it once; `step` and `solve_into`
/// allocate nothing afterwards (QP excepted where its inner solver
/// allocates, measured in README).
pub trait Solver: Send {
    /// Short name (`jik`, `pg`, `cpg`, `priority`, `qp`, …).
    fn name(&self) -> &'static str;

    /// The model.
    fn model(&self) -> &Model;

    /// The loop settings in use.
    fn settings(&self) -> &Settings;

    /// One iteration at `q` towards `target`, applied to `q` in place (for a
    /// real-time loop). Returns the errors measured at `q` before the step.
    ///
    /// # Errors
    /// q of the wrong length or non-finite, or a target that does not fit
    /// the model's tasks ([`Target::check`]).
    fn step(&mut self, q: &mut [f64], target: &Target) -> Result<StepInfo, SolveError>;

    /// Iterates from `q` until convergence (or a stop condition), writing the
    /// result into `q` and the outcome into `report` (reused: no allocation).
    /// On failure `q` holds the best iterate found.
    ///
    /// # Errors
    /// As [`Solver::step`].
    fn solve_into(
        &mut self,
        q: &mut [f64],
        target: &Target,
        report: &mut Report,
    ) -> Result<(), SolveError>;

    /// The kinematic state (FK of every link) of the solver's last
    /// evaluation when it was at exactly `q` (bit for bit), as after
    /// [`Solver::solve_into`] at the answer it returned: a caller that
    /// needs link frames at the answer reads them here instead of
    /// computing FK again. `None` otherwise (and by default).
    fn state_at(&self, q: &[f64]) -> Option<&crate::chain::KinematicState> {
        let _ = q;
        None
    }

    /// Convenience form of [`Solver::solve_into`] returning a new report.
    ///
    /// # Errors
    /// As [`Solver::step`].
    fn solve(&mut self, q: &mut [f64], target: &Target) -> Result<Report, SolveError> {
        let mut report = Report::for_model(self.model());
        self.solve_into(q, target, &mut report)?;
        Ok(report)
    }
}

/// The task-priority solver: [`IkSolver`] running [`Priority`].
///
/// # Examples
/// ```
/// use std::sync::Arc;
/// use jointly_core::{Frame, Joint, JointKind, Limits, MimicMode, Model, Robot};
/// use jointly_core::constraint::Mirror;
/// use jointly_core::solver::{PriorityIk, PrioritySettings, Settings, Solver, Target};
/// let robot = Robot::new("arm")
///     .with_link("base").with_link("l1").with_link("l2").with_link("l3").with_link("tip")
///     .with_joint(Joint::new("j1", JointKind::Revolute, "base", "l1"))
///     .with_joint(Joint::new("j2", JointKind::Revolute, "l1", "l2")
///         .with_origin(Frame::from_xyz_rpy([0.5, 0.0, 0.0], [0.0; 3])))
///     .with_joint(Joint::new("j3", JointKind::Revolute, "l2", "l3")
///         .with_origin(Frame::from_xyz_rpy([0.5, 0.0, 0.0], [0.0; 3])))
///     .with_joint(Joint::new("t", JointKind::Fixed, "l3", "tip")
///         .with_origin(Frame::from_xyz_rpy([0.5, 0.0, 0.0], [0.0; 3])));
/// let chain = robot.chain(None, "tip", MimicMode::Constraint)?;
/// let mirror = Mirror::new(&chain, "j3", "j2")?; // j3 = −j2
/// let model = Arc::new(Model::builder(chain).constraint(mirror).build()?);
/// let mut solver = PriorityIk::new(model, PrioritySettings::default(), Settings::default())?;
/// let mut q = vec![0.2, 0.3, -0.3];
/// let report = solver.solve(&mut q, &Target::position([1.2, 0.3, 0.0]))?;
/// assert!(report.status.is_converged());
/// assert!((q[2] + q[1]).abs() < 1e-10); // the coupling holds
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub type PriorityIk = IkSolver<Priority>;

impl IkSolver<Priority> {
    /// A priority solver for `model`.
    ///
    /// # Errors
    /// Invalid settings.
    pub fn new(
        model: impl Into<Arc<Model>>,
        rule: PrioritySettings,
        settings: Settings,
    ) -> Result<Self, ModelError> {
        let model = model.into();
        let rule = Priority::new(&model, rule)?;
        IkSolver::with_rule(model, rule, settings)
    }
}

/// The core solvers by name. (`jointly-qp` adds the QP ones; the facade's
/// `SolverKind` lists both.)
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum Method {
    /// J-IK (paper Eq. 2-3): ignores the constraints.
    Jik,
    /// PG-IK (paper Algorithm 1).
    Pg,
    /// CPG-IK (paper Algorithm 2).
    Cpg,
    /// Task priority: couplings first, tasks level by level in their null
    /// space, joint limits by saturation in the null space.
    Priority,
}

/// The rule settings of every core method, for building by name.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct MethodSettings {
    /// J-IK, PG, CPG.
    pub differential: DiffSettings,
    /// Priority.
    pub priority: PrioritySettings,
}

impl Method {
    /// Every core method, in Table I order.
    pub const ALL: [Method; 4] = [Self::Jik, Self::Pg, Self::Cpg, Self::Priority];

    /// Short name (`jik`, `pg`, `cpg`, `priority`).
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Jik => "jik",
            Self::Pg => "pg",
            Self::Cpg => "cpg",
            Self::Priority => "priority",
        }
    }

    /// The name in the paper's Table I (or ours).
    pub fn label(self) -> &'static str {
        match self {
            Self::Jik => "J-IK",
            Self::Pg => "PG-IK",
            Self::Cpg => "CPG-IK",
            Self::Priority => "Priority",
        }
    }

    /// Builds the solver for `model`.
    ///
    /// # Errors
    /// Invalid settings, or a model the method cannot solve (several task
    /// levels for J-IK/PG/CPG).
    ///
    /// # Examples
    /// ```
    /// # use std::sync::Arc;
    /// # use jointly_core::{Frame, Joint, JointKind, MimicMode, Model, Robot};
    /// use jointly_core::solver::{Method, MethodSettings, Settings, Solver, Target};
    /// # let robot = Robot::new("r").with_link("a").with_link("b").with_link("c")
    /// #   .with_joint(Joint::new("j1", JointKind::Revolute, "a", "b"))
    /// #   .with_joint(Joint::new("j2", JointKind::Revolute, "b", "c")
    /// #       .with_origin(Frame::from_xyz_rpy([1.0, 0.0, 0.0], [0.0; 3])));
    /// # let chain = robot.chain(None, "c", MimicMode::Constraint)?;
    /// # let model = Arc::new(Model::builder(chain).build()?);
    /// let mut solver = Method::Pg.build(model, &MethodSettings::default(), Settings::default())?;
    /// let mut q = vec![0.2, 0.2];
    /// let report = solver.solve(&mut q, &Target::position([0.0, 1.0, 0.0]))?;
    /// assert!(report.status.is_converged());
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn build(
        self,
        model: Arc<Model>,
        rules: &MethodSettings,
        settings: Settings,
    ) -> Result<Box<dyn Solver>, ModelError> {
        let diff = |m| -> Result<Box<dyn Solver>, ModelError> {
            Ok(Box::new(DiffIk::new(
                Arc::clone(&model),
                m,
                rules.differential,
                settings,
            )?))
        };
        match self {
            Self::Jik => diff(DiffMethod::Jik),
            Self::Pg => diff(DiffMethod::Pg),
            Self::Cpg => diff(DiffMethod::Cpg),
            Self::Priority => Ok(Box::new(PriorityIk::new(
                Arc::clone(&model),
                rules.priority,
                settings,
            )?)),
        }
    }
}

impl std::fmt::Display for Method {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}
