//! # jointly-core
//!
//! Kinematic chains cut from a robot tree, exact forward kinematics and
//! geometric Jacobians, joint equality constraints (the `JointEquality`
//! plug-in trait and its built-ins), tasks, models and the IK solvers. No
//! I/O: files are read by `jointly-urdf`.
//!
//! Data flow: [`Robot`] (a tree) → [`Chain`] (base → task links) →
//! [`Model`] (chain + couplings + tasks + home, built by
//! [`Model::builder`]) → a [`solver::Solver`] → [`solver::Report`].
//!
//! Features: `parallel` (rayon: [`solver::solve_batch`]), `serde`
//! (`Serialize`/`Deserialize` on settings, targets, reports and statuses).
#![forbid(unsafe_code)]

pub mod chain;
pub mod error;
mod fastmath;
pub mod format;
pub mod frame;
pub mod joint;
pub mod rng;
pub mod robot;
pub mod task;
pub mod warning;

pub use chain::{Chain, ChainJoint, ChainLink, KinematicState, LinkId, MimicMode};
pub use error::{Error, ModelError, Result, SolveError};
pub use frame::Frame;
pub use joint::{Joint, JointKind, Limits, Mimic};
pub use robot::Robot;
pub use task::{Task, TaskKind};
pub use warning::Warning;

pub mod constraint;
pub use constraint::{ConstraintSet, JointEquality};

pub mod model;
pub use model::{Model, ModelBuilder};

pub mod solver;

/// The linear-algebra crate of the public API (frames, Jacobians, targets).
pub use nalgebra;
