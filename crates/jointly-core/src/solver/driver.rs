//! The iteration loop every solver shares: evaluate, test convergence, track
//! the best iterate, detect stalls and deadlines, step, apply limits. A
//! solver is this loop plus a [`StepRule`] that turns the evaluated
//! workspace into a joint step.
//!
//! ## The best iterate, and progress
//! The iterate returned when a solve does not converge is the best one,
//! compared lexicographically: first how far the couplings are beyond a
//! *holding band* (the method's tolerance ×10, at least 1e-6 rad or m: a
//! residual below it is physically held), then the link tasks level by level
//! (each normalised by the tolerances, 0 within them). So an iterate that
//! holds the couplings and is closer to the target wins, whatever its
//! residual below the band — an out-of-reach optimum, or a QP iterate whose
//! residual hovers at 3e-10, is not lost to a seed that holds the couplings
//! exactly.
//!
//! Progress (for the stall test) is measured separately, by the sum of the
//! normalised task errors and the residual over the holding band: a method
//! whose couplings converge slowly (CPG) progresses through iterates outside
//! the band and is not mistaken for stalled, and the second-order residual a
//! velocity-bounded step leaves on a nonlinear coupling (~1e-5 rad on
//! Harmony at 10 ms) no longer drowns the task's progress (over the
//! method's 1e-10 tolerance it did, and a reachable target was called
//! unreachable).
//!
//! ## Globalisation
//! A rule that asks for it ([`StepRule::globalised`]: priority) has its
//! steps judged: from an iterate that holds the couplings (within the
//! band), a step whose link tasks are lexicographically worse (level by
//! level, as in the merit) is rejected; the couplings' residual is not
//! judged (a step's second-order effect on a nonlinear coupling is the next
//! step's to restore). q goes back to
//! that iterate (re-evaluated at the next iteration, which counts), the
//! rule is told which merit level got worse and takes a more cautious step
//! (priority damps that level, then goes second order); a kept step tells
//! the rule too, so it can relax. Merits within a relative 1e-9 are equal
//! and tasks within tolerance count as 0: a step that meets a level never
//! loses to one that was closer below tolerance.
//! Judging starts at the fifth iteration of a solve: tracking points and
//! most reachable targets converge before it, and from a singular seed
//! Gauss-Newton's first long steps may pass through worse postures on
//! their way to the target (judged from the first iteration, 4 of 100 UR5
//! pose targets from its zero posture no longer converged). Out of reach
//! this turns an oscillation at the step cap into convergence to a local
//! optimum of the task error with the couplings held.
//!
//! ## Restoring the couplings
//! A rule with hard couplings ([`StepRule::restoration`]
//! [`Restoration::AfterEachStep`]: priority, `qp`, `hqp`) has the couplings
//! restored after each step: at the stepped posture, Newton on c(q) = 0 over the
//! dependent joints (the independent ones kept). A step meets the
//! linearised couplings, so on a nonlinear coupling (the SHR polynomial of
//! an elevation) it leaves a second-order residual (~4e-6 rad on Harmony's
//! tracking points); restored, it is ~1e-12, and a tracking point whose
//! task is met after one step converges there instead of spending a second
//! full iteration on the residual. Affine couplings (linear, mirror, URDF
//! mimic) are held exactly by the step and skipped. After every step, not
//! only near the goal: the best iterate and the globalisation compare
//! iterates that hold the couplings, and from far away a step of the
//! 0.5 rad cap leaves a residual of ~1e-2 rad, so without the restoration no
//! iterate held them and the exactly coupled seed came back as the best
//! (Harmony, 0.26 m from the goal: `tests/optimality.rs`,
//! `regression_harmony_far_targets_returned_the_seed`). A restoration takes
//! up to three Newton steps, one FK each, and stops without checking once a
//! step started below √tol (Newton then lands at about tol; the loop's next
//! evaluation checks). It is not taken when it would move a dependent joint
//! outside its limits or its velocity box (the next step restores the
//! couplings within its bounds). It is part of the step it follows, not an
//! iteration. A rule with weighted couplings ([`Restoration::BeyondBand`]:
//! `qp-soft`) keeps their give: its couplings are restored only when the
//! evaluation of a stepped iterate finds them outside the holding band
//! (10 × the tolerance, where the best-iterate merit counts them as held),
//! which costs nothing within the band; far from the goal the step cap's
//! linearisation error is far outside it, and without the restoration
//! `qp-soft` too returned the seed. The global solver, which restarts a
//! stalled attempt instead of returning a best iterate, restores only after a step that starts within
//! [`RESTORE_WITHIN`] tolerances of every goal (restoring after every step
//! of Harmony's global pose solves cost 8% more instructions than none;
//! near the goals 4% less).
//!
//! ## Chord steps
//! A rule may take its next step from the linearisation of its last one
//! ([`StepRule::may_chord`]: the QP rules after the first, closed-form step
//! of a solve). The loop then evaluates the stepped iterate without the
//! Jacobian rows (FK, task errors and coupling residuals only), and when it
//! has not converged offers it to [`StepRule::chord`], which solves the last
//! step's system, already factored, for the new errors (the simplified
//! Newton, or chord, method). A rule that declines gets the rows computed
//! at the same iterate, its kinematics reused, and steps as usual. The
//! convergence test and the best iterate read the same errors and residuals
//! either way; only the linearisation the step is computed from differs.
//! The rows a converged solve did not compute are computed at the next
//! solve's seed when it starts there (a tracking point), from the kinematic
//! state kept.
//!
//! ## How a solve ends
//! `Converged` when every link task is within tolerance and the couplings
//! within the method's tolerance; `Unreachable` when the step vanishes or
//! the best iterate has not improved by 0.01% for `stall_iterations`
//! (a local optimum that misses the target); `MaxIterations`; `Deadline`;
//! or a status from the rule (`Infeasible`, `Failed`).

