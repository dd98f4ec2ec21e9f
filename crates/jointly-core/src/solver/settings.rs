//! The settings of the loop every solver shares. What is specific to one
//! method (gains, pseudo-inverses, QP damping, restarts) is owned by that
//! method's step rule and validated when the solver is built.

use crate::error::ModelError;

/// Settings of the shared iteration loop ([`crate::solver::IkSolver`]).
/// `Default` gives the values used to reproduce the paper; `with_*` methods
/// change one field. Validated once, when a solver is built.
///
/// # Examples
/// ```
/// use jointly_core::solver::Settings;
/// let s = Settings::default().with_max_iterations(50).with_dt(Some(0.01));
/// assert_eq!(s.max_iterations, 50);
/// assert!(s.validate().is_ok());
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Settings {
    /// Position tolerance thr_task of every link task (m). Default 1e-5
    /// (0.01 mm).
    pub task_tolerance: f64,
    /// Orientation tolerance of every link task with an orientation (rad).
    /// Default 1e-5.
    pub orientation_tolerance: f64,
    /// Iteration cap per solve. Default 100.
    pub max_iterations: usize,
    /// Iterations without progress (the best iterate improved by less than
    /// 0.01%) before the solve ends as `Unreachable`. Default 30.
    pub stall_iterations: usize,
    /// Largest joint change per iteration (rad or m, ∞-norm); longer steps
    /// are scaled down. Default 0.5.
    pub max_step: f64,
    /// Keep q within the joint limits. Default true. Solvers that handle
    /// limits in the step (priority with saturation in the null space, the
    /// QPs) plan within them; the others are clamped after the step.
    pub respect_limits: bool,
    /// Time step (s) of a trajectory. When given, the solve is one time
    /// step: its answer keeps |q_i − seed_i| ≤ v_max,i·dt (the joint
    /// velocity limits) however many iterations it takes, and a target
    /// the joints cannot reach in that time is not converged. `None`
    /// (default, a one-shot solve) applies no velocity bound.
    pub dt: Option<f64>,
    /// Optional wall-clock budget for one `solve`, in microseconds.
    pub deadline_us: Option<u64>,
}

impl Default for Settings {
    fn default() -> Self {
        Self {
            task_tolerance: 1e-5,
            orientation_tolerance: 1e-5,
            max_iterations: 100,
            stall_iterations: 30,
            max_step: 0.5,
            respect_limits: true,
            dt: None,
            deadline_us: None,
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
    /// Sets [`Settings::max_iterations`].
    with_max_iterations: max_iterations: usize,
    /// Sets [`Settings::stall_iterations`].
    with_stall_iterations: stall_iterations: usize,
    /// Sets [`Settings::max_step`].
    with_max_step: max_step: f64,
    /// Sets [`Settings::respect_limits`].
    with_respect_limits: respect_limits: bool,
    /// Sets [`Settings::dt`].
    with_dt: dt: Option<f64>,
    /// Sets [`Settings::deadline_us`].
    with_deadline_us: deadline_us: Option<u64>,
}

/// `Err(InvalidSetting)` unless `value > 0` (+∞ allowed).
pub(crate) fn positive(field: &'static str, value: f64) -> Result<(), ModelError> {
    if value.is_nan() || value <= 0.0 {
        return Err(ModelError::InvalidSetting {
            field,
            value,
            expected: "a number > 0",
        });
    }
    Ok(())
}

/// `Err(InvalidSetting)` unless `value` is finite and ≥ 0.
pub(crate) fn non_negative(field: &'static str, value: f64) -> Result<(), ModelError> {
    if !(value.is_finite() && value >= 0.0) {
        return Err(ModelError::InvalidSetting {
            field,
            value,
            expected: "a finite number >= 0",
        });
    }
    Ok(())
}

impl Settings {
    /// Checks every number: tolerances, `max_step` and `dt` must be > 0
    /// (+∞ allowed except for `dt`).
    ///
    /// # Errors
    /// [`ModelError::InvalidSetting`] naming the first bad field.
    ///
    /// # Examples
    /// ```
    /// use jointly_core::solver::Settings;
    /// let err = Settings::default().with_task_tolerance(f64::NAN).validate().unwrap_err();
    /// assert!(err.to_string().contains("task_tolerance"));
    /// ```
    pub fn validate(&self) -> Result<(), ModelError> {
        positive("task_tolerance", self.task_tolerance)?;
        positive("orientation_tolerance", self.orientation_tolerance)?;
        positive("max_step", self.max_step)?;
        if let Some(dt) = self.dt {
            positive("dt", dt)?;
            if !dt.is_finite() {
                return Err(ModelError::InvalidSetting {
                    field: "dt",
                    value: dt,
                    expected: "a finite number > 0",
                });
            }
        }
        Ok(())
    }
}
