//! Global IK from any seed: Levenberg-Marquardt attempts ([`Levenberg`] on
//! the shared loop) with the couplings held as in `priority` (restored after
//! a step that starts near the goal: the shared loop's module docs,
//! "Restoring the couplings"), joint limits clamped after every step, and
//! random restarts (uniform within the limits, projected onto the
//! constraints within the limits) when an
//! attempt stalls, until success, the restart cap or the budget.
//!
//! * [`GlobalSolver`]: one model, one thread; reuse it. After construction
//!   [`GlobalSolver::solve_into`] allocates nothing (the report's `q` is
//!   resized only when its length differs from the model's dof).
//! * [`solve_batch`] (feature `parallel`): many targets in parallel on
//!   rayon, results in input order and bit-identical to
//!   [`solve_sequential`]: target `i` draws its restarts from the RNG stream
//!   [`stream_seed`]`(settings.rng_seed, i)`, never from thread identity.
//!
//! Determinism: the sequence of iterates depends only on the seed posture,
//! the target, the settings and the RNG seed. With [`Budget::Time`] where it
//! stops can depend on the clock; [`Budget::Iterations`] caps the total
//! iterations instead and is bit-deterministic whatever the load.
//!
//! Files: `sampling.rs` (random postures and targets), `levenberg.rs` (the
//! step rule), `batch.rs` (many targets).

mod batch;
mod levenberg;
mod sampling;
mod step;
mod table;

use std::sync::Arc;
use std::time::{Duration, Instant};

pub use batch::{Seeds, solve_sequential};
#[cfg(feature = "parallel")]
pub use batch::{solve_batch, solve_batch_on_threads};
pub use levenberg::{Levenberg, LevenbergSettings};
pub use sampling::{mid_range, random_reachable_targets, sample_within_limits};
pub use table::{Neighbours, PostureTable};

use super::driver::{RESTORE_WITHIN, StepRule};
use super::report::Status;
use super::settings::Settings;
use super::target::Target;
use super::workspace::Workspace;
use crate::constraint::Projector;
use crate::error::{ModelError, SolveError, check_input};
use crate::model::Model;
pub use crate::rng::{SplitMix64, stream_seed};

/// What ends a global search besides success and the restart cap.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum Budget {
    /// Wall-clock time per target (µs). Default 5 000 (5 ms, as TRAC-IK).
    Time(u64),
    /// Total solver iterations per target, over all attempts:
    /// bit-deterministic whatever the machine's load.
    Iterations(usize),
}

impl Default for Budget {
    fn default() -> Self {
        Self::Time(5_000)
    }
}

/// Settings of the global solver (besides the loop's tolerances).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct GlobalSettings {
    /// The step rule's settings.
    pub levenberg: LevenbergSettings,
    /// Iteration cap of one attempt (from the seed or one restart).
    /// Default 30.
    pub attempt_iterations: usize,
    /// Iterations without progress that end an attempt. Default 3.
    pub restart_stall_iterations: usize,
    /// Relative improvement of an attempt's best error that counts as
    /// progress (the error: the task errors over their tolerances, plus
    /// the largest coupling residual over the orientation tolerance).
    /// Default 0.1: an attempt that gains less than 10% in
    /// `restart_stall_iterations` iterations is given up for the next
    /// seed.
    pub min_progress: f64,
    /// Restarts before giving up (besides the budget). Default 100 000.
    pub max_restarts: usize,
    /// Time or iteration budget per target.
    pub budget: Budget,
    /// RNG seed of the restarts. Batch target `i` uses the stream
    /// `stream_seed(rng_seed, i)`. Default 0.
    pub rng_seed: u64,
    /// Postures in the table of reachable postures the restarts start
    /// from ([`PostureTable`]); 0: random restarts only. Default 16 384.
    pub table_size: usize,
    /// Nearest table postures tried before random restarts. Default 16.
    pub table_neighbours: usize,
}

impl Default for GlobalSettings {
    fn default() -> Self {
        Self {
            levenberg: LevenbergSettings::default(),
            attempt_iterations: 30,
            restart_stall_iterations: 3,
            min_progress: 0.1,
            max_restarts: 100_000,
            budget: Budget::default(),
            rng_seed: 0,
            table_size: 16_384,
            table_neighbours: 16,
        }
    }
}

