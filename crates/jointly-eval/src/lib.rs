//! Evaluation tools for `jointly`: the task-space test trajectories, the
//! performance metrics and the plots of the paper's experiments (section IV,
//! Table I, Fig. 4).
//!
//! [`runner`] tracks a trajectory with any solver (a [`SolverSpec`]: name,
//! label, factory); the other modules take and return plain data (slices, arrays, maps):
//! * [`trajectory`]: circle / square paths in the frontal, sagittal and horizontal
//!   planes at constant or variable speed;
//! * [`csv`]: the one CSV reader (trajectories, targets, joint tables) and the writers;
//! * [`files`]: safe, atomic writes inside one output directory;
//! * [`metrics`]: `I#`, `E3D`, `Eθ`, `S_M` and their aggregation over planes;
//! * `plot` (feature `plots`): SVG + PNG line charts and path projections;
//! * [`rng`]: a small deterministic RNG (SplitMix64);
//! * [`names`]: the enums named by words (planes, shapes, speeds, experiments).
#![forbid(unsafe_code)]

pub mod csv;
pub mod experiment;
pub mod files;
pub mod metrics;
pub mod names;
pub mod output;
#[cfg(feature = "plots")]
pub mod plot;
pub mod rng;
pub mod runner;
pub mod trajectory;

/// The workspace's scratch-path guard, for the unit tests.
#[cfg(test)]
#[path = "../../../tests/support/scratch.rs"]
pub(crate) mod test_scratch;

pub use runner::{SolverName, SolverSpec};
