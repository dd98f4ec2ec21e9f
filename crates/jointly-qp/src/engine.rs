//! One bounded, equality-constrained damped least-squares step, solved the fastest exact
//! way available:
//!
//! 1. **Exact path** ([`crate::kkt`]): the closed-form KKT solution without the bounds.
//!    When it lies within the box (to 1e-12), it *is* the QP optimum: Clarabel is not
//!    called and nothing is allocated.
//! 2. **Active set** (when [`QpOptions::active_set`]): the bounds the closed form crossed
//!    are fixed at their values and the rest solved in closed form again, then refined
//!    primal-dual style for a few rounds (a free joint beyond a bound is fixed, a fixed
//!    joint whose multiplier has the wrong sign is freed), then by a primal active-set
//!    method from the first feasible set (a step to the first bound met, or one wrong
//!    multiplier freed, per round; the objective decreases, so no set comes back) until the
//!    optimality conditions hold. A bound the fixed joints and the couplings already imply
//!    is freed (degenerate sets). Each round is one closed-form solve on the coupling rows
//!    read once per step, O(non-zeros + m·n), no allocation. When it has not settled
//!    within about one round per joint:
//! 3. **Bounded path** ([`crate::lifted`]): Clarabel on the lifted QP.
//! 4. **Polish**: the bounds Clarabel found active (dual above slack) are fixed at their
//!    values and the exact solver is run on the rest. When that point is feasible and every
//!    fixed bound's multiplier has the right sign, it satisfies the QP's KKT conditions
//!    exactly, so it is the optimum to rounding, without the interior-point solution's
//!    offset from the bounds (which made tracking near a limit drift by ~1e-4 rad per
//!    iteration and left the couplings ~3e-10 off). Otherwise the interior-point step is
//!    kept, with a minimum-norm correction of the hard rows' residual on the joints that
//!    are not at a bound.

use jointly_core::solver::Rows;

use crate::error::QpError;
use crate::kkt::{DenseRows, Kkt, KktFailure, SparseRows};
use crate::lifted::{Layout, Lifted, LiftedData, Row};
use crate::step::{QpOptions, QpStats};

/// A step within the box by this much (relative to 1 + |bound|) is clamped, not refused.
const BOUND_SLACK: f64 = 1e-12;
/// Largest hard-row residual (relative to 1 + |rhs|) of an exact solution.
const EXACT_RESIDUAL: f64 = 1e-11;
/// A fixed bound's multiplier may have the wrong sign by this much (in units of the step).
const MULTIPLIER_SLACK: f64 = 1e-8;
/// Rounds of the polish that change every wrong bound at once (then one a round).
const POLISH_BULK_ROUNDS: usize = 3;
/// Rounds of the active-set method before it hands over to Clarabel: this many per joint,
/// plus [`ACTIVE_SET_SINGLE_ROUNDS`] (a round is one closed-form solve, O(non-zeros + m·n);
/// Clarabel on the lifted QP costs about as much as a few dozen of them).
const ACTIVE_SET_ROUNDS_PER_JOINT: usize = 1;
/// See [`ACTIVE_SET_ROUNDS_PER_JOINT`].
const ACTIVE_SET_SINGLE_ROUNDS: usize = 8;
/// Fraction of a box's width within which a crossed bound counts as active.
const NEAR_BOUND: f64 = 1e-3;

/// How the last step was found.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum QpPath {
    /// The closed-form solution: no bound active.
    Exact,
    /// The closed form on an active set found from the bounds it crossed, verified
    /// optimal, without Clarabel.
    ActiveSet,
    /// Clarabel, then the exact solution on the bounds it found active.
    Polished,
    /// Clarabel's interior-point solution (polishing did not verify), corrected onto the
    /// hard rows.
    Interior,
}

/// How often each path ran.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct PathCounts {
    /// Steps solved in closed form.
    pub exact: u64,
    /// Steps solved by the active-set method (no Clarabel).
    pub active_set: u64,
    /// Steps solved by Clarabel and polished.
    pub polished: u64,
    /// Steps where Clarabel's solution was kept.
    pub interior: u64,
    /// Chord steps: the previous closed-form step's factor with new right-hand sides
    /// (`QpRule`'s second step of a solve, module docs of `solver.rs`).
    pub chord: u64,
}

