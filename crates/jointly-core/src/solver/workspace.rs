//! The per-iteration evaluation every solver needs: FK, the task rows of the
//! Jacobian, the task error, the constraint residuals and their Jacobian.
//! Built once per solver; `evaluate` allocates nothing.

use nalgebra::Vector3;

use super::target::Target;
use crate::chain::KinematicState;
use crate::error::{Error, Result, check_vector};
use crate::frame::rotation_log;
use crate::model::Model;

/// Buffers filled by [`Workspace::evaluate`].
#[derive(Debug, Clone)]
pub struct Workspace {
    /// Kinematic state at the last evaluated q.
    pub state: KinematicState,
    jac: Vec<f64>,
    /// Active task rows of the Jacobian, row-major `rows × n`.
    pub task: Vec<f64>,
    /// Task error (target − current) for the active rows: position rows
    /// first, then the rotation vector log(R_target·Rᵀ) rows.
    pub task_error: [f64; 6],
    /// Number of active task rows.
    pub rows: usize,
    /// Constraint Jacobian C, row-major `p × n`.
    pub constraint_rows: Vec<f64>,
    /// Constraint residuals c.
    pub residuals: Vec<f64>,
    /// ‖position error‖ (m).
    pub position_error: f64,
    /// Orientation error angle (rad), 0 without orientation target.
    pub orientation_error: f64,
    n: usize,
}

impl Workspace {
    /// Buffers for `model`.
    pub fn new(model: &Model) -> Self {
        let n = model.dof();
        let p = model.constraints.len();
        Self {
            state: model.chain.state(),
            jac: vec![0.0; 6 * n],
            task: vec![0.0; 6 * n],
            task_error: [0.0; 6],
            rows: 0,
            constraint_rows: vec![0.0; p * n],
            residuals: vec![0.0; p],
            position_error: 0.0,
            orientation_error: 0.0,
            n,
        }
    }

    /// Largest |c|.
    pub fn max_residual(&self) -> f64 {
        self.residuals.iter().fold(0.0, |m, v| m.max(v.abs()))
    }

    /// Checks q and the target.
    pub fn check(&self, q: &[f64], target: &Target) -> Result<()> {
        check_vector("q", q, self.n)?;
        if !target.is_finite() {
            return Err(Error::NonFiniteInput {
                what: "target",
                index: 0,
            });
        }
        Ok(())
    }

    /// FK and errors only (no Jacobians): for the final report.
    pub fn evaluate_errors(&mut self, model: &Model, q: &[f64], target: &Target) -> Result<()> {
        model.chain.update(&mut self.state, q)?;
        self.errors(target);
        model
            .constraints
            .residuals_into(&model.chain, &self.state, &mut self.residuals);
        Ok(())
    }

    fn errors(&mut self, target: &Target) {
        let tip = self.state.tip();
        let ep: Vector3<f64> = target.position - tip.translation;
        let mut k = 0;
        for i in 0..3 {
            if target.mask[i] {
                self.task_error[k] = ep[i];
                k += 1;
            }
        }
        let mut pe2 = 0.0;
        for i in 0..3 {
            if target.mask[i] {
                pe2 += ep[i] * ep[i];
            }
        }
        self.position_error = if pe2.is_finite() {
            pe2.sqrt()
        } else {
            // Huge targets (|e| > 1e154): the overflow-free norm.
            (0..3)
                .filter(|&i| target.mask[i])
                .fold(0.0_f64, |n, i| n.hypot(ep[i]))
        };
        self.orientation_error = 0.0;
        if let Some(rt) = &target.orientation {
            let eo = rotation_log(&(rt * tip.rotation.transpose()));
            let mut oe2 = 0.0;
            for i in 0..3 {
                if target.mask[3 + i] {
                    self.task_error[k] = eo[i];
                    k += 1;
                    oe2 += eo[i] * eo[i];
                }
            }
            self.orientation_error = oe2.sqrt();
        }
        self.rows = k;
    }

    /// FK, task rows, task error, constraint residuals and Jacobian at q.
    ///
    /// # Errors
    /// q of the wrong length or non-finite.
    pub fn evaluate(&mut self, model: &Model, q: &[f64], target: &Target) -> Result<()> {
        self.evaluate_with(model, q, target, true)
    }

    /// As [`Workspace::evaluate`]; with `constraint_jacobian = false` only the
    /// residuals are computed and `constraint_rows` is left as it was (for
    /// step rules that never read it: J-IK, the paper's PG/CPG).
    ///
    /// # Errors
    /// q of the wrong length or non-finite.
    pub fn evaluate_with(
        &mut self,
        model: &Model,
        q: &[f64],
        target: &Target,
        constraint_jacobian: bool,
    ) -> Result<()> {
        model.chain.update(&mut self.state, q)?;
        self.errors(target);
        model.chain.tip_jacobian_into(&self.state, &mut self.jac);
        let n = self.n;
        let has_rot = target.orientation.is_some();
        let mut k = 0;
        for row in 0..6 {
            if target.mask[row] && (row < 3 || has_rot) {
                for col in 0..n {
                    self.task[k * n + col] = self.jac[6 * col + row];
                }
                k += 1;
            }
        }
        if constraint_jacobian {
            model.constraints.jacobian_into(
                &model.chain,
                &self.state,
                &mut self.residuals,
                &mut self.constraint_rows,
            );
        } else {
            model
                .constraints
                .residuals_into(&model.chain, &self.state, &mut self.residuals);
        }
        Ok(())
    }
}
