//! Global IK from any seed: damped Gauss-Newton (Levenberg-Marquardt) steps
//! with the constraints handled as in `priority` (constraints first, the task
//! in their null space), joint limits clamped after every step, and random
//! restarts (uniform within the limits, projected onto the constraints) when
//! an attempt stalls, until success, the restart cap or the time budget.
//!
//! * [`GlobalSolver`]: one model, one thread; reuse it. After construction
//!   [`GlobalSolver::solve_into`] allocates nothing (the report's `q` is
//!   resized only when its length differs from the model's dof).
//! * [`solve_batch`]: many targets in parallel (rayon), one solver per rayon
//!   job (`map_init`), results in input order and bit-identical to
//!   [`solve_sequential`]: target `i` draws its restarts from the RNG stream
//!   [`stream_seed`]`(settings.rng_seed, i)`, never from thread identity.
//!
//! Determinism: the sequence of iterates depends only on the seed posture,
//! the target, the settings and the RNG seed. Where it stops can depend on
//! the clock when the deadline ends the search; with
//! `deadline_us = Some(u64::MAX)` only `max_restarts` ends it and the result
//! is fully reproducible.
//!
//! The loop is [`IkSolver`] around the step rule [`Levenberg`]; one attempt is
//! one `IkSolver::solve_into` with `attempt_iterations` and
//! `restart_stall_iterations` as its caps.

use std::sync::Arc;
use std::time::{Duration, Instant};

use rayon::prelude::*;

use super::Solver;
use super::driver::{IkSolver, StepRule};
use super::report::{Report, Status};
use super::settings::Settings;
use super::target::Target;
use super::workspace::Workspace;
use crate::chain::KinematicState;
use crate::error::{Error, Result, check_vector};
use crate::joint::Limits;
use crate::model::{Model, TaskKind};
pub use crate::rng::{SplitMix64, stream_seed};

/// Time budget of one global solve when [`Settings::deadline_us`] is `None`.
pub const DEFAULT_GLOBAL_DEADLINE_US: u64 = 5_000;

/// The sampling interval of a joint: its limits; [−π, π] when unlimited;
/// a 2π-wide interval from the finite bound when only one is finite.
fn sample_interval(l: &Limits) -> (f64, f64) {
    use std::f64::consts::PI;
    match (l.lower.is_finite(), l.upper.is_finite()) {
        (true, true) => (l.lower, l.upper),
        (true, false) => (l.lower, l.lower + 2.0 * PI),
        (false, true) => (l.upper - 2.0 * PI, l.upper),
        (false, false) => (-PI, PI),
    }
}

/// Uniform q within the limits (see [`Settings`] docs of the global solver:
/// unlimited joints in [−π, π]), written into `q`.
pub fn sample_within_limits(limits: &[Limits], rng: &mut SplitMix64, q: &mut [f64]) {
    for (v, l) in q.iter_mut().zip(limits) {
        let (lo, hi) = sample_interval(l);
        *v = rng.range(lo, hi);
    }
}

/// The middle of each joint's range (0 for unlimited joints), projected onto
/// the constraints when possible. The default seed of `jointly bench`.
pub fn mid_range(model: &Model) -> Vec<f64> {
    let mut q: Vec<f64> = model
        .chain
        .limits()
        .iter()
        .map(|l| {
            if l.is_bounded() {
                0.5 * (l.lower + l.upper)
            } else {
                0.0
            }
        })
        .collect();
    let mut projected = q.clone();
    if model
        .constraints
        .project(&model.chain, &mut projected, 1e-12)
        .is_ok()
    {
        q = projected;
    }
    q
}

/// `n` random reachable targets: q uniform within the limits, projected onto
/// the constraints and clamped (retried until both hold), then FK. `task`
/// chooses full pose or position targets. Deterministic in `seed`.
/// Allocates; not for hot paths.
///
/// # Errors
/// Never for a valid model; a model whose constraints cannot be met within
/// the limits after 1000 draws per target gives `BadConstraint`.
pub fn random_reachable_targets(
    model: &Model,
    n: usize,
    task: TaskKind,
    seed: u64,
) -> Result<Vec<Target>> {
    let mut rng = SplitMix64::new(seed);
    let mut projector = Projector::new(model);
    let mut q = vec![0.0; model.dof()];
    let mut out = Vec::with_capacity(n);
    for _ in 0..n {
        let mut ok = false;
        for _ in 0..1000 {
            sample_within_limits(model.chain.limits(), &mut rng, &mut q);
            if projector.project(model, &mut q) {
                ok = true;
                break;
            }
        }
        if !ok {
            return Err(Error::BadConstraint {
                joint: model.constraints.names().join(", "),
                message: "no random posture meets the constraints within the limits".into(),
            });
        }
        let f = model.chain.fk(&q)?;
        out.push(match task {
            TaskKind::Pose => Target::frame(&f),
            TaskKind::Position => Target::position(f.translation.into()),
        });
    }
    Ok(out)
}

