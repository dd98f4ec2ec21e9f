//! QP differential inverse kinematics for `jointly`, on the Clarabel interior-point solver.
//!
//! One IK step solves, over the joint step `d` (`n` variables),
//!
//! ```text
//! minimise    ½‖W(J d − dx)‖² + ½ μ ‖d‖²
//! subject to  C d = −c            (p hard joint-coupling rows, p may be 0)
//!             lo ≤ d ≤ hi         (joint position and velocity limits, see [`box_bounds`])
//! ```
//!
//! with `J` the `m×n` task Jacobian, `dx` the task error and `W = diag(w)` per-row task
//! weights. [`QpStep`] keeps one Clarabel solver alive and overwrites its data in place on
//! every step; the returned `d` is clamped to the box, so joint limits are never violated,
//! and failures (infeasible constraint sets with the rows involved, iteration limits,
//! numerical trouble, bad input) come back as [`QpError`].
//!
//! Clarabel settings: `verbose(false)`; `presolve_enable(false)` and
//! `input_sparse_dropzeros(false)` (otherwise Clarabel refuses in-place data updates);
//! equilibration on (computed once, from the first solve's data); `tol_feas`,
//! `tol_gap_abs`, `tol_gap_rel` = `1e-11` so `|C d + c| < 1e-10`; `max_iter = 100`.
//! See [`QpOptions`].
//!
//! Cost (n = 8, m = 3, p = 2, `benches/qp_step.rs`): about 45 µs per in-place solve
//! (about 8 interior-point iterations) against about 62 µs when the solver is rebuilt.
//! Heap allocations: an in-place [`QpStep::solve`] allocates nothing in this crate;
//! Clarabel 0.11.1 allocates 1 block per solve internally (first solve, which builds the
//! solver: 114), measured by `tests/alloc_count.rs`.
#![forbid(unsafe_code)]

mod error;
mod solver;
mod step;

pub use error::QpError;
pub use solver::{QpIk, QpKind, QpRule, QpSettings, qp_solver};
pub use step::{INFINITE_BOUND, QpOptions, QpProblem, QpStats, QpStep, box_bounds};
