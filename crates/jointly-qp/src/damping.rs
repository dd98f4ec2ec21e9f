//! Levenberg-Marquardt control of the step within one solve, with a box trust region.
//!
//! The rule remembers the iterate its last step started from (a [`Snapshot`] of what the
//! step was computed from) and, at the next iterate, compares the actual decrease of the
//! task merit ½‖e‖² with the decrease the step's model predicted (Gauss-Newton, plus the
//! second-order term when the step was second order), over the step the loop actually
//! applied:
//!
//! * ratio < 1e-4: the step is rejected. μ grows ×10 and the trust box shrinks to a
//!   quarter of the step; the new step is computed *at the remembered iterate* from the
//!   snapshot, and the loop is sent from the rejected point straight to its end (no
//!   iteration is spent going back);
//! * ratio < 1/4: μ ×4;
//! * ratio > 3/4: μ ÷4 (down to μ₀·1e-8, unless the loop cut the step: then the damping
//!   was not what limited it) and the box doubles (it never exceeds the loop's box, which
//!   holds `max_step`).
//!
//! The first five steps of a solve are not judged, as the loop does not judge priority's
//! (`jointly_core::solver::IkSolver`, "Globalisation"): a ratio below 1/4 there changes
//! neither μ nor the box and rejects nothing (a good ratio still relaxes them). Gauss-Newton's
//! first long steps towards a reachable target may pass through worse postures on their
//! way; rejected, the box shrank to a quarter of the step and the rule crept back in short
//! steps: 3 iterations more than priority on the Panda (±1 rad) and from the UR5's singular
//! zero posture (regression test in `tests/qp_iterations.rs`).
//!
//! The rule goes second order (`jointly_core::solver::newton`) when the Gauss-Newton
//! model is persistently poor (the damping has had to grow to 100 μ₀), when, from the
//! fifth step of a solve on,
//! the second-order model predicted the actual decrease better than Gauss-Newton and
//! Gauss-Newton missed it by more than 10% (the test of NL2SOL, Dennis, Gay and Welsch
//! 1981: a large residual, out of reach), or when
//! Gauss-Newton stops at a stationary point short of the target. In tracking, where each
//! point is close to the last and takes two or three steps, every ratio is near 1 and none
//! of this changes a step.

use std::ops::Range;

use jointly_core::solver::{Rows, Workspace};

/// The data one step is computed from, borrowed from a workspace or from a snapshot.
#[derive(Debug, Clone, Copy)]
pub(crate) struct StepInput<'a> {
    /// Task rows, stacked level by level.
    pub rows: Rows<'a>,
    /// Task errors.
    pub error: &'a [f64],
    /// Coupling Jacobian.
    pub crows: Rows<'a>,
    /// Coupling residuals c.
    pub residuals: &'a [f64],
    /// Row range of each level.
    pub levels: &'a [Range<usize>],
    /// The loop's step box (joint and velocity limits).
    pub lower: &'a [f64],
    /// See `lower`.
    pub upper: &'a [f64],
}

impl<'a> StepInput<'a> {
    /// The step input of the iterate `ws` was last evaluated at (`None` only if its
    /// buffers were inconsistent, which construction rules out).
    pub(crate) fn of(ws: &'a Workspace) -> Option<Self> {
        let p = ws.residuals.len();
        let crows = ws.constraint_rows();
        Some(StepInput {
            rows: ws.task_rows(),
            error: ws.task_error(),
            crows: Rows::new(crows.as_slice().get(..p * ws.dof())?, p, ws.dof())?,
            residuals: &ws.residuals,
            levels: ws.level_ranges(),
            lower: &ws.lower,
            upper: &ws.upper,
        })
    }
}

/// A copy of what a step was computed from (allocated once). Only the part the next
/// judgement reads (q, task rows and errors) while that judgement cannot reject (the first
/// [`UNJUDGED`] steps of a solve): the step is then computed from the workspace itself.
#[derive(Debug, Clone, Default)]
pub(crate) struct Snapshot {
    n: usize,
    /// Whether the rest (coupling rows and residuals, levels, box) was copied too.
    full: bool,
    pub q: Vec<f64>,
    rows: Vec<f64>,
    nrows: usize,
    error: Vec<f64>,
    crows: Vec<f64>,
    residuals: Vec<f64>,
    levels: Vec<Range<usize>>,
    lower: Vec<f64>,
    upper: Vec<f64>,
}

