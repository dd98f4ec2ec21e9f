//! Task priority on a stack of levels, with the joint couplings first and
//! joint limits handled by Saturation in the Null Space (SNS; Flacco, De
//! Luca, Khatib, ICRA 2012 and IROS 2012).
//!
//! Level 0 is the couplings, `C dθ = −c`; levels 1…k are the tasks by
//! priority (rows stacked by [`Workspace`]). Level k is solved in the null
//! space of every level above it:
//!
//! ```text
//! dθ_k = dθ̃ + (A_k P̄)⁺ (e_k − A_k dθ̃),   dθ̃ = dθ_{k−1} + (saturated joints' motion)
//! ```
//!
//! with `P` the projector onto the null space of levels 0…k−1, kept as an
//! orthonormal basis of their row space (no n × n matrix is formed).
//!
//! **SNS.** When dθ_k leaves the box `lo ≤ dθ ≤ hi` (joint limits, and
//! velocity limits × dt when a time step is given), the most critical joint
//! is saturated at its bound: its motion is fixed, reached through the null
//! space of the levels above (so they are kept), and level k is re-solved
//! with the other joints (`P̄` = `P` without that joint). The largest task
//! scaling s ∈ [0, 1] that keeps the step in the box is tracked; when no
//! joint is left to saturate, the best scaled solution is used (s < 1: the
//! level is only partly achieved this iteration, never at the expense of a
//! higher one). With `LimitHandling::Clamp` the step is computed ignoring
//! the box and the loop clamps q afterwards (the pre-SNS behaviour, kept
//! for comparison).
//!
//! Pseudo-inverses: truncated for the couplings (singular values below
//! √`regularization` dropped), the configured [`Pinv`] (adaptive damped
//! least squares by default) for the tasks.

use super::driver::StepRule;
use super::linalg::Pinv;
use super::report::{Infeasibility, Status};
use super::settings::{non_negative, positive};
use super::sns::Stack;
use super::workspace::Workspace;
use crate::error::ModelError;
use crate::model::Model;

/// How the priority solver treats the joint-limit box.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum LimitHandling {
    /// Saturation in the Null Space (module docs). Default.
    #[default]
    Sns,
    /// Ignore the box in the step; the loop clamps q afterwards.
    Clamp,
}

/// Settings of the priority solver.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct PrioritySettings {
    /// Pseudo-inverse of the task levels. Default: adaptive DLS.
    pub pinv: Pinv,
    /// Largest |c| (rad or m) at convergence. Default 1e-10.
    pub constraint_tolerance: f64,
    /// Singular values of the coupling rows below √regularization are
    /// dropped. Default 1e-9.
    pub regularization: f64,
    /// Joint limits in the step (SNS) or clamped after it.
    pub limits: LimitHandling,
    /// Cap the task levels' DLS damping μ² at ‖e‖² of the level
    /// (error-scaled damping, as Levenberg-Marquardt): damped far from the
    /// target, undamped in the last steps, so that convergence near a
    /// singular posture stays quadratic. Default true.
    pub error_scaled_damping: bool,
    /// Largest motion (rad or m, ∞-norm) per iteration of a level that
    /// holds only objectives (posture, joint limits, manipulability).
    /// Default 1e-3: the second-order effect of that motion on the tasks
    /// above stays far below their tolerance, so a `solve` converges
    /// whatever the objectives' gains (1 rad/s in a 1 kHz loop).
    pub objective_step: f64,
}

impl Default for PrioritySettings {
    fn default() -> Self {
        Self {
            pinv: Pinv::default(),
            constraint_tolerance: 1e-10,
            regularization: 1e-9,
            limits: LimitHandling::Sns,
            error_scaled_damping: true,
            objective_step: 1e-3,
        }
    }
}

impl PrioritySettings {
    /// Checks every number.
    ///
    /// # Errors
    /// [`ModelError::InvalidSetting`] naming the first bad field.
    pub fn validate(&self) -> Result<(), ModelError> {
        positive("constraint_tolerance", self.constraint_tolerance)?;
        non_negative("regularization", self.regularization)?;
        positive("objective_step", self.objective_step)?;
        self.pinv.validate()
    }