/// Newton projection of q onto c(q) = 0 over the dependent joints
/// (allocation-free after construction), then clamping into the limits.
#[derive(Debug, Clone)]
struct Projector {
    state: KinematicState,
    res: Vec<f64>,
    rows: Vec<f64>,
    block: Vec<f64>,
    rhs: Vec<f64>,
    deps: Vec<usize>,
}

impl Projector {
    fn new(model: &Model) -> Self {
        let p = model.constraints.len();
        Self {
            state: model.chain.state(),
            res: vec![0.0; p],
            rows: vec![0.0; p * model.dof()],
            block: vec![0.0; p * p],
            rhs: vec![0.0; p],
            deps: model.constraints.iter().map(|c| c.dependent()).collect(),
        }
    }

    /// Projects and clamps; true when |c| < 1e-12 and q within the limits.
    fn project(&mut self, model: &Model, q: &mut [f64]) -> bool {
        let limits = model.chain.limits();
        let p = self.res.len();
        if p > 0 {
            let n = model.dof();
            let mut met = false;
            for _ in 0..30 {
                if model.chain.update(&mut self.state, q).is_err() {
                    return false;
                }
                model.constraints.jacobian_into(
                    &model.chain,
                    &self.state,
                    &mut self.res,
                    &mut self.rows,
                );
                if self.res.iter().all(|r| r.abs() < 1e-12) {
                    met = true;
                    break;
                }
                for i in 0..p {
                    for (j, &d) in self.deps.iter().enumerate() {
                        self.block[i * p + j] = self.rows[i * n + d];
                    }
                    self.rhs[i] = self.res[i];
                }
                if !solve_dense(&mut self.block, &mut self.rhs, p) {
                    return false;
                }
                for (&d, s) in self.deps.iter().zip(&self.rhs) {
                    q[d] -= s;
                }
                if q.iter().any(|v| !v.is_finite()) {
                    return false;
                }
            }
            if !met {
                return false;
            }
        }
        let mut inside = true;
        for (v, l) in q.iter_mut().zip(limits) {
            if !l.contains(*v) {
                inside = false;
                *v = l.clamp(*v);
            }
        }
        inside
    }
}

/// Gaussian elimination with partial pivoting on the row-major p × p `a`;
/// the solution replaces `b`. False when singular.
fn solve_dense(a: &mut [f64], b: &mut [f64], p: usize) -> bool {
    for k in 0..p {
        let mut piv = k;
        for i in k + 1..p {
            if a[i * p + k].abs() > a[piv * p + k].abs() {
                piv = i;
            }
        }
        if a[piv * p + k].abs() < 1e-14 {
            return false;
        }
        if piv != k {
            for j in 0..p {
                a.swap(k * p + j, piv * p + j);
            }
            b.swap(k, piv);
        }
        let d = a[k * p + k];
        for i in k + 1..p {
            let f = a[i * p + k] / d;
            if f != 0.0 {
                for j in k..p {
                    a[i * p + j] -= f * a[k * p + j];
                }
                b[i] -= f * b[k];
            }
        }
    }
    for k in (0..p).rev() {
        let mut s = b[k];
        for j in k + 1..p {
            s -= a[k * p + j] * b[j];
        }
        b[k] = s / a[k * p + k];
    }
    true
}

/// In-place Cholesky of the row-major r × r SPD `a`, then `b ← a⁻¹ b`.
/// False when not positive definite.
fn cholesky_solve(a: &mut [f64], b: &mut [f64], r: usize) -> bool {
    if !cholesky_factor(a, r) {
        return false;
    }
    cholesky_apply(a, b, r);
    true
}