/// The three-stage solver of the module docs for one [`Layout`].
#[derive(Debug)]
pub(crate) struct Engine {
    n: usize,
    /// Leading dense rows that are hard (the rest are soft).
    hard_dense: usize,
    kkt: Kkt,
    lifted: Lifted,
    d: Vec<f64>,
    free: Vec<bool>,
    diag: Vec<f64>,
    residual: Vec<f64>,
    delta: Vec<f64>,
    counts: PathCounts,
    options: QpOptions,
    /// Per joint: the bound the closed-form solution crossed (−1 lower, +1 upper, 0 none),
    /// and by how much.
    crossed: Vec<i8>,
    cross_amount: Vec<f64>,
    crossed_known: bool,
    /// Per joint: the bound it is fixed at in the polish (−1, +1) or free (0).
    side: Vec<i8>,
    /// Per sparse row: dropped as dependent with every joint free (the couplings' own
    /// dependence, not one the fixed joints made).
    base_drop: Vec<bool>,
    /// A point within the box on the active set of the active-set method.
    feasible: Vec<f64>,
    /// The columns of one coupling row (capacity n: filling it never allocates).
    cols: Vec<usize>,
}

impl Engine {
    /// An engine for `layout` (its hard dense rows must come first).
    pub(crate) fn new(layout: Layout, options: QpOptions) -> Self {
        let n = layout.n;
        let md = layout.md();
        let p = layout.p;
        let hard_dense = layout.dense_soft.iter().take_while(|s| !**s).count();
        Self {
            n,
            hard_dense,
            kkt: Kkt::new(n, p, md),
            lifted: Lifted::new(layout, options.clone()),
            d: vec![0.0; n],
            free: vec![true; n],
            diag: vec![0.0; md],
            residual: vec![0.0; p + md],
            delta: vec![0.0; n],
            counts: PathCounts::default(),
            options,
            crossed: vec![0; n],
            cross_amount: vec![0.0; n],
            crossed_known: false,
            side: vec![0; n],
            base_drop: vec![false; p],
            feasible: vec![0.0; n],
            cols: Vec::with_capacity(n),
        }
    }

    /// The step of the last successful solve.
    pub(crate) fn d(&self) -> &[f64] {
        &self.d
    }

    /// Counters of the Clarabel solver.
    pub(crate) fn stats(&self) -> QpStats {
        self.lifted.stats()
    }

    /// How often each path ran.
    pub(crate) fn counts(&self) -> PathCounts {
        self.counts
    }

    fn set_diag(&mut self, data: &LiftedData<'_>) {
        let md = self.lifted.layout().md();
        for i in 0..md.min(data.dense.rows()) {
            let soft = self.lifted.layout().dense_soft[i];
            self.diag[i] = if soft {
                data.damping / data.dense_weight.get(i).copied().unwrap_or(1.0)
            } else {
                0.0
            };
        }
    }

    fn sparse_diag(&self, data: &LiftedData<'_>) -> f64 {
        if self.lifted.layout().sparse_soft {
            data.damping / data.sparse_weight
        } else {
            0.0
        }
    }

    fn exact(&mut self, data: &LiftedData<'_>) -> Result<(), KktFailure> {
        let dr = data.dense.rows();
        let sparse = SparseRows {
            rhs: data.sparse_rhs,
            diag: self.sparse_diag(data),
        };
        let dense = DenseRows {
            rows: data.dense,
            rhs: &data.dense_rhs[..dr],
            diag: &self.diag[..dr],
        };
        self.kkt
            .solve_loaded(sparse, dense, &self.free, &mut self.d)
    }

    /// Largest hard-row residual of `self.d`, relative to 1 + |rhs|.
    fn hard_residual(&self, data: &LiftedData<'_>) -> f64 {
        self.hard_residual_with(data, None)
    }

    /// [`Engine::hard_residual`] right after [`Engine::exact`]: the coupling rows' part
    /// as that solve computed it on its final step, when it did.
    fn hard_residual_after_exact(&self, data: &LiftedData<'_>) -> f64 {
        self.hard_residual_with(data, self.kkt.last_sparse_residual())
    }

