//! The differential solvers: J-IK (paper Eq. 2-3), PG-IK (Algorithm 1),
//! CPG-IK (Algorithm 2) and task-priority, sharing one loop.
//!
//! ## How we read the paper's pseudo-code
//! * Algorithm 1 and 2 compute `e_task = x_{i+1} − x_i`, the change of the
//!   tip between iterations. We use the error against the target,
//!   `x_target − x_{i+1}`, which is what "the cartesian error between desired
//!   and computed positions is below a certain threshold" (Section III-B.0)
//!   describes; a change-based test would stop on a stalled iterate.
//! * Algorithm 2 loops `while e_task > thr_task and e_joint > thr_joint`.
//!   Read literally it would exit as soon as EITHER error is small, which
//!   contradicts the text ("in order to exit the convergence loop, the error
//!   in joint-space must be below a desired threshold"). We exit only when
//!   BOTH are below their thresholds (loop while either is above).
//! * `e_joint = θ_{i+1} − θ̄_i` uses the target of the previous iterate; we
//!   re-evaluate every constraint at θ_{i+1}.
//! * Eq. 11 writes Δq_i = k(θ_i − θ̄_i); with the null-space term added to
//!   the step this increases H (Eq. 10), so we use Δq_i = −k(θ_i − θ̄_i),
//!   which lowers H. k = 1 as in the paper.
//! * The loop checks convergence before each step, so a point that is
//!   already within tolerance costs 0 iterations (a trajectory point never is).

use std::sync::Arc;
use std::time::Instant;

use super::linalg::{GramPinv, Pinv};
use super::report::{Report, Status, StepInfo};
use super::settings::Settings;
use super::target::Target;
use super::workspace::Workspace;
use super::{ConstraintErrors, Solver};
use crate::error::Result;
use crate::model::Model;

/// The perturbation Δq projected into the null space by PG and CPG.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum PgMode {
    /// Paper Eq. 11: Δq_i = −k(θ_i − θ̄_i) on each dependent joint i.
    #[default]
    Paper,
    /// Δq = −k∇H with H = ½Σ c_j(q)², using the constraints' exact gradients.
    ExactGradient,
}

/// Which differential method [`DiffIk`] runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    /// J-IK: dθ = J⁺dx; ignores the constraints.
    Jik,
    /// PG-IK: dθ = J⁺dx + (I − J⁺J)Δq; exits on the task error only.
    Pg,
    /// CPG-IK: the PG step; exits when task AND constraint errors are small.
    Cpg,
    /// Task priority: constraints first (C dθ = −c), the task in their null
    /// space; exits when the task error and |c| < `constraint_tolerance`.
    Priority,
}

impl Method {
    /// Short name (`jik`, `pg`, `cpg`, `priority`).
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Jik => "jik",
            Self::Pg => "pg",
            Self::Cpg => "cpg",
            Self::Priority => "priority",
        }
    }
}

/// A differential IK solver. Build once per model and thread; reuse.
///
/// # Examples
/// ```
/// use std::sync::Arc;
/// use jointly_core::{ConstraintSet, Joint, JointKind, MimicMode, Model, Robot, TaskKind, Frame};
/// use jointly_core::solver::{DiffIk, Method, Settings, Solver, Target};
/// let robot = Robot::new("planar")
///     .with_link("base").with_link("l1").with_link("l2").with_link("tip")
///     .with_joint(Joint::new("j1", JointKind::Revolute, "base", "l1"))
///     .with_joint(Joint::new("j2", JointKind::Revolute, "l1", "l2")
///         .with_origin(Frame::from_xyz_rpy([1.0, 0.0, 0.0], [0.0; 3])))
///     .with_joint(Joint::new("t", JointKind::Fixed, "l2", "tip")
///         .with_origin(Frame::from_xyz_rpy([1.0, 0.0, 0.0], [0.0; 3])));
/// let chain = robot.chain(None, "tip", MimicMode::Constraint)?;
/// let model = Model::new("planar", chain, ConstraintSet::empty(), TaskKind::Position, None)?;
/// let mut solver = DiffIk::new(Arc::new(model), Method::Jik, Settings::default());
/// let mut q = vec![0.3, 0.3];
/// let report = solver.solve(&mut q, &Target::position([1.0, 1.0, 0.0]))?;
/// assert!(report.status.is_converged());
/// assert!(report.position_error < 1e-5);
/// # Ok::<(), jointly_core::Error>(())
/// ```
#[derive(Debug, Clone)]
pub struct DiffIk {
    model: Arc<Model>,
    settings: Settings,
    method: Method,
    ws: Workspace,
    pinv: GramPinv,
    cpinv: GramPinv,
    dtheta: Vec<f64>,
    dq: Vec<f64>,
    tmp: Vec<f64>,
    projected: Vec<f64>,
    rhs: [f64; 6],
    cy: Vec<f64>,
    best_q: Vec<f64>,
}

