//! The paper's differential solvers: J-IK (Eq. 2-3), PG-IK (Algorithm 1)
//! and CPG-IK (Algorithm 2), one step rule on the shared loop. They solve
//! one level of tasks (the paper's single task); a model with several
//! priority levels is refused when the solver is built.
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

//! * Limit-aware mode (opt-in, `DiffSettings::limit_aware`): the PG/CPG
//!   step is planned within the joint-limit box by saturation in the null
//!   space (see `sns.rs`): a joint that would cross its limit is held at
//!   it and the task is re-solved with the others, instead of the paper's
//!   clamp after the step (which can stall at a limit).

use std::sync::Arc;

use super::driver::{IkSolver, StepRule};
use super::linalg::{GramPinv, Pinv, dot};
use super::report::Status;
use super::settings::{Settings, non_negative, positive};
use super::sns::Stack;
use super::workspace::Workspace;
use crate::error::ModelError;
use crate::model::Model;

/// The perturbation Δq projected into the null space by PG and CPG.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum PgMode {
    /// Paper Eq. 11: Δq_i = −k(θ_i − θ̄_i) on each dependent joint i.
    #[default]
    Paper,
    /// Δq = −k∇H with H = ½Σ c_j(q)², using the constraints' exact gradients.
    ExactGradient,
}

/// Which of the paper's methods [`DiffIk`] runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum DiffMethod {
    /// J-IK: dθ = J⁺dx; ignores the constraints.
    Jik,
    /// PG-IK: dθ = J⁺dx + (I − J⁺J)Δq; exits on the task error only.
    Pg,
    /// CPG-IK: the PG step; exits when task AND constraint errors are small.
    Cpg,
}

impl DiffMethod {
    /// Short name (`jik`, `pg`, `cpg`).
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Jik => "jik",
            Self::Pg => "pg",
            Self::Cpg => "cpg",
        }
    }
}

/// Settings of J-IK, PG and CPG.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct DiffSettings {
    /// Pseudo-inverse of the task Jacobian. Default: adaptive DLS.
    pub pinv: Pinv,
    /// Null-space gain k of PG/CPG (paper: k = 1).
    pub gain: f64,
    /// Null-space perturbation of PG/CPG. Default: the paper's.
    pub pg_mode: PgMode,
    /// Constraint tolerance thr_joint of CPG (rad). Default 0.05° (paper).
    pub joint_tolerance: f64,
    /// Plan PG/CPG steps within the joint limits (module docs). Default
    /// false: the paper's step, clamped afterwards.
    pub limit_aware: bool,
}

impl Default for DiffSettings {
    fn default() -> Self {
        Self {
            pinv: Pinv::default(),
            gain: 1.0,
            pg_mode: PgMode::Paper,
            joint_tolerance: 0.05_f64.to_radians(),
            limit_aware: false,
        }
    }
}

impl DiffSettings {
    /// Checks every number.
    ///
    /// # Errors
    /// [`ModelError::InvalidSetting`] naming the first bad field.
    pub fn validate(&self) -> Result<(), ModelError> {
        non_negative("gain", self.gain)?;
        positive("joint_tolerance", self.joint_tolerance)?;
        self.pinv.validate()
    }
    /// Sets [`DiffSettings::gain`].
    pub fn with_gain(mut self, gain: f64) -> Self {
        self.gain = gain;
        self
    }
    /// Sets [`DiffSettings::pg_mode`].
    pub fn with_pg_mode(mut self, mode: PgMode) -> Self {
        self.pg_mode = mode;
        self
    }
    /// Sets [`DiffSettings::joint_tolerance`] (rad).
    pub fn with_joint_tolerance(mut self, tol: f64) -> Self {
        self.joint_tolerance = tol;
        self
    }
    /// Sets [`DiffSettings::pinv`].
    pub fn with_pinv(mut self, pinv: Pinv) -> Self {
        self.pinv = pinv;
        self
    }
    /// Sets [`DiffSettings::limit_aware`].
    pub fn with_limit_aware(mut self, on: bool) -> Self {
        self.limit_aware = on;
        self
    }
}

/// The step rule of J-IK, PG and CPG (see [`DiffMethod`]).
#[derive(Debug, Clone)]
pub struct Differential {
    method: DiffMethod,
    settings: DiffSettings,
    pinv: GramPinv,
    dq: Vec<f64>,
    tmp: Vec<f64>,
    rhs: Vec<f64>,
    stack: Option<Stack>,
}

impl Differential {
    /// The rule for `model`.
    ///
    /// # Errors
    /// Invalid settings, or a model with several priority levels (the
    /// paper's methods solve one task level; use `priority`).
    pub fn new(
        model: &Model,
        method: DiffMethod,
        settings: DiffSettings,
    ) -> Result<Self, ModelError> {
        settings.validate()?;
        if model.levels() > 1 {
            return Err(ModelError::Unsupported {
                solver: method.as_str(),
                message: format!(
                    "the paper's methods solve one task level, the model has {} priority levels; use the `priority` or `hqp` solver",
                    model.levels()
                ),
            });
        }
        let n = model.dof();
        let rows: usize = model
            .tasks()
            .iter()
            .map(|t| t.max_rows(model.chain()))
            .sum();
        let rows = rows.max(1);
        let stack = (settings.limit_aware && method != DiffMethod::Jik).then(|| Stack::new(model));
        Ok(Self {
            method,
            settings,
            pinv: GramPinv::new(rows),
            dq: vec![0.0; n],
            tmp: vec![0.0; n],
            rhs: vec![0.0; rows],
            stack,
        })
    }

