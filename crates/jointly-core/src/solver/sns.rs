//! Prioritised least squares with Saturation in the Null Space (Flacco, De
//! Luca, Khatib 2012), shared by the priority solver and the limit-aware
//! CPG.
//!
//! Each level `A dθ = e` is solved in the null space of the levels before
//! it, `P` kept as an orthonormal basis of their row space (no n × n
//! matrix). When the step leaves the box `lo ≤ dθ ≤ hi`, the most critical
//! joint is saturated at its bound — its motion fixed and reached through
//! the null space of the levels before, so they are kept — and the level is
//! solved again with the other joints. The largest task scaling s ∈ [0, 1]
//! that keeps the step in the box is remembered; when no joint is left to
//! saturate, the best scaled step is used. A level can ask to go on along
//! its projected gradient when that falls short ([`Stack::descend_next_level`]).

use super::linalg::{GramPinv, Pinv, RowMatrix, Rows, dot};
use crate::model::Model;

/// A stack of prioritised least-squares levels solved one after the other,
/// each in the null space of the levels before it, with Saturation in the
/// Null Space for the step's box (module docs). Buffers built once.
#[derive(Debug, Clone)]
pub(crate) struct Stack {
    n: usize,
    /// Orthonormal rows, row-major: `[0, rank)` span the levels solved so
    /// far, `[rank, rank + sat)` the saturated joints of the current level
    /// (projected on the null space of the levels above).
    basis: Vec<f64>,
    /// Per basis row, the range of its non-zero entries: on a tree a row
    /// lives on one branch and its trunk, and `deflate` skips the rest.
    spans: Vec<(usize, usize)>,
    rank: usize,
    sat: usize,
    /// The level's rows projected on the null space of the levels above
    /// (`A P`), and further without the saturated joints (`A P̄`).
    proj: RowMatrix,
    proj_sat: RowMatrix,
    norms: Vec<f64>,
    pinv: GramPinv,
    /// Joints out of the current level's scaling (saturated, or fixed by a
    /// saturated partner).
    saturated: Vec<usize>,
    /// The saturated joints that own a basis row, in row order.
    sat_rows: Vec<usize>,
    is_saturated: Vec<bool>,
    sat_motion: Vec<f64>,
    sat_matrix: Vec<f64>,
    base: Vec<f64>,
    step: Vec<f64>,
    a: Vec<f64>,
    b: Vec<f64>,
    best_a: Vec<f64>,
    best_b: Vec<f64>,
    rhs: Vec<f64>,
    v: Vec<f64>,
    /// The saturated joints of the last level solved, with `true` for an
    /// upper bound (for an infeasibility report).
    last_saturated: Vec<(usize, bool)>,
    /// Largest ∞-norm of the next level's increment (∞: none).
    motion_cap: f64,
    /// The next level is the last of the step.
    last: bool,
    /// The next level, when its SNS step makes no progress, descends along
    /// its projected gradient ([`Stack::descend_next_level`]).
    descend: bool,
}

/// An SNS step that leaves more than this fraction of its level's squared
/// error made no progress ([`Stack::descend_next_level`]).
const NO_PROGRESS: f64 = 0.99;

/// In [`Stack::descend`], a joint whose room along the gradient is below
/// this fraction of the line-search length is at its bound: fixed, the
/// gradient projected off it. (A joint with room, however little, only
/// shortens the step: the step cap is part of the box, and fixing a joint
/// for it, as [`Stack::objective`] does below half the step, fixed the
/// very joints that could move.)
const STUCK: f64 = 1e-9;

/// A row that keeps less than this fraction of its norm after projection is
/// taken as dependent on the basis.
const RANK_TOL: f64 = 1e-10;

/// `v ← v − Σ (v·b) b` over the rows `b` of `basis` (twice, for
/// orthogonality to rounding).
fn deflate(v: &mut [f64], basis: &[f64], spans: &[(usize, usize)]) {
    let n = v.len();
    if n == 0 || basis.is_empty() {
        return;
    }
    // "Twice is enough" (Kahan, Parlett): a second pass only when the
    // first removed most of the vector, where rounding can leave it
    // visibly non-orthogonal.
    let before = dot(v, v);
    for pass in 0..2 {
        for (b, &(lo, hi)) in basis.chunks_exact(n).zip(spans) {
            let (vs, bs) = (&mut v[lo..hi], &b[lo..hi]);
            let c = dot(vs, bs);
            if c != 0.0 {
                for (x, y) in vs.iter_mut().zip(bs) {
                    *x -= c * y;
                }
            }
        }
        if pass == 0 && dot(v, v) > 0.25 * before {
            break;
        }
    }
}