    fn hard_residual_with(&self, data: &LiftedData<'_>, sparse: Option<f64>) -> f64 {
        let mut worst = 0.0_f64;
        if !self.lifted.layout().sparse_soft {
            worst = match sparse {
                Some(r) => r,
                None => self.kkt.sparse_residual(data.sparse_rhs, &self.d),
            };
        }
        for i in 0..self.hard_dense.min(data.dense.rows()) {
            let r = data.dense.dot_row(i, &self.d) - data.dense_rhs[i];
            worst = worst.max(r.abs() / (1.0 + data.dense_rhs[i].abs()));
        }
        worst
    }

    /// Clamps `d` into the box when it is within [`BOUND_SLACK`] of it; false otherwise.
    fn clamp_if_inside(&mut self, data: &LiftedData<'_>) -> bool {
        let mut outside = false;
        for ((&v, &lo), &hi) in self.d.iter().zip(data.lower).zip(data.upper) {
            if v < lo {
                if v < lo - BOUND_SLACK * (1.0 + lo.abs()) {
                    return false;
                }
                outside = true;
            } else if v > hi {
                if v > hi + BOUND_SLACK * (1.0 + hi.abs()) {
                    return false;
                }
                outside = true;
            }
        }
        if outside {
            for j in 0..self.n {
                self.d[j] = self.d[j].max(data.lower[j]).min(data.upper[j]);
            }
        }
        true
    }

    /// Keep the factor of the next closed-form steps (while `on`) for [`Engine::chord`].
    pub(crate) fn keep_next(&mut self, on: bool) {
        self.kkt.keep_next(on);
    }

    /// A chord step: the last closed-form step's factor and rows (kept by
    /// [`Engine::keep_next`]; the last step must have been [`QpPath::Exact`]) with the
    /// right-hand sides of `data`. True when it is finite and lies within `data`'s box,
    /// as a closed-form step must (then [`Engine::d`] holds it); nothing is factored.
    pub(crate) fn chord(&mut self, data: &LiftedData<'_>) -> bool {
        let dr = data.dense.rows().min(data.dense_rhs.len());
        if self
            .kkt
            .resolve(data.sparse_rhs, &data.dense_rhs[..dr], &mut self.d)
            .is_err()
            || !self.clamp_if_inside(data)
        {
            return false;
        }
        self.counts.chord += 1;
        true
    }

    /// Solves one step (module docs); `exact_first = false` goes to Clarabel directly.
    ///
    /// # Errors
    /// Clarabel's failures as [`QpError`]; an infeasible step as [`QpError::Infeasible`]
    /// with the rows of the certificate (sparse rows as equality rows).
    pub(crate) fn solve(
        &mut self,
        data: &LiftedData<'_>,
        exact_first: bool,
    ) -> Result<QpPath, QpError> {
        let path = self.solve_path(data, exact_first);
        if !matches!(path, Ok(QpPath::Exact)) {
            // (the kept factor is of a closed-form solution that was not the step)
            self.kkt.forget_kept();
        }
        path
    }

    /// [`Engine::solve`].
    fn solve_path(&mut self, data: &LiftedData<'_>, exact_first: bool) -> Result<QpPath, QpError> {
        self.set_diag(data);
        self.kkt.load(data.sparse);
        self.crossed_known = false;
        // The closed form divides by μ (module docs of `kkt.rs`): without damping only
        // Clarabel answers.
        let closed_form = data.damping > 0.0;
        if exact_first && closed_form {
            self.free.fill(true);
            let ok = self.exact(data);
            self.record_base_drops(ok.is_ok());
            if ok.is_ok() {
                if self.hard_residual_after_exact(data) <= EXACT_RESIDUAL
                    && self.clamp_if_inside(data)
                {
                    self.counts.exact += 1;
                    return Ok(QpPath::Exact);
                }
                self.mark_crossed(data);
                if self.options.active_set && self.active_set(data) {
                    self.counts.active_set += 1;
                    return Ok(QpPath::ActiveSet);
                }
            }
        }
        match self.lifted.solve(data) {
            Ok(()) => {}
            Err(QpError::Infeasible { .. }) => {
                let rows = self.lifted.certificate(data);
                let mut equality_rows = Vec::new();
                let mut lower_bound_vars = Vec::new();
                let mut upper_bound_vars = Vec::new();
                for r in rows {
                    match r {
                        Row::Sparse(k) => equality_rows.push(k),
                        Row::Lower(j) => lower_bound_vars.push(j),
                        Row::Upper(j) => upper_bound_vars.push(j),
                        Row::Dense => {}
                    }
                }
                return Err(QpError::Infeasible {
                    equality_rows,
                    lower_bound_vars,
                    upper_bound_vars,
                });
            }
            Err(e) => return Err(e),
        }
        if self.options.polish && closed_form && self.polish(data) {
            self.counts.polished += 1;
            return Ok(QpPath::Polished);
        }
        self.interior(data);
        if self.lifted.almost() {
            let equality_residual = self.hard_residual(data);
            if !self.options.accept_almost_solved
                || equality_residual > self.options.almost_solved_tolerance
            {
                return Err(QpError::AlmostSolved { equality_residual });
            }
        }
        self.counts.interior += 1;
        Ok(QpPath::Interior)
    }

