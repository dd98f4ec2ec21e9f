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
//! higher one). When the SNS step of the first task level makes no
//! progress (from a seed with joints at their limits, no scaling of the
//! task's direction may fit), that level then descends along its projected
//! gradient: the exact line-search minimiser of its error along Aᵀe, in the
//! null space of the couplings, off the joints at their bounds, within the
//! box. So a single-level solve stops unmoved only where no feasible
//! direction reduces the error;
//! before, 23 of 200 reachable Panda targets from seeds at the limits came
//! back unmoved after one iteration (`tests/seeds_at_limits.rs`).
//! With `LimitHandling::Clamp` the step is computed ignoring
//! the box and the loop clamps q afterwards (the pre-SNS behaviour, kept
//! for comparison).
//!
//! **Out of reach.** The loop judges every step (driver docs,
//! "Globalisation"): a step that makes a level worse is undone and the
//! level damped (Levenberg-Marquardt: μ from a tenth of the level's row
//! scale, ×4 per rejection, ÷4 per kept step, off below 1e-4 of the
//! scale). With a single task level and a position task, the second
//! rejection switches the rest of the solve to the second-order step
//! ([`super::newton`]: the residual's curvature, which Gauss-Newton drops,
//! with the couplings as equality rows and the box held), so that an
//! out-of-reach solve ends at a local optimum of the task error with the
//! couplings held and says `unreachable` there.
//!
//! Pseudo-inverses: truncated for the couplings (singular values below
//! √`regularization` dropped), the configured [`Pinv`] (adaptive damped
//! least squares by default) for the tasks.

use super::driver::{Restoration, StepRule};
use super::linalg::{Pinv, dot};
use super::newton::{Newton, NewtonInput};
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
    /// Levenberg-Marquardt damping μ of each task level after rejected
    /// steps (0: the configured pseudo-inverse), and the row scale of each
    /// level at its last step (the first μ is a tenth of it).
    damping: Vec<f64>,
    row_scale: Vec<f64>,
    /// The second-order step of a single task level (`None` for stacks of
    /// levels and for models without a position task), and whether this
    /// solve uses it (after the first rejected step of the task level).
    newton: Option<Newton>,
    second_order: bool,
    rejections: usize,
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
            damping: vec![0.0; model.levels()],
            row_scale: vec![0.0; model.levels()],
            newton: if model.levels() == 1 {
                Newton::new(model)
            } else {
                None
            },
            second_order: false,
            rejections: 0,
        })
    }

    /// The settings.
    pub fn settings(&self) -> &PrioritySettings {
        &self.settings
    }
}

/// Length (∞-norm, rad or m) of a step along negative curvature when the
/// task level is undamped.
const ESCAPE: f64 = 0.1;
/// Rejected steps of the task level after which a solve goes second order:
/// one may be a single long step; two say that the Gauss-Newton model is
/// poor here (a large residual, out of reach).
const SECOND_ORDER_AFTER: usize = 2;

impl Priority {
    /// The second-order step of the single task level with the couplings
    /// held (module docs, "Out of reach"); false when it does not give a
    /// descent direction (the stack's step is taken instead).
    fn newton_step(&mut self, model: &Model, ws: &Workspace, dtheta: &mut [f64]) -> bool {
        let Some(newton) = self.newton.as_mut() else {
            return false;
        };
        let (rows, error) = ws.level(0);
        let (d, scale) = (self.damping[0], self.row_scale[0]);
        let escape = if d > 0.0 {
            ESCAPE * (0.1 * scale / d).min(1.0)
        } else {
            ESCAPE
        };
        newton.second_order(model, ws);
        let input = NewtonInput {
            rows,
            error,
            crows: ws.constraint_rows(),
            residuals: &ws.residuals,
        };
        newton.step(&input, &ws.lower, &ws.upper, None, d * d, escape, dtheta)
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

    fn globalised(&self) -> bool {
        true
    }

    fn restoration(&self) -> Restoration {
        Restoration::AfterEachStep
    }

    fn reset(&mut self) {
        self.damping.fill(0.0);
        self.second_order = false;
        self.rejections = 0;
    }

    /// The lowest task level made worse (the loop judges no other): damp it
    /// (×4, from a tenth of its row scale), which turns its step towards its
    /// gradient and shortens it.
    fn step_rejected(&mut self, level: usize) {
        let levels = level.saturating_sub(1).min(self.damping.len())..level.min(self.damping.len());
        if level == 1 && self.newton.is_some() && self.settings.limits == LimitHandling::Sns {
            self.rejections += 1;
            self.second_order |= self.rejections >= SECOND_ORDER_AFTER;
        }
        for k in levels {
            let d = &mut self.damping[k];
            *d = if *d > 0.0 {
                4.0 * *d
            } else {
                0.1 * self.row_scale[k].max(1e-12)
            };
        }
    }

    /// A kept step: relax every damping (÷4; off below 1e-4 of the row
    /// scale).
    fn step_accepted(&mut self) {
        for (d, s) in self.damping.iter_mut().zip(&self.row_scale) {
            *d *= 0.25;
            if *d < 1e-4 * s {
                *d = 0.0;
            }
        }
    }

    fn compute(
        &mut self,
        model: &Model,
        ws: &Workspace,
        _q: &[f64],
        dtheta: &mut [f64],
    ) -> Result<(), Status> {
        let sns = self.settings.limits == LimitHandling::Sns;
        if self.second_order && self.newton_step(model, ws, dtheta) {
            return Ok(());
        }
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
            let r = rows.rows().max(1);
            let frob: f64 = (0..rows.rows())
                .map(|i| dot(rows.row(i), rows.row(i)))
                .sum();
            self.row_scale[k] = (frob / r as f64).sqrt();
            let pinv = match self.damping[k] {
                d if d > 0.0 => Pinv::Fixed { damping: d },
                _ => self.settings.pinv,
            };
            if k == 0 {
                // The first task level only: a lower level in conflict with
                // the ones above makes no progress by design, and descending
                // there moved it by the step cap in their null space, whose
                // second-order drift kept a reachable level 1 mm off.
                self.stack.descend_next_level();
            }
            self.stack
                .level_capped(rows, e, &ws.lower, &ws.upper, pinv, cap, sns, dtheta);
        }
        Ok(())
    }
}