/// The range `[first, last + 1)` of the non-zero entries of `v` (`(0, 0)`
/// when there is none).
fn span(v: &[f64]) -> (usize, usize) {
    match v.iter().position(|x| *x != 0.0) {
        Some(first) => {
            let last = v.iter().rposition(|x| *x != 0.0).unwrap_or(first);
            (first, last + 1)
        }
        None => (0, 0),
    }
}

/// The largest s ∈ [0, 1] with `lo ≤ b + s·a ≤ hi` on the free joints, and
/// the joint that limits it. `(s ≥ 1, None)` when nothing limits;
/// `(−1, Some(j))` when joint j is out of its box for every s. Components
/// of `a` below 1e-12·max|a| are rounding (a joint the level cannot move)
/// and count as zero.
fn scaling(a: &[f64], b: &[f64], lo: &[f64], hi: &[f64], fixed: &[bool]) -> (f64, Option<usize>) {
    const SLACK: f64 = 1e-12;
    let amax = a
        .iter()
        .zip(fixed)
        .filter(|(_, f)| !**f)
        .fold(0.0_f64, |m, (x, _)| m.max(x.abs()));
    let tiny = 1e-12 * amax;
    let mut smax = f64::INFINITY;
    let mut smin = f64::NEG_INFINITY;
    let mut critical = None;
    for i in 0..a.len() {
        if fixed[i] {
            continue;
        }
        let (ai, bi) = (a[i], b[i]);
        if ai.abs() <= tiny {
            if bi < lo[i] - SLACK || bi > hi[i] + SLACK {
                return (-1.0, Some(i));
            }
            continue;
        }
        let (mut s1, mut s2) = ((lo[i] - bi) / ai, (hi[i] - bi) / ai);
        if s1 > s2 {
            std::mem::swap(&mut s1, &mut s2);
        }
        if s2 < smax {
            smax = s2;
            critical = Some(i);
        }
        smin = smin.max(s1);
    }
    if smax >= 1.0 {
        return (smax, None);
    }
    if smin > smax + SLACK || smax < -SLACK || smin > 1.0 {
        return (-1.0, critical);
    }
    (smax.max(0.0), critical)
}

/// The largest s ≤ `s0` with `lo ≤ dq + s·v ≤ hi` (from where dq is: a
/// joint already past its bound along v allows 0), and the joint that
/// limits it (`None` when nothing does).
fn ratio_test(v: &[f64], dq: &[f64], lo: &[f64], hi: &[f64], s0: f64) -> (f64, Option<usize>) {
    let mut s = s0;
    let mut blocking = None;
    for (j, ((&v, &d), (&l, &h))) in v.iter().zip(dq).zip(lo.iter().zip(hi)).enumerate() {
        let room = if v > 0.0 {
            h - d
        } else if v < 0.0 {
            l - d
        } else {
            continue;
        };
        let limit = (room / v).max(0.0);
        if limit < s {
            s = limit;
            blocking = Some(j);
        }
    }
    (s, blocking)
}