    /// The exact solution on an active set, seeded with the bounds Clarabel found active
    /// (dual above slack) and those the closed-form solution crossed (a bound that is
    /// active with a tiny multiplier, where the interior point stays ~1e-5 inside it), then
    /// refined primal-dual style: a free joint beyond a bound is fixed there, a fixed joint
    /// whose multiplier has the wrong sign is freed. True when a set verifies (feasible,
    /// couplings exact, every multiplier of the right sign) within a few rounds.
    fn polish(&mut self, data: &LiftedData<'_>) -> bool {
        let n = self.n;
        // The crossed bounds of the closed-form solution (computed here if it was not).
        if !self.crossed_known {
            self.free.fill(true);
            let ok = self.exact(data).is_ok();
            self.record_base_drops(ok);
            if ok {
                self.mark_crossed(data);
            } else {
                self.crossed.fill(0);
            }
        }
        self.crossed_known = false;
        let mut fixed = 0;
        for j in 0..n {
            // A bound the closed form crossed joins when Clarabel's point is close to it
            // (within 1e-3 of the box's width): active with a tiny multiplier.
            let x = self.lifted.x()[j];
            let (lo, hi) = (data.lower[j], data.upper[j]);
            let near = NEAR_BOUND * (hi - lo).min(1.0);
            let side = if self.lifted.bound_active(Row::Lower(j)) {
                -1
            } else if self.lifted.bound_active(Row::Upper(j)) {
                1
            } else if (self.crossed[j] < 0 && x - lo <= near)
                || (self.crossed[j] > 0 && hi - x <= near)
            {
                self.crossed[j]
            } else {
                0
            };
            self.side[j] = side;
            fixed += usize::from(side != 0);
        }
        if fixed == 0 {
            // Clarabel found no bound active and the closed form crossed none: the closed
            // form is the optimum (its solve is still in `d` when it succeeded).
            self.free.fill(true);
            return self.exact(data).is_ok()
                && self.hard_residual(data) <= EXACT_RESIDUAL
                && self.clamp_if_inside(data);
        }
        self.active_set_loop(data, true)
    }

