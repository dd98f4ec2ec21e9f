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
//! Heap allocations: an in-place [`QpStep::solve`] allocates nothing in this crate;
//! Clarabel 0.11.1 allocates a small fixed number of blocks per solve internally
//! (measured by `tests/alloc_count.rs`).
#![forbid(unsafe_code)]

mod error;
mod step;

pub use error::QpError;
pub use step::{INFINITE_BOUND, QpOptions, QpProblem, QpStats, QpStep, box_bounds};
