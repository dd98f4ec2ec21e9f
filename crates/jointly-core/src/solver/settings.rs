//! Solver settings with defaults and a builder.

use super::diff::PgMode;
use super::linalg::Pinv;

/// Settings shared by every solver. `Default` gives the values used to
/// reproduce the paper; `with_*` methods change one field.
///
/// # Examples
/// ```
/// use jointly_core::solver::Settings;
/// let s = Settings::default().with_max_iterations(50).with_gain(0.5);
/// assert_eq!(s.max_iterations, 50);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Settings {
    /// Position tolerance thr_task (m). Default 1e-5 (0.01 mm).
    pub task_tolerance: f64,
    /// Orientation tolerance (rad) for pose targets. Default 1e-5.
    pub orientation_tolerance: f64,
    /// Constraint tolerance thr_joint (rad). Default 0.05° (paper).
    pub joint_tolerance: f64,
    /// Constraint tolerance of the hard-constraint solvers (priority, QP),
    /// rad. Default 1e-10.
    pub constraint_tolerance: f64,
    /// Iteration cap per solve. Default 100.
    pub max_iterations: usize,
    /// Pseudo-inverse of the task Jacobian. Default: adaptive DLS.
    pub pinv: Pinv,
    /// Null-space gain k of PG/CPG (paper: k = 1).
    pub gain: f64,
    /// Null-space perturbation of PG/CPG. Default: the paper's.
    pub pg_mode: PgMode,
    /// Damping μ of the QP objective ½μ‖dθ‖² and of the priority solver's
    /// constraint pseudo-inverse. Default 1e-9.
    pub regularization: f64,
    /// Time step (s) for velocity limits |dθ| ≤ v_max·dt (QP). Default 0.01.
    pub dt: f64,
    /// Largest joint change per iteration (rad or m, ∞-norm); longer steps
    /// are scaled down. Default 0.5.
    pub max_step: f64,
    /// Clamp q into the joint limits after every step. Default true.
    pub respect_limits: bool,
    /// Iterations without progress (best merit down by < 0.1%) before
    /// `Unreachable`. Default 30.
    pub stall_iterations: usize,
    /// Optional wall-clock budget for one `solve`, in microseconds. The
    /// global solver ([`crate::solver::GlobalSolver`]) uses
    /// [`crate::solver::DEFAULT_GLOBAL_DEADLINE_US`] (5 ms) when `None`.
    pub deadline_us: Option<u64>,
    /// Global solve: restarts from random configurations before giving up
    /// (besides the deadline). Default 100 000 (the deadline ends first).
    pub max_restarts: usize,
    /// Global solve: iteration cap of one attempt (from the seed or one
    /// restart). Default 60.
    pub attempt_iterations: usize,
    /// Global solve: iterations without progress (best merit down by
    /// < 0.1%) that end an attempt and trigger a restart. Default 8.
    pub restart_stall_iterations: usize,
    /// Global solve, Levenberg-Marquardt damping λ = `lm_error_damping`·E +
    /// `lm_damping` with E = ½‖e‖² the task error (Sugihara 2011). Default 1.0.
    pub lm_error_damping: f64,
    /// Global solve: constant part of the LM damping λ (m², rad²).
    /// Default 1e-6.
    pub lm_damping: f64,
    /// Global solve: RNG seed of the random restarts. Batch target `i` uses
    /// the stream `stream_seed(rng_seed, i)`. Default 0.
    pub rng_seed: u64,
}

impl Default for Settings {
    fn default() -> Self {
        Self {
            task_tolerance: 1e-5,
            orientation_tolerance: 1e-5,
            joint_tolerance: 0.05_f64.to_radians(),
            constraint_tolerance: 1e-10,
            max_iterations: 100,
            pinv: Pinv::default(),
            gain: 1.0,
            pg_mode: PgMode::Paper,
            regularization: 1e-9,
            dt: 0.01,
            max_step: 0.5,
            respect_limits: true,
            stall_iterations: 30,
            deadline_us: None,
            max_restarts: 100_000,
            attempt_iterations: 60,
            restart_stall_iterations: 8,
            lm_error_damping: 1.0,
            lm_damping: 1e-6,
            rng_seed: 0,
        }
    }
}

macro_rules! with {
    ($($(#[$doc:meta])* $name:ident : $field:ident : $ty:ty),* $(,)?) => {
        impl Settings {
            $($(#[$doc])* pub fn $name(mut self, v: $ty) -> Self { self.$field = v; self })*
        }
    };
}

with! {
    /// Sets [`Settings::task_tolerance`].
    with_task_tolerance: task_tolerance: f64,
    /// Sets [`Settings::orientation_tolerance`].
    with_orientation_tolerance: orientation_tolerance: f64,
    /// Sets [`Settings::joint_tolerance`] (rad).
    with_joint_tolerance: joint_tolerance: f64,
    /// Sets [`Settings::constraint_tolerance`] (rad).
    with_constraint_tolerance: constraint_tolerance: f64,
    /// Sets [`Settings::max_iterations`].
    with_max_iterations: max_iterations: usize,
    /// Sets [`Settings::pinv`].
    with_pinv: pinv: Pinv,
    /// Sets [`Settings::gain`].
    with_gain: gain: f64,
    /// Sets [`Settings::pg_mode`].
    with_pg_mode: pg_mode: PgMode,
    /// Sets [`Settings::regularization`].
    with_regularization: regularization: f64,
    /// Sets [`Settings::dt`].
    with_dt: dt: f64,
    /// Sets [`Settings::max_step`].
    with_max_step: max_step: f64,
    /// Sets [`Settings::respect_limits`].
    with_respect_limits: respect_limits: bool,
    /// Sets [`Settings::stall_iterations`].
    with_stall_iterations: stall_iterations: usize,
    /// Sets [`Settings::deadline_us`].
    with_deadline_us: deadline_us: Option<u64>,
    /// Sets [`Settings::max_restarts`].
    with_max_restarts: max_restarts: usize,
    /// Sets [`Settings::attempt_iterations`].
    with_attempt_iterations: attempt_iterations: usize,
    /// Sets [`Settings::restart_stall_iterations`].
    with_restart_stall_iterations: restart_stall_iterations: usize,
    /// Sets [`Settings::lm_error_damping`].
    with_lm_error_damping: lm_error_damping: f64,
    /// Sets [`Settings::lm_damping`].
    with_lm_damping: lm_damping: f64,
    /// Sets [`Settings::rng_seed`].
    with_rng_seed: rng_seed: u64,
}