    /// Sets the pseudo-inverse of the tasks.
    pub fn with_pinv(mut self, pinv: Pinv) -> Self {
        self.pinv = pinv;
        self
    }

    /// Sets the coupling tolerance.
    pub fn with_constraint_tolerance(mut self, tol: f64) -> Self {
        self.constraint_tolerance = tol;
        self
    }

    /// Sets the limit handling.
    pub fn with_limits(mut self, limits: LimitHandling) -> Self {
        self.limits = limits;
        self
    }
}

/// The step rule of the priority solver (module docs).
#[derive(Debug, Clone)]
pub struct Priority {
    settings: PrioritySettings,
    stack: Stack,
    /// −c, the right-hand side of the couplings level.
    coupling_rhs: Vec<f64>,
}

impl Priority {
    /// A priority rule for `model`.
    ///
    /// # Errors
    /// Invalid settings.
    pub fn new(model: &Model, settings: PrioritySettings) -> Result<Self, ModelError> {
        settings.validate()?;
        Ok(Self {
            settings,
            stack: Stack::new(model),
            coupling_rhs: vec![0.0; model.constraints().len()],
        })
    }

    /// The settings.
    pub fn settings(&self) -> &PrioritySettings {
        &self.settings
    }
}

impl StepRule for Priority {
    fn name(&self) -> &'static str {
        "priority"
    }

    fn constraint_tolerance(&self) -> Option<f64> {
        Some(self.settings.constraint_tolerance)
    }

    fn plans_within_bounds(&self) -> bool {
        self.settings.limits == LimitHandling::Sns
    }

    fn compute(
        &mut self,
        model: &Model,
        ws: &Workspace,
        _q: &[f64],
        dtheta: &mut [f64],
    ) -> Result<(), Status> {
        let sns = self.settings.limits == LimitHandling::Sns;
        self.stack.reset();
        dtheta.fill(0.0);
        let p = model.constraints().len();
        if p > 0 {
            let threshold = self.settings.regularization.sqrt().max(1e-12);
            let mut e = std::mem::take(&mut self.coupling_rhs);
            for (r, c) in e.iter_mut().zip(&ws.residuals) {
                *r = -c;
            }
            let scale = self.stack.level(
                ws.constraint_rows(),
                &e,
                &ws.lower,
                &ws.upper,
                Pinv::Svd { threshold },
                sns,
                dtheta,
            );
            self.coupling_rhs = e;
            let tol = self.settings.constraint_tolerance;
            if scale <= 0.0 && ws.max_residual() > tol {
                let names = model.constraints().names();
                let equalities = ws
                    .residuals
                    .iter()
                    .zip(names.iter())
                    .filter(|(c, _)| c.abs() > tol)
                    .map(|(_, n)| n.clone())
                    .collect();
                let name = |j: usize| model.chain().variable_joint(j).name.clone();
                let lower_bounds = self
                    .stack
                    .last_saturated()
                    .iter()
                    .filter(|(_, upper)| !upper)
                    .map(|&(j, _)| name(j))
                    .collect();
                let upper_bounds = self
                    .stack
                    .last_saturated()
                    .iter()
                    .filter(|(_, upper)| *upper)
                    .map(|&(j, _)| name(j))
                    .collect();
                return Err(Status::Infeasible(Infeasibility {
                    equalities,
                    lower_bounds,
                    upper_bounds,
                }));
            }
        }
        for k in 0..ws.levels() {
            let (rows, e) = ws.level(k);
            if k + 1 == ws.levels() {
                self.stack.last_level();
            }
            if ws.level_is_objective(k) {
                self.stack.cap_next_level(self.settings.objective_step);
                self.stack.objective(rows, e, &ws.lower, &ws.upper, dtheta);
                continue;
            }
            let cap = if self.settings.error_scaled_damping {
                e.iter().map(|x| x * x).sum::<f64>().sqrt()
            } else {
                f64::INFINITY
            };
            self.stack.level_capped(
                rows,
                e,
                &ws.lower,
                &ws.upper,
                self.settings.pinv,
                cap,
                sns,
                dtheta,
            );
        }
        Ok(())
    }
}
