//! The QP step rules behind the common [`Solver`](jointly_core::solver::Solver) API.
//!
//! Each iteration solves, over the joint step dθ, a damped least-squares QP with the joint
//! box `lo ≤ dθ ≤ hi` (position limits, and velocity limits × dt when the loop has a time
//! step) at every level:
//!
//! * **`qp`** — hard couplings: min ½‖J dθ − dx‖² + ½μ‖dθ‖² s.t. C dθ = −c.
//! * **`qp-soft`** — the couplings as a weighted task, the way mink treats equality
//!   constraints: min ½‖J dθ − dx‖² + ½w‖C dθ + c‖² + ½μ‖dθ‖² (w =
//!   [`QpSettings::coupling_weight`]).
//! * **`hqp`** — lexicographic: the couplings first, then each task level in turn, every
//!   level keeping what the levels above achieved (as equalities) and the box. When the
//!   couplings cannot hold within the box, the first level is their least-squares best
//!   instead of an infeasibility.
//!
//! Every level is solved by the same engine (`engine.rs`): the closed-form KKT solution
//! when it lies in the box (no Clarabel call, no allocation), else Clarabel on the lifted
//! problem, polished to the exact optimum on the active bounds.
//!
//! ## Damping
//! The damping is error-scaled (Yamashita and Fukushima 2001, the rule priority's damped
//! least squares follows with its damping capped at ‖e‖): a step uses
//! μ · min(1, ‖e‖²/μ₀), never below μ · 1e-6, where μ is the Levenberg-Marquardt damping
//! of `damping.rs` (μ₀ at the start of a solve). Far from a target (‖e‖ ≥ 1 cm at μ₀ =
//! 1e-4) it is μ; near it the step is Gauss-Newton, whose convergence is quadratic even
//! at a singular posture where the error bound holds. With a fixed μ₀ a tracking point a
//! few millimetres from the last kept μ₀/σ² of its error after one step, and a third of
//! some of Table I's circles' points took a second step that priority does not take
//! (`tests/harmony_tracking.rs`).
//!
//! ## Chord steps
//! The first step of a solve keeps its closed-form factor. When it shrank the task error
//! at least tenfold (the linear model was good, as in tracking, where a point is a few
//! millimetres from the last), the second step reuses that factor with the new errors and
//! residuals instead of new Jacobians (the chord method; `jointly_core::solver`, "Chord
//! steps"): two triangular solves instead of the Jacobians, the Gram matrix and its
//! factorisation. It must lie in the new box, as a closed-form step must; otherwise, or
//! after any other first step (a bound active, a second-order step, `hqp` with more than
//! one task level), the second step is computed as usual. On Harmony's tracking points
//! the chord step converges where the full second step did (the same iterations in
//! `reproduce harmony`, every point converged), and the steps after a chord are
//! computed as usual. Only the second step of a solve may be a chord, so a long solve
//! keeps the convergence of its fresh linearisations.

use std::sync::Arc;

use jointly_core::solver::{
    IkSolver, Infeasibility, Restoration, Rows, Settings, Status, StepRule, Workspace,
};
use jointly_core::{Model, ModelError};

use crate::QpError;
use crate::damping::{Damping, Snapshot, StepInput};
use crate::engine::{Engine, PathCounts, QpPath};
use crate::lifted::{Layout, LiftedData};
use crate::step::{QpOptions, QpStats};
use jointly_core::solver::newton::{Newton, NewtonInput};

/// Settings of the QP rules.
#[derive(Debug, Clone, PartialEq)]
pub struct QpSettings {
    /// Damping μ₀ of the objective ½μ‖dθ‖² (> 0), scaled down near the target: a step
    /// uses μ · min(1, ‖e‖²/μ₀), which is min(μ₀, ‖e‖²) before the damping adapts
    /// (module docs, "Damping"). Default 1e-4: far from the target it keeps steps bounded
    /// near singularities; within 1 cm the damping gives way, so the last steps are
    /// Gauss-Newton. It does not move the solution a solve converges to (a step of zero
    /// is optimal exactly where the task gradient vanishes on the couplings).
    pub damping: f64,
    /// Largest |c| (rad or m) at convergence. Default 1e-10.
    pub constraint_tolerance: f64,
    /// Weight w of the couplings in `qp-soft` (relative to task rows of weight 1, in the
    /// task's units: 1 rad of coupling costs as much as √w m of position error). Default
    /// 1e6.
    pub coupling_weight: f64,
    /// Largest |c| at convergence for `qp-soft` (its couplings are a task, so out of reach
    /// they give way by about (task error × lever arm)/w). Default 1e-6.
    pub soft_tolerance: f64,
    /// Try the closed-form solution first and call Clarabel only when it leaves the box.
    /// Default true; false calls Clarabel on every step (for comparison).
    pub exact_first: bool,
    /// Take the second step of a solve as a chord step when the first one, closed-form,
    /// shrank the task error tenfold (module docs, "Chord steps"). Default true; false
    /// computes every step from fresh Jacobians (for comparison).
    pub chord_steps: bool,
    /// Options of the bounded solves (Clarabel).
    pub options: QpOptions,
}