#[inline]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// The step rule of the global solver: Levenberg-Marquardt on the task in
/// the null space of the constraints.
///
/// * constraints (p > 0), as `priority`: dθ₁ = Cᵀ(CCᵀ)⁻¹(−c), projected task
///   rows Ĵ = J(I − C⁺C), remaining error ê = e − J dθ₁;
/// * task: dθ = dθ₁ + Ĵᵀ(ĴĴᵀ + λI)⁻¹ê with λ = `lm_error_damping`·½‖e‖² +
///   `lm_damping` (Sugihara's error-scaled damping: Gauss-Newton near the
///   solution, gradient-like far away).
///
/// Both systems are r × r or p × p Cholesky solves (r ≤ 6), no
/// eigen-decomposition.
#[derive(Debug, Clone)]
pub struct Levenberg {
    gram: [f64; 36],
    y: [f64; 6],
    cgram: Vec<f64>,
    cy: Vec<f64>,
    dq: Vec<f64>,
    projected: Vec<f64>,
}

impl Levenberg {
    /// Buffers for `model`.
    pub fn new(model: &Model) -> Self {
        let n = model.dof();
        let p = model.constraints.len();
        Self {
            gram: [0.0; 36],
            y: [0.0; 6],
            cgram: vec![0.0; p * p],
            cy: vec![0.0; p],
            dq: vec![0.0; n],
            projected: vec![0.0; 6 * n],
        }
    }

    /// Factors CCᵀ (+ a relative 1e-12 ridge) into `cgram`; false if singular.
    fn factor_constraints(&mut self, c: &[f64], p: usize, n: usize) -> bool {
        for i in 0..p {
            for j in 0..=i {
                let d = dot(&c[i * n..(i + 1) * n], &c[j * n..(j + 1) * n]);
                self.cgram[i * p + j] = d;
                self.cgram[j * p + i] = d;
            }
        }
        for i in 0..p {
            self.cgram[i * p + i] *= 1.0 + 1e-12;
            self.cgram[i * p + i] += 1e-300;
        }
        cholesky_factor(&mut self.cgram, p)
    }
}

fn cholesky_factor(a: &mut [f64], r: usize) -> bool {
    for j in 0..r {
        let mut d = a[j * r + j];
        for k in 0..j {
            d -= a[j * r + k] * a[j * r + k];
        }
        if d <= 0.0 || !d.is_finite() {
            return false;
        }
        let d = d.sqrt();
        a[j * r + j] = d;
        for i in j + 1..r {
            let mut s = a[i * r + j];
            for k in 0..j {
                s -= a[i * r + k] * a[j * r + k];
            }
            a[i * r + j] = s / d;
        }
    }
    true
}

/// `b ← (LLᵀ)⁻¹ b` with the factor from [`cholesky_factor`].
fn cholesky_apply(l: &[f64], b: &mut [f64], r: usize) {
    for i in 0..r {
        let mut s = b[i];
        for k in 0..i {
            s -= l[i * r + k] * b[k];
        }
        b[i] = s / l[i * r + i];
    }
    for i in (0..r).rev() {
        let mut s = b[i];
        for k in i + 1..r {
            s -= l[k * r + i] * b[k];
        }
        b[i] = s / l[i * r + i];
    }
}

impl StepRule for Levenberg {
    fn name(&self) -> &'static str {
        "global"
    }

    fn constraint_tolerance(&self, settings: &Settings) -> Option<f64> {
        Some(settings.constraint_tolerance)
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
        let e = &ws.task_error[..r];
        let mut rhs = [0.0; 6];
        rhs[..r].copy_from_slice(e);
        let energy = 0.5 * dot(e, e);
        let lambda = settings.lm_error_damping * energy + settings.lm_damping;
        let constrained = p > 0 && {
            let c = &ws.constraint_rows[..p * n];
            self.factor_constraints(c, p, n)
        };
        let rows: &[f64] = if constrained {
            let c = &ws.constraint_rows[..p * n];
            let a = &ws.task[..r * n];
            // dθ₁ = Cᵀ (CCᵀ)⁻¹ (−c)
            for (y, res) in self.cy.iter_mut().zip(&ws.residuals) {
                *y = -res;
            }
            cholesky_apply(&self.cgram, &mut self.cy, p);
            self.dq.fill(0.0);
            for (j, y) in self.cy.iter().enumerate() {
                for (d, x) in self.dq.iter_mut().zip(&c[j * n..(j + 1) * n]) {
                    *d += x * y;
                }
            }
            for i in 0..r {
                let row = &a[i * n..(i + 1) * n];
                for (j, y) in self.cy.iter_mut().enumerate() {
                    *y = dot(&c[j * n..(j + 1) * n], row);
                }
                cholesky_apply(&self.cgram, &mut self.cy, p);
                let out = &mut self.projected[i * n..(i + 1) * n];
                out.copy_from_slice(row);
                for (j, y) in self.cy.iter().enumerate() {
                    for (o, x) in out.iter_mut().zip(&c[j * n..(j + 1) * n]) {
                        *o -= x * y;
                    }
                }
                rhs[i] -= dot(row, &self.dq);
            }
            &self.projected[..r * n]
        } else {
            self.dq.fill(0.0);
            &ws.task[..r * n]
        };
        // (ĴĴᵀ + λI) y = ê ; dθ = Ĵᵀ y + dθ₁
        let g = &mut self.gram[..r * r];
        for i in 0..r {
            let ri = &rows[i * n..(i + 1) * n];
            for j in 0..=i {
                let d = dot(ri, &rows[j * n..(j + 1) * n]);
                g[i * r + j] = d;
                g[j * r + i] = d;
            }
            g[i * r + i] += lambda;
        }
        self.y[..r].copy_from_slice(&rhs[..r]);
        if !cholesky_solve(g, &mut self.y[..r], r) {
            dtheta.fill(0.0);
            return Ok(());
        }
        dtheta.copy_from_slice(&self.dq);
        for (i, y) in self.y[..r].iter().enumerate() {
            for (d, x) in dtheta.iter_mut().zip(&rows[i * n..(i + 1) * n]) {
                *d += x * y;
            }
        }
        Ok(())
    }
}

