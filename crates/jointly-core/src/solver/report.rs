//! What a solve returns.

use std::sync::Arc;
use std::time::Duration;

use crate::model::Model;

/// Which rows made a step infeasible, by name: the couplings and joint
/// bounds (position, velocity) that cannot all hold.
#[derive(Debug, Clone, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Infeasibility {
    /// Couplings involved (constraint names).
    pub equalities: Vec<String>,
    /// Joints whose lower bound (position or velocity) is involved.
    pub lower_bounds: Vec<String>,
    /// Joints whose upper bound is involved.
    pub upper_bounds: Vec<String>,
}

/// How a solve ended.
#[derive(Debug, Clone, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[non_exhaustive]
pub enum Status {
    /// Every convergence criterion of the method is met: every link task
    /// within its tolerance and, for methods that hold the couplings, every
    /// |c| below the method's tolerance.
    Converged,
    /// The iteration cap was reached while still progressing.
    #[default]
    MaxIterations,
    /// The best iterate is a local optimum that misses the tolerance: out
    /// of reach, or stuck at a singularity or a joint limit. `q` is the
    /// best iterate (couplings held where the method holds them).
    Unreachable,
    /// No step can satisfy the couplings and the joint bounds together; the
    /// rows involved are named.
    Infeasible(Infeasibility),
    /// The deadline passed.
    Deadline,
    /// The step's inner solver failed (e.g. a QP solver reporting a
    /// numerical error); `solver` names it and `reason` is its own status.
    Failed {
        /// The inner solver (`clarabel`, …).
        solver: String,
        /// Its status or error.
        reason: String,
    },
}

impl Status {
    /// True for [`Status::Converged`].
    pub fn is_converged(&self) -> bool {
        matches!(self, Self::Converged)
    }
    /// Short lowercase name (`converged`, `max_iterations`, `unreachable`,
    /// `infeasible`, `deadline`, `failed`).
    pub fn as_str(&self) -> &'static str {
        match self {
            Self::Converged => "converged",
            Self::MaxIterations => "max_iterations",
            Self::Unreachable => "unreachable",
            Self::Infeasible(_) => "infeasible",
            Self::Deadline => "deadline",
            Self::Failed { .. } => "failed",
        }
    }
    /// Every short name, in a fixed order (for per-status counts).
    pub const NAMES: [&'static str; 6] = [
        "converged",
        "max_iterations",
        "unreachable",
        "infeasible",
        "deadline",
        "failed",
    ];
}

impl std::fmt::Display for Status {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Infeasible(inf) => write!(
                f,
                "infeasible (couplings {:?}, lower bounds {:?}, upper bounds {:?})",
                inf.equalities, inf.lower_bounds, inf.upper_bounds
            ),
            Self::Failed { solver, reason } => write!(f, "failed ({solver}: {reason})"),
            s => f.write_str(s.as_str()),
        }
    }
}

/// Residual of each constraint, by name (rad for angular joints).
#[derive(Debug, Clone, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct ConstraintErrors {
    names: Arc<[String]>,
    values: Vec<f64>,
}

impl ConstraintErrors {
    /// Zeros for the model's constraints.
    pub fn for_model(model: &Model) -> Self {
        Self {
            names: model.constraints().names().clone(),
            values: vec![0.0; model.constraints().len()],
        }
    }
    /// (name, residual) pairs.
    pub fn iter(&self) -> impl Iterator<Item = (&str, f64)> {
        self.names
            .iter()
            .map(String::as_str)
            .zip(self.values.iter().copied())
    }
    /// Residual values, in constraint order.
    pub fn values(&self) -> &[f64] {
        &self.values
    }
    /// Residual of the constraint named `name`.
    pub fn get(&self, name: &str) -> Option<f64> {
        self.names
            .iter()
            .position(|n| n == name)
            .map(|i| self.values[i])
    }
    /// Largest |residual| (0 without constraints).
    pub fn max_abs(&self) -> f64 {
        self.values.iter().fold(0.0, |m, v| m.max(v.abs()))
    }
    /// Overwrites the values (lengths must match; extra values are ignored).
    pub fn set(&mut self, values: &[f64]) {
        for (d, s) in self.values.iter_mut().zip(values) {
            *d = *s;
        }
    }
}