impl Default for QpSettings {
    fn default() -> Self {
        Self {
            damping: 1e-4,
            constraint_tolerance: 1e-10,
            coupling_weight: 1e6,
            soft_tolerance: 1e-6,
            exact_first: true,
            chord_steps: true,
            options: QpOptions::default(),
        }
    }
}

impl QpSettings {
    /// Checks every number.
    ///
    /// # Errors
    /// [`ModelError::InvalidSetting`] naming the first bad field.
    pub fn validate(&self) -> Result<(), ModelError> {
        let positive = |field: &'static str, value: f64, finite: bool| {
            if value.is_nan() || value <= 0.0 || (finite && !value.is_finite()) {
                Err(ModelError::InvalidSetting {
                    field,
                    value,
                    expected: if finite {
                        "a finite number > 0"
                    } else {
                        "a number > 0"
                    },
                })
            } else {
                Ok(())
            }
        };
        positive("damping", self.damping, true)?;
        positive("constraint_tolerance", self.constraint_tolerance, false)?;
        positive("coupling_weight", self.coupling_weight, true)?;
        positive("soft_tolerance", self.soft_tolerance, false)?;
        let o = &self.options;
        positive("options.tolerance", o.tolerance, true)?;
        let non_negative = |field: &'static str, value: f64| {
            if value.is_finite() && value >= 0.0 {
                Ok(())
            } else {
                Err(ModelError::InvalidSetting {
                    field,
                    value,
                    expected: "a finite number >= 0",
                })
            }
        };
        non_negative("options.almost_solved_tolerance", o.almost_solved_tolerance)?;
        non_negative("options.certificate_threshold", o.certificate_threshold)?;
        non_negative("options.static_regularization", o.static_regularization)?;
        if o.max_iter == 0 {
            return Err(ModelError::InvalidSetting {
                field: "options.max_iter",
                value: 0.0,
                expected: "at least 1",
            });
        }
        Ok(())
    }

    /// Sets [`QpSettings::damping`].
    pub fn with_damping(mut self, damping: f64) -> Self {
        self.damping = damping;
        self
    }

    /// Sets [`QpSettings::coupling_weight`].
    pub fn with_coupling_weight(mut self, weight: f64) -> Self {
        self.coupling_weight = weight;
        self
    }

    /// Sets [`QpSettings::chord_steps`].
    pub fn with_chord_steps(mut self, on: bool) -> Self {
        self.chord_steps = on;
        self
    }

    /// Sets [`QpSettings::exact_first`].
    pub fn with_exact_first(mut self, on: bool) -> Self {
        self.exact_first = on;
        self
    }
}

/// The QP formulations by name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum QpKind {
    /// Hard couplings, joint limits (and velocity limits × dt) as bounds.
    Qp,
    /// Couplings as a weighted task (mink's equality-constraint task), bounds hard.
    QpSoft,
    /// Lexicographic: couplings, then each task level; bounds at every level.
    Hqp,
}

impl QpKind {
    /// Every QP formulation.
    pub const ALL: [QpKind; 3] = [Self::Qp, Self::QpSoft, Self::Hqp];

    /// Short name (`qp`, `qp-soft`, `hqp`).
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Qp => "qp",
            Self::QpSoft => "qp-soft",
            Self::Hqp => "hqp",
        }
    }

    /// The name in tables.
    pub fn label(self) -> &'static str {
        match self {
            Self::Qp => "QP",
            Self::QpSoft => "QP-soft",
            Self::Hqp => "HQP",
        }
    }

    /// Builds the solver for `model`.
    ///
    /// # Errors
    /// As [`QpRule::new`] and [`IkSolver::with_rule`].
    pub fn build(
        self,
        model: Arc<Model>,
        rule: &QpSettings,
        settings: Settings,
    ) -> Result<Box<dyn jointly_core::solver::Solver>, ModelError> {
        Ok(Box::new(qp_solver_of(self, model, rule.clone(), settings)?))
    }
}

impl std::fmt::Display for QpKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// A task error whose largest entry exceeds this (m or rad) is scaled down to it before
/// the QP: the step is capped far below anyway, and Clarabel's residual norms would
/// overflow on a target 1e300 m away.
const MAX_ERROR: f64 = 1e6;