impl Stack {
    /// Buffers for `model`.
    pub(crate) fn new(model: &Model) -> Self {
        let n = model.dof();
        let max_rows = model
            .tasks()
            .iter()
            .map(|t| t.max_rows(model.chain()))
            .max()
            .unwrap_or(0)
            .max(model.constraints().len())
            .max(1);
        Self {
            n,
            basis: vec![0.0; n * n],
            spans: vec![(0, n); n],
            rank: 0,
            sat: 0,
            proj: RowMatrix::with_capacity(max_rows * model.tasks().len().max(1), n),
            proj_sat: RowMatrix::with_capacity(max_rows * model.tasks().len().max(1), n),
            norms: vec![0.0; max_rows * model.tasks().len().max(1)],
            pinv: GramPinv::new(max_rows * model.tasks().len().max(1)),
            saturated: Vec::with_capacity(n),
            sat_rows: Vec::with_capacity(n),
            is_saturated: vec![false; n],
            sat_motion: vec![0.0; n],
            sat_matrix: vec![0.0; n * n],
            base: vec![0.0; n],
            step: vec![0.0; n],
            a: vec![0.0; n],
            b: vec![0.0; n],
            best_a: vec![0.0; n],
            best_b: vec![0.0; n],
            rhs: vec![0.0; max_rows * model.tasks().len().max(1)],
            v: vec![0.0; n],
            last_saturated: Vec::with_capacity(n),
            motion_cap: f64::INFINITY,
            last: false,
            descend: false,
        }
    }

    /// Starts a new step: no level solved yet.
    pub(crate) fn reset(&mut self) {
        self.rank = 0;
    }

    /// Marks the next level as the last one of this step: its rows need
    /// not join the basis (then resets).
    pub(crate) fn last_level(&mut self) {
        self.last = true;
    }

    /// Caps the ∞-norm of the next level's increment (then resets).
    pub(crate) fn cap_next_level(&mut self, cap: f64) {
        self.motion_cap = cap;
    }

    /// When the next level's SNS step makes (next to) no progress — it
    /// removes less than 1% of the level's squared error: a task scaling
    /// s = 0, or s = 1 with no motion when the saturated joints took the
    /// whole rank of its rows — the step then descends along the level's
    /// projected gradient ([`Stack::descend`]; then resets). SNS scales the
    /// task's own direction, and from a seed with joints at their limits no
    /// scaling of it may fit: the seed came back unmoved after one
    /// iteration, `unreachable`, with the target reachable.
    pub(crate) fn descend_next_level(&mut self) {
        self.descend = true;
    }

    /// The saturated joints of the last level solved (`true`: upper bound).
    pub(crate) fn last_saturated(&self) -> &[(usize, bool)] {
        &self.last_saturated
    }

    /// Adds `v` (already deflated against the first `len` basis rows) as
    /// basis row `len` when it is independent; returns whether it was.
    fn push(&mut self, len: usize, reference: f64) -> bool {
        let n = self.n;
        if len >= n {
            return false;
        }
        let norm = dot(&self.v, &self.v).sqrt();
        if !(norm > RANK_TOL * reference.max(1e-300) && norm > 1e-300) {
            return false;
        }
        for (d, s) in self.basis[len * n..(len + 1) * n].iter_mut().zip(&self.v) {
            *d = s / norm;
        }
        self.spans[len] = span(&self.v);
        true
    }

    /// The motion x in the null space of the levels above with
    /// `x_j = sat_motion_j` on every saturated joint, added to `step`.
    fn add_saturated_motion(&mut self) -> bool {
        let (n, s) = (self.n, self.sat);
        if s == 0 {
            return true;
        }
        // x = Uᵀ y with U the saturated basis rows: (U E_S)ᵀ y = m.
        let rows = &self.basis[self.rank * n..(self.rank + s) * n];
        let m = &mut self.sat_matrix[..s * s];
        for (i, &j) in self.sat_rows.iter().enumerate() {
            for k in 0..s {
                m[i * s + k] = rows[k * n + j];
            }
        }
        let y = &mut self.a[..s];
        for (yi, &j) in y.iter_mut().zip(&self.sat_rows) {
            *yi = self.sat_motion[j];
        }
        if !super::linalg::solve_dense(m, y, s) {
            return false;
        }
        for (k, yk) in y.iter().enumerate() {
            for (st, u) in self.step.iter_mut().zip(&rows[k * n..(k + 1) * n]) {
                *st += u * yk;
            }
        }
        true
    }

    /// Solves one level into `dq` (module docs). Returns the task scaling
    /// achieved (1 = fully, < 1 partly, 0 = not at all).
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn level(
        &mut self,
        rows: Rows<'_>,
        e: &[f64],
        lo: &[f64],
        hi: &[f64],
        mode: Pinv,
        sns: bool,
        dq: &mut [f64],
    ) -> f64 {
        self.level_capped(rows, e, lo, hi, mode, f64::INFINITY, sns, dq)
    }