impl Snapshot {
    fn new(n: usize, m: usize, p: usize, levels: usize) -> Self {
        Self {
            n,
            full: false,
            q: vec![0.0; n],
            rows: vec![0.0; m * n],
            nrows: 0,
            error: vec![0.0; m],
            crows: vec![0.0; p * n],
            residuals: vec![0.0; p],
            levels: vec![0..0; levels],
            lower: vec![0.0; n],
            upper: vec![0.0; n],
        }
    }

    fn take(&mut self, ws: &Workspace, q: &[f64], full: bool) {
        let n = self.n;
        let rows = ws.task_rows();
        let r = rows.rows().min(self.error.len());
        self.q.copy_from_slice(q);
        self.rows[..r * n].copy_from_slice(&rows.as_slice()[..r * n]);
        self.nrows = r;
        self.error[..r].copy_from_slice(&ws.task_error()[..r]);
        self.full = full;
        if !full {
            return;
        }
        let p = self.residuals.len();
        self.crows
            .copy_from_slice(&ws.constraint_rows().as_slice()[..p * n]);
        self.residuals.copy_from_slice(&ws.residuals);
        for (k, l) in self.levels.iter_mut().enumerate() {
            *l = if k < ws.levels() {
                ws.level_range(k)
            } else {
                0..0
            };
        }
        self.lower.copy_from_slice(&ws.lower);
        self.upper.copy_from_slice(&ws.upper);
    }

    /// The snapshot as a step input (`None` when it is not full, or if its buffers were
    /// inconsistent, which construction rules out).
    pub(crate) fn input(&self) -> Option<StepInput<'_>> {
        if !self.full {
            return None;
        }
        let n = self.n;
        let p = self.residuals.len();
        Some(StepInput {
            rows: Rows::new(&self.rows, self.nrows, n)?,
            error: self.error.get(..self.nrows)?,
            crows: Rows::new(&self.crows, p, n)?,
            residuals: &self.residuals,
            levels: &self.levels,
            lower: &self.lower,
            upper: &self.upper,
        })
    }
}

/// Largest μ / μ₀.
const MAX_DAMPING_RATIO: f64 = 1e10;
/// Smallest μ / μ₀: where the model predicts well, the damping gives way, so that the end
/// of a solve is Gauss-Newton (quadratic) even where a singular value is below √μ₀.
const MIN_DAMPING_RATIO: f64 = 1e-8;
/// A step whose actual/predicted decrease ratio is below this is rejected.
const REJECT: f64 = 1e-4;
/// The NL2SOL switch needs Gauss-Newton's prediction to miss the actual decrease by more
/// than this fraction of it.
const GN_POOR: f64 = 0.1;
/// μ / μ₀ at which the rule goes second order.
const SWITCH: f64 = 100.0;
/// Length (∞-norm, rad or m) of a step along negative curvature at μ = μ₀.
const ESCAPE: f64 = 0.1;
/// Steps of a solve that are not judged (module docs): the loop's globalisation judges
/// priority's iterates from its fifth iteration on, so its first five steps stand.
const UNJUDGED: usize = 5;
/// [`UNJUDGED`], for the tests of the rule.
#[cfg(test)]
pub(crate) const UNJUDGED_STEPS: usize = UNJUDGED;
/// Steps of a solve after which the second-order term is computed and its model compared.
const SECOND_ORDER_AFTER: usize = 5;

/// The damping, the trust box and the remembered iterate (module docs).
#[derive(Debug, Clone)]
pub(crate) struct Damping {
    mu0: f64,
    /// μ of the next step.
    pub mu: f64,
    /// The box trust region: every step component within ±radius.
    pub radius: f64,
    max_radius: f64,
    /// Couplings below this count as held for the merit test.
    manifold: f64,
    /// Whether the formulation may go second order (one task level, a position task).
    may_switch: bool,
    /// Second order from here on.
    pub newton: bool,
    has_prev: bool,
    on_manifold: bool,
    phi_prev: f64,
    /// The iterate the last step started from (boxed, so that a step can move it out
    /// while it reads it by moving a pointer; `None` only during such a step).
    pub snapshot: Option<Box<Snapshot>>,
    /// The second-order term at the remembered iterate, when `w_known`.
    pub w_prev: Vec<f64>,
    /// Whether `w_prev` holds the second-order term at the remembered iterate.
    pub w_known: bool,
    /// Whether the last step's model included it (a second-order step).
    pub second_prev: bool,
    /// Steps remembered in this solve.
    steps: usize,
    /// ∞-norm of the last step returned.
    pub step_norm: f64,
    /// Scratch: the step the loop applied, in [`Damping::reject`].
    step: Vec<f64>,
    rejections: u64,
}

