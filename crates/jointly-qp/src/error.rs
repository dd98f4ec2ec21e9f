//! Errors of the QP step.

use thiserror::Error;

/// Everything that can go wrong while building or solving a [`QpStep`](crate::QpStep).
///
/// Every variant names the item at fault (a field of [`QpProblem`](crate::QpProblem),
/// a constraint row, or the Clarabel status).
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum QpError {
    /// An input slice has the wrong length, or a size given to [`QpStep::new`](crate::QpStep::new)
    /// is unusable (zero variables, zero task rows, or a size that overflows).
    #[error("dimension mismatch in `{what}`: expected {expected}, got {got}")]
    Dimension {
        /// The field or argument at fault, e.g. `"jacobian"`.
        what: &'static str,
        /// The length the solver expected.
        expected: usize,
        /// The length it received.
        got: usize,
    },

    /// An input contains NaN or an infinity where only finite values are allowed
    /// (bounds may be infinite in the "open" direction only: `lower` may be `-inf`,
    /// `upper` may be `+inf`).
    #[error("non-finite value in `{what}` at index {index}")]
    NonFinite {
        /// The field or argument at fault, e.g. `"task_error"`.
        what: &'static str,
        /// Index of the first offending entry.
        index: usize,
    },

    /// A scalar parameter is out of its range (e.g. negative damping, `dt <= 0`).
    #[error("invalid parameter `{what}`: {reason}")]
    InvalidParameter {
        /// The parameter at fault.
        what: &'static str,
        /// Why it was rejected.
        reason: &'static str,
    },

    /// The constraints admit no step. The index lists name the rows that take part in
    /// the infeasibility, read from Clarabel's certificate (rows whose dual value is
    /// significant) or found directly when a box is empty (`lower_i > upper_i`: the
    /// variable is then listed in both bound lists).
    #[error(
        "QP infeasible: equality rows {equality_rows:?}, lower bounds of variables \
         {lower_bound_vars:?}, upper bounds of variables {upper_bound_vars:?}"
    )]
    Infeasible {
        /// Indices `k` of the involved equality rows (`C[k,:] d = -c[k]`).
        equality_rows: Vec<usize>,
        /// Variables `i` whose lower bound `lower[i] <= d[i]` is involved.
        lower_bound_vars: Vec<usize>,
        /// Variables `i` whose upper bound `d[i] <= upper[i]` is involved.
        upper_bound_vars: Vec<usize>,
    },

    /// Clarabel reported dual infeasibility (an unbounded objective). Impossible for
    /// this QP in exact arithmetic (the objective is bounded below); seen only on
    /// numerically degenerate data such as `damping = 0` with a rank-deficient Jacobian.
    #[error("QP reported unbounded (dual infeasible); the data is numerically degenerate")]
    Unbounded,

    /// Clarabel hit its iteration limit.
    #[error("Clarabel reached its iteration limit ({iterations} iterations)")]
    MaxIterations {
        /// Iterations performed.
        iterations: u32,
    },

    /// Clarabel stopped with a numerical error (e.g. a failed KKT factorisation).
    #[error("Clarabel stopped with a numerical error after {iterations} iterations")]
    NumericalError {
        /// Iterations performed.
        iterations: u32,
    },

    /// Clarabel stopped because it made insufficient progress.
    #[error("Clarabel made insufficient progress after {iterations} iterations")]
    InsufficientProgress {
        /// Iterations performed.
        iterations: u32,
    },

    /// Clarabel returned `AlmostSolved` (reduced accuracy) and the equality residual of
    /// the returned step exceeds [`QpOptions::almost_solved_tolerance`](crate::QpOptions),
    /// or accepting reduced accuracy is disabled.
    #[error("Clarabel only almost solved the QP: equality residual {equality_residual:e}")]
    AlmostSolved {
        /// `max_k |C[k,:] d + c[k]|` of the clamped step.
        equality_residual: f64,
    },

    /// Any other Clarabel outcome: setup or data-update failure, or an unexpected status.
    #[error("Clarabel failure: {0}")]
    Solver(String),
}
