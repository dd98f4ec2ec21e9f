//! The QP step rule behind the common [`Solver`](jointly_core::solver::Solver)
//! API: each iteration solves
//! min ½‖J dθ − dx‖² + ½μ‖dθ‖² s.t. C dθ = −c, q_min ≤ q + dθ ≤ q_max, and
//! |dθ| ≤ v_max·dt when the loop has a time step, with one [`QpStep`] kept
//! alive.

use std::sync::Arc;

use jointly_core::solver::linalg::GramPinv;
use jointly_core::solver::{IkSolver, Infeasibility, Pinv, Settings, Status, StepRule, Workspace};
use jointly_core::{Model, ModelError};

use crate::{QpError, QpOptions, QpProblem, QpStep};

/// Settings of the QP rule.
#[derive(Debug, Clone, PartialEq)]
pub struct QpSettings {
    /// Damping μ of the objective ½μ‖dθ‖². Default 1e-4: large enough that
    /// the interior-point solution is the minimum-norm step, small enough
    /// that the task converges by ~1e-3 per iteration.
    pub damping: f64,
    /// Largest |c| (rad or m) at convergence. Default 1e-10.
    pub constraint_tolerance: f64,
    /// Options of the inner QP (Clarabel). Default tolerance 1e-9: the IK
    /// loop re-linearises and re-solves every iteration.
    pub options: QpOptions,
}

impl Default for QpSettings {
    fn default() -> Self {
        Self {
            damping: 1e-4,
            constraint_tolerance: 1e-10,
            options: QpOptions {
                tolerance: 1e-9,
                ..QpOptions::default()
            },
        }
    }
}

impl QpSettings {
    /// Checks every number.
    ///
    /// # Errors
    /// [`ModelError::InvalidSetting`] naming the first bad field.
    pub fn validate(&self) -> Result<(), ModelError> {
        if !(self.damping.is_finite() && self.damping >= 0.0) {
            return Err(ModelError::InvalidSetting {
                field: "damping",
                value: self.damping,
                expected: "a finite number >= 0",
            });
        }
        if self.constraint_tolerance.is_nan() || self.constraint_tolerance <= 0.0 {
            return Err(ModelError::InvalidSetting {
                field: "constraint_tolerance",
                value: self.constraint_tolerance,
                expected: "a number > 0",
            });
        }
        Ok(())
    }
}

/// The QP step rule (see the module docs). Converges when the task error and
/// every |c| < `QpSettings::constraint_tolerance`.
#[derive(Debug)]
pub struct QpRule {
    settings: QpSettings,
    qp: QpStep,
    m: usize,
    jac: Vec<f64>,
    err: Vec<f64>,
    eq: Vec<f64>,
    lower: Vec<f64>,
    upper: Vec<f64>,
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
/// use jointly_core::{Frame, Joint, JointKind, MimicMode, Model, Robot};
/// use jointly_core::solver::{Settings, Solver, Target};
/// let robot = Robot::new("planar")
///     .with_link("base").with_link("l1").with_link("l2").with_link("tip")
///     .with_joint(Joint::new("j1", JointKind::Revolute, "base", "l1"))
///     .with_joint(Joint::new("j2", JointKind::Revolute, "l1", "l2")
///         .with_origin(Frame::from_xyz_rpy([1.0, 0.0, 0.0], [0.0; 3])))
///     .with_joint(Joint::new("t", JointKind::Fixed, "l2", "tip")
///         .with_origin(Frame::from_xyz_rpy([1.0, 0.0, 0.0], [0.0; 3])));
/// let chain = robot.chain(None, "tip", MimicMode::Constraint)?;
/// let model = Model::builder(chain).build()?;
/// let mut solver = jointly_qp::qp_solver(Arc::new(model), Default::default(), Settings::default())?;
/// let mut q = vec![0.3, 0.3];
/// let report = solver.solve(&mut q, &Target::position([1.0, 1.0, 0.0]))?;
/// assert!(report.status.is_converged());
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub type QpIk = IkSolver<QpRule>;

impl QpRule {
    /// Buffers for `model`.
    ///
    /// # Errors
    /// Invalid settings, a model with several task levels (use `hqp` or
    /// `priority`), or a QP that cannot be set up.
    pub fn new(model: &Model, settings: QpSettings) -> Result<Self, ModelError> {
        settings.validate()?;
        if model.levels() > 1 {
            return Err(ModelError::Unsupported {
                solver: "qp",
                message: format!(
                    "the model has {} priority levels; `qp` solves one level (use `hqp` or `priority`)",
                    model.levels()
                ),
            });
        }
        let n = model.dof();
        let p = model.constraints().len();
        let m: usize = model
            .tasks()
            .iter()
            .map(|t| t.max_rows(model.chain()))
            .sum::<usize>()
            .max(1);
        let qp = QpStep::with_options(n, m, p, settings.options.clone()).map_err(|e| {
            ModelError::Unsupported {
                solver: "qp",
                message: e.to_string(),
            }
        })?;
        Ok(Self {
            settings,
            qp,
            m,
            jac: vec![0.0; m * n],
            err: vec![0.0; m],
            eq: vec![0.0; p * n],
            lower: vec![0.0; n],
            upper: vec![0.0; n],
            eq_pinv: GramPinv::new(p),
            eq_residual: vec![0.0; p],
            correction: vec![0.0; n],
            last_error: None,
        })
    }

