//! The iteration loop every solver shares: evaluate, test convergence, track
//! the best iterate, detect stalls and deadlines, step, apply limits. A
//! solver is this loop plus a [`StepRule`] that turns the evaluated
//! workspace into a joint step.

use std::sync::Arc;
use std::time::Instant;

use super::Solver;
use super::report::{ConstraintErrors, Report, Status, StepInfo};
use super::settings::Settings;
use super::target::Target;
use super::workspace::Workspace;
use crate::error::Result;
use crate::model::Model;

/// How one iteration's joint step is computed from the evaluated workspace.
pub trait StepRule: Send {
    /// Short name (`jik`, `pg`, …).
    fn name(&self) -> &'static str;

    /// `Some(tol)` when the constraint residuals must be below `tol` to
    /// converge; `None` when only the task counts.
    fn constraint_tolerance(&self, settings: &Settings) -> Option<f64>;

    /// Whether `compute` reads the constraint Jacobian (`constraint_rows`);
    /// when not, each iteration computes only the residuals. Default true.
    fn needs_constraint_jacobian(&self, settings: &Settings) -> bool {
        let _ = settings;
        true
    }

    /// Writes the step dθ for the evaluated `ws` at `q` into `dtheta`.
    ///
    /// # Errors
    /// A status that ends the solve (e.g. [`Status::Infeasible`]).
    fn compute(
        &mut self,
        model: &Model,
        ws: &Workspace,
        q: &[f64],
        settings: &Settings,
        dtheta: &mut [f64],
    ) -> Result<(), Status>;
}

/// An IK solver: the shared loop around a [`StepRule`].
#[derive(Debug, Clone)]
pub struct IkSolver<R> {
    model: Arc<Model>,
    settings: Settings,
    rule: R,
    ws: Workspace,
    dtheta: Vec<f64>,
    best_q: Vec<f64>,
}

impl<R: StepRule> IkSolver<R> {
    /// A solver for `model` running `rule`.
    pub fn with_rule(model: impl Into<Arc<Model>>, rule: R, settings: Settings) -> Self {
        let model = model.into();
        let n = model.dof();
        Self {
            ws: Workspace::new(&model),
            dtheta: vec![0.0; n],
            best_q: vec![0.0; n],
            model,
            settings,
            rule,
        }
    }

    /// The step rule.
    pub fn rule(&self) -> &R {
        &self.rule
    }

    /// The step rule, mutably.
    pub fn rule_mut(&mut self) -> &mut R {
        &mut self.rule
    }

    /// The workspace after the last evaluation.
    pub fn workspace(&self) -> &Workspace {
        &self.ws
    }

    /// Replaces the settings.
    pub fn set_settings(&mut self, settings: Settings) {
        self.settings = settings;
    }

    /// The shared model.
    pub fn model_arc(&self) -> &Arc<Model> {
        &self.model
    }

    /// FK and errors (no Jacobians) at `q` into the workspace.
    ///
    /// # Errors
    /// q of the wrong length or non-finite.
    pub fn evaluate_errors(&mut self, q: &[f64], target: &Target) -> Result<&Workspace> {
        self.ws.evaluate_errors(&self.model, q, target)?;
        Ok(&self.ws)
    }

    fn task_ok(&self) -> bool {
        self.ws.position_error < self.settings.task_tolerance
            && self.ws.orientation_error < self.settings.orientation_tolerance
    }

    fn converged(&self) -> bool {
        self.task_ok()
            && self
                .rule
                .constraint_tolerance(&self.settings)
                .is_none_or(|tol| self.ws.max_residual() < tol)
    }

    fn merit(&self) -> f64 {
        let s = &self.settings;
        let task = self.ws.position_error / s.task_tolerance
            + self.ws.orientation_error / s.orientation_tolerance;
        match self.rule.constraint_tolerance(s) {
            None => task,
            Some(tol) => task + self.ws.max_residual() / tol,
        }
    }

