//! Solver settings with defaults and a builder.

use super::diff::PgMode;
use super::linalg::Pinv;
use crate::error::Error;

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
    /// Regularisation of the priority solver's constraint pseudo-inverse
    /// (singular values below √regularization are dropped). Default 1e-9.
    pub regularization: f64,
    /// Damping μ of the QP objective ½μ‖dθ‖². Default 1e-4: large enough
    /// that the interior-point solution is the minimum-norm step (with a
    /// near-zero μ the redundant directions are flat and the solver returns
    /// the analytic centre of the box instead, which drifts), small enough
    /// that the task converges by ~1e-3 per iteration.
    pub qp_damping: f64,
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
    /// restart). Default 30.
    pub attempt_iterations: usize,
    /// Global solve: iterations without progress (best merit down by
    /// < 0.1%) that end an attempt and trigger a restart. Default 4.
    pub restart_stall_iterations: usize,
    /// Global solve, Levenberg-Marquardt damping λ = `lm_error_damping`·E +
    /// `lm_damping` with E = ½‖e‖² the task error (Sugihara 2011). Default 0.1.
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
            qp_damping: 1e-4,
            dt: 0.01,
            max_step: 0.5,
            respect_limits: true,
            stall_iterations: 30,
            deadline_us: None,
            max_restarts: 100_000,
            attempt_iterations: 30,
            restart_stall_iterations: 4,
            lm_error_damping: 0.1,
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
    /// Sets [`Settings::qp_damping`].
    with_qp_damping: qp_damping: f64,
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

impl Settings {
    /// Checks every number: tolerances, `dt` and `max_step` must be > 0
    /// (+∞ allowed), gains and dampings finite and ≥ 0. Called by every
    /// solve and step, so bad settings give a typed error instead of NaN.
    ///
    /// # Errors
    /// [`Error::InvalidSetting`] naming the first bad field.
    ///
    /// # Examples
    /// ```
    /// use jointly_core::solver::Settings;
    /// assert!(Settings::default().validate().is_ok());
    /// let err = Settings::default().with_task_tolerance(f64::NAN).validate().unwrap_err();
    /// assert!(err.to_string().contains("task_tolerance"));
    /// ```
    pub fn validate(&self) -> Result<(), Error> {
        const POSITIVE: &str = "a number > 0";
        const NON_NEGATIVE: &str = "a finite number >= 0";
        let positive = [
            ("task_tolerance", self.task_tolerance),
            ("orientation_tolerance", self.orientation_tolerance),
            ("joint_tolerance", self.joint_tolerance),
            ("constraint_tolerance", self.constraint_tolerance),
            ("dt", self.dt),
            ("max_step", self.max_step),
        ];
        for (field, value) in positive {
            if value.is_nan() || value <= 0.0 {
                return Err(Error::InvalidSetting {
                    field,
                    value,
                    expected: POSITIVE,
                });
            }
        }
        let (p1, p2) = match self.pinv {
            Pinv::Svd { threshold } => (("pinv.threshold", threshold), ("pinv.threshold", 0.0)),
            Pinv::Dls {
                max_damping,
                threshold,
            } => (
                ("pinv.max_damping", max_damping),
                ("pinv.threshold", threshold),
            ),
            Pinv::Fixed { damping } => (("pinv.damping", damping), ("pinv.damping", 0.0)),
        };
        let non_negative = [
            ("gain", self.gain),
            ("regularization", self.regularization),
            ("qp_damping", self.qp_damping),
            ("lm_error_damping", self.lm_error_damping),
            ("lm_damping", self.lm_damping),
            p1,
            p2,
        ];
        for (field, value) in non_negative {
            if !(value.is_finite() && value >= 0.0) {
                return Err(Error::InvalidSetting {
                    field,
                    value,
                    expected: NON_NEGATIVE,
                });
            }
        }
        Ok(())
    }
}