/// Largest |v_i| (NaN entries ignored, as `f64::max` would).
fn inf_norm(v: &[f64]) -> f64 {
    v.iter()
        .fold(0.0_f64, |m, x| if x.abs() > m { x.abs() } else { m })
}

/// The QP step rule of one [`QpKind`] (module docs).
#[derive(Debug)]
pub struct QpRule {
    kind: QpKind,
    settings: QpSettings,
    /// qp / qp-soft: one engine. hqp: one per task level, then the relaxed couplings.
    engines: Vec<Engine>,
    /// Row capacity of each task level (hqp pads its levels to these).
    level_caps: Vec<usize>,
    n: usize,
    ones: Vec<f64>,
    rhs_c: Vec<f64>,
    error: Vec<f64>,
    /// hqp: the padded rows and right-hand sides of the current level.
    rows: Vec<f64>,
    rhs: Vec<f64>,
    achieved_c: Vec<f64>,
    /// The adaptive damping, the trust box and the remembered iterate.
    lm: Damping,
    /// The second-order step, for models with a position task and one level.
    newton: Option<Newton>,
    /// μ of the step being computed.
    mu_now: f64,
    trial: Vec<f64>,
    /// The box of the step: the loop's (joint and velocity limits) within the trust
    /// region.
    lo: Vec<f64>,
    hi: Vec<f64>,
    /// The last error of the QP, if the last step failed.
    last_error: Option<QpError>,
    /// Steps computed in this solve.
    steps: usize,
    /// Whether the last step was a closed-form single-level step (`QpPath::Exact`).
    last_exact: bool,
    /// A chord step may follow (module docs, "Chord steps").
    chord: bool,
}

/// The error scaling takes the damping down to μ times this at most (at μ₀ = 1e-4, 1e-10,
/// where ‖e‖ is at the 1e-5 m task tolerance).
const MIN_DAMPING_SCALE: f64 = 1e-6;

/// A chord step needs the task error to have shrunk at least this much (as a norm)
/// over the step before it: the linear model was good there.
const CHORD_CONTRACTION: f64 = 0.1;