/// The outcome of one global solve.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct GlobalReport {
    /// `Converged`, or `Unreachable` when the budget or the restart cap ran
    /// out (q is then the best iterate found).
    pub status: Status,
    /// True when converged: task within tolerance and |c| < tolerance.
    pub success: bool,
    /// The answer (within the joint limits).
    pub q: Vec<f64>,
    /// Iterations over all attempts.
    pub iterations: usize,
    /// Random restarts used (0: solved from the seed).
    pub restarts: usize,
    /// Position error at q (m).
    pub position_error: f64,
    /// Orientation error at q (rad; 0 for position targets).
    pub orientation_error: f64,
    /// Largest |constraint residual| at q.
    pub constraint_error: f64,
    /// Wall-clock time of this solve.
    pub time: Duration,
}

/// Global IK solver for one model (see the module docs). Build once per
/// thread; `solve_into` allocates nothing.
///
/// # Examples
/// ```
/// use std::sync::Arc;
/// use jointly_core::{ConstraintSet, Frame, Joint, JointKind, Limits, MimicMode, Model, Robot, TaskKind};
/// use jointly_core::solver::{GlobalSolver, Settings, Target};
/// let robot = Robot::new("planar")
///     .with_link("base").with_link("l1").with_link("l2").with_link("tip")
///     .with_joint(Joint::new("j1", JointKind::Revolute, "base", "l1")
///         .with_limits(Limits::position(-3.0, 3.0)))
///     .with_joint(Joint::new("j2", JointKind::Revolute, "l1", "l2")
///         .with_origin(Frame::from_xyz_rpy([1.0, 0.0, 0.0], [0.0; 3]))
///         .with_limits(Limits::position(-3.0, 3.0)))
///     .with_joint(Joint::new("t", JointKind::Fixed, "l2", "tip")
///         .with_origin(Frame::from_xyz_rpy([1.0, 0.0, 0.0], [0.0; 3])));
/// let chain = robot.chain(None, "tip", MimicMode::Constraint)?;
/// let model = Model::new("planar", chain, ConstraintSet::empty(), TaskKind::Position, None)?;
/// let mut solver = GlobalSolver::new(Arc::new(model), Settings::default());
/// let report = solver.solve(&[0.0, 0.0], &Target::position([0.5, 1.2, 0.0]), 1)?;
/// assert!(report.success);
/// assert!(report.position_error < 1e-5);
/// # Ok::<(), jointly_core::Error>(())
/// ```
#[derive(Debug, Clone)]
pub struct GlobalSolver {
    /// The model, borrowed per solve (cloning the Arc per solve would write
    /// its shared reference count from every thread).
    model: Arc<Model>,
    inner: IkSolver<Levenberg>,
    settings: Settings,
    projector: Projector,
    attempt: Report,
    q: Vec<f64>,
    best_q: Vec<f64>,
}