/// The errors of one link task at the returned q.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct TaskError {
    /// Priority level of the task (1 = highest).
    pub level: usize,
    /// ‖position error‖ (m); 0 for orientation tasks.
    pub position: f64,
    /// Orientation error angle (rad); 0 for position tasks.
    pub orientation: f64,
    /// Within the solver's tolerances.
    pub converged: bool,
}

/// The errors of every link task, by task name, in the model's goal order.
#[derive(Debug, Clone, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct TaskErrors {
    names: Arc<[String]>,
    values: Vec<TaskError>,
}

impl TaskErrors {
    /// Zeros for the model's link tasks.
    pub fn for_model(model: &Model) -> Self {
        let tasks = model.link_tasks();
        Self {
            names: tasks.iter().map(|t| t.name().to_string()).collect(),
            values: tasks
                .iter()
                .map(|t| TaskError {
                    level: t.priority(),
                    ..TaskError::default()
                })
                .collect(),
        }
    }
    /// (name, errors) pairs.
    pub fn iter(&self) -> impl Iterator<Item = (&str, &TaskError)> {
        self.names
            .iter()
            .map(String::as_str)
            .zip(self.values.iter())
    }
    /// The errors of the task named `name`.
    pub fn get(&self, name: &str) -> Option<&TaskError> {
        self.names
            .iter()
            .position(|n| n == name)
            .map(|i| &self.values[i])
    }
    /// The errors, in goal order.
    pub fn values(&self) -> &[TaskError] {
        &self.values
    }
    /// The errors, mutably (for solvers).
    pub fn values_mut(&mut self) -> &mut [TaskError] {
        &mut self.values
    }
    /// True when every link task of priority `level` converged (levels
    /// without link tasks count as converged).
    pub fn level_converged(&self, level: usize) -> bool {
        self.values
            .iter()
            .filter(|t| t.level == level)
            .all(|t| t.converged)
    }
}

/// The outcome of a solve.
#[derive(Debug, Clone, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Report {
    /// How it ended.
    pub status: Status,
    /// Iterations (steps taken).
    pub iterations: usize,
    /// Largest position error over the link tasks at the returned q (m).
    pub position_error: f64,
    /// Largest orientation error over the link tasks at the returned q
    /// (rad; 0 without orientation).
    pub orientation_error: f64,
    /// The errors of each link task.
    pub tasks: TaskErrors,
    /// Constraint residuals at the returned q.
    pub constraint_errors: ConstraintErrors,
    /// Wall-clock time of the solve.
    pub time: Duration,
}

impl Report {
    /// An empty report sized for `model` (allocates once; reuse it with
    /// [`crate::solver::Solver::solve_into`]).
    pub fn for_model(model: &Model) -> Self {
        Self {
            tasks: TaskErrors::for_model(model),
            constraint_errors: ConstraintErrors::for_model(model),
            ..Default::default()
        }
    }

    /// True when the report's buffers fit `model`.
    pub fn fits(&self, model: &Model) -> bool {
        self.constraint_errors.values().len() == model.constraints().len()
            && self.tasks.values().len() == model.link_task_indices().len()
    }
}

/// What one [`crate::solver::Solver::step`] measured before stepping.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct StepInfo {
    /// Largest position error over the link tasks (m).
    pub position_error: f64,
    /// Largest orientation error over the link tasks (rad).
    pub orientation_error: f64,
    /// Largest |constraint residual|.
    pub constraint_error: f64,
    /// ∞-norm of the step applied.
    pub step_norm: f64,
}
