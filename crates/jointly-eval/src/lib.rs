//! Evaluation tools for `jointly`: the task-space test trajectories, the
//! performance metrics and the plots of the paper's experiments (section IV,
//! Table I, Fig. 4).
//!
//! The modules take and return plain data (slices, arrays, maps), so they do not
//! depend on the solver crates:
//! * [`trajectory`]: circle / square paths in the frontal, sagittal and horizontal
//!   planes at constant or variable speed;
//! * [`csv`]: trajectory and joint-table CSV files;
//! * [`metrics`]: `I#`, `E3D`, `Eθ`, `S_M` and their aggregation over planes;
//! * [`plot`]: SVG + PNG line charts and path projections;
//! * [`rng`]: a small deterministic RNG (SplitMix64).

pub mod csv;
pub mod metrics;
pub mod plot;
pub mod rng;
pub mod trajectory;
