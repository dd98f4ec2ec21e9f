//! # jointly
//!
//! Inverse kinematics for redundant robots whose joints are coupled by
//! equality constraints (scapulohumeral rhythm, parallelogram virtual joints,
//! URDF mimic joints), loaded from a URDF plus a TOML model file.
//!
//! This facade re-exports the workspace crates: [`core`] (chains,
//! kinematics, constraints, tasks, solvers), and by feature [`urdf`]
//! (loading, feature `urdf`), [`models`] (the shipped models), [`qp`] (the
//! QP formulations on Clarabel, feature `qp`), [`eval`] (trajectories,
//! metrics, experiments, feature `eval`; plots with `plots`). Features
//! `serde` and `parallel` (rayon batches) pass through to the core.
//! [`SolverKind`] builds any built-in solver by name.
//!
//! # Examples
//! ```
//! use std::sync::Arc;
//! use jointly::solver::{Settings, Target};
//! use jointly::SolverKind;
//!
//! // The shipped Harmony exoskeleton (right arm): SHR + parallelogram constraints.
//! let model = Arc::new(jointly::load("harmony", &Default::default())?.model);
//! let mut q = model.home().to_vec();
//! let mut solver = SolverKind::Priority.build(Arc::clone(&model), Settings::default())?;
//! let home = model.chain().fk(&q)?.translation;
//! let target = Target::position([home.x, home.y + 0.05, home.z + 0.05]);
//! let report = solver.solve(&mut q, &target)?;
//! assert!(report.status.is_converged());
//! assert!(report.position_error < 1e-5);
//! assert!(report.constraint_errors.max_abs() < 1e-9); // the couplings hold
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
#![forbid(unsafe_code)]

mod solver_kind;

pub use jointly_core as core;
#[cfg(feature = "eval")]
pub use jointly_eval as eval;
#[cfg(feature = "urdf")]
pub use jointly_models as models;
#[cfg(feature = "qp")]
pub use jointly_qp as qp;
#[cfg(feature = "urdf")]
pub use jointly_urdf as urdf;

pub use jointly_core::constraint::{self, JointEquality};
pub use jointly_core::nalgebra;
pub use jointly_core::solver;
pub use jointly_core::{
    Chain, ConstraintSet, Error, Frame, Joint, JointKind, KinematicState, Limits, MimicMode, Model,
    ModelError, Robot, SolveError, Task, TaskKind, Warning,
};
#[cfg(feature = "urdf")]
pub use jointly_urdf::{LoadError, LoadOptions, Loaded, load};
pub use solver_kind::{SolverConfig, SolverKind, UnknownSolver};

/// The README's code blocks are compiled and run as doctests.
#[cfg(all(doctest, feature = "urdf", feature = "qp"))]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;

/// README.md's library example, run as a doctest with unused imports and
/// variables denied: what a user copies into a fresh crate must build
/// warning-free (it once imported `Solver` for nothing).
#[doc = include_str!("../README.md")]
#[cfg(doctest)]
pub struct ReadmeExample;