    /// Statistics of the underlying QP (solves, in-place updates, …).
    pub fn stats(&self) -> crate::QpStats {
        self.qp.stats()
    }

    /// The settings.
    pub fn settings(&self) -> &QpSettings {
        &self.settings
    }
}

/// A QP solver for `model`.
///
/// # Errors
/// As [`QpRule::new`] and [`IkSolver::with_rule`].
pub fn qp_solver(
    model: impl Into<Arc<Model>>,
    rule: QpSettings,
    settings: Settings,
) -> Result<QpIk, ModelError> {
    let model = model.into();
    let rule = QpRule::new(&model, rule)?;
    IkSolver::with_rule(model, rule, settings)
}

fn names(idx: &[usize], f: impl Fn(usize) -> String) -> Vec<String> {
    idx.iter().map(|&i| f(i)).collect()
}

impl StepRule for QpRule {
    fn name(&self) -> &'static str {
        "qp"
    }

    fn constraint_tolerance(&self) -> Option<f64> {
        Some(self.settings.constraint_tolerance)
    }

    fn compute(
        &mut self,
        model: &Model,
        ws: &Workspace,
        _q: &[f64],
        dtheta: &mut [f64],
    ) -> Result<(), Status> {
        let p = model.constraints().len();
        let m = self.m;
        let rows = ws.task_rows();
        let r = rows.rows().min(m);
        // task rows: row-major r×n -> column-major m×n, zero-padded
        self.jac.fill(0.0);
        self.err.fill(0.0);
        for i in 0..r {
            for (j, v) in rows.row(i).iter().enumerate() {
                self.jac[j * m + i] = *v;
            }
        }
        self.err[..r].copy_from_slice(&ws.task_error()[..r]);
        let crows = ws.constraint_rows();
        for k in 0..p {
            for (j, v) in crows.row(k).iter().enumerate() {
                self.eq[j * p + k] = *v;
            }
        }
        self.lower.copy_from_slice(&ws.lower);
        self.upper.copy_from_slice(&ws.upper);
        let problem = QpProblem {
            jacobian: &self.jac,
            task_error: &self.err,
            weights: None,
            eq_jacobian: &self.eq,
            eq_residual: &ws.residuals,
            lower: &self.lower,
            upper: &self.upper,
            damping: self.settings.damping,
        };
        match self.qp.solve(&problem) {
            Ok(d) => {
                dtheta.copy_from_slice(d);
                // An interior-point solution meets C d = −c only to the
                // solver's tolerance (~1e-9 on Harmony with long steps), above
                // the 1e-10 rad exit test: remove the equality residual with
                // a minimum-norm correction d −= C⁺(C d + c) (≈ 1e-9 rad, so
                // the box is kept up to the final clamp).
                if p > 0 {
                    for (k, r) in self.eq_residual.iter_mut().enumerate() {
                        *r = crows.dot_row(k, dtheta) + ws.residuals[k];
                    }
                    self.eq_pinv.factor(crows, Pinv::Svd { threshold: 1e-12 });
                    self.eq_pinv
                        .apply(crows, &self.eq_residual, &mut self.correction);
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
                let cname = |i: usize| model.constraints().names()[i].clone();
                let jname = |i: usize| model.chain().variable_joint(i).name.clone();
                Err(Status::Infeasible(Infeasibility {
                    equalities: names(&equality_rows, cname),
                    lower_bounds: names(&lower_bound_vars, jname),
                    upper_bounds: names(&upper_bound_vars, jname),
                }))
            }
            Err(e) => {
                let reason = e.to_string();
                self.last_error = Some(e);
                Err(Status::Failed {
                    solver: "clarabel".into(),
                    reason,
                })
            }
        }
    }
}

/// The QP solvers by name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum QpKind {
    /// Hard couplings, joint limits (and velocity limits × dt) as bounds.
    Qp,
}

impl QpKind {
    /// Every QP solver.
    pub const ALL: [QpKind; 1] = [Self::Qp];

    /// Short name (`qp`).
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Qp => "qp",
        }
    }

    /// The name in tables.
    pub fn label(self) -> &'static str {
        match self {
            Self::Qp => "QP",
        }
    }

    /// Builds the solver for `model`.
    ///
    /// # Errors
    /// As [`qp_solver`].
    pub fn build(
        self,
        model: Arc<Model>,
        rule: &QpSettings,
        settings: Settings,
    ) -> Result<Box<dyn jointly_core::solver::Solver>, ModelError> {
        match self {
            Self::Qp => Ok(Box::new(qp_solver(model, rule.clone(), settings)?)),
        }
    }
}