impl GlobalSettings {
    /// Checks every number.
    ///
    /// # Errors
    /// [`ModelError::InvalidSetting`] naming the first bad field.
    pub fn validate(&self) -> Result<(), ModelError> {
        self.levenberg.validate()?;
        if self.attempt_iterations == 0 {
            return Err(ModelError::InvalidSetting {
                field: "attempt_iterations",
                value: 0.0,
                expected: "at least 1",
            });
        }
        if !(0.0..1.0).contains(&self.min_progress) {
            return Err(ModelError::InvalidSetting {
                field: "min_progress",
                value: self.min_progress,
                expected: "a number in [0, 1)",
            });
        }
        if self.restart_stall_iterations == 0 {
            return Err(ModelError::InvalidSetting {
                field: "restart_stall_iterations",
                value: 0.0,
                expected: "at least 1",
            });
        }
        Ok(())
    }
}

/// The outcome of one global solve.
#[derive(Debug, Clone, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct GlobalReport {
    /// `Converged`; otherwise `Deadline` (the time budget ran out),
    /// `MaxIterations` (the iteration budget did) or `Unreachable` (the
    /// restart cap did: every attempt failed). q is then the best iterate
    /// found.
    pub status: Status,
    /// True when converged: every link task within tolerance, |c| below the
    /// tolerance, and q within the limits.
    pub success: bool,
    /// The answer (within the joint limits).
    pub q: Vec<f64>,
    /// Iterations over all attempts.
    pub iterations: usize,
    /// Random restarts used (0: solved from the seed).
    pub restarts: usize,
    /// Largest position error over the link tasks at q (m).
    pub position_error: f64,
    /// Largest orientation error at q (rad; 0 without orientation).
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
/// use jointly_core::{Frame, Joint, JointKind, Limits, MimicMode, Model, Robot};
/// use jointly_core::solver::{GlobalSettings, GlobalSolver, Settings, Target};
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
/// let model = Model::builder(chain).build()?;
/// let mut solver = GlobalSolver::new(Arc::new(model), GlobalSettings::default(), Settings::default())?;
/// let report = solver.solve(&[0.0, 0.0], &Target::position([0.5, 1.2, 0.0]), 1)?;
/// assert!(report.success);
/// assert!(report.position_error < 1e-5);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone)]
pub struct GlobalSolver {
    /// The model, borrowed per solve (cloning the Arc per solve would write
    /// its shared reference count from every thread).
    model: Arc<Model>,
    rule: Levenberg,
    ws: Workspace,
    global: GlobalSettings,
    settings: Settings,
    projector: Projector,
    q: Vec<f64>,
    dq: Vec<f64>,
    best_q: Vec<f64>,
    q_min: Vec<f64>,
    q_max: Vec<f64>,
    table: Option<Arc<PostureTable>>,
    /// The nearest table posture of the target, and the next ones.
    first: Neighbours,
    more: Neighbours,
    /// The key of the last seed (`seed_q`), reused while the seed repeats
    /// (a batch from one seed).
    seed_key: Vec<f64>,
    seed_q: Vec<f64>,
    /// Whether the couplings are restored after each step (some are not
    /// affine).
    restores: bool,
}

/// Seed of the posture table (the same table for every RNG seed).
const TABLE_SEED: u64 = 0x7ab1e;

/// What ends the search besides success: a deadline or an iteration count.
#[derive(Debug, Clone, Copy)]
enum Clock {
    Time(Instant),
    Iterations(usize),
}

/// How an attempt ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Outcome {
    Converged,
    /// Stalled, stuck or at its iteration cap: restart.
    Restart,
    /// The budget ran out.
    OutOfBudget,
}

/// Leaves of the posture table's k-d tree a seed query scans (4 postures
/// each): the nearest cell and the three the backtracking reaches first.
/// Measured on the Panda (2 000 targets, instructions per solve under
/// callgrind): the unbudgeted query costs more than the iterations its
/// nearer seeds save (p50 45.2 k instructions; 8 leaves 40.9 k, 4 leaves
/// 39.4 k, 2 leaves 39.5 k).
const SEED_LEAVES: usize = 4;