impl Damping {
    /// For `n` variables, `m` task rows, `p` couplings and `levels` task levels.
    pub(crate) fn new(mu0: f64, n: usize, m: usize, p: usize, levels: usize) -> Self {
        Self {
            mu0,
            mu: mu0,
            radius: f64::INFINITY,
            max_radius: f64::INFINITY,
            manifold: 1e-6,
            may_switch: false,
            newton: false,
            has_prev: false,
            on_manifold: false,
            phi_prev: 0.0,
            snapshot: Some(Box::new(Snapshot::new(n, m, p, levels))),
            w_prev: vec![0.0; n * n],
            w_known: false,
            second_prev: false,
            steps: 0,
            step_norm: 0.0,
            step: vec![0.0; n],
            rejections: 0,
        }
    }

    /// Couplings below `tol` count as held.
    pub(crate) fn set_manifold(&mut self, tol: f64) {
        self.manifold = tol;
    }

    /// Whether the rule may go second order.
    pub(crate) fn set_may_switch(&mut self, on: bool) {
        self.may_switch = on;
    }

    /// Whether second order is allowed.
    pub(crate) fn may_switch(&self) -> bool {
        self.may_switch
    }

    /// Rejected steps so far.
    pub(crate) fn rejections(&self) -> u64 {
        self.rejections
    }

    /// A new solve: nothing remembered.
    pub(crate) fn reset(&mut self) {
        self.mu = self.mu0;
        self.radius = self.max_radius;
        self.has_prev = false;
        self.newton = false;
        self.second_prev = false;
        self.w_known = false;
        self.steps = 0;
    }

    /// ½‖e‖²: the task part of the objective. (For `qp-soft` the couplings' part is left
    /// out: with the large weight it takes, the couplings' curvature over one tracking step
    /// dwarfs the task's decrease and the test would throttle every step, as a penalty
    /// method does; the test runs there while the couplings are within `soft_tolerance`.)
    pub(crate) fn merit(error: &[f64]) -> f64 {
        0.5 * error.iter().map(|v| v * v).sum::<f64>()
    }

    /// The merit of the remembered iterate.
    pub(crate) fn phi_prev(&self) -> f64 {
        self.phi_prev
    }

