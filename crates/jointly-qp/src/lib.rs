//! QP differential inverse kinematics for `jointly`: three formulations behind the common
//! [`Solver`](jointly_core::solver::Solver) API, an exact closed-form path, and Clarabel
//! for the steps where a joint bound is active.
//!
//! One IK step solves, over the joint step `d` (`n` variables),
//!
//! ```text
//! minimise    ½‖J d − dx‖² + ½ μ ‖d‖²
//! subject to  C d = −c            (p hard joint-coupling rows, p may be 0)
//!             lo ≤ d ≤ hi         (joint position limits; velocity limits × dt with a time step)
//! ```
//!
//! (`qp`), or the same with the couplings as a weighted task (`qp-soft`), or level by level
//! with the couplings first (`hqp`); see [`QpKind`] and the `solver` module docs.
//!
//! **How a step is solved** (`engine.rs`):
//! 1. the equality-constrained least-squares solution in closed form (`kkt.rs`: a block
//!    factorisation of `R Rᵀ + D` with the sparse coupling rows first, skipping their zeros;
//!    nothing n × n, no allocation). When it is inside the box it is the QP optimum and
//!    Clarabel is not called;
//! 2. otherwise Clarabel on the *lifted* QP (`lifted.rs`: `y = J d − dx` as variables, so
//!    `P` is diagonal and `A` as sparse as the couplings), one solver kept alive and updated
//!    in place;
//! 3. then a polish: the bounds Clarabel found active are fixed and the rest solved exactly;
//!    when the result verifies the optimality conditions it replaces the interior-point
//!    answer (which sits ~1e-9 inside its bounds and drifted near joint limits).
//!
//! [`QpStep`] is the stand-alone one-step API on dense column-major data (always through
//! Clarabel, then polished). Failures are typed: [`QpError`] for the QP, and in a solve
//! [`Status::Infeasible`](jointly_core::solver::Status) naming the couplings and joint
//! bounds involved, or `Status::Failed { solver: "clarabel", reason }`.
#![forbid(unsafe_code)]
// Dense numerical kernels index several arrays with one loop variable (rows, columns,
// multipliers, masks): iterator chains over four slices would read worse, not better.
#![allow(clippy::needless_range_loop)]

mod damping;
mod engine;
mod error;
mod kkt;
mod lifted;
mod solver;
mod step;

pub use engine::{PathCounts, QpPath};
pub use error::QpError;
pub use solver::{QpIk, QpKind, QpRule, QpSettings, qp_solver, qp_solver_of};
pub use step::{INFINITE_BOUND, LinearSolver, QpOptions, QpProblem, QpStats, QpStep, box_bounds};