/// Random draws of a restart before it takes a posture off the couplings.
const RESTART_DRAWS: usize = 8;

/// A step whose ∞-norm is below this (rad or m) does not move.
const STILL: f64 = 1e-14;

impl GlobalSolver {
    /// A solver for `model` (allocates its buffers once). `settings` gives
    /// the tolerances and the step cap; the iteration caps come from
    /// `global`.
    ///
    /// # Errors
    /// Invalid settings.
    pub fn new(
        model: impl Into<Arc<Model>>,
        global: GlobalSettings,
        settings: Settings,
    ) -> Result<Self, ModelError> {
        global.validate()?;
        settings.validate()?;
        let model = model.into();
        let n = model.dof();
        let rule = Levenberg::new(&model, global.levenberg)?;
        let limits = model.chain().limits();
        let samples = global.table_size;
        let table = (samples > 0).then(|| PostureTable::shared(&model, samples, TABLE_SEED));
        let dim = table.as_ref().map_or(0, |t| t.key_dim());
        Ok(Self {
            first: Neighbours::new(1, dim).with_leaf_budget(SEED_LEAVES),
            more: Neighbours::new(global.table_neighbours, dim).with_leaf_budget(SEED_LEAVES),
            seed_key: vec![0.0; dim],
            seed_q: vec![f64::NAN; n],
            table,
            projector: Projector::new(model.chain(), model.constraints()),
            restores: !model.constraints().is_affine(),
            ws: Workspace::new(&model),
            q: vec![0.0; n],
            dq: vec![0.0; n],
            best_q: vec![0.0; n],
            q_min: limits.iter().map(|l| l.lower).collect(),
            q_max: limits.iter().map(|l| l.upper).collect(),
            rule,
            model,
            global,
            settings,
        })
    }

    /// The model.
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// The loop settings (tolerances).
    pub fn settings(&self) -> &Settings {
        &self.settings
    }

    /// The global settings.
    pub fn global_settings(&self) -> &GlobalSettings {
        &self.global
    }

    /// The posture table the seeds are drawn from (`None` with
    /// `table_size` 0): one per model, shared by every solver of the same
    /// `Arc<Model>` ([`PostureTable::shared`]).
    pub fn table(&self) -> Option<&Arc<PostureTable>> {
        self.table.as_ref()
    }