    /// As [`Stack::level`] with the DLS damping capped at `cap²` (see
    /// [`GramPinv::factor_capped`]).
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn level_capped(
        &mut self,
        rows: Rows<'_>,
        e: &[f64],
        lo: &[f64],
        hi: &[f64],
        mode: Pinv,
        cap: f64,
        sns: bool,
        dq: &mut [f64],
    ) -> f64 {
        let n = self.n;
        let r = rows.rows();
        if r == 0 {
            return 1.0;
        }
        self.proj.set_rows(r);
        self.proj_sat.set_rows(r);
        for i in 0..r {
            let out = self.proj.row_mut(i);
            out.copy_from_slice(rows.row(i));
            deflate(out, &self.basis[..self.rank * n], &self.spans[..self.rank]);
            self.norms[i] = dot(rows.row(i), rows.row(i)).sqrt();
        }
        self.base.copy_from_slice(dq);
        self.saturated.clear();
        self.sat_rows.clear();
        self.last_saturated.clear();
        self.sat = 0;
        let mut best = -1.0_f64;
        let scale;
        loop {
            self.step.copy_from_slice(&self.base);
            let solved = self.add_saturated_motion();
            let sat_rows = &self.basis[self.rank * n..(self.rank + self.sat) * n];
            for i in 0..r {
                let src = self.proj.view().row(i);
                let out = self.proj_sat.row_mut(i);
                out.copy_from_slice(src);
                deflate(out, sat_rows, &self.spans[self.rank..self.rank + self.sat]);
            }
            let a_mat = self.proj_sat.view();
            self.pinv.factor_capped(a_mat, mode, cap);
            for (i, rh) in self.rhs[..r].iter_mut().enumerate() {
                *rh = e[i] - rows.dot_row(i, &self.step);
            }
            self.pinv.apply(a_mat, &self.rhs[..r], &mut self.b);
            for (bi, st) in self.b.iter_mut().zip(&self.step) {
                *bi += st;
            }
            if !sns || !solved {
                if solved {
                    dq.copy_from_slice(&self.b);
                    scale = 1.0;
                } else {
                    scale = best.max(0.0);
                    self.use_best(best, dq);
                }
                break;
            }
            // b now holds the full step; split it into b + s·a.
            self.pinv.apply(a_mat, &e[..r], &mut self.a);
            for (bi, ai) in self.b.iter_mut().zip(&self.a) {
                *bi -= ai;
            }
            let (s, critical) = scaling(&self.a, &self.b, lo, hi, &self.is_saturated);
            if s >= 1.0 {
                for ((d, bi), ai) in dq.iter_mut().zip(&self.b).zip(&self.a) {
                    *d = bi + ai;
                }
                scale = 1.0;
                break;
            }
            if s > best {
                best = s;
                self.best_a.copy_from_slice(&self.a);
                self.best_b.copy_from_slice(&self.b);
            }
            let Some(j) = critical else {
                scale = best.max(0.0);
                self.use_best(best, dq);
                break;
            };
            // Saturate joint j at the bound it would cross.
            let full = self.b[j] + self.a[j];
            let bound = if full > hi[j] || self.b[j] > hi[j] {
                hi[j]
            } else {
                lo[j]
            };
            if !bound.is_finite() || self.saturated.len() >= n {
                scale = best.max(0.0);
                self.use_best(best, dq);
                break;
            }
            self.v.fill(0.0);
            self.v[j] = 1.0;
            let len = self.rank + self.sat;
            deflate(&mut self.v, &self.basis[..len * n], &self.spans[..len]);
            self.is_saturated[j] = true;
            self.saturated.push(j);
            self.last_saturated.push((j, bound == hi[j]));
            if self.push(len, 1.0) {
                self.sat_motion[j] = bound - self.base[j];
                self.sat_rows.push(j);
                self.sat += 1;
            }
            // else: the joint's motion is already fixed by the levels above
            // and the joints saturated before (a coupled partner of one):
            // it only leaves the scaling.
        }
        for &j in &self.saturated {
            self.is_saturated[j] = false;
        }
        // Without a saturated joint the step is the level's (damped) least
        // squares, s = 1, and its progress is not in question: the test is
        // skipped on that, the tracking path.
        if std::mem::take(&mut self.descend) && sns && !self.saturated.is_empty() {
            self.descend(rows, e, lo, hi, dq);
        }
        // A motion cap for this level: its increment scaled down (a convex
        // combination of two steps in the box stays in the box, and the
        // increment stays in the null space of the levels above).
        if self.motion_cap.is_finite() {
            let largest = dq
                .iter()
                .zip(&self.base)
                .fold(0.0_f64, |m, (d, b)| m.max((d - b).abs()));
            if largest > self.motion_cap {
                let f = self.motion_cap / largest;
                for (d, b) in dq.iter_mut().zip(&self.base) {
                    *d = b + f * (*d - b);
                }
            }
            self.motion_cap = f64::INFINITY;
        }
        // The levels below work in the null space of this level's rows
        // (without saturation: each level saturates afresh). The last
        // level has none below it.
        if self.last {
            self.last = false;
            return scale;
        }
        for i in 0..r {
            self.v.copy_from_slice(self.proj.view().row(i));
            deflate(
                &mut self.v,
                &self.basis[..self.rank * n],
                &self.spans[..self.rank],
            );
            if self.push(self.rank, self.norms[i]) {
                self.rank += 1;
            }
        }
        scale
    }