    /// Computes and applies one step at the evaluated workspace.
    fn advance(&mut self, q: &mut [f64]) -> Result<f64, Status> {
        // Borrow the fields, never clone the Arc here: its reference count
        // is shared by every thread solving with the same model, and an
        // atomic write per iteration made two threads ~60% slower each
        // (regression test `two_threads_do_not_share_a_written_cache_line`).
        self.rule
            .compute(&self.model, &self.ws, q, &self.settings, &mut self.dtheta)?;
        Ok(self.apply_step(q))
    }

    /// Applies dθ to q: NaN guard, step cap, joint limits.
    fn apply_step(&mut self, q: &mut [f64]) -> f64 {
        if self.dtheta.iter().any(|v| !v.is_finite()) {
            self.dtheta.fill(0.0);
            return 0.0;
        }
        let mut norm = self.dtheta.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
        if norm > self.settings.max_step {
            let s = self.settings.max_step / norm;
            for d in &mut self.dtheta {
                *d *= s;
            }
            norm = self.settings.max_step;
        }
        let limits = self.model.chain.limits();
        for ((qi, d), lim) in q.iter_mut().zip(&self.dtheta).zip(limits) {
            *qi += d;
            if self.settings.respect_limits {
                *qi = lim.clamp(*qi);
            }
        }
        norm
    }
}

impl<R: StepRule> Solver for IkSolver<R> {
    fn name(&self) -> &'static str {
        self.rule.name()
    }

    fn model(&self) -> &Model {
        &self.model
    }

    fn settings(&self) -> &Settings {
        &self.settings
    }

    fn step(&mut self, q: &mut [f64], target: &Target) -> Result<StepInfo> {
        self.settings.validate()?;
        self.ws.check(q, target)?;
        let jacobian = self.rule.needs_constraint_jacobian(&self.settings);
        self.ws.evaluate_with(&self.model, q, target, jacobian)?;
        let step_norm = self.advance(q).unwrap_or(0.0);
        Ok(StepInfo {
            position_error: self.ws.position_error,
            orientation_error: self.ws.orientation_error,
            constraint_error: self.ws.max_residual(),
            step_norm,
        })
    }

    fn solve_into(&mut self, q: &mut [f64], target: &Target, report: &mut Report) -> Result<()> {
        let start = Instant::now();
        self.settings.validate()?;
        self.ws.check(q, target)?;
        if report.constraint_errors.values().len() != self.model.constraints.len() {
            report.constraint_errors = ConstraintErrors::for_model(&self.model);
        }
        let jacobian = self.rule.needs_constraint_jacobian(&self.settings);
        let mut best = f64::INFINITY;
        let mut stalled = 0;
        let mut iterations = 0;
        self.best_q.copy_from_slice(q);
        let status = loop {
            self.ws.evaluate_with(&self.model, q, target, jacobian)?;
            if self.converged() {
                break Status::Converged;
            }
            let merit = self.merit();
            if merit < best * (1.0 - 1e-3) {
                stalled = 0;
            } else {
                stalled += 1;
            }
            if merit < best {
                best = merit;
                self.best_q.copy_from_slice(q);
            }
            if iterations >= self.settings.max_iterations {
                break Status::MaxIterations;
            }
            if stalled >= self.settings.stall_iterations {
                break Status::Unreachable;
            }
            if let Some(us) = self.settings.deadline_us
                && start.elapsed().as_micros() >= u128::from(us)
            {
                break Status::Deadline;
            }
            if let Err(status) = self.advance(q) {
                break status;
            }
            iterations += 1;
        };
        if !status.is_converged() {
            q.copy_from_slice(&self.best_q);
            self.ws.evaluate_errors(&self.model, q, target)?;
        }
        report.status = status;
        report.iterations = iterations;
        report.position_error = self.ws.position_error;
        report.orientation_error = self.ws.orientation_error;
        report.constraint_errors.set(&self.ws.residuals);
        report.time = start.elapsed();
        Ok(())
    }
}