impl DiffIk {
    /// A solver for `model` (allocates its workspace once).
    pub fn new(model: impl Into<Arc<Model>>, method: Method, settings: Settings) -> Self {
        let model = model.into();
        let n = model.dof();
        let p = model.constraints.len();
        Self {
            ws: Workspace::new(&model),
            pinv: GramPinv::new(6),
            cpinv: GramPinv::new(p),
            dtheta: vec![0.0; n],
            dq: vec![0.0; n],
            tmp: vec![0.0; n],
            projected: vec![0.0; 6 * n],
            rhs: [0.0; 6],
            cy: vec![0.0; p.max(1)],
            best_q: vec![0.0; n],
            model,
            settings,
            method,
        }
    }

    /// The method.
    pub fn method(&self) -> Method {
        self.method
    }

    /// The workspace after the last evaluation.
    pub fn workspace(&self) -> &Workspace {
        &self.ws
    }

    /// Replaces the settings.
    pub fn set_settings(&mut self, settings: Settings) {
        self.settings = settings;
    }

    fn constraint_tolerance(&self) -> f64 {
        match self.method {
            Method::Priority => self.settings.constraint_tolerance,
            _ => self.settings.joint_tolerance,
        }
    }

    fn task_ok(&self) -> bool {
        self.ws.position_error < self.settings.task_tolerance
            && self.ws.orientation_error < self.settings.orientation_tolerance
    }

    fn converged(&self) -> bool {
        match self.method {
            Method::Jik | Method::Pg => self.task_ok(),
            Method::Cpg | Method::Priority => {
                self.task_ok() && self.ws.max_residual() < self.constraint_tolerance()
            }
        }
    }

    fn merit(&self) -> f64 {
        let s = &self.settings;
        let task = self.ws.position_error / s.task_tolerance
            + self.ws.orientation_error / s.orientation_tolerance;
        match self.method {
            Method::Jik | Method::Pg => task,
            _ => task + self.ws.max_residual() / self.constraint_tolerance(),
        }
    }