    /// Solves `target` from `seed` (clamped into the limits first), drawing
    /// restarts from `SplitMix64::new(rng_seed)`; the outcome goes into
    /// `report` (reused: no allocation once its `q` has the model's length).
    ///
    /// # Errors
    /// A seed of the wrong length or non-finite, or a target that does not
    /// fit the model.
    pub fn solve_into(
        &mut self,
        seed: &[f64],
        target: &Target,
        rng_seed: u64,
        report: &mut GlobalReport,
    ) -> Result<(), SolveError> {
        let start = Instant::now();
        let n = self.q.len();
        check_input("seed", seed, n)?;
        target.check(&self.model)?;
        let mut clock = match self.global.budget {
            Budget::Time(us) => Clock::Time(start + Duration::from_micros(us)),
            Budget::Iterations(total) => Clock::Iterations(total),
        };
        let mut rng = SplitMix64::new(rng_seed);
        for ((q, s), l) in self.q.iter_mut().zip(seed).zip(self.model.chain().limits()) {
            *q = l.clamp(*s);
        }
        let mut best = (f64::INFINITY, f64::INFINITY);
        let mut iterations = 0;
        let mut restarts = 0;
        // Where the attempts start: the seed when it is closer to the
        // target in task space than the nearest table posture (a good
        // seed, e.g. the last solution of a trajectory), then the nearest
        // table postures in order, then the seed when it was not first,
        // then random postures.
        let mut seed_tried = true;
        let mut next_table = 0;
        let mut more_found = false;
        if let Some(t) = &self.table {
            t.set_target(&self.model, target, &mut self.first);
            t.nearest(&mut self.first);
            if let Some(near) = t.neighbour(&self.first, 0) {
                if self.seed_q != self.q {
                    self.ws.update_state(&self.model, &self.q)?;
                    t.posture_key(&self.model, self.ws.state(), &mut self.seed_key);
                    self.seed_q.copy_from_slice(&self.q);
                }
                let seed_d = t.distance2(&self.seed_key, &self.first);
                if self.first.distance2(0) < seed_d {
                    self.q.copy_from_slice(near);
                    seed_tried = false;
                    next_table = 1;
                }
            }
        }
        let mut out_of_budget = false;
        let success = loop {
            let first = restarts == 0;
            let outcome = self.attempt(target, &mut clock, first, &mut iterations, &mut best)?;
            match outcome {
                Outcome::Converged => break true,
                Outcome::OutOfBudget => {
                    out_of_budget = true;
                    break false;
                }
                Outcome::Restart if restarts >= self.global.max_restarts => break false,
                Outcome::Restart => {}
            }
            restarts += 1;
            if let Some(t) = &self.table {
                if !more_found {
                    more_found = true;
                    t.set_target(&self.model, target, &mut self.more);
                    t.nearest(&mut self.more);
                }
                if let Some(p) = t.neighbour(&self.more, next_table) {
                    self.q.copy_from_slice(p);
                    next_table += 1;
                    continue;
                }
            }
            if !seed_tried {
                seed_tried = true;
                for ((q, s), l) in self.q.iter_mut().zip(seed).zip(self.model.chain().limits()) {
                    *q = l.clamp(*s);
                }
                continue;
            }
            // A random posture on the couplings within the limits (every
            // constraint kind, by the projector); redrawn a few times when
            // the projection fails or leaves the limits, then the last one
            // clamped (the steps hold the couplings again).
            let model = &*self.model;
            for _ in 0..RESTART_DRAWS {
                sample_within_limits(model.chain().limits(), &mut rng, &mut self.q);
                if sampling::project_within_limits(model, &mut self.projector, &mut self.q) {
                    break;
                }
            }
        };
        if !success {
            // The best iterate over every attempt, and its errors (one FK).
            self.q.copy_from_slice(&self.best_q);
            self.ws.evaluate_errors(&self.model, &self.q, target)?;
        }
        if report.q.len() != n {
            report.q = vec![0.0; n];
        }
        report.q.copy_from_slice(&self.q);
        // A budget that ran out says nothing about reach: only the restart
        // cap (every attempt failed) gives `Unreachable`.
        report.status = match (success, out_of_budget, self.global.budget) {
            (true, _, _) => Status::Converged,
            (false, true, Budget::Time(_)) => Status::Deadline,
            (false, true, Budget::Iterations(_)) => Status::MaxIterations,
            (false, false, _) => Status::Unreachable,
        };
        report.success = success;
        report.iterations = iterations;
        report.restarts = restarts;
        report.position_error = self.ws.position_error;
        report.orientation_error = self.ws.orientation_error;
        report.constraint_error = self.ws.max_residual();
        report.time = start.elapsed();
        Ok(())
    }