/// A Gauss-Newton step shorter than this (rad or m) means a stationary point.
const STATIONARY: f64 = 1e-9;
/// A trust box smaller than this (rad or m) has collapsed.
const MIN_RADIUS: f64 = 1e-9;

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
    /// The rule of `kind` for `model`.
    ///
    /// # Errors
    /// Invalid settings, or a model with several task levels for `qp` / `qp-soft` (use
    /// `hqp` or `priority`).
    pub fn new(kind: QpKind, model: &Model, settings: QpSettings) -> Result<Self, ModelError> {
        settings.validate()?;
        let levels = model.levels();
        if levels > 1 && kind != QpKind::Hqp {
            return Err(ModelError::Unsupported {
                solver: kind.as_str(),
                message: format!(
                    "the model has {levels} priority levels; `{}` solves one level (use `hqp` or `priority`)",
                    kind.as_str()
                ),
            });
        }
        let n = model.dof();
        let p = model.constraints().len();
        let chain = model.chain();
        let mut level_caps = vec![0; levels.max(1)];
        for t in model.tasks() {
            if let Some(c) = level_caps.get_mut(t.priority().saturating_sub(1)) {
                *c += t.max_rows(chain);
            }
        }
        let m: usize = level_caps.iter().sum();
        let pattern = model.coupling_pattern();
        let layout = |dense_soft: Vec<bool>, sparse_soft: bool| Layout {
            n,
            dense_soft,
            p,
            sparse_soft,
            pattern: pattern.to_vec(),
        };
        let options = settings.options.clone();
        let engines = match kind {
            QpKind::Qp => vec![Engine::new(layout(vec![true; m], false), options)],
            QpKind::QpSoft => vec![Engine::new(layout(vec![true; m], true), options)],
            QpKind::Hqp => {
                let mut v = Vec::with_capacity(levels + 1);
                let mut above = 0;
                for &cap in &level_caps {
                    let mut soft = vec![false; above];
                    soft.extend(std::iter::repeat_n(true, cap));
                    v.push(Engine::new(layout(soft, false), options.clone()));
                    above += cap;
                }
                v.push(Engine::new(layout(Vec::new(), true), options));
                v
            }
        };
        let mut lm = Damping::new(settings.damping, n, m, p, levels.max(1));
        if kind == QpKind::QpSoft {
            lm.set_manifold(settings.soft_tolerance);
        }
        let newton = if levels <= 1 {
            Newton::new(model)
        } else {
            None
        };
        lm.set_may_switch(newton.is_some());
        Ok(Self {
            kind,
            engines,
            level_caps,
            n,
            ones: vec![1.0; m.max(1)],
            rhs_c: vec![0.0; p],
            error: vec![0.0; m],
            rows: vec![0.0; m * n],
            rhs: vec![0.0; m],
            achieved_c: vec![0.0; p],
            lm,
            newton,
            mu_now: settings.damping,
            trial: vec![0.0; n],
            lo: vec![0.0; n],
            hi: vec![0.0; n],
            settings,
            last_error: None,
            steps: 0,
            last_exact: false,
            chord: false,
        })
    }

    /// The formulation.
    pub fn kind(&self) -> QpKind {
        self.kind
    }

    /// The settings.
    pub fn settings(&self) -> &QpSettings {
        &self.settings
    }

    /// Counters of the Clarabel solves, summed over the levels.
    pub fn stats(&self) -> QpStats {
        let mut s = QpStats::default();
        for e in &self.engines {
            let t = e.stats();
            s.solves += t.solves;
            s.solver_builds += t.solver_builds;
            s.in_place_updates += t.in_place_updates;
            s.almost_solved += t.almost_solved;
            s.total_iterations += t.total_iterations;
            s.last_iterations = s.last_iterations.max(t.last_iterations);
        }
        s
    }

    /// How often each path (closed form, polished Clarabel, interior-point Clarabel) gave
    /// a level's step, summed over the levels.
    pub fn paths(&self) -> PathCounts {
        let mut c = PathCounts::default();
        for e in &self.engines {
            let t = e.counts();
            c.exact += t.exact;
            c.active_set += t.active_set;
            c.polished += t.polished;
            c.interior += t.interior;
            c.chord += t.chord;
        }
        c
    }

    /// Steps the damping control rejected (each cost one iteration, never a step back).
    pub fn rejections(&self) -> u64 {
        self.lm.rejections()
    }

    /// The error of the last step's QP, when it failed.
    pub fn last_error(&self) -> Option<&QpError> {
        self.last_error.as_ref()
    }

    /// The task error, scaled down to [`MAX_ERROR`] when larger.
    fn scaled_error(&mut self, e: &[f64]) {
        let big = inf_norm(e);
        let s = if big > MAX_ERROR {
            MAX_ERROR / big
        } else {
            1.0
        };
        for (d, v) in self.error.iter_mut().zip(e) {
            *d = v * s;
        }
    }

    fn status(&mut self, model: &Model, e: QpError) -> Status {
        let status = match &e {
            QpError::Infeasible {
                equality_rows,
                lower_bound_vars,
                upper_bound_vars,
            } => {
                let names = model.constraints().names();
                let joint = |i: &usize| model.chain().variable_joint(*i).name.clone();
                Status::Infeasible(Infeasibility {
                    equalities: equality_rows
                        .iter()
                        .filter_map(|&k| names.get(k).cloned())
                        .collect(),
                    lower_bounds: lower_bound_vars.iter().map(joint).collect(),
                    upper_bounds: upper_bound_vars.iter().map(joint).collect(),
                })
            }
            other => Status::Failed {
                solver: "clarabel".into(),
                reason: other.to_string(),
            },
        };
        self.last_error = Some(e);
        status
    }

    /// qp and qp-soft: one level.
    fn single(&mut self, input: &StepInput<'_>, dtheta: &mut [f64]) -> Result<(), QpError> {
        self.one_level(input, dtheta, false).map(|_| ())
    }

    /// The one-level QP at `input` into `dtheta`: solved, or with `chord` the chord step
    /// from the kept factor (`Ok(false)` when that declines, `dtheta` untouched).
    fn one_level(
        &mut self,
        input: &StepInput<'_>,
        dtheta: &mut [f64],
        chord: bool,
    ) -> Result<bool, QpError> {
        let r = input.rows.rows();
        self.scaled_error(input.error);
        let data = LiftedData {
            dense: input.rows,
            dense_rhs: &self.error[..r],
            dense_weight: &self.ones,
            sparse: input.crows,
            sparse_rhs: &self.rhs_c,
            sparse_weight: self.settings.coupling_weight,
            lower: &self.lo,
            upper: &self.hi,
            damping: self.mu_now,
        };
        let engine = &mut self.engines[0];
        if chord {
            if !engine.chord(&data) {
                return Ok(false);
            }
        } else {
            let path = engine.solve(&data, self.settings.exact_first)?;
            self.last_exact = path == QpPath::Exact;
        }
        dtheta.copy_from_slice(engine.d());
        Ok(true)
    }

    /// hqp: the levels in turn (module docs).
    fn lexicographic(&mut self, input: &StepInput<'_>, dtheta: &mut [f64]) -> Result<(), QpError> {
        let n = self.n;
        let crows = input.crows;
        self.achieved_c.copy_from_slice(&self.rhs_c);
        self.scaled_error(input.error);
        dtheta.fill(0.0);
        let mut relaxed = false;
        let mut above = 0; // padded rows of the levels above
        let mut level = 0;
        let levels = input.levels.len().min(self.level_caps.len());
        while level < levels {
            let cap = self.level_caps[level];
            let range = input.levels[level].clone();
            let total = above + cap;
            // A single level that fills its capacity is solved on the input's rows (no
            // copy, and nothing achieved to record for a level below).
            let direct = level + 1 == levels
                && above == 0
                && range.len() == cap
                && range.end <= input.rows.rows().min(self.error.len());
            let (dense, dense_rhs) = if direct {
                (input.rows.range(range.clone()), &self.error[range.clone()])
            } else {
                // Rows of this level, padded to its capacity; right-hand side = its error.
                for t in 0..cap {
                    let at = (above + t) * n;
                    let src = range.start + t;
                    if src < range.end {
                        self.rows[at..at + n].copy_from_slice(input.rows.row(src));
                        self.rhs[above + t] = self.error[src];
                    } else {
                        self.rows[at..at + n].fill(0.0);
                        self.rhs[above + t] = 0.0;
                    }
                }
                let Some(dense) = Rows::new(&self.rows, total, n) else {
                    return Err(QpError::Solver("internal buffer sizes".into()));
                };
                (dense, &self.rhs[..total])
            };
            let data = LiftedData {
                dense,
                dense_rhs,
                dense_weight: &self.ones,
                sparse: crows,
                sparse_rhs: &self.achieved_c,
                sparse_weight: 1.0,
                lower: &self.lo,
                upper: &self.hi,
                damping: self.mu_now,
            };
            match self.engines[level].solve(&data, self.settings.exact_first) {
                // (one level solved directly is `qp`'s step: a chord may follow it)
                Ok(path) => self.last_exact = direct && !relaxed && path == QpPath::Exact,
                Err(QpError::Infeasible { .. }) if !relaxed && crows.rows() > 0 => {
                    // The couplings cannot hold within the box: their least-squares best
                    // becomes the first level, and the task levels start again.
                    relaxed = true;
                    self.relax(crows)?;
                    above = 0;
                    level = 0;
                    continue;
                }
                Err(e) => return Err(e),
            }
            let d = self.engines[level].d();
            dtheta.copy_from_slice(d);
            if direct {
                break;
            }
            // What this level achieved becomes an equality for the levels below.
            for t in 0..cap {
                let at = (above + t) * n;
                self.rhs[above + t] = jointly_core::solver::linalg::dot(&self.rows[at..at + n], d);
            }
            above = total;
            level += 1;
        }
        Ok(())
    }

    /// The couplings' least-squares best within the box, as the right-hand side the task
    /// levels keep.
    fn relax(&mut self, crows: Rows<'_>) -> Result<(), QpError> {
        let Some(engine) = self.engines.last_mut() else {
            return Err(QpError::Solver("no relaxation level".into()));
        };
        let Some(empty) = Rows::new(&[], 0, self.n) else {
            return Err(QpError::Solver("internal buffer sizes".into()));
        };
        let data = LiftedData {
            dense: empty,
            dense_rhs: &[],
            dense_weight: &self.ones,
            sparse: crows,
            sparse_rhs: &self.rhs_c,
            sparse_weight: 1.0,
            lower: &self.lo,
            upper: &self.hi,
            damping: self.mu_now,
        };
        engine.solve(&data, self.settings.exact_first)?;
        let d = engine.d();
        for k in 0..crows.rows() {
            self.achieved_c[k] = crows.dot_row(k, d);
        }
        Ok(())
    }

    /// The second-order term at the evaluated workspace (the remembered iterate).
    fn second_order(&mut self, model: &Model, ws: &Workspace) {
        if let Some(newton) = self.newton.as_mut() {
            newton.second_order(model, ws);
            self.lm.w_prev.copy_from_slice(newton.w());
            self.lm.w_known = true;
        }
    }

    /// The step from the remembered iterate with the current damping and trust box, into
    /// `d`: from the snapshot when it is full, else from `ws` (the workspace the iterate
    /// was just remembered from; `None` where it has moved on since).
    fn step_from_remembered(
        &mut self,
        ws: Option<&Workspace>,
        d: &mut [f64],
    ) -> Result<(), QpError> {
        // (the snapshot is moved out while the step reads it: a pointer, no copy, no
        // allocation)
        let snapshot = self.lm.snapshot.take();
        let input = snapshot
            .as_deref()
            .and_then(Snapshot::input)
            .or_else(|| ws.and_then(StepInput::of));
        let out = match input {
            Some(input) => self.step_at(&input, d),
            None => Err(QpError::Solver("internal buffer sizes".into())),
        };
        self.lm.snapshot = snapshot;
        let second = out.as_ref().is_ok_and(|s| *s);
        self.lm.second_prev = second;
        self.lm.step_norm = inf_norm(d);
        out.map(|_| ())
    }

    /// The step's box: the loop's, within the trust box of `self.lm`.
    fn set_box(&mut self, input: &StepInput<'_>) {
        // The box always leaves room to restore the couplings.
        let c_max = inf_norm(input.residuals);
        let r = self.lm.radius.max(10.0 * c_max);
        // lo.max(−r).min(lo.max(0)) and hi.min(r).max(hi.min(0)) by comparisons (r is
        // never NaN; a NaN bound gives what `f64::max` / `min` give).
        let (max, min) = (
            |a: f64, b: f64| if a > b { a } else { b },
            |a: f64, b: f64| if a < b { a } else { b },
        );
        let boxes = self.lo.iter_mut().zip(self.hi.iter_mut());
        for ((l, h), (&lo, &hi)) in boxes.zip(input.lower.iter().zip(input.upper)) {
            *l = min(max(lo, -r), max(lo, 0.0));
            *h = max(min(hi, r), min(hi, 0.0));
        }
    }

    /// One step at `input` with the damping and box of `self.lm`; `Ok(true)` when it is
    /// second order.
    fn step_at(&mut self, input: &StepInput<'_>, d: &mut [f64]) -> Result<bool, QpError> {
        self.last_exact = false;
        for (r, c) in self.rhs_c.iter_mut().zip(input.residuals) {
            *r = -c;
        }
        // Error-scaled damping (module docs): μ · min(1, ‖e‖² / μ₀), which is min(μ₀, ‖e‖²)
        // before the damping adapts.
        let e2 = 2.0 * Damping::merit(input.error);
        let ratio = e2 / self.settings.damping;
        // (a NaN error keeps μ: the step's own checks reject it)
        let scale = if ratio < 1.0 {
            ratio.max(MIN_DAMPING_SCALE)
        } else {
            1.0
        };
        self.mu_now = self.lm.mu * scale;
        if self.lm.radius < MIN_RADIUS {
            // The trust box has collapsed: no step of a nanoradian improves the merit, the
            // iterate is a local optimum as far as the model can tell. A zero step ends the
            // solve (the loop's vanishing step: `Unreachable`).
            d.fill(0.0);
            return Ok(false);
        }
        self.set_box(input);
        let soft = (self.kind == QpKind::QpSoft).then_some(self.settings.coupling_weight);
        if self.lm.newton
            && self.lm.w_known
            && let Some(newton) = self.newton.as_mut()
            && newton.step(
                &NewtonInput {
                    rows: input.rows,
                    error: input.error,
                    crows: input.crows,
                    residuals: input.residuals,
                },
                &self.lo,
                &self.hi,
                soft,
                self.lm.mu,
                self.lm.escape(),
                d,
            )
        {
            return Ok(true);
        }
        match self.kind {
            QpKind::Qp | QpKind::QpSoft => self.single(input, d)?,
            QpKind::Hqp => self.lexicographic(input, d)?,
        }
        Ok(false)
    }
}

