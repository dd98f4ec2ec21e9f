//! # jointly-core
//!
//! Kinematic chains cut from a robot tree, exact forward kinematics and
//! geometric Jacobians, joint equality constraints (the `JointEquality`
//! plug-in trait and its built-ins) and the IK solvers. No I/O: files are
//! read by `jointly-urdf`.
//!
//! Data flow: [`Robot`] (a tree) → [`Chain`] (base → tip) → [`KinematicState`]
//! (frames at q, filled in place) → Jacobians and constraint residuals →
//! solvers.

#![forbid(unsafe_code)]

pub mod chain;
pub mod error;
mod fastmath;
pub mod frame;
pub mod joint;
pub mod rng;
pub mod robot;

pub use chain::{Chain, ChainJoint, ChainLink, KinematicState, LinkId, MimicMode};
pub use error::{Error, Result};
pub use frame::Frame;
pub use joint::{Joint, JointKind, Limits, Mimic};
pub use robot::Robot;

pub mod constraint;
pub use constraint::{ConstraintSet, JointEquality};

pub mod model;
pub use model::{Model, TaskKind};

pub mod solver;