use std::sync::Arc;
use std::time::Instant;

use super::Solver;
use super::report::{Report, Status, StepInfo};
use super::settings::Settings;
use super::target::Target;
use super::workspace::Workspace;
use crate::constraint::Projector;
use crate::error::{ModelError, SolveError};
use crate::model::Model;

/// When the loop restores a rule's nonlinear couplings (module docs,
/// "Restoring the couplings"): Newton on c(q) = 0 over the dependent joints,
/// to the rule's [`StepRule::constraint_tolerance`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Restoration {
    /// Never (the paper's methods).
    Never,
    /// After every step (hard couplings: priority, `qp`, `hqp`). A step on
    /// a nonlinear coupling always leaves a second-order residual above the
    /// tolerance, so the loop restores without checking first.
    AfterEachStep,
    /// Only an evaluated iterate whose largest |c| is outside the holding
    /// band, max(10 × tolerance, 1e-6), within which the best-iterate merit
    /// counts the couplings as held (weighted couplings, `qp-soft`: beyond
    /// the band the residual is a long step's linearisation error, not the
    /// weight's give). Decided from the evaluation the loop makes anyway:
    /// nothing is computed for an iterate within the band.
    BeyondBand,
}

/// How one iteration's joint step is computed from the evaluated workspace.
/// A rule owns its own settings, validated when it is built.
pub trait StepRule: Send {
    /// Short name (`jik`, `pg`, …).
    fn name(&self) -> &'static str;

    /// `Some(tol)` when the constraint residuals must be below `tol` to
    /// converge; `None` when only the tasks count.
    fn constraint_tolerance(&self) -> Option<f64>;

    /// Whether `compute` reads the constraint Jacobian; when not, each
    /// iteration computes only the residuals. Default true.
    fn needs_constraint_jacobian(&self) -> bool {
        true
    }

    /// True when `compute` keeps its step within the box `ws.lower ≤ dθ ≤
    /// ws.upper`, which then also holds `|dθ_i| ≤ max_step` (a saturation
    /// in the null space gives the step cap to the lowest levels first).
    /// False (default): the loop scales the whole step down to `max_step`
    /// and clamps q into the limits.
    fn plans_within_bounds(&self) -> bool {
        false
    }

