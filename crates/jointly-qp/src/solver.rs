//! The QP step rule behind the common [`Solver`](jointly_core::solver::Solver)
//! API: each iteration solves
//! min ½‖J dθ − dx‖² + ½μ‖dθ‖² s.t. C dθ = −c, q_min ≤ q + dθ ≤ q_max,
//! |dθ| ≤ v_max·dt with one [`QpStep`] kept alive.

use std::sync::Arc;

use jointly_core::Model;
use jointly_core::solver::linalg::GramPinv;
use jointly_core::solver::{IkSolver, Infeasibility, Pinv, Settings, Status, StepRule, Workspace};

use crate::{QpError, QpOptions, QpProblem, QpStep, box_bounds};

/// The QP step rule (see the module docs). Converges when the task error and
/// every |c| < `Settings::constraint_tolerance`.
#[derive(Debug)]
pub struct QpRule {
    qp: Option<QpStep>,
    jac: Vec<f64>,
    err: [f64; 6],
    eq: Vec<f64>,
    lower: Vec<f64>,
    upper: Vec<f64>,
    q_min: Vec<f64>,
    q_max: Vec<f64>,
    v_max: Vec<f64>,
    no_min: Vec<f64>,
    no_max: Vec<f64>,
    eq_pinv: GramPinv,
    eq_residual: Vec<f64>,
    correction: Vec<f64>,
    /// The last error of the QP, if the last step failed.
    pub last_error: Option<QpError>,
}

/// The QP solver: [`IkSolver`] running [`QpRule`].
///
/// # Examples
/// ```
/// use std::sync::Arc;
/// use jointly_core::{ConstraintSet, Frame, Joint, JointKind, MimicMode, Model, Robot, TaskKind};
/// use jointly_core::solver::{Settings, Solver, Target};
/// let robot = Robot::new("planar")
///     .with_link("base").with_link("l1").with_link("l2").with_link("tip")
///     .with_joint(Joint::new("j1", JointKind::Revolute, "base", "l1"))
///     .with_joint(Joint::new("j2", JointKind::Revolute, "l1", "l2")
///         .with_origin(Frame::from_xyz_rpy([1.0, 0.0, 0.0], [0.0; 3])))
///     .with_joint(Joint::new("t", JointKind::Fixed, "l2", "tip")
///         .with_origin(Frame::from_xyz_rpy([1.0, 0.0, 0.0], [0.0; 3])));
/// let chain = robot.chain(None, "tip", MimicMode::Constraint)?;
/// let model = Model::new("planar", chain, ConstraintSet::empty(), TaskKind::Position, None)?;
/// let mut solver = jointly_qp::qp_solver(Arc::new(model), Settings::default());
/// let mut q = vec![0.3, 0.3];
/// let report = solver.solve(&mut q, &Target::position([1.0, 1.0, 0.0]))?;
/// assert!(report.status.is_converged());
/// # Ok::<(), jointly_core::Error>(())
/// ```
pub type QpIk = IkSolver<QpRule>;

impl QpRule {
    /// Buffers for `model`.
    pub fn new(model: &Model) -> Self {
        let n = model.dof();
        let p = model.constraints.len();
        let limits = model.chain.limits();
        Self {
            // The IK loop re-linearises and re-solves every iteration, so
            // each QP need not be solved to 1e-11: 1e-9 takes 12% fewer
            // instructions (callgrind, Harmony circle) for the same final
            // accuracy (|c| < 1e-10 rad is still the exit test).
            qp: QpStep::with_options(
                n,
                6,
                p,
                QpOptions {
                    tolerance: 1e-9,
                    ..QpOptions::default()
                },
            )
            .ok(),
            jac: vec![0.0; 6 * n],
            err: [0.0; 6],
            eq: vec![0.0; p * n],
            lower: vec![0.0; n],
            upper: vec![0.0; n],
            q_min: limits.iter().map(|l| l.lower).collect(),
            q_max: limits.iter().map(|l| l.upper).collect(),
            v_max: limits.iter().map(|l| l.velocity).collect(),
            no_min: vec![f64::NEG_INFINITY; n],
            no_max: vec![f64::INFINITY; n],
            eq_pinv: GramPinv::new(p),
            eq_residual: vec![0.0; p],
            correction: vec![0.0; n],
            last_error: None,
        }
    }