    /// The active-set rounds from `side` (module docs); the multipliers that rank the
    /// fixed joints when the couplings cannot hold come from Clarabel (`with_duals`) or
    /// from how far the closed form crossed each bound.
    ///
    /// First a few primal-dual rounds that change every wrong bound at once (fast when
    /// they settle, but they can cycle); then a primal active-set method: from the first
    /// feasible solution of an active set, each round either moves towards the next set's
    /// solution until the first free joint meets a bound (which is then fixed), or, at a
    /// set's solution, frees the fixed joint with the most wrong-signed multiplier. The
    /// objective decreases every round, so no set comes back; a round is one closed-form
    /// solve (O(non-zeros + m·n), no allocation). Before Clarabel the rounds are capped
    /// by the chain's size.
    fn active_set_loop(&mut self, data: &LiftedData<'_>, with_duals: bool) -> bool {
        let n = self.n;
        let rounds = POLISH_BULK_ROUNDS
            + if with_duals {
                4 * n + 8
            } else {
                ACTIVE_SET_ROUNDS_PER_JOINT * n + ACTIVE_SET_SINGLE_ROUNDS
            };
        let mut round = 0;
        // Passes that only free implied bounds (each frees at least one joint).
        let mut implied = n;
        // Whether `feasible` holds a point within the box on the current active set.
        let mut have_feasible = false;
        while round < rounds {
            for j in 0..n {
                self.free[j] = self.side[j] == 0;
                if self.side[j] < 0 {
                    self.d[j] = data.lower[j];
                } else if self.side[j] > 0 {
                    self.d[j] = data.upper[j];
                }
            }
            round += 1;
            if self.exact(data).is_err() || self.hard_residual(data) > EXACT_RESIDUAL {
                // The fixed joints leave the couplings no solution (a degenerate vertex: a
                // bound Clarabel's point touches within its tolerance but that is not
                // active): free the fixed joint with the smallest multiplier, try again.
                let mut weakest = (f64::INFINITY, usize::MAX);
                for j in 0..n {
                    if self.side[j] != 0 {
                        let row = if self.side[j] < 0 {
                            Row::Lower(j)
                        } else {
                            Row::Upper(j)
                        };
                        let z = if with_duals {
                            self.lifted.bound_dual(row)
                        } else {
                            self.cross_amount[j]
                        };
                        if z < weakest.0 {
                            weakest = (z, j);
                        }
                    }
                }
                if weakest.1 >= n {
                    break;
                }
                self.side[weakest.1] = 0;
                have_feasible = false;
                continue;
            }
            if implied > 0 && self.free_implied_bounds() {
                // (the freed joints stay where the couplings hold them: `feasible` stays
                // a point of the set)
                implied -= 1;
                round -= 1;
                continue;
            }
            let bulk = round <= POLISH_BULK_ROUNDS;
            // Joints beyond a bound: the step from `feasible` stops at the first one.
            let mut block = (f64::INFINITY, usize::MAX, 0_i8);
            let mut beyond = false;
            for j in 0..n {
                if self.side[j] != 0 {
                    continue;
                }
                let (lo, hi, v) = (data.lower[j], data.upper[j], self.d[j]);
                let side = if v - hi > BOUND_SLACK * (1.0 + hi.abs()) {
                    1
                } else if lo - v > BOUND_SLACK * (1.0 + lo.abs()) {
                    -1
                } else {
                    continue;
                };
                beyond = true;
                if bulk || !have_feasible {
                    self.side[j] = side;
                    continue;
                }
                let x = self.feasible[j];
                let bound = if side > 0 { hi } else { lo };
                let alpha = ((bound - x) / (v - x)).clamp(0.0, 1.0);
                if alpha < block.0 {
                    block = (alpha, j, side);
                }
            }
            if beyond {
                if !bulk && have_feasible && block.1 < n {
                    let alpha = block.0;
                    for j in 0..n {
                        self.feasible[j] += alpha * (self.d[j] - self.feasible[j]);
                    }
                    let j = block.1;
                    self.side[j] = block.2;
                    self.feasible[j] = if block.2 > 0 {
                        data.upper[j]
                    } else {
                        data.lower[j]
                    };
                } else {
                    have_feasible = false;
                }
                continue;
            }
            // Within the box: a feasible point of this set. Multipliers of the fixed joints.
            self.feasible.copy_from_slice(&self.d);
            have_feasible = true;
            let mut worst = (0.0_f64, usize::MAX);
            for j in 0..n {
                let (lo, hi) = (data.lower[j], data.upper[j]);
                if self.side[j] == 0 || lo == hi {
                    // (a pinned joint is held by either sign)
                    continue;
                }
                let want = self.kkt.desired(data.dense, j) - self.d[j];
                let slack = MULTIPLIER_SLACK * (1.0 + self.d[j].abs());
                let wrong = if self.side[j] > 0 { -want } else { want };
                if wrong > slack {
                    if bulk {
                        self.side[j] = 0;
                    }
                    if wrong > worst.0 {
                        worst = (wrong, j);
                    }
                }
            }
            if worst.1 >= n {
                self.free.fill(true);
                return self.clamp_if_inside(data);
            }
            if bulk {
                have_feasible = false;
            } else {
                self.side[worst.1] = 0;
            }
        }
        self.free.fill(true);
        false
    }

    /// Remembers which sparse rows the all-free closed form dropped (none when it failed).
    fn record_base_drops(&mut self, ok: bool) {
        for (k, b) in self.base_drop.iter_mut().enumerate() {
            *b = ok && self.kkt.is_dropped(k);
        }
    }