    /// Whether and when the loop restores nonlinear couplings (module docs,
    /// "Restoring the couplings"). Default [`Restoration::Never`]: the
    /// paper's methods step as published.
    fn restoration(&self) -> Restoration {
        Restoration::Never
    }

    /// True when the loop judges this rule's steps (module docs,
    /// "Globalisation"): an iterate whose lexicographic merit is worse than
    /// the one its step started from is rejected, the loop goes back to
    /// that iterate and calls [`StepRule::step_rejected`]; an iterate that
    /// is not worse calls [`StepRule::step_accepted`]. Default false: the
    /// paper's methods take every step they compute.
    fn globalised(&self) -> bool {
        false
    }

    /// The last step made the link tasks of priority level `level` (≥ 1)
    /// worse and was undone; the next
    /// `compute` starts from the same iterate and should take a shorter,
    /// more cautious step. Called only when [`StepRule::globalised`].
    fn step_rejected(&mut self, level: usize) {
        let _ = level;
    }

    /// The last step was kept. Called only when [`StepRule::globalised`].
    fn step_accepted(&mut self) {}

    /// Called when a solve starts and before every single [`Solver::step`]: a rule that
    /// learns from its own iterations (an adaptive damping, a memory of the last step)
    /// forgets them here, so a new target never meets an old one's history. Default:
    /// nothing.
    fn reset(&mut self) {}

    /// True when the rule may take its next step from the last step's
    /// linearisation (a chord step, module docs "Chord steps"): the loop then
    /// evaluates the next iterate without the Jacobian rows and offers it to
    /// [`StepRule::chord`] first. Default false.
    fn may_chord(&self) -> bool {
        false
    }

    /// A chord step at the iterate `ws` was just evaluated at, whose errors,
    /// residuals and box are current but whose Jacobian rows are those of
    /// the last step: writes dθ and returns true, or returns false when the
    /// rule needs the Jacobian rows (the loop then computes them, the
    /// kinematics reused, and calls [`StepRule::compute`]). Called only after
    /// [`StepRule::may_chord`] said true. Default false.
    fn chord(&mut self, ws: &Workspace, dtheta: &mut [f64]) -> bool {
        let _ = (ws, dtheta);
        false
    }