impl GlobalSolver {
    /// A solver for `model` (allocates its buffers once).
    pub fn new(model: impl Into<Arc<Model>>, settings: Settings) -> Self {
        let model = model.into();
        let n = model.dof();
        let rule = Levenberg::new(&model);
        Self {
            projector: Projector::new(&model),
            attempt: Report::for_model(&model),
            q: vec![0.0; n],
            best_q: vec![0.0; n],
            inner: IkSolver::with_rule(Arc::clone(&model), rule, settings),
            model,
            settings,
        }
    }

    /// The model.
    pub fn model(&self) -> &Model {
        self.inner.model()
    }

    /// The settings.
    pub fn settings(&self) -> &Settings {
        &self.settings
    }

    /// Replaces the settings.
    pub fn set_settings(&mut self, settings: Settings) {
        self.settings = settings;
    }

    /// Solves `target` from `seed` (clamped into the limits first), drawing
    /// restarts from `SplitMix64::new(rng_seed)`; the outcome goes into
    /// `report` (reused: no allocation once its `q` has the model's length).
    ///
    /// # Errors
    /// A seed of the wrong length or non-finite, or a non-finite target.
    pub fn solve_into(
        &mut self,
        seed: &[f64],
        target: &Target,
        rng_seed: u64,
        report: &mut GlobalReport,
    ) -> Result<()> {
        let start = Instant::now();
        self.settings.validate()?;
        let n = self.q.len();
        check_vector("seed", seed, n)?;
        let model = &*self.model;
        let limits = model.chain.limits();
        let budget = self
            .settings
            .deadline_us
            .unwrap_or(DEFAULT_GLOBAL_DEADLINE_US);
        let mut rng = SplitMix64::new(rng_seed);
        for ((q, s), l) in self.q.iter_mut().zip(seed).zip(limits) {
            *q = l.clamp(*s);
        }
        let base = self
            .settings
            .with_max_iterations(self.settings.attempt_iterations)
            .with_stall_iterations(self.settings.restart_stall_iterations);
        let mut best = f64::INFINITY;
        let mut iterations = 0;
        let mut restarts = 0;
        let mut success = false;
        loop {
            let used = u64::try_from(start.elapsed().as_micros()).unwrap_or(u64::MAX);
            let remaining = budget.saturating_sub(used);
            self.inner
                .set_settings(base.with_deadline_us(Some(remaining)));
            self.inner
                .solve_into(&mut self.q, target, &mut self.attempt)?;
            iterations += self.attempt.iterations;
            if self.attempt.status.is_converged() {
                success = true;
                break;
            }
            let merit = self.attempt.position_error / self.settings.task_tolerance
                + self.attempt.orientation_error / self.settings.orientation_tolerance
                + self.attempt.constraint_errors.max_abs() / self.settings.constraint_tolerance;
            if merit < best {
                best = merit;
                self.best_q.copy_from_slice(&self.q);
            }
            if restarts >= self.settings.max_restarts
                || start.elapsed().as_micros() >= u128::from(budget)
            {
                self.q.copy_from_slice(&self.best_q);
                break;
            }
            restarts += 1;
            sample_within_limits(limits, &mut rng, &mut self.q);
            self.projector.project(model, &mut self.q);
        }
        if !success {
            // errors at the best attempt's answer (one FK)
            let ws = self.inner.evaluate_errors(&self.q, target)?;
            self.attempt.position_error = ws.position_error;
            self.attempt.orientation_error = ws.orientation_error;
            self.attempt.constraint_errors.set(&ws.residuals);
        }
        if report.q.len() != n {
            report.q = vec![0.0; n];
        }
        report.q.copy_from_slice(&self.q);
        report.status = if success {
            Status::Converged
        } else {
            Status::Unreachable
        };
        report.success = success;
        report.iterations = iterations;
        report.restarts = restarts;
        report.position_error = self.attempt.position_error;
        report.orientation_error = self.attempt.orientation_error;
        report.constraint_error = self.attempt.constraint_errors.max_abs();
        report.time = start.elapsed();
        Ok(())
    }

    /// [`GlobalSolver::solve_into`] returning a new report.
    ///
    /// # Errors
    /// As [`GlobalSolver::solve_into`].
    pub fn solve(&mut self, seed: &[f64], target: &Target, rng_seed: u64) -> Result<GlobalReport> {
        let mut report = GlobalReport::default();
        self.solve_into(seed, target, rng_seed, &mut report)?;
        Ok(report)
    }
}