    /// The method.
    pub fn method(&self) -> DiffMethod {
        self.method
    }

    /// The settings.
    pub fn settings(&self) -> &DiffSettings {
        &self.settings
    }
}

/// A J-IK, PG or CPG solver. Build once per model and thread; reuse.
///
/// # Examples
/// ```
/// use std::sync::Arc;
/// use jointly_core::{Joint, JointKind, MimicMode, Model, Robot, Frame};
/// use jointly_core::solver::{DiffIk, DiffMethod, DiffSettings, Settings, Solver, Target};
/// let robot = Robot::new("planar")
///     .with_link("base").with_link("l1").with_link("l2").with_link("tip")
///     .with_joint(Joint::new("j1", JointKind::Revolute, "base", "l1"))
///     .with_joint(Joint::new("j2", JointKind::Revolute, "l1", "l2")
///         .with_origin(Frame::from_xyz_rpy([1.0, 0.0, 0.0], [0.0; 3])))
///     .with_joint(Joint::new("t", JointKind::Fixed, "l2", "tip")
///         .with_origin(Frame::from_xyz_rpy([1.0, 0.0, 0.0], [0.0; 3])));
/// let chain = robot.chain(None, "tip", MimicMode::Constraint)?;
/// let model = Arc::new(Model::builder(chain).build()?);
/// let mut solver = DiffIk::new(model, DiffMethod::Jik, DiffSettings::default(), Settings::default())?;
/// let mut q = vec![0.3, 0.3];
/// let report = solver.solve(&mut q, &Target::position([1.0, 1.0, 0.0]))?;
/// assert!(report.status.is_converged());
/// assert!(report.position_error < 1e-5);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub type DiffIk = IkSolver<Differential>;

impl IkSolver<Differential> {
    /// A J-IK, PG or CPG solver for `model` (allocates its workspace once).
    ///
    /// # Errors
    /// As [`Differential::new`] and [`IkSolver::with_rule`].
    pub fn new(
        model: impl Into<Arc<Model>>,
        method: DiffMethod,
        rule: DiffSettings,
        settings: Settings,
    ) -> Result<Self, ModelError> {
        let model = model.into();
        let rule = Differential::new(&model, method, rule)?;
        IkSolver::with_rule(model, rule, settings)
    }

    /// The method.
    pub fn method(&self) -> DiffMethod {
        self.rule().method
    }
}

impl StepRule for Differential {
    fn name(&self) -> &'static str {
        self.method.as_str()
    }

    fn constraint_tolerance(&self) -> Option<f64> {
        match self.method {
            DiffMethod::Jik | DiffMethod::Pg => None,
            DiffMethod::Cpg => Some(self.settings.joint_tolerance),
        }
    }

    fn needs_constraint_jacobian(&self) -> bool {
        match self.method {
            DiffMethod::Jik => false,
            DiffMethod::Pg | DiffMethod::Cpg => self.settings.pg_mode == PgMode::ExactGradient,
        }
    }

    fn compute(
        &mut self,
        model: &Model,
        ws: &Workspace,
        _q: &[f64],
        dtheta: &mut [f64],
    ) -> Result<(), Status> {
        let a = ws.task_rows();
        let e = ws.task_error();
        let r = a.rows();
        let mode = self.settings.pinv;
        self.pinv.factor(a, mode);
        if self.method == DiffMethod::Jik {
            self.pinv.apply(a, e, dtheta);
            return Ok(());
        }
        let k = self.settings.gain;
        self.dq.fill(0.0);
        match self.settings.pg_mode {
            PgMode::Paper => {
                for (c, res) in model.constraints().iter().zip(&ws.residuals) {
                    self.dq[c.dependent()] -= k * res;
                }
            }
            PgMode::ExactGradient => {
                let rows = ws.constraint_rows();
                for (j, res) in ws.residuals.iter().enumerate() {
                    for (d, g) in self.dq.iter_mut().zip(rows.row(j)) {
                        *d -= k * res * g;
                    }
                }
            }
        }
        // (I − J⁺J)Δq = Δq − J⁺(JΔq)
        for (i, rhs) in self.rhs[..r].iter_mut().enumerate() {
            *rhs = dot(a.row(i), &self.dq);
        }
        self.pinv.apply(a, &self.rhs[..r], &mut self.tmp);
        for (d, t) in self.dq.iter_mut().zip(&self.tmp) {
            *d -= t;
        }
        if let Some(stack) = self.stack.as_mut() {
            // Limit-aware: the null-space motion is the base of the task
            // level, solved with saturation in the box.
            dtheta.copy_from_slice(&self.dq);
            stack.reset();
            stack.level(a, e, &ws.lower, &ws.upper, mode, true, dtheta);
            return Ok(());
        }
        self.pinv.apply(a, e, dtheta);
        for (d, q) in dtheta.iter_mut().zip(&self.dq) {
            *d += q;
        }
        Ok(())
    }
}
