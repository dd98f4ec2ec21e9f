//! Global IK from any seed: Levenberg-Marquardt attempts ([`Levenberg`] on
//! the shared loop) with the couplings held as in `priority`, joint limits
//! clamped after every step, and random restarts (uniform within the
//! limits, projected onto the constraints within the limits) when an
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

use std::sync::Arc;
use std::time::{Duration, Instant};

pub use batch::{Seeds, solve_sequential};
#[cfg(feature = "parallel")]
pub use batch::{solve_batch, solve_batch_on_threads};
pub use levenberg::{Levenberg, LevenbergSettings};
pub use sampling::{mid_range, random_reachable_targets, sample_within_limits};

use super::Solver;
use super::driver::IkSolver;
use super::report::{Report, Status};
use super::settings::Settings;
use super::target::Target;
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
    /// Iterations without progress that end an attempt. Default 4.
    pub restart_stall_iterations: usize,
    /// Restarts before giving up (besides the budget). Default 100 000.
    pub max_restarts: usize,
    /// Time or iteration budget per target.
    pub budget: Budget,
    /// RNG seed of the restarts. Batch target `i` uses the stream
    /// `stream_seed(rng_seed, i)`. Default 0.
    pub rng_seed: u64,
}

impl Default for GlobalSettings {
    fn default() -> Self {
        Self {
            levenberg: LevenbergSettings::default(),
            attempt_iterations: 30,
            restart_stall_iterations: 4,
            max_restarts: 100_000,
            budget: Budget::default(),
            rng_seed: 0,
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
    /// `Converged`, or `Unreachable` when the budget or the restart cap ran
    /// out (q is then the best iterate found).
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
    inner: IkSolver<Levenberg>,
    global: GlobalSettings,
    settings: Settings,
    projector: Projector,
    attempt: Report,
    q: Vec<f64>,
    best_q: Vec<f64>,
}

impl GlobalSolver {
    /// A solver for `model` (allocates its buffers once). `settings` gives
    /// the tolerances; its iteration caps are replaced by the attempt caps
    /// of `global`.
    ///
    /// # Errors
    /// Invalid settings.
    pub fn new(
        model: impl Into<Arc<Model>>,
        global: GlobalSettings,
        settings: Settings,
    ) -> Result<Self, ModelError> {
        global.validate()?;
        let model = model.into();
        let n = model.dof();
        let rule = Levenberg::new(&model, global.levenberg)?;
        let attempt = settings
            .with_max_iterations(global.attempt_iterations)
            .with_stall_iterations(global.restart_stall_iterations);
        Ok(Self {
            projector: Projector::new(model.chain(), model.constraints()),
            attempt: Report::for_model(&model),
            q: vec![0.0; n],
            best_q: vec![0.0; n],
            inner: IkSolver::with_rule(Arc::clone(&model), rule, attempt)?,
            model,
            global,
            settings,
        })
    }

    /// The model.
    pub fn model(&self) -> &Model {
        self.inner.model()
    }

    /// The loop settings (tolerances).
    pub fn settings(&self) -> &Settings {
        &self.settings
    }

    /// The global settings.
    pub fn global_settings(&self) -> &GlobalSettings {
        &self.global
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
        let model = &*self.model;
        let limits = model.chain().limits();
        let mut rng = SplitMix64::new(rng_seed);
        for ((q, s), l) in self.q.iter_mut().zip(seed).zip(limits) {
            *q = l.clamp(*s);
        }
        let base = self
            .settings
            .with_max_iterations(self.global.attempt_iterations)
            .with_stall_iterations(self.global.restart_stall_iterations);
        let s = &self.settings;
        let tol_c = self.global.levenberg.constraint_tolerance;
        let mut best = f64::INFINITY;
        let mut iterations = 0;
        let mut restarts = 0;
        let mut success = false;
        loop {
            let attempt = match self.global.budget {
                Budget::Time(budget) => {
                    let used = u64::try_from(start.elapsed().as_micros()).unwrap_or(u64::MAX);
                    base.with_deadline_us(Some(budget.saturating_sub(used)))
                }
                Budget::Iterations(total) => base
                    .with_max_iterations(
                        self.global
                            .attempt_iterations
                            .min(total.saturating_sub(iterations)),
                    )
                    .with_deadline_us(None),
            };
            // The settings were validated when the solver was built and
            // only the caps change here.
            let _ = self.inner.set_settings(attempt);
            self.inner
                .solve_into(&mut self.q, target, &mut self.attempt)?;
            iterations += self.attempt.iterations;
            if self.attempt.status.is_converged() {
                success = true;
                break;
            }
            let merit = self.attempt.position_error / s.task_tolerance
                + self.attempt.orientation_error / s.orientation_tolerance
                + self.attempt.constraint_errors.max_abs() / tol_c;
            if merit < best {
                best = merit;
                self.best_q.copy_from_slice(&self.q);
            }
            let out_of_budget = match self.global.budget {
                Budget::Time(budget) => start.elapsed().as_micros() >= u128::from(budget),
                Budget::Iterations(total) => iterations >= total,
            };
            if restarts >= self.global.max_restarts || out_of_budget {
                self.q.copy_from_slice(&self.best_q);
                break;
            }
            restarts += 1;
            sample_within_limits(limits, &mut rng, &mut self.q);
            sampling::project_within_limits(model, &mut self.projector, &mut self.q);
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