    /// Statistics of the underlying QP (solves, in-place updates, …).
    pub fn stats(&self) -> Option<crate::QpStats> {
        self.qp.as_ref().map(QpStep::stats)
    }
}

/// A QP solver for `model`.
pub fn qp_solver(model: impl Into<Arc<Model>>, settings: Settings) -> QpIk {
    let model = model.into();
    let rule = QpRule::new(&model);
    IkSolver::with_rule(model, rule, settings)
}

fn names(idx: &[usize], f: impl Fn(usize) -> String) -> Vec<String> {
    idx.iter().map(|&i| f(i)).collect()
}

impl StepRule for QpRule {
    fn name(&self) -> &'static str {
        "qp"
    }

    fn constraint_tolerance(&self, settings: &Settings) -> Option<f64> {
        Some(settings.constraint_tolerance)
    }

    fn compute(
        &mut self,
        model: &Model,
        ws: &Workspace,
        q: &[f64],
        settings: &Settings,
        dtheta: &mut [f64],
    ) -> Result<(), Status> {
        let n = model.dof();
        let p = model.constraints.len();
        let r = ws.rows;
        // task rows: row-major r×n -> column-major 6×n, zero-padded
        self.jac.fill(0.0);
        for i in 0..r {
            for j in 0..n {
                self.jac[j * 6 + i] = ws.task[i * n + j];
            }
        }
        self.err = [0.0; 6];
        self.err[..r].copy_from_slice(&ws.task_error[..r]);
        for k in 0..p {
            for j in 0..n {
                self.eq[j * p + k] = ws.constraint_rows[k * n + j];
            }
        }
        let (q_min, q_max): (&[f64], &[f64]) = if settings.respect_limits {
            (&self.q_min, &self.q_max)
        } else {
            (&self.no_min, &self.no_max)
        };
        if let Err(e) = box_bounds(
            q,
            q_min,
            q_max,
            &self.v_max,
            settings.dt,
            &mut self.lower,
            &mut self.upper,
        ) {
            self.last_error = Some(e);
            return Err(Status::Unreachable);
        }
        let Some(qp) = self.qp.as_mut() else {
            return Err(Status::Unreachable);
        };
        let problem = QpProblem {
            jacobian: &self.jac,
            task_error: &self.err,
            weights: None,
            eq_jacobian: &self.eq,
            eq_residual: &ws.residuals,
            lower: &self.lower,
            upper: &self.upper,
            damping: settings.qp_damping,
        };
        match qp.solve(&problem) {
            Ok(d) => {
                dtheta.copy_from_slice(d);
                // An interior-point solution meets C d = −c only to the
                // solver's tolerance (~1e-9 on Harmony with long steps), above
                // the 1e-10 rad exit test: remove the equality residual with
                // a minimum-norm correction d −= C⁺(C d + c) (≈ 1e-9 rad, so
                // the box is kept up to the final clamp).
                if p > 0 {
                    let rows = &ws.constraint_rows[..p * n];
                    for (k, r) in self.eq_residual.iter_mut().enumerate() {
                        let row = &rows[k * n..(k + 1) * n];
                        *r = row
                            .iter()
                            .zip(dtheta.iter())
                            .map(|(a, b)| a * b)
                            .sum::<f64>()
                            + ws.residuals[k];
                    }
                    self.eq_pinv
                        .factor(rows, p, n, Pinv::Svd { threshold: 1e-12 });
                    self.eq_pinv
                        .apply(rows, &self.eq_residual, &mut self.correction);
                    for ((d, c), (lo, hi)) in dtheta
                        .iter_mut()
                        .zip(&self.correction)
                        .zip(self.lower.iter().zip(&self.upper))
                    {
                        *d = (*d - c).clamp(*lo, *hi);
                    }
                }
                self.last_error = None;
                Ok(())
            }
            Err(QpError::Infeasible {
                equality_rows,
                lower_bound_vars,
                upper_bound_vars,
            }) => {
                let cname = |i: usize| model.constraints.names()[i].clone();
                let jname = |i: usize| model.chain.variable_joint(i).name.clone();
                Err(Status::Infeasible(Infeasibility {
                    equalities: names(&equality_rows, cname),
                    lower_bounds: names(&lower_bound_vars, jname),
                    upper_bounds: names(&upper_bound_vars, jname),
                }))
            }
            Err(e) => {
                self.last_error = Some(e);
                Err(Status::Unreachable)
            }
        }
    }
}