    /// Writes the step dθ for the evaluated `ws` at `q` into `dtheta`. The
    /// loop scales it to `max_step` and clamps q into the limits afterwards
    /// (see [`StepRule::plans_within_bounds`]).
    ///
    /// # Errors
    /// A status that ends the solve (e.g. [`Status::Infeasible`]).
    fn compute(
        &mut self,
        model: &Model,
        ws: &Workspace,
        q: &[f64],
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
    merit: Vec<f64>,
    best: Vec<f64>,
    /// The progress measure of the evaluated iterate and the best so far.
    progress: f64,
    best_progress: f64,
    q_min: Vec<f64>,
    q_max: Vec<f64>,
    v_max: Vec<f64>,
    /// Globalisation: the merit of the iterate the last step started from,
    /// and that iterate.
    anchor: Vec<f64>,
    anchor_q: Vec<f64>,
    /// The posture the solve (or `step`) started from: with a time step the
    /// velocity box is around it, so the answer moves each joint by at most
    /// v_max·dt however many iterations it took.
    origin: Vec<f64>,
    /// The lowest priority level that holds link tasks (0: none).
    lowest_task_level: usize,
    /// Buffers of the couplings' restoration (`None`: the model's
    /// couplings are all affine, or there are none).
    restorer: Option<Projector>,
}

/// Relative change below which two merit components count as equal.
const SAME: f64 = 1e-9;
/// The holding band: residuals below max(BAND × tolerance, BAND_FLOOR) count
/// as held when choosing the best iterate.
const BAND: f64 = 10.0;
const BAND_FLOOR: f64 = 1e-6;
/// The holding band of a coupling tolerance.
fn band(tol: f64) -> f64 {
    (BAND * tol).max(BAND_FLOOR)
}
/// Relative improvement of the best iterate that counts as progress.
const PROGRESS: f64 = 1e-4;
/// A step whose ∞-norm is below this (rad or m) does not move.
const STILL: f64 = 1e-14;
/// The global solver restores the couplings after a step that starts within
/// this many tolerances of every link goal (1 cm and 0.01 rad by default;
/// module docs, "Restoring the couplings").
pub(crate) const RESTORE_WITHIN: f64 = 1e3;
/// Newton steps of one restoration at most.
const RESTORE_STEPS: usize = 3;
/// Globalisation judges the iterates from this iteration of a solve on
/// (module docs).
const JUDGE_FROM: usize = 5;

impl<R: StepRule> IkSolver<R> {
    /// A solver for `model` running `rule`.
    ///
    /// # Errors
    /// Invalid settings ([`Settings::validate`]).
    pub fn with_rule(
        model: impl Into<Arc<Model>>,
        rule: R,
        settings: Settings,
    ) -> Result<Self, ModelError> {
        settings.validate()?;
        let model = model.into();
        let n = model.dof();
        let limits = model.chain().limits();
        let levels = model.levels() + 1;
        Ok(Self {
            ws: Workspace::new(&model),
            dtheta: vec![0.0; n],
            best_q: vec![0.0; n],
            merit: vec![0.0; levels],
            best: vec![f64::INFINITY; levels],
            progress: 0.0,
            best_progress: f64::INFINITY,
            q_min: limits.iter().map(|l| l.lower).collect(),
            q_max: limits.iter().map(|l| l.upper).collect(),
            v_max: limits.iter().map(|l| l.velocity).collect(),
            anchor: vec![f64::INFINITY; levels],
            anchor_q: vec![0.0; n],
            origin: vec![0.0; n],
            lowest_task_level: model
                .link_task_indices()
                .iter()
                .map(|&t| model.tasks()[t].priority())
                .max()
                .unwrap_or(0)
                .min(levels - 1),
            restorer: (!model.constraints().is_affine())
                .then(|| Projector::new(model.chain(), model.constraints())),
            model,
            settings,
            rule,
        })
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

    /// Replaces the loop settings.
    ///
    /// # Errors
    /// Invalid settings ([`Settings::validate`]); the old ones are kept.
    pub fn set_settings(&mut self, settings: Settings) -> Result<(), ModelError> {
        settings.validate()?;
        self.settings = settings;
        Ok(())
    }

    /// The shared model.
    pub fn model_arc(&self) -> &Arc<Model> {
        &self.model
    }

    /// FK and errors (no Jacobians) at `q` into the workspace.
    ///
    /// # Errors
    /// q of the wrong length or non-finite, or a target that does not fit.
    pub fn evaluate_errors(
        &mut self,
        q: &[f64],
        target: &Target,
    ) -> Result<&Workspace, SolveError> {
        self.ws.check(&self.model, q, target)?;
        self.ws.evaluate_errors(&self.model, q, target)?;
        Ok(&self.ws)
    }

    fn task_ok(&self, k: usize) -> bool {
        let e = &self.ws.link_errors[k];
        e.position < self.settings.task_tolerance
            && e.orientation < self.settings.orientation_tolerance
    }

    fn converged(&self) -> bool {
        (0..self.ws.link_errors.len()).all(|k| self.task_ok(k))
            && self
                .rule
                .constraint_tolerance()
                .is_none_or(|tol| self.ws.max_residual() < tol)
    }

    /// The lexicographic merit and the progress measure of the evaluated
    /// iterate (module docs).
    fn compute_merit(&mut self) {
        let s = &self.settings;
        self.merit.fill(0.0);
        self.progress = 0.0;
        if let Some(tol) = self.rule.constraint_tolerance() {
            let r = self.ws.max_residual();
            let band = band(tol);
            self.merit[0] = if r <= band { 0.0 } else { r / tol };
            self.progress += r / band;
        }
        let links = self.model.link_task_indices();
        for (k, &ti) in links.iter().enumerate() {
            let e = &self.ws.link_errors[k];
            let m = e.position / s.task_tolerance + e.orientation / s.orientation_tolerance;
            self.progress += m;
            if m >= 1.0 || !self.task_ok(k) {
                let level = self.model.tasks()[ti].priority();
                if let Some(slot) = self.merit.get_mut(level) {
                    *slot += m;
                }
            }
        }
    }

    /// True when the current merit beats the best one (lexicographically).
    fn better(&self) -> bool {
        first_difference(&self.merit, &self.best).is_some_and(|(_, less)| less)
    }

    /// Globalisation (module docs): judges the evaluated iterate against
    /// the one the last step started from. Returns true when it is
    /// rejected: q is back at that iterate and the rule was told.
    fn judge(&mut self, q: &mut [f64], after_rejection: bool) -> bool {
        // The task levels are judged, from an iterate that held the
        // couplings: a step's second-order effect on nonlinear couplings is
        // the next step's to restore, not a reason to reject it.
        // Only once every level above the lowest task level is met: while
        // one is unmet, its own next step corrects what the levels below
        // disturbed (task priority as published).
        let last = self.lowest_task_level;
        if last > 0
            && self.anchor[0] == 0.0
            && self.anchor[1..last].iter().all(|&m| m == 0.0)
            && let Some((k, false)) =
                first_difference(&self.merit[1..=last], &self.anchor[1..=last])
        {
            q.copy_from_slice(&self.anchor_q);
            self.rule.step_rejected(k + 1);
            return true;
        }
        if !after_rejection && self.anchor[0].is_finite() {
            self.rule.step_accepted();
        }
        self.anchor.copy_from_slice(&self.merit);
        self.anchor_q.copy_from_slice(q);
        false
    }

    /// The box of the next step: joint limits (when respected), velocity
    /// limits × dt around the posture the solve started from (when dt is
    /// given: the whole solve is one time step), and ±`max_step` for rules
    /// that plan within the box. For the others the loop scales the whole step down
    /// to `max_step`, which keeps a step that is within the box within it.
    fn set_bounds(&mut self, q: &[f64]) {
        let s = &self.settings;
        let cap = if self.rule.plans_within_bounds() {
            s.max_step
        } else {
            f64::INFINITY
        };
        let rows = q
            .iter()
            .zip(self.q_min.iter().zip(&self.q_max))
            .zip(self.v_max.iter().zip(&self.origin))
            .zip(self.ws.lower.iter_mut().zip(self.ws.upper.iter_mut()));
        for (((qi, (q_min, q_max)), (v_max, origin)), (lower, upper)) in rows {
            let mut lo = -cap;
            let mut hi = cap;
            if let Some(dt) = s.dt {
                let v = v_max * dt;
                lo = lo.max(origin - v - qi);
                hi = hi.min(origin + v - qi);
            }
            if s.respect_limits {
                lo = lo.max(q_min - qi);
                hi = hi.min(q_max - qi);
            }
            // A q outside its limits (a seed given outside them): allow
            // moving back in only.
            if lo > hi {
                if qi < q_min {
                    hi = lo;
                } else {
                    lo = hi;
                }
            }
            *lower = lo;
            *upper = hi;
        }
    }

    /// With `respect_limits`, a seed outside the joint limits is clamped
    /// into them before the first evaluation, so that no answer (not even
    /// a seed that already meets the target) is outside them. Before, a
    /// home outside its limits came back `Converged` unchanged.
    fn clamp_seed(&self, q: &mut [f64]) {
        if self.settings.respect_limits {
            for ((qi, lo), hi) in q.iter_mut().zip(&self.q_min).zip(&self.q_max) {
                *qi = qi.max(*lo).min(*hi);
            }
        }
    }

    /// Computes and applies one step at the evaluated workspace (`chorded`:
    /// the bounds are set and dθ is the rule's chord step already).
    fn advance(&mut self, q: &mut [f64], chorded: bool) -> Result<f64, Status> {
        if !chorded {
            self.set_bounds(q);
            // Borrow the fields, never clone the Arc here: its reference count
            // is shared by every thread solving with the same model, and an
            // atomic write per iteration made two threads ~60% slower each
            // (regression test `two_threads_do_not_share_a_written_cache_line`).
            self.rule
                .compute(&self.model, &self.ws, q, &mut self.dtheta)?;
        }
        let norm = self.apply_step(q);
        if norm > STILL && self.rule.restoration() == Restoration::AfterEachStep {
            self.restore(q, false);
        }
        Ok(norm)
    }

    /// For [`Restoration::BeyondBand`]: restores the couplings of the iterate
    /// just evaluated when its residual is outside the holding band, and
    /// evaluates the restored iterate.
    fn restore_evaluated(
        &mut self,
        q: &mut [f64],
        target: &Target,
        rows: bool,
        jacobian: bool,
    ) -> Result<(), SolveError> {
        let (Restoration::BeyondBand, Some(tol)) =
            (self.rule.restoration(), self.rule.constraint_tolerance())
        else {
            return Ok(());
        };
        if self.ws.max_residual() > band(tol) && self.restore(q, true) {
            self.ws
                .evaluate_with(&self.model, q, target, rows, rows && jacobian)?;
        }
        Ok(())
    }

    /// Restores nonlinear couplings (module docs, "Restoring the
    /// couplings"), within the joint limits and the velocity box; with
    /// `evaluated`, the workspace's kinematics are those at q. True when q
    /// moved. (Inlined at both calls: a call here cost ~100 instructions a
    /// Harmony tracking point.)
    #[inline(always)]
    fn restore(&mut self, q: &mut [f64], evaluated: bool) -> bool {
        let (Some(restorer), Some(tol)) =
            (self.restorer.as_mut(), self.rule.constraint_tolerance())
        else {
            return false;
        };
        let s = &self.settings;
        let (q_min, q_max, v_max, origin) = (&self.q_min, &self.q_max, &self.v_max, &self.origin);
        let mut moved = false;
        for k in 0..RESTORE_STEPS {
            if !(evaluated && k == 0) && self.ws.update_state(&self.model, q).is_err() {
                return moved;
            }
            let started = restorer.newton_step(
                self.model.chain(),
                self.model.constraints(),
                self.ws.state(),
                q,
                tol,
                |i, v| {
                    (!s.respect_limits || (q_min[i] <= v && v <= q_max[i]))
                        && s.dt.is_none_or(|dt| (v - origin[i]).abs() <= v_max[i] * dt)
                },
            );
            // Newton from |c| < √tol lands at about tol: no FK to check it (the
            // loop's next evaluation does).
            match started {
                Some(c) => {
                    moved = true;
                    if c < tol.sqrt() {
                        return true;
                    }
                }
                None => return moved,
            }
        }
        moved
    }

    /// Applies dθ to q: NaN guard, step cap, velocity bound, joint limits.
    fn apply_step(&mut self, q: &mut [f64]) -> f64 {
        if self.dtheta.iter().any(|v| !v.is_finite()) {
            self.dtheta.fill(0.0);
            return 0.0;
        }
        let mut norm = self.dtheta.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
        if norm > self.settings.max_step && !self.rule.plans_within_bounds() {
            let s = self.settings.max_step / norm;
            for d in &mut self.dtheta {
                *d *= s;
            }
        }
        let respect = self.settings.respect_limits;
        let velocity = self.settings.dt.is_some() || self.rule.plans_within_bounds();
        norm = 0.0;
        for (i, (qi, d)) in q.iter_mut().zip(&self.dtheta).enumerate() {
            let mut d = *d;
            if velocity {
                d = d.clamp(self.ws.lower[i].min(0.0), self.ws.upper[i].max(0.0));
            }
            let before = *qi;
            *qi += d;
            if respect {
                *qi = qi.max(self.q_min[i]).min(self.q_max[i]);
            }
            norm = norm.max((*qi - before).abs());
        }
        norm
    }

    fn fill_report(&self, report: &mut Report) {
        report.position_error = self.ws.position_error;
        report.orientation_error = self.ws.orientation_error;
        report.constraint_errors.set(&self.ws.residuals);
        for (k, t) in report.tasks.values_mut().iter_mut().enumerate() {
            let e = &self.ws.link_errors[k];
            t.position = e.position;
            t.orientation = e.orientation;
            t.converged = self.task_ok(k);
        }
    }
}

/// The first merit component where `a` and `b` differ beyond a relative
/// [`SAME`], and whether `a` is the smaller there; an infinite `b` (no
/// iterate yet) is beaten at component 0. `None` when they are equal.
fn first_difference(a: &[f64], b: &[f64]) -> Option<(usize, bool)> {
    for (k, (m, b)) in a.iter().zip(b).enumerate() {
        if !b.is_finite() {
            return Some((k, true));
        }
        if (m - b).abs() > SAME * m.abs().max(*b) {
            return Some((k, m < b));
        }
    }
    None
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

    fn state_at(&self, q: &[f64]) -> Option<&crate::chain::KinematicState> {
        self.ws.state_at(q)
    }

    fn step(&mut self, q: &mut [f64], target: &Target) -> Result<StepInfo, SolveError> {
        self.ws.check(&self.model, q, target)?;
        self.clamp_seed(q);
        let jacobian = self.rule.needs_constraint_jacobian();
        self.ws
            .evaluate_with(&self.model, q, target, true, jacobian)?;
        self.rule.reset();
        self.origin.copy_from_slice(q);
        let step_norm = self.advance(q, false).unwrap_or(0.0);
        Ok(StepInfo {
            position_error: self.ws.position_error,
            orientation_error: self.ws.orientation_error,
            constraint_error: self.ws.max_residual(),
            step_norm,
        })
    }

    fn solve_into(
        &mut self,
        q: &mut [f64],
        target: &Target,
        report: &mut Report,
    ) -> Result<(), SolveError> {
        let start = Instant::now();
        self.ws.check(&self.model, q, target)?;
        if !report.fits(&self.model) {
            *report = Report::for_model(&self.model);
        }
        let jacobian = self.rule.needs_constraint_jacobian();
        let mut stalled = 0;
        let mut iterations = 0;
        self.best.fill(f64::INFINITY);
        self.best_progress = f64::INFINITY;
        self.clamp_seed(q);
        self.best_q.copy_from_slice(q);
        self.origin.copy_from_slice(q);
        self.rule.reset();
        let globalised = self.rule.globalised();
        let mut rejected = false;
        self.anchor.fill(f64::INFINITY);
        let mut stepped = false;
        let status = loop {
            // Without the Jacobian rows when the rule may take a chord step.
            let rows = !(stepped && self.rule.may_chord());
            self.ws
                .evaluate_with(&self.model, q, target, rows, rows && jacobian)?;
            if stepped {
                self.restore_evaluated(q, target, rows, jacobian)?;
            }
            if self.converged() {
                break Status::Converged;
            }
            self.compute_merit();
            if self.better() {
                self.best.copy_from_slice(&self.merit);
                self.best_q.copy_from_slice(q);
            }
            if self.progress < self.best_progress * (1.0 - PROGRESS) {
                stalled = 0;
            } else {
                stalled += 1;
            }
            self.best_progress = self.best_progress.min(self.progress);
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
            if globalised && iterations >= JUDGE_FROM {
                rejected = self.judge(q, rejected);
                if rejected {
                    iterations += 1;
                    stepped = false;
                    continue;
                }
            }
            stepped = true;
            let mut chorded = false;
            if !rows {
                self.set_bounds(q);
                chorded = self.rule.chord(&self.ws, &mut self.dtheta);
                if !chorded {
                    // (the kinematics at q are reused: only the rows are computed)
                    self.ws
                        .evaluate_with(&self.model, q, target, true, jacobian)?;
                }
            }
            match self.advance(q, chorded) {
                Err(status) => break status,
                Ok(norm) if norm <= STILL => {
                    iterations += 1;
                    break Status::Unreachable;
                }
                Ok(_) => {}
            }
            iterations += 1;
        };
        if !status.is_converged() {
            // Every evaluated iterate was compared: return the best one.
            q.copy_from_slice(&self.best_q);
            self.ws.evaluate_errors(&self.model, q, target)?;
        }
        report.status = status;
        report.iterations = iterations;
        self.fill_report(report);
        report.time = start.elapsed();
        Ok(())
    }
}
