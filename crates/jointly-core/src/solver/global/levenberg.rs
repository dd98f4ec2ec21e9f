//! The step rule of the global solver: Levenberg-Marquardt on the tasks in
//! the null space of the couplings.

use crate::error::ModelError;
use crate::model::Model;
use crate::solver::driver::StepRule;
use crate::solver::linalg::{Pinv, dot};
use crate::solver::report::Status;
use crate::solver::settings::{non_negative, positive};
use crate::solver::sns::Stack;
use crate::solver::workspace::Workspace;

/// Settings of the [`Levenberg`] rule.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct LevenbergSettings {
    /// Largest |c| (rad or m) at convergence. Default 1e-10.
    pub constraint_tolerance: f64,
    /// λ = `error_damping`·E + `damping` with E = ½‖e‖² the level's task
    /// error (Sugihara 2011). Default 0.1.
    pub error_damping: f64,
    /// Constant part of λ (m², rad²). Default 1e-6.
    pub damping: f64,
}

impl Default for LevenbergSettings {
    fn default() -> Self {
        Self {
            constraint_tolerance: 1e-10,
            error_damping: 0.1,
            damping: 1e-6,
        }
    }
}

impl LevenbergSettings {
    /// Checks every number.
    ///
    /// # Errors
    /// [`ModelError::InvalidSetting`] naming the first bad field.
    pub fn validate(&self) -> Result<(), ModelError> {
        positive("constraint_tolerance", self.constraint_tolerance)?;
        non_negative("error_damping", self.error_damping)?;
        non_negative("damping", self.damping)
    }
}

/// Levenberg-Marquardt with the couplings first, as in `priority`:
///
/// * couplings: dθ₁ = C⁺(−c) (Cholesky of CCᵀ);
/// * each task level in the null space of the levels above:
///   dθ += Ĵᵀ(ĴĴᵀ + λI)⁻¹(e − J dθ) with λ = `error_damping`·½‖e‖² +
///   `damping` (Gauss-Newton near the solution, gradient-like far away).
///
/// The null-space rows come from the same prioritised stack as `priority`
/// (without saturation: the loop clamps into the limits).
#[derive(Debug, Clone)]
pub struct Levenberg {
    settings: LevenbergSettings,
    stack: Stack,
    rhs: Vec<f64>,
}

impl Levenberg {
    /// Buffers for `model`.
    ///
    /// # Errors
    /// Invalid settings.
    pub fn new(model: &Model, settings: LevenbergSettings) -> Result<Self, ModelError> {
        settings.validate()?;
        Ok(Self {
            settings,
            stack: Stack::new(model),
            rhs: vec![0.0; model.constraints().len()],
        })
    }

    /// The settings.
    pub fn settings(&self) -> &LevenbergSettings {
        &self.settings
    }
}

impl StepRule for Levenberg {
    fn name(&self) -> &'static str {
        "global"
    }

    fn constraint_tolerance(&self) -> Option<f64> {
        Some(self.settings.constraint_tolerance)
    }

    fn compute(
        &mut self,
        _model: &Model,
        ws: &Workspace,
        _q: &[f64],
        dtheta: &mut [f64],
    ) -> Result<(), Status> {
        self.stack.reset();
        dtheta.fill(0.0);
        if !self.rhs.is_empty() {
            for (r, c) in self.rhs.iter_mut().zip(&ws.residuals) {
                *r = -c;
            }
            let rhs = std::mem::take(&mut self.rhs);
            let fixed = Pinv::Fixed { damping: 0.0 };
            self.stack.level(
                ws.constraint_rows(),
                &rhs,
                &ws.lower,
                &ws.upper,
                fixed,
                false,
                dtheta,
            );
            self.rhs = rhs;
        }
        for k in 0..ws.levels() {
            if k + 1 == ws.levels() {
                self.stack.last_level();
            }
            let (rows, e) = ws.level(k);
            let energy = 0.5 * dot(e, e);
            let lambda = self.settings.error_damping * energy + self.settings.damping;
            let mode = Pinv::Fixed {
                damping: lambda.sqrt(),
            };
            self.stack
                .level(rows, e, &ws.lower, &ws.upper, mode, false, dtheta);
        }
        Ok(())
    }
}
