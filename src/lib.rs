//! # jointly
//!
//! Inverse kinematics for redundant robots whose joints are coupled by
//! equality constraints (scapulohumeral rhythm, parallelogram virtual joints,
//! URDF mimic joints), loaded from a URDF plus a TOML model file.
//!
//! This facade re-exports the workspace crates:
//! [`core`] (chains, kinematics, constraints, solvers), [`urdf`] (loading),
//! [`qp`] (the Clarabel QP solver), [`eval`] (trajectories, metrics,
//! experiments) and [`models`] (the shipped models and the Harmony generator).
//!
//! # Examples
//! ```
//! use std::sync::Arc;
//! use jointly::solver::{Settings, Solver, Target};
//! use jointly::SolverKind;
//!
//! // The shipped Harmony exoskeleton (right arm): SHR + parallelogram constraints.
//! let model = Arc::new(jointly::load("harmony", &Default::default())?.model);
//! let mut q = model.home.clone();
//! let mut solver = SolverKind::Priority.build(Arc::clone(&model), Settings::default());
//! let home = model.chain.fk(&q)?.translation;
//! let target = Target::position([home.x, home.y + 0.05, home.z + 0.05]);
//! let report = solver.solve(&mut q, &target)?;
//! assert!(report.status.is_converged());
//! assert!(report.position_error < 1e-5);
//! assert!(report.constraint_errors.max_abs() < 1e-9); // the couplings hold
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
#![forbid(unsafe_code)]

pub use jointly_core as core;
pub use jointly_eval as eval;
pub use jointly_models as models;
pub use jointly_qp as qp;
pub use jointly_urdf as urdf;

pub use jointly_core::constraint::{self, JointEquality};
pub use jointly_core::solver;
pub use jointly_core::{
    Chain, ConstraintSet, Error, Frame, Joint, JointKind, KinematicState, Limits, MimicMode, Model,
    Robot, TaskKind,
};
pub use jointly_eval::SolverKind;
pub use jointly_urdf::{LoadError, LoadOptions, Loaded, load};

/// The README's code blocks are compiled and run as doctests.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;