/// A `qp` solver for `model`.
///
/// # Errors
/// As [`QpRule::new`] and [`IkSolver::with_rule`].
pub fn qp_solver(
    model: impl Into<Arc<Model>>,
    rule: QpSettings,
    settings: Settings,
) -> Result<QpIk, ModelError> {
    qp_solver_of(QpKind::Qp, model, rule, settings)
}

/// A solver of the formulation `kind` for `model`.
///
/// # Errors
/// As [`QpRule::new`] and [`IkSolver::with_rule`].
pub fn qp_solver_of(
    kind: QpKind,
    model: impl Into<Arc<Model>>,
    rule: QpSettings,
    settings: Settings,
) -> Result<QpIk, ModelError> {
    let model = model.into();
    let rule = QpRule::new(kind, &model, rule)?;
    IkSolver::with_rule(model, rule, settings)
}

impl StepRule for QpRule {
    fn name(&self) -> &'static str {
        self.kind.as_str()
    }

    fn constraint_tolerance(&self) -> Option<f64> {
        Some(match self.kind {
            QpKind::QpSoft => self.settings.soft_tolerance,
            _ => self.settings.constraint_tolerance,
        })
    }

    fn reset(&mut self) {
        self.lm.reset();
        self.steps = 0;
        self.chord = false;
    }

    fn may_chord(&self) -> bool {
        self.chord
    }

    fn chord(&mut self, ws: &Workspace, dtheta: &mut [f64]) -> bool {
        if !std::mem::take(&mut self.chord) {
            return false;
        }
        let phi = Damping::merit(ws.task_error());
        // (a NaN merit declines too)
        let contracted = phi <= CHORD_CONTRACTION * CHORD_CONTRACTION * self.lm.phi_prev();
        if !contracted {
            return false;
        }
        let Some(input) = StepInput::of(ws) else {
            return false;
        };
        for (r, c) in self.rhs_c.iter_mut().zip(input.residuals) {
            *r = -c;
        }
        self.set_box(&input);
        if !matches!(self.one_level(&input, dtheta, true), Ok(true)) {
            return false;
        }
        // (the next step is judged from its own start, not over the chord step)
        self.lm.forget();
        self.lm.step_norm = inf_norm(dtheta);
        true
    }

    /// The QP keeps every step within the loop's box, which then also holds the step cap
    /// `max_step` (a box trust region, instead of the whole step scaled down).
    fn plans_within_bounds(&self) -> bool {
        true
    }

    /// The hard formulations (`qp`, `hqp`) after each step; `qp-soft` only
    /// an iterate beyond the holding band (10 × its tolerance): the give of
    /// its weighted couplings (~1e-6 rad) is left to the weight, the residual
    /// a long step's linearisation leaves (~1e-2 rad at the 0.5 rad cap) is
    /// not. Without it, far from the goal no `qp-soft` iterate held the
    /// couplings and the seed came back as the best one.
    fn restoration(&self) -> Restoration {
        match self.kind {
            QpKind::QpSoft => Restoration::BeyondBand,
            _ => Restoration::AfterEachStep,
        }
    }

    fn compute(
        &mut self,
        model: &Model,
        ws: &Workspace,
        q: &[f64],
        dtheta: &mut [f64],
    ) -> Result<(), Status> {
        self.chord = false;
        if self.lm.reject(ws, q) {
            // A new step from the remembered iterate, with more damping and a smaller box;
            // the loop goes there straight from this rejected point.
            let mut trial = std::mem::take(&mut self.trial);
            // (a rejection is possible only after a full snapshot: `Damping::remember`)
            let out = self.step_from_remembered(None, &mut trial);
            let from: &[f64] = self.lm.snapshot.as_deref().map_or(&[], |s| &s.q);
            for ((d, t), (a, b)) in dtheta.iter_mut().zip(&trial).zip(from.iter().zip(q)) {
                *d = a + t - b;
            }
            self.trial = trial;
            return match out {
                Ok(()) => {
                    self.last_error = None;
                    Ok(())
                }
                Err(e) => {
                    dtheta.fill(0.0);
                    Err(self.status(model, e))
                }
            };
        }
        self.lm.remember(ws, q);
        if self.lm.wants_second_order() {
            self.second_order(model, ws);
        }
        // The first step of a solve keeps its factor for a chord step after it.
        let first = self.steps == 0 && self.settings.chord_steps;
        self.steps += 1;
        self.engines[0].keep_next(first);
        let out = self.step_from_remembered(Some(ws), dtheta);
        self.chord = first && self.last_exact && out.is_ok();
        match out {
            Ok(()) => {
                self.last_error = None;
                // Gauss-Newton sees a stationary point with the task unmet: it cannot tell
                // a minimum from a saddle or a maximum; the second-order model can.
                if self.lm.step_norm < STATIONARY
                    && self.lm.may_switch()
                    && !self.lm.newton
                    && self.lm.phi_prev() > 0.0
                    && let Some(newton) = self.newton.as_mut()
                {
                    self.chord = false;
                    self.lm.newton = true;
                    newton.second_order(model, ws);
                    self.lm.w_prev.copy_from_slice(newton.w());
                    self.lm.w_known = true;
                    let mut trial = std::mem::take(&mut self.trial);
                    if self.step_from_remembered(Some(ws), &mut trial).is_ok()
                        && self.lm.second_prev
                    {
                        dtheta.copy_from_slice(&trial);
                    }
                    self.trial = trial;
                }
                Ok(())
            }
            Err(e) => {
                dtheta.fill(0.0);
                Err(self.status(model, e))
            }
        }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;
    use crate::damping::UNJUDGED_STEPS;
    use jointly_core::constraint::Linear;
    use jointly_core::{Frame, Joint, JointKind, MimicMode, Robot};

    fn model() -> Model {
        let o = |x: f64| Frame::from_xyz_rpy([x, 0.0, 0.0], [0.0; 3]);
        let mut r = Robot::new("r").with_link("l0");
        for i in 0..3 {
            r = r.with_link(&format!("l{}", i + 1)).with_joint(
                Joint::new(
                    &format!("j{}", i + 1),
                    JointKind::Revolute,
                    &format!("l{i}"),
                    &format!("l{}", i + 1),
                )
                .with_origin(o(0.3)),
            );
        }
        let chain = r.chain(None, "l3", MimicMode::Constraint).unwrap();
        let c = Linear::new(&chain, "j3", &[("j2", 0.5)], 0.0).unwrap();
        Model::builder(chain).constraint(c).build().unwrap()
    }

    /// The first steps of a solve remember only what their judgement reads and compute the
    /// step from the workspace; from the sixth on the snapshot is full. Both give the same
    /// step, bit for bit.
    #[test]
    fn a_step_from_the_workspace_equals_the_step_from_a_full_snapshot() {
        use jointly_core::solver::Target;
        let model = model();
        for kind in QpKind::ALL {
            let mut rule = QpRule::new(kind, &model, QpSettings::default()).unwrap();
            let mut ws = Workspace::new(&model);
            let q = [0.4, -0.3, -0.1];
            let target = Target::position([0.5, 0.4, 0.0]);
            ws.evaluate_with(&model, &q, &target, true, true).unwrap();
            ws.lower.fill(-0.5);
            ws.upper.fill(0.5);
            rule.lm.remember(&ws, &q);
            assert!(rule.lm.snapshot.as_deref().unwrap().input().is_none());
            let mut from_ws = [0.0; 3];
            rule.step_from_remembered(Some(&ws), &mut from_ws).unwrap();
            for _ in 1..=UNJUDGED_STEPS {
                rule.lm.remember(&ws, &q);
            }
            assert!(rule.lm.snapshot.as_deref().unwrap().input().is_some());
            let mut from_snapshot = [0.0; 3];
            rule.step_from_remembered(None, &mut from_snapshot).unwrap();
            assert!(from_ws.iter().any(|v| *v != 0.0), "{kind:?}: {from_ws:?}");
            assert_eq!(
                from_ws.map(f64::to_bits),
                from_snapshot.map(f64::to_bits),
                "{kind:?}"
            );
            // Without a full snapshot and without the workspace there is nothing to step
            // from: an error, not a step from stale data.
            rule.lm.reset();
            rule.lm.remember(&ws, &q);
            assert!(rule.step_from_remembered(None, &mut from_snapshot).is_err());
        }
    }

    #[test]
    fn qp_errors_become_the_statuses_they_mean() {
        let model = model();
        let mut rule = QpRule::new(QpKind::Qp, &model, QpSettings::default()).unwrap();
        let inf = QpError::Infeasible {
            equality_rows: vec![0],
            lower_bound_vars: vec![1],
            upper_bound_vars: vec![2],
        };
        match rule.status(&model, inf.clone()) {
            Status::Infeasible(i) => {
                assert_eq!(i.equalities, vec!["j3".to_string()]);
                assert_eq!(i.lower_bounds, vec!["j2".to_string()]);
                assert_eq!(i.upper_bounds, vec!["j3".to_string()]);
            }
            s => panic!("{s}"),
        }
        assert_eq!(rule.last_error(), Some(&inf));
        for e in [
            QpError::Unbounded,
            QpError::MaxIterations { iterations: 3 },
            QpError::NumericalError { iterations: 3 },
            QpError::InsufficientProgress { iterations: 3 },
            QpError::AlmostSolved {
                equality_residual: 1e-3,
            },
            QpError::Solver("setup failed".into()),
        ] {
            match rule.status(&model, e.clone()) {
                Status::Failed { solver, reason } => {
                    assert_eq!(solver, "clarabel");
                    assert_eq!(reason, e.to_string());
                }
                s => panic!("{e:?}: {s}"),
            }
        }
    }

    #[test]
    fn settings_are_validated() {
        let model = model();
        for (s, field) in [
            (QpSettings::default().with_damping(0.0), "damping"),
            (QpSettings::default().with_damping(f64::NAN), "damping"),
            (
                QpSettings::default().with_coupling_weight(-1.0),
                "coupling_weight",
            ),
            (
                QpSettings {
                    soft_tolerance: 0.0,
                    ..QpSettings::default()
                },
                "soft_tolerance",
            ),
            (
                QpSettings {
                    options: QpOptions {
                        tolerance: f64::INFINITY,
                        ..QpOptions::default()
                    },
                    ..QpSettings::default()
                },
                "tolerance",
            ),
        ] {
            let err = QpRule::new(QpKind::Qp, &model, s).unwrap_err();
            assert!(err.to_string().contains(field), "{err}");
        }
    }
}