    /// Frees fixed joints whose bound the others already imply: a hard coupling row that
    /// the fixed joints left without an independent free joint (dropped as dependent,
    /// where it was not with every joint free) makes the active set degenerate, its
    /// multipliers not unique, and the sign test of the fixed joints meaningless (a group
    /// of mimic joints at a bound: fixing all four leaves three rows empty, and each
    /// joint's own pull decides nothing, only the group's). For each such row the fixed
    /// joint in the fewest coupling rows is freed; the couplings then hold it where it was.
    /// True when a joint was freed.
    fn free_implied_bounds(&mut self) -> bool {
        if self.lifted.layout().sparse_soft || self.kkt.sparse_dropped() == 0 {
            return false;
        }
        let n = self.n;
        let mut freed = false;
        for k in 0..self.base_drop.len() {
            if !self.kkt.is_dropped(k) || self.base_drop[k] {
                continue;
            }
            let mut pick = (usize::MAX, usize::MAX);
            let mut cols = std::mem::take(&mut self.cols);
            self.kkt.row_columns_into(k, &mut cols);
            for &j in &cols {
                if j < n && self.side[j] != 0 {
                    let c = self.kkt.column_count(j);
                    if c < pick.0 {
                        pick = (c, j);
                    }
                }
            }
            self.cols = cols;
            if pick.1 < n {
                self.side[pick.1] = 0;
                freed = true;
            }
        }
        freed
    }

    /// `crossed[j]`: −1 / +1 when the closed-form `d` is below / above joint j's box.
    fn mark_crossed(&mut self, data: &LiftedData<'_>) {
        for j in 0..self.n {
            let (lo, hi, v) = (data.lower[j], data.upper[j], self.d[j]);
            (self.crossed[j], self.cross_amount[j]) = if v < lo - BOUND_SLACK * (1.0 + lo.abs()) {
                (-1, lo - v)
            } else if v > hi + BOUND_SLACK * (1.0 + hi.abs()) {
                (1, v - hi)
            } else {
                (0, 0.0)
            };
        }
        self.crossed_known = true;
    }

    /// The active-set method without Clarabel: from the bounds the closed form crossed,
    /// fixed at their values, the rounds of [`Engine::active_set_loop`]. True when a set
    /// verifies the optimality conditions (then it is the QP's optimum: the QP is strictly
    /// convex).
    fn active_set(&mut self, data: &LiftedData<'_>) -> bool {
        for j in 0..self.n {
            self.side[j] = self.crossed[j];
        }
        self.active_set_loop(data, false)
    }

    /// Clarabel's step, with the hard rows' residual removed by a minimum-norm correction
    /// on the joints away from their bounds.
    fn interior(&mut self, data: &LiftedData<'_>) {
        self.d.copy_from_slice(self.lifted.x());
        let p = data.sparse.rows();
        let hard_sparse = !self.lifted.layout().sparse_soft;
        let hd = self.hard_dense.min(data.dense.rows());
        if (!hard_sparse || p == 0) && hd == 0 {
            return;
        }
        for j in 0..self.n {
            let (lo, hi, v) = (data.lower[j], data.upper[j], self.d[j]);
            self.free[j] = v > lo && v < hi;
            self.delta[j] = 0.0;
        }
        let ps = if hard_sparse { p } else { 0 };
        for k in 0..ps {
            self.residual[k] = data.sparse_rhs[k] - data.sparse.dot_row(k, &self.d);
        }
        for i in 0..hd {
            self.residual[ps + i] = data.dense_rhs[i] - data.dense.dot_row(i, &self.d);
        }
        self.diag[..hd].fill(0.0);
        let (sparse_rows, _) = split_rows(data.sparse, ps);
        let (dense_rows, _) = split_rows(data.dense, hd);
        let sparse = SparseRows {
            rhs: &self.residual[..ps],
            diag: 0.0,
        };
        let dense = DenseRows {
            rows: dense_rows,
            rhs: &self.residual[ps..ps + hd],
            diag: &self.diag[..hd],
        };
        self.kkt.load(sparse_rows);
        let solved = self
            .kkt
            .solve_loaded(sparse, dense, &self.free, &mut self.delta)
            .is_ok();
        self.kkt.load(data.sparse);
        if solved {
            for j in 0..self.n {
                if self.free[j] {
                    self.d[j] = (self.d[j] + self.delta[j])
                        .max(data.lower[j])
                        .min(data.upper[j]);
                }
            }
        }
        self.set_diag(data);
        self.free.fill(true);
    }
}

/// The first `k` rows of `rows`, and the rest.
fn split_rows(rows: Rows<'_>, k: usize) -> (Rows<'_>, Rows<'_>) {
    (rows.range(0..k), rows.range(k..rows.rows()))
}