/// Where each target of a batch starts.
#[derive(Debug, Clone, Copy)]
pub enum Seeds<'a> {
    /// The model's home posture.
    Home,
    /// The middle of the joint ranges ([`mid_range`]).
    MidRange,
    /// The same seed for every target.
    Same(&'a [f64]),
    /// One seed per target.
    PerTarget(&'a [Vec<f64>]),
}

fn check_seeds(model: &Model, n_targets: usize, seeds: Seeds<'_>) -> Result<Option<Vec<f64>>> {
    match seeds {
        Seeds::Home => Ok(Some(model.home.clone())),
        Seeds::MidRange => Ok(Some(mid_range(model))),
        Seeds::Same(s) => {
            check_vector("seed", s, model.dof())?;
            Ok(Some(s.to_vec()))
        }
        Seeds::PerTarget(v) => {
            if v.len() != n_targets {
                return Err(Error::Dimension {
                    what: "seeds",
                    expected: n_targets,
                    got: v.len(),
                });
            }
            for s in v {
                check_vector("seed", s, model.dof())?;
            }
            Ok(None)
        }
    }
}

fn solve_one(
    solver: &mut GlobalSolver,
    common: Option<&[f64]>,
    seeds: Seeds<'_>,
    index: usize,
    target: &Target,
) -> Result<GlobalReport> {
    let seed: &[f64] = match (common, seeds) {
        (Some(s), _) => s,
        (None, Seeds::PerTarget(v)) => &v[index],
        (None, _) => &[],
    };
    let rng = stream_seed(solver.settings.rng_seed, index as u64);
    solver.solve(seed, target, rng)
}

/// Solves every target in parallel on the current rayon pool (one
/// [`GlobalSolver`] per rayon job via `map_init`). Results are in input
/// order and bit-identical to [`solve_sequential`] (target `i` uses the RNG
/// stream [`stream_seed`]`(settings.rng_seed, i)`), except where the
/// deadline cut a search (see the module docs). Allocates the result vector
/// and each report's `q`.
///
/// # Errors
/// Bad seeds (length, finiteness, count) or a non-finite target.
pub fn solve_batch(
    model: &Arc<Model>,
    targets: &[Target],
    seeds: Seeds<'_>,
    settings: Settings,
) -> Result<Vec<GlobalReport>> {
    let common = check_seeds(model, targets.len(), seeds)?;
    targets
        .par_iter()
        .enumerate()
        .map_init(
            || GlobalSolver::new(Arc::clone(model), settings),
            |solver, (i, t)| solve_one(solver, common.as_deref(), seeds, i, t),
        )
        .collect()
}

/// [`solve_batch`] on the calling thread, one solver.
///
/// # Errors
/// As [`solve_batch`].
pub fn solve_sequential(
    model: &Arc<Model>,
    targets: &[Target],
    seeds: Seeds<'_>,
    settings: Settings,
) -> Result<Vec<GlobalReport>> {
    let common = check_seeds(model, targets.len(), seeds)?;
    let mut solver = GlobalSolver::new(Arc::clone(model), settings);
    targets
        .iter()
        .enumerate()
        .map(|(i, t)| solve_one(&mut solver, common.as_deref(), seeds, i, t))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cholesky_solves_spd() {
        let mut a = [4.0, 1.0, 0.5, 1.0, 3.0, 0.2, 0.5, 0.2, 2.0];
        let m = a;
        let x = [0.3, -1.0, 2.0];
        let mut b: [f64; 3] = std::array::from_fn(|i| dot(&m[i * 3..i * 3 + 3], &x));
        assert!(cholesky_solve(&mut a, &mut b, 3));
        for (u, v) in b.iter().zip(&x) {
            assert!((u - v).abs() < 1e-12);
        }
        let mut a = [4.0, 1.0, 0.5, 1.0, 3.0, 0.2, 0.5, 0.2, 2.0];
        let mut b: [f64; 3] = std::array::from_fn(|i| dot(&m[i * 3..i * 3 + 3], &x));
        assert!(solve_dense(&mut a, &mut b, 3));
        for (u, v) in b.iter().zip(&x) {
            assert!((u - v).abs() < 1e-12);
        }
    }

    #[test]
    fn splitmix_streams_differ_and_repeat() {
        assert_ne!(stream_seed(1, 0), stream_seed(1, 1));
        assert_eq!(stream_seed(1, 5), stream_seed(1, 5));
        let mut r = SplitMix64::new(3);
        for _ in 0..1000 {
            let x = r.next_f64();
            assert!((0.0..1.0).contains(&x));
        }
    }
}