    /// An objective level (posture, joint limits, manipulability: unit rows
    /// on joints) by gradient projection: the level's gradient
    /// g = Σ rowᵢᵀ·eᵢ/‖rowᵢ‖² projected into the null space of the levels
    /// above (g − B Bᵀg with B their orthonormal rows), capped by the motion
    /// cap and scaled down until `lo ≤ dq + s·Ng ≤ hi`, then added to `dq`.
    /// O(n·(rows + rank)): no pseudo-inverse, whatever the number of joints.
    /// Returns the scale applied (1 = the whole projected gradient).
    pub(crate) fn objective(
        &mut self,
        rows: Rows<'_>,
        e: &[f64],
        lo: &[f64],
        hi: &[f64],
        dq: &mut [f64],
    ) -> f64 {
        let n = self.n;
        let r = rows.rows();
        self.last_saturated.clear();
        if r == 0 {
            self.motion_cap = f64::INFINITY;
            self.last = false;
            return 1.0;
        }
        self.v.fill(0.0);
        for (i, ei) in e.iter().enumerate().take(r) {
            let row = rows.row(i);
            let nn = dot(row, row);
            if nn > 0.0 {
                let c = ei / nn;
                for (v, x) in self.v.iter_mut().zip(row) {
                    *v += c * x;
                }
            }
        }
        deflate(
            &mut self.v,
            &self.basis[..self.rank * n],
            &self.spans[..self.rank],
        );
        let largest = self.v.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
        let cap = if self.motion_cap.is_finite() && largest > self.motion_cap {
            self.motion_cap / largest
        } else {
            1.0
        };
        self.motion_cap = f64::INFINITY;
        // A joint that would cut the step below half its size is fixed
        // instead (saturation in the null space): the gradient is projected
        // off its axis too, and the rest moves.
        let mut sat = 0;
        let mut s;
        loop {
            let blocking;
            (s, blocking) = ratio_test(&self.v, dq, lo, hi, cap);
            let Some(j) = blocking else { break };
            if s >= 0.5 * cap || self.rank + sat >= n {
                break;
            }
            let upper = self.v[j] > 0.0;
            if !self.fix_joint(self.rank + sat, j) {
                break;
            }
            self.last_saturated.push((j, upper));
            sat += 1;
        }
        for (d, v) in dq.iter_mut().zip(&self.v) {
            *d += s * v;
        }
        if self.last {
            self.last = false;
            return s;
        }
        for i in 0..r {
            self.v.copy_from_slice(rows.row(i));
            let norm = dot(&self.v, &self.v).sqrt();
            deflate(
                &mut self.v,
                &self.basis[..self.rank * n],
                &self.spans[..self.rank],
            );
            if self.push(self.rank, norm) {
                self.rank += 1;
            }
        }
        s
    }

