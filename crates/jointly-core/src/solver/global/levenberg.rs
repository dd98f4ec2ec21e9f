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

use super::step::{Bounds, ReducedStep};

/// Settings of the [`Levenberg`] rule.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct LevenbergSettings {
    /// Largest |c| (rad or m) at convergence. Default 1e-10.
    pub constraint_tolerance: f64,
    /// λ = `error_damping`·E + `damping` with E = ½‖e‖² the level's task
    /// error (Sugihara 2011). Default 0.1.
    pub error_damping: f64,
    /// Constant part of λ (m², rad²). Default 1e-10.
    pub damping: f64,
}

impl Default for LevenbergSettings {
    fn default() -> Self {
        Self {
            constraint_tolerance: 1e-10,
            error_damping: 0.1,
            damping: 1e-10,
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

/// Levenberg-Marquardt on the tasks with the couplings held to first
/// order, λ = `error_damping`·½‖e‖² + `damping` (Gauss-Newton near the
/// solution, gradient-like far away):
///
/// * one task level (the usual case): damped least squares in the
///   independent joints, the dependent ones following the linearised
///   couplings (`step.rs`: one p × p elimination and an r × r or
///   (n − p) × (n − p) Cholesky);
/// * several levels, or a dependent block the couplings cannot move: the
///   prioritised stack of `priority` — couplings dθ₁ = C⁺(−c), then each
///   level in the null space of the levels above,
///   dθ += Ĵᵀ(ĴĴᵀ + λI)⁻¹(e − J dθ) (without saturation: the loop clamps
///   into the limits).
#[derive(Debug, Clone)]
pub struct Levenberg {
    settings: LevenbergSettings,
    stack: Stack,
    rhs: Vec<f64>,
    reduced: ReducedStep,
}

impl Levenberg {
    /// Buffers for `model`.
    ///
    /// # Errors
    /// Invalid settings.
    pub fn new(model: &Model, settings: LevenbergSettings) -> Result<Self, ModelError> {
        settings.validate()?;
        let rows: usize = model
            .tasks()
            .iter()
            .map(|t| t.max_rows(model.chain()))
            .sum();
        Ok(Self {
            settings,
            reduced: ReducedStep::new(model, rows),
            stack: Stack::new(model),
            rhs: vec![0.0; model.constraints().len()],
        })
    }

    /// The settings.
    pub fn settings(&self) -> &LevenbergSettings {
        &self.settings
    }

    /// λ for a level with error `e`.
    fn lambda(&self, e: &[f64]) -> f64 {
        self.settings.error_damping * 0.5 * dot(e, e) + self.settings.damping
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
        if ws.levels() == 1 {
            let (rows, e) = ws.level(0);
            let lambda = self.lambda(e);
            let c = ws.constraint_rows();
            let bounds = Bounds {
                lo: &ws.lower,
                hi: &ws.upper,
            };
            if self
                .reduced
                .compute(rows, e, c, &ws.residuals, lambda, bounds, dtheta)
            {
                return Ok(());
            }
        }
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
            let lambda = self.lambda(e);
            let mode = Pinv::Fixed {
                damping: lambda.sqrt(),
            };
            self.stack
                .level(rows, e, &ws.lower, &ws.upper, mode, false, dtheta);
        }
        Ok(())
    }
}