    /// Judges the step from the remembered iterate to `q`, adapting μ and the box; true
    /// when it is rejected (the next step is then computed from the snapshot).
    pub(crate) fn reject(&mut self, ws: &Workspace, q: &[f64]) -> bool {
        if !self.has_prev || !self.on_manifold {
            return false;
        }
        let phi = Self::merit(ws.task_error());
        if !phi.is_finite() || !self.phi_prev.is_finite() {
            return false;
        }
        let n = q.len().min(self.step.len());
        let Some(prev) = self.snapshot.as_deref() else {
            return false;
        };
        // The step actually applied (after scaling and clamping), and its ∞-norm (NaN
        // entries ignored, as `f64::max` would).
        let mut applied = 0.0_f64;
        for ((s, a), b) in self.step.iter_mut().zip(q).zip(&prev.q) {
            *s = a - b;
            if s.abs() > applied {
                applied = s.abs();
            }
        }
        let step = &self.step[..n];
        let capped = applied < 0.999 * self.step_norm;
        // The model's value at that step.
        let mut model = 0.0;
        for i in 0..prev.nrows {
            let row = &prev.rows[i * n..(i + 1) * n];
            let mut r = -prev.error[i];
            for (rj, sj) in row.iter().zip(step) {
                r += rj * sj;
            }
            model += r * r;
        }
        let mut sws = 0.0;
        if self.w_known {
            for a in 0..n {
                let sa = step[a];
                if sa == 0.0 {
                    continue;
                }
                let row = &self.w_prev[a * n..(a + 1) * n];
                let mut r = 0.0;
                for (wb, sb) in row.iter().zip(step) {
                    r += wb * sb;
                }
                sws += sa * r;
            }
        }
        let predicted_gn = self.phi_prev - 0.5 * model;
        let predicted_second = predicted_gn + 0.5 * sws;
        let predicted = if self.second_prev {
            predicted_second
        } else {
            predicted_gn
        };
        let actual = self.phi_prev - phi;
        let ratio = if predicted > 0.0 {
            actual / predicted
        } else if actual >= 0.0 {
            1.0
        } else {
            -1.0
        };
        // NL2SOL's test: the second-order model predicted the actual decrease better than
        // Gauss-Newton did, so the residual's curvature matters here: go second order.
        // Only where Gauss-Newton itself predicted poorly: when both models are close to
        // the actual decrease (a reachable target far away, each step held by the box),
        // a tiny difference would otherwise switch, and the second-order direction scaled
        // into a velocity box makes a quarter of the progress (UR5 with dt = 0.01 s: 100
        // iterations without converging, where Gauss-Newton converges in 26).
        let gn_miss = (actual - predicted_gn).abs();
        if self.may_switch
            && !self.newton
            && self.w_known
            && gn_miss > GN_POOR * actual.abs()
            && (actual - predicted_second).abs() < 0.5 * gn_miss
        {
            self.newton = true;
        }
        if ratio < 0.25 && self.steps <= UNJUDGED {
            // One of the first steps of a solve (module docs): it stands, and the damping
            // and the box stay as they were.
            return false;
        }
        let max = self.mu0 * MAX_DAMPING_RATIO;
        if ratio < REJECT {
            self.mu = (self.mu * 10.0).min(max);
            // The step may have been limited by the box, not by the damping: shrink both.
            self.radius = 0.25 * applied.max(f64::MIN_POSITIVE);
            self.switch_if_poor();
            self.rejections += 1;
            return true;
        }
        if ratio < 0.25 {
            self.mu = (self.mu * 4.0).min(max);
            self.switch_if_poor();
        } else if ratio > 0.75 {
            if !capped {
                self.mu = (self.mu / 4.0).max(self.mu0 * MIN_DAMPING_RATIO);
            }
            self.radius = (2.0 * self.radius.max(applied)).min(self.max_radius);
        }
        false
    }

    /// Goes second order once the damping has had to grow to 100 μ₀: the Gauss-Newton
    /// model is poor here not for one long step but persistently (a large residual).
    fn switch_if_poor(&mut self) {
        if self.may_switch && !self.newton && self.mu >= SWITCH * self.mu0 {
            self.newton = true;
            self.mu = self.mu0;
        }
    }

    /// The length of a negative-curvature step: shorter as μ grows (each rejection).
    pub(crate) fn escape(&self) -> f64 {
        ESCAPE * (self.mu0 / self.mu).sqrt().min(1.0)
    }

    /// Remembers the iterate the next step starts from.
    ///
    /// The snapshot is full only when the next judgement may reject the step (the step
    /// must then be computed again from it); otherwise the step is computed from `ws`.
    pub(crate) fn remember(&mut self, ws: &Workspace, q: &[f64]) {
        let full = self.steps + 1 > UNJUDGED;
        if let Some(s) = self.snapshot.as_deref_mut() {
            s.take(ws, q, full);
        }
        self.phi_prev = Self::merit(ws.task_error());
        self.on_manifold = ws.max_residual() <= self.manifold;
        self.has_prev = true;
        self.second_prev = false;
        self.w_known = false;
        self.steps += 1;
    }

    /// The step just taken is not judged: it was not computed from the remembered
    /// iterate's model (a chord step).
    pub(crate) fn forget(&mut self) {
        self.has_prev = false;
    }

    /// Whether the second-order term is worth computing at the iterate just remembered:
    /// in second-order mode, and from the fifth step of a solve on (a solve that has not
    /// converged by then may have a large residual; tracking points take two or three).
    pub(crate) fn wants_second_order(&self) -> bool {
        self.may_switch && (self.newton || self.steps >= SECOND_ORDER_AFTER)
    }
}