    /// From `dq`, a step along the projected gradient of the level's error
    /// `½‖e − A dq‖²`: g = Aᵀ(e − A dq) in the null space of the levels
    /// above, with every joint already at its bound along g fixed
    /// (saturation in the null space, [`STUCK`]), then the exact minimiser along g of the
    /// level's quadratic model, shortened to stay in the box. It never
    /// increases the model's error, keeps the levels above, and is zero
    /// only where no feasible direction decreases it (first-order
    /// stationarity in the box). The basis rows past `rank` are scratch.
    fn descend(&mut self, rows: Rows<'_>, e: &[f64], lo: &[f64], hi: &[f64], dq: &mut [f64]) {
        let n = self.n;
        let r = rows.rows();
        let (mut left, mut before) = (0.0, 0.0);
        for (i, rh) in self.rhs[..r].iter_mut().enumerate() {
            *rh = e[i] - rows.dot_row(i, dq);
            let b = e[i] - rows.dot_row(i, &self.base);
            left += *rh * *rh;
            before += b * b;
        }
        // Only a step that made (next to) no progress: a scaling s = 0, or
        // s = 1 with no motion (the saturated joints took the whole rank of
        // the level's rows, and nothing limits a step of zero). A partial
        // step (0 < s < 1) is SNS's own answer, kept: descending there too
        // moved an unreachable lowest level by the step cap in the null
        // space of the levels above every iteration, and their second-order
        // drift kept a reachable level 1 mm off.
        if left <= NO_PROGRESS * before {
            return;
        }
        self.v.fill(0.0);
        for (i, &c) in self.rhs[..r].iter().enumerate() {
            if c != 0.0 {
                for (v, x) in self.v.iter_mut().zip(rows.row(i)) {
                    *v += c * x;
                }
            }
        }
        deflate(
            &mut self.v,
            &self.basis[..self.rank * n],
            &self.spans[..self.rank],
        );
        let mut sat = 0;
        loop {
            // The exact line search on the model: min_s ‖res − s A g‖².
            let (mut num, mut den) = (0.0, 0.0);
            for (i, &c) in self.rhs[..r].iter().enumerate() {
                let ag = rows.dot_row(i, &self.v);
                num += c * ag;
                den += ag * ag;
            }
            if !(num > 0.0 && den > 0.0) {
                return;
            }
            let exact = num / den;
            let (s, blocking) = ratio_test(&self.v, dq, lo, hi, exact);
            let fix = match blocking {
                Some(j) if s <= STUCK * exact && self.rank + sat < n => j,
                _ => {
                    if s.is_finite() {
                        for (d, v) in dq.iter_mut().zip(&self.v) {
                            *d += s * v;
                        }
                    }
                    return;
                }
            };
            if !self.fix_joint(self.rank + sat, fix) {
                return;
            }
            sat += 1;
        }
    }

    /// Fixes joint `j` for the direction `v` (saturation in the null
    /// space): basis row `len` becomes e_j deflated against the rows before
    /// it and normalised, `v` loses its component along it (staying
    /// orthogonal to the basis) and `v_j` becomes 0. False when e_j is
    /// already in their span (nothing to fix).
    fn fix_joint(&mut self, len: usize, j: usize) -> bool {
        let n = self.n;
        let (done, rest) = self.basis.split_at_mut(len * n);
        let u = &mut rest[..n];
        u.fill(0.0);
        u[j] = 1.0;
        deflate(u, done, &self.spans[..len]);
        let norm = dot(u, u).sqrt();
        if norm <= RANK_TOL {
            return false;
        }
        for x in u.iter_mut() {
            *x /= norm;
        }
        self.spans[len] = span(u);
        let c = dot(&self.v, u);
        for (v, x) in self.v.iter_mut().zip(u.iter()) {
            *v -= c * x;
        }
        self.v[j] = 0.0;
        true
    }

    /// The best scaled step found, or no motion of this level (s < 0).
    fn use_best(&self, best: f64, dq: &mut [f64]) {
        if best >= 0.0 {
            for ((d, bi), ai) in dq.iter_mut().zip(&self.best_b).zip(&self.best_a) {
                *d = bi + best * ai;
            }
        } else {
            dq.copy_from_slice(&self.base);
        }
    }
}