    /// Computes dθ at the evaluated workspace into `self.dtheta`.
    fn compute_step(&mut self) {
        let n = self.model.dof();
        let r = self.ws.rows;
        let p = self.model.constraints.len();
        let a = &self.ws.task[..r * n];
        let e = &self.ws.task_error[..r];
        match self.method {
            Method::Jik => {
                self.pinv.factor(a, r, n, self.settings.pinv);
                self.pinv.apply(a, e, &mut self.dtheta);
            }
            Method::Pg | Method::Cpg => {
                self.pinv.factor(a, r, n, self.settings.pinv);
                self.pinv.apply(a, e, &mut self.dtheta);
                let k = self.settings.gain;
                self.dq.fill(0.0);
                match self.settings.pg_mode {
                    PgMode::Paper => {
                        for (c, res) in self.model.constraints.iter().zip(&self.ws.residuals) {
                            self.dq[c.dependent()] -= k * res;
                        }
                    }
                    PgMode::ExactGradient => {
                        for (j, res) in self.ws.residuals.iter().enumerate() {
                            let row = &self.ws.constraint_rows[j * n..(j + 1) * n];
                            for (d, g) in self.dq.iter_mut().zip(row) {
                                *d -= k * res * g;
                            }
                        }
                    }
                }
                // (I − J⁺J)Δq = Δq − J⁺(JΔq)
                for i in 0..r {
                    let row = &a[i * n..(i + 1) * n];
                    self.rhs[i] = row.iter().zip(&self.dq).map(|(x, y)| x * y).sum();
                }
                self.pinv.apply(a, &self.rhs[..r], &mut self.tmp);
                for i in 0..n {
                    self.dtheta[i] += self.dq[i] - self.tmp[i];
                }
            }
            Method::Priority => {
                let cr = &self.ws.constraint_rows[..p * n];
                self.cpinv.factor(
                    cr,
                    p,
                    n,
                    Pinv::Svd {
                        threshold: self.settings.regularization.sqrt().max(1e-12),
                    },
                );
                // dθ1 = C⁺(−c)
                for (y, c) in self.cy.iter_mut().zip(&self.ws.residuals) {
                    *y = -c;
                }
                self.cpinv.apply(cr, &self.cy[..p], &mut self.dq);
                // Task rows projected into null(C): row − C⁺(C row).
                for i in 0..r {
                    let row = &a[i * n..(i + 1) * n];
                    for j in 0..p {
                        let crow = &cr[j * n..(j + 1) * n];
                        self.cy[j] = crow.iter().zip(row).map(|(x, y)| x * y).sum();
                    }
                    self.cpinv.apply(cr, &self.cy[..p], &mut self.tmp);
                    for col in 0..n {
                        self.projected[i * n + col] = row[col] - self.tmp[col];
                    }
                    // remaining task error after the constraint step
                    let moved: f64 = row.iter().zip(&self.dq).map(|(x, y)| x * y).sum();
                    self.rhs[i] = e[i] - moved;
                }
                let jt = &self.projected[..r * n];
                self.pinv.factor(jt, r, n, self.settings.pinv);
                self.pinv.apply(jt, &self.rhs[..r], &mut self.dtheta);
                for i in 0..n {
                    self.dtheta[i] += self.dq[i];
                }
            }
        }
    }

    /// Applies dθ to q: step cap, NaN guard, joint limits.
    fn apply_step(&mut self, q: &mut [f64]) -> f64 {
        let mut norm = self.dtheta.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
        if !norm.is_finite() {
            self.dtheta.fill(0.0);
            return 0.0;
        }
        if norm > self.settings.max_step {
            let s = self.settings.max_step / norm;
            for d in &mut self.dtheta {
                *d *= s;
            }
            norm = self.settings.max_step;
        }
        let limits = self.model.chain.limits();
        for i in 0..q.len() {
            q[i] += self.dtheta[i];
            if self.settings.respect_limits {
                q[i] = limits[i].clamp(q[i]);
            }
        }
        norm
    }
}

impl Solver for DiffIk {
    fn name(&self) -> &'static str {
        self.method.as_str()
    }

    fn model(&self) -> &Model {
        &self.model
    }

    fn settings(&self) -> &Settings {
        &self.settings
    }

    fn step(&mut self, q: &mut [f64], target: &Target) -> Result<StepInfo> {
        self.ws.check(q, target)?;
        let model = Arc::clone(&self.model);
        self.ws.evaluate(&model, q, target)?;
        self.compute_step();
        let step_norm = self.apply_step(q);
        Ok(StepInfo {
            position_error: self.ws.position_error,
            orientation_error: self.ws.orientation_error,
            constraint_error: self.ws.max_residual(),
            step_norm,
        })
    }

    fn solve_into(&mut self, q: &mut [f64], target: &Target, report: &mut Report) -> Result<()> {
        let start = Instant::now();
        self.ws.check(q, target)?;
        let model = Arc::clone(&self.model);
        if report.constraint_errors.values().len() != model.constraints.len() {
            report.constraint_errors = ConstraintErrors::for_model(&model);
        }
        let mut best = f64::INFINITY;
        let mut stalled = 0;
        let mut iterations = 0;
        self.best_q.copy_from_slice(q);
        let status = loop {
            self.ws.evaluate(&model, q, target)?;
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
            self.compute_step();
            self.apply_step(q);
            iterations += 1;
        };
        if !status.is_converged() {
            q.copy_from_slice(&self.best_q);
            self.ws.evaluate_errors(&model, q, target)?;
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
