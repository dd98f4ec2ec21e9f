//! Inverse kinematics behind one API: the [`Solver`] trait, [`Target`],
//! [`Settings`] and [`Report`].
//!
//! Every solver is one loop, [`IkSolver`], around a [`StepRule`] that turns
//! the evaluated [`Workspace`] (FK, task Jacobian and error, constraint
//! residuals and Jacobian) into a joint step. The paper's J-IK, PG-IK and
//! CPG-IK and the task-priority solver are the rule [`Differential`]
//! ([`DiffIk`], selected by [`Method`]); the QP rule lives in `jointly-qp`.

mod diff;
mod driver;
mod global;
pub mod linalg;
mod report;
mod settings;
mod target;
mod workspace;

pub use diff::{DiffIk, Differential, Method, PgMode};
pub use driver::{IkSolver, StepRule};
pub use global::{
    DEFAULT_GLOBAL_DEADLINE_US, GlobalReport, GlobalSolver, Levenberg, Seeds, SplitMix64,
    mid_range, random_reachable_targets, sample_within_limits, solve_batch, solve_sequential,
    stream_seed,
};
pub use linalg::Pinv;
pub use report::{ConstraintErrors, Infeasibility, Report, Status, StepInfo};
pub use settings::Settings;
pub use target::Target;
pub use workspace::Workspace;

use crate::error::Result;
use crate::model::Model;

/// An IK solver bound to one model. Build it once; `step` and `solve_into`
/// allocate nothing afterwards (QP excepted: Clarabel allocates internally,
/// measured in README).
pub trait Solver: Send {
    /// Short name (`jik`, `pg`, `cpg`, `priority`, `qp`).
    fn name(&self) -> &'static str;

    /// The model.
    fn model(&self) -> &Model;

    /// The settings in use.
    fn settings(&self) -> &Settings;

    /// One iteration at `q` towards `target`, applied to `q` in place (for a
    /// real-time loop). Returns the errors measured at `q` before the step.
    ///
    /// # Errors
    /// q of the wrong length or non-finite, or a target that does not match
    /// the model's task.
    fn step(&mut self, q: &mut [f64], target: &Target) -> Result<StepInfo>;

    /// Iterates from `q` until convergence (or a stop condition), writing the
    /// result into `q` and the outcome into `report` (reused: no allocation).
    /// On failure `q` holds the best iterate found.
    ///
    /// # Errors
    /// As [`Solver::step`].
    fn solve_into(&mut self, q: &mut [f64], target: &Target, report: &mut Report) -> Result<()>;

    /// Convenience form of [`Solver::solve_into`] returning a new report.
    ///
    /// # Errors
    /// As [`Solver::step`].
    fn solve(&mut self, q: &mut [f64], target: &Target) -> Result<Report> {
        let mut report = Report::for_model(self.model());
        self.solve_into(q, target, &mut report)?;
        Ok(report)
    }
}