    /// One Levenberg-Marquardt attempt from `self.q`: evaluate, converged?,
    /// track the best iterate (lexicographic: couplings beyond their
    /// tolerance, then the tasks), stalled?, budget?, step, clamp.
    ///
    /// The time budget does not cut the `first` attempt (at most
    /// `attempt_iterations` iterations, a few µs each): on a loaded machine
    /// a solve preempted for longer than the budget before its first
    /// iteration ended `deadline` after 0 iterations on easy targets.
    fn attempt(
        &mut self,
        target: &Target,
        clock: &mut Clock,
        first: bool,
        iterations: &mut usize,
        best: &mut (f64, f64),
    ) -> Result<Outcome, SolveError> {
        let model = &*self.model;
        let s = &self.settings;
        let tol_c = self.global.levenberg.constraint_tolerance;
        let jacobian = !model.constraints().is_empty();
        let mut attempt_best = f64::INFINITY;
        let mut stalled = 0;
        let mut steps = 0;
        loop {
            self.ws
                .evaluate_with(model, &self.q, target, true, jacobian)?;
            let c = self.ws.max_residual();
            let mut task = 0.0;
            let mut within = c < tol_c;
            for e in &self.ws.link_errors {
                within &= e.position < s.task_tolerance && e.orientation < s.orientation_tolerance;
                task += e.position / s.task_tolerance + e.orientation / s.orientation_tolerance;
            }
            if within {
                return Ok(Outcome::Converged);
            }
            let excess = if c < tol_c { 0.0 } else { c / tol_c };
            if excess < best.0 || (excess == best.0 && task < best.1) {
                *best = (excess, task);
                self.best_q.copy_from_slice(&self.q);
            }
            // Progress of this attempt: the couplings count like an angle.
            let merit = task + c / s.orientation_tolerance;
            if merit < attempt_best * (1.0 - self.global.min_progress) {
                stalled = 0;
            } else {
                stalled += 1;
            }
            attempt_best = attempt_best.min(merit);
            if steps >= self.global.attempt_iterations
                || stalled >= self.global.restart_stall_iterations
            {
                return Ok(Outcome::Restart);
            }
            match clock {
                Clock::Iterations(0) => return Ok(Outcome::OutOfBudget),
                Clock::Iterations(left) => *left -= 1,
                Clock::Time(deadline) => {
                    if !first && Instant::now() >= *deadline {
                        return Ok(Outcome::OutOfBudget);
                    }
                }
            }
            if s.respect_limits {
                let rows = self.q.iter().zip(self.q_min.iter().zip(&self.q_max));
                let bounds = self.ws.lower.iter_mut().zip(self.ws.upper.iter_mut());
                for ((q, (lo, hi)), (l, u)) in rows.zip(bounds) {
                    *l = lo - q;
                    *u = hi - q;
                }
            }
            // (only where something would be restored: not for affine or no couplings)
            let near = self.restores
                && self.ws.link_errors.iter().all(|e| {
                    e.position < RESTORE_WITHIN * s.task_tolerance
                        && e.orientation < RESTORE_WITHIN * s.orientation_tolerance
                });
            // The rule never fails (`Levenberg::compute` returns Ok).
            let _ = self.rule.compute(model, &self.ws, &self.q, &mut self.dq);
            *iterations += 1;
            steps += 1;
            if apply_step(&mut self.q, &self.dq, &self.q_min, &self.q_max, s) <= STILL {
                return Ok(Outcome::Restart);
            }
            // The couplings restored after a step from near the goal (`driver`
            // module docs, "Restoring the couplings").
            if near && self.ws.update_state(model, &self.q).is_ok() {
                let (q_min, q_max) = (&self.q_min, &self.q_max);
                let respect = s.respect_limits;
                self.projector.newton_step(
                    model.chain(),
                    model.constraints(),
                    self.ws.state(),
                    &mut self.q,
                    tol_c,
                    |i, v| !respect || (q_min[i] <= v && v <= q_max[i]),
                );
            }
        }
    }

    /// [`GlobalSolver::solve_into`] returning a new report.
    ///
    /// # Errors
    /// As [`GlobalSolver::solve_into`].
    pub fn solve(
        &mut self,
        seed: &[f64],
        target: &Target,
        rng_seed: u64,
    ) -> Result<GlobalReport, SolveError> {
        let mut report = GlobalReport::default();
        self.solve_into(seed, target, rng_seed, &mut report)?;
        Ok(report)
    }
}

/// q += dθ scaled to `max_step` (∞-norm) and clamped into the limits (when
/// respected); returns the ∞-norm of the change (0 for a non-finite step,
/// which is not taken).
fn apply_step(q: &mut [f64], dq: &[f64], q_min: &[f64], q_max: &[f64], s: &Settings) -> f64 {
    let norm = dq.iter().fold(0.0_f64, |m, d| m.max(d.abs()));
    if !norm.is_finite() {
        return 0.0;
    }
    let scale = if norm > s.max_step {
        s.max_step / norm
    } else {
        1.0
    };
    let mut moved = 0.0_f64;
    for ((q, d), (lo, hi)) in q.iter_mut().zip(dq).zip(q_min.iter().zip(q_max)) {
        let before = *q;
        let mut v = before + scale * d;
        if s.respect_limits {
            v = v.max(*lo).min(*hi);
        }
        *q = v;
        moved = moved.max((v - before).abs());
    }
    moved
}
