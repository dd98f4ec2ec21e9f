//! What a solve returns.

use std::sync::Arc;
use std::time::Duration;

use crate::model::Model;

/// Which rows of a QP made it infeasible, by name.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Infeasibility {
    /// Equality constraints involved (constraint names).
    pub equalities: Vec<String>,
    /// Joints whose lower bound (position or velocity) is involved.
    pub lower_bounds: Vec<String>,
    /// Joints whose upper bound is involved.
    pub upper_bounds: Vec<String>,
}

/// How a solve ended.
#[derive(Debug, Clone, PartialEq, Default)]
pub enum Status {
    /// Every convergence criterion of the method is met.
    Converged,
    /// The iteration cap was reached while still progressing.
    #[default]
    MaxIterations,
    /// Progress stalled away from the target (out of reach, or stuck at a
    /// singularity or a joint limit). `q` is the best iterate.
    Unreachable,
    /// The QP had no feasible point; the rows involved are named.
    Infeasible(Infeasibility),
    /// The deadline of [`crate::solver::Settings::deadline_us`] passed.
    Deadline,
}

impl Status {
    /// True for [`Status::Converged`].
    pub fn is_converged(&self) -> bool {
        matches!(self, Self::Converged)
    }
    /// Short lowercase name (`converged`, `max_iterations`, ...).
    pub fn as_str(&self) -> &'static str {
        match self {
            Self::Converged => "converged",
            Self::MaxIterations => "max_iterations",
            Self::Unreachable => "unreachable",
            Self::Infeasible(_) => "infeasible",
            Self::Deadline => "deadline",
        }
    }
}

/// Residual of each constraint, by name (rad for angular joints).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ConstraintErrors {
    names: Arc<[String]>,
    values: Vec<f64>,
}

impl ConstraintErrors {
    /// Zeros for the model's constraints.
    pub fn for_model(model: &Model) -> Self {
        Self {
            names: model.constraints.names().clone(),
            values: vec![0.0; model.constraints.len()],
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

/// The outcome of a solve.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Report {
    /// How it ended.
    pub status: Status,
    /// Iterations (steps taken).
    pub iterations: usize,
    /// Position error ‖p_target − p‖ at the returned q (m).
    pub position_error: f64,
    /// Orientation error angle at the returned q (rad; 0 for position tasks).
    pub orientation_error: f64,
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
            constraint_errors: ConstraintErrors::for_model(model),
            ..Default::default()
        }
    }
}

/// What one [`crate::solver::Solver::step`] measured before stepping.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StepInfo {
    /// Position error (m).
    pub position_error: f64,
    /// Orientation error (rad).
    pub orientation_error: f64,
    /// Largest |constraint residual|.
    pub constraint_error: f64,
    /// ∞-norm of the step applied.
    pub step_norm: f64,
}
