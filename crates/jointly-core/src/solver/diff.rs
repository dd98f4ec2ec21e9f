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

use super::driver::{IkSolver, StepRule};
use super::linalg::{GramPinv, Pinv};
use super::report::Status;
use super::settings::Settings;
use super::workspace::Workspace;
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

/// The step rule of J-IK, PG, CPG and priority (see [`Method`]).
#[derive(Debug, Clone)]
pub struct Differential {
    method: Method,
    pinv: GramPinv,
    cpinv: GramPinv,
    dq: Vec<f64>,
    tmp: Vec<f64>,
    projected: Vec<f64>,
    rhs: [f64; 6],
    cy: Vec<f64>,
}

impl Differential {
    /// Buffers for `model`.
    pub fn new(model: &Model, method: Method) -> Self {
        let n = model.dof();
        let p = model.constraints.len();
        Self {
            method,
            pinv: GramPinv::new(6),
            cpinv: GramPinv::new(p),
            dq: vec![0.0; n],
            tmp: vec![0.0; n],
            projected: vec![0.0; 6 * n],
            rhs: [0.0; 6],
            cy: vec![0.0; p.max(1)],
        }
    }

    /// The method.
    pub fn method(&self) -> Method {
        self.method
    }
}

/// A differential IK solver (J-IK, PG, CPG or priority). Build once per
/// model and thread; reuse.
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
pub type DiffIk = IkSolver<Differential>;

impl IkSolver<Differential> {
    /// A differential solver for `model` (allocates its workspace once).
    pub fn new(model: impl Into<Arc<Model>>, method: Method, settings: Settings) -> Self {
        let model = model.into();
        let rule = Differential::new(&model, method);
        IkSolver::with_rule(model, rule, settings)
    }

    /// The method.
    pub fn method(&self) -> Method {
        self.rule().method
    }
}

impl StepRule for Differential {
    fn name(&self) -> &'static str {
        self.method.as_str()
    }

    fn constraint_tolerance(&self, settings: &Settings) -> Option<f64> {
        match self.method {
            Method::Jik | Method::Pg => None,
            Method::Cpg => Some(settings.joint_tolerance),
            Method::Priority => Some(settings.constraint_tolerance),
        }
    }

    fn needs_constraint_jacobian(&self, settings: &Settings) -> bool {
        match self.method {
            Method::Jik => false,
            Method::Pg | Method::Cpg => settings.pg_mode == PgMode::ExactGradient,
            Method::Priority => true,
        }
    }

    fn compute(
        &mut self,
        model: &Model,
        ws: &Workspace,
        _q: &[f64],
        settings: &Settings,
        dtheta: &mut [f64],
    ) -> Result<(), Status> {
        let n = model.dof();
        let r = ws.rows;
        let p = model.constraints.len();
        let a = &ws.task[..r * n];
        let e = &ws.task_error[..r];
        match self.method {
            Method::Jik => {
                self.pinv.factor(a, r, n, settings.pinv);
                self.pinv.apply(a, e, dtheta);
            }
            Method::Pg | Method::Cpg => {
                self.pinv.factor(a, r, n, settings.pinv);
                self.pinv.apply(a, e, dtheta);
                let k = settings.gain;
                self.dq.fill(0.0);
                match settings.pg_mode {
                    PgMode::Paper => {
                        for (c, res) in model.constraints.iter().zip(&ws.residuals) {
                            self.dq[c.dependent()] -= k * res;
                        }
                    }
                    PgMode::ExactGradient => {
                        for (j, res) in ws.residuals.iter().enumerate() {
                            let row = &ws.constraint_rows[j * n..(j + 1) * n];
                            for (d, g) in self.dq.iter_mut().zip(row) {
                                *d -= k * res * g;
                            }
                        }
                    }
                }
                // (I − J⁺J)Δq = Δq − J⁺(JΔq)
                for (i, rhs) in self.rhs[..r].iter_mut().enumerate() {
                    let row = &a[i * n..(i + 1) * n];
                    *rhs = dot(row, &self.dq);
                }
                self.pinv.apply(a, &self.rhs[..r], &mut self.tmp);
                for ((d, q), t) in dtheta.iter_mut().zip(&self.dq).zip(&self.tmp) {
                    *d += q - t;
                }
            }
            Method::Priority => {
                let cr = &ws.constraint_rows[..p * n];
                let threshold = settings.regularization.sqrt().max(1e-12);
                self.cpinv.factor(cr, p, n, Pinv::Svd { threshold });
                // dθ1 = C⁺(−c)
                for (y, c) in self.cy.iter_mut().zip(&ws.residuals) {
                    *y = -c;
                }
                self.cpinv.apply(cr, &self.cy[..p], &mut self.dq);
                // Task rows projected into null(C): row − C⁺(C row).
                for i in 0..r {
                    let row = &a[i * n..(i + 1) * n];
                    for (j, y) in self.cy[..p].iter_mut().enumerate() {
                        *y = dot(&cr[j * n..(j + 1) * n], row);
                    }
                    self.cpinv.apply(cr, &self.cy[..p], &mut self.tmp);
                    let out = &mut self.projected[i * n..(i + 1) * n];
                    for ((o, x), t) in out.iter_mut().zip(row).zip(&self.tmp) {
                        *o = x - t;
                    }
                    // task error left after the constraint step
                    self.rhs[i] = e[i] - dot(row, &self.dq);
                }
                let jt = &self.projected[..r * n];
                self.pinv.factor(jt, r, n, settings.pinv);
                self.pinv.apply(jt, &self.rhs[..r], dtheta);
                for (d, q) in dtheta.iter_mut().zip(&self.dq) {
                    *d += q;
                }
            }
        }
        Ok(())
    }
}

#[inline]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}
