//! The QP differential-IK step on Clarabel, as a stand-alone API on dense data.
//!
//! ```text
//! minimise ½‖W(J d − dx)‖² + ½μ‖d‖²   s.t.  C d = −c,  lo ≤ d ≤ hi
//! ```
//!
//! is given to Clarabel in lifted form (`y = J d − dx` as extra variables, so `P` is
//! diagonal and `A` sparse, see `lifted.rs`), one solver kept alive and updated in place.
//! [`QpStep`] always runs the interior-point solver (it is the reference the IK rules'
//! exact path is checked against) and then polishes its answer: the bounds found active are
//! fixed and the rest solved exactly (see [`QpOptions::polish`]).

use jointly_core::solver::Rows;

use crate::engine::{Engine, PathCounts, QpPath};
use crate::error::QpError;
use crate::lifted::Layout;

/// Bounds whose magnitude is at least this value are treated as absent (infinite).
///
/// Clarabel needs finite data, and huge finite bounds hurt interior-point numerics; the
/// same threshold is used by Clarabel's own presolver.
pub const INFINITE_BOUND: f64 = 1e20;

/// One QP differential-IK problem instance: the data of a single step.
///
/// All matrices are dense and column-major. Dimensions (`n` variables, `m` task rows,
/// `p` equality rows) are fixed by the [`QpStep`] that solves the problem.
#[derive(Debug, Clone, Copy)]
pub struct QpProblem<'a> {
    /// Task Jacobian `J`, `m×n` column-major (`jacobian[j*m + k] = J[k, j]`).
    pub jacobian: &'a [f64],
    /// Task error `dx`, length `m`.
    pub task_error: &'a [f64],
    /// Per-row task weights `W = diag(w)`, length `m`; `None` means all ones. Only `w²`
    /// enters the objective.
    pub weights: Option<&'a [f64]>,
    /// Equality Jacobian `C`, `p×n` column-major (`eq_jacobian[j*p + k] = C[k, j]`);
    /// empty when `p = 0`.
    pub eq_jacobian: &'a [f64],
    /// Equality residual `c`, length `p`; the step enforces `C d = −c`.
    pub eq_residual: &'a [f64],
    /// Lower bounds `lo` of the step, length `n`; `-inf` (or `<= -INFINITE_BOUND`) means none.
    pub lower: &'a [f64],
    /// Upper bounds `hi` of the step, length `n`; `+inf` (or `>= INFINITE_BOUND`) means none.
    pub upper: &'a [f64],
    /// Damping `μ ≥ 0` of the regulariser `½μ‖d‖²`.
    pub damping: f64,
}

impl QpProblem<'_> {
    /// The objective `½‖W(J d − dx)‖² + ½μ‖d‖²` at `d` (with `n = d.len()` and
    /// `m = task_error.len()`).
    ///
    /// Returns NaN if the slices are inconsistent with those dimensions.
    pub fn objective(&self, d: &[f64]) -> f64 {
        let m = self.task_error.len();
        let n = d.len();
        if Some(self.jacobian.len()) != m.checked_mul(n)
            || self.weights.is_some_and(|w| w.len() != m)
        {
            return f64::NAN;
        }
        let mut task = 0.0;
        for (k, &dxk) in self.task_error.iter().enumerate() {
            let jd: f64 = d
                .iter()
                .enumerate()
                .map(|(j, &dj)| self.jacobian[j * m + k] * dj)
                .sum();
            let w = self.weights.map_or(1.0, |w| w[k]);
            let r = w * (jd - dxk);
            task += r * r;
        }
        let reg: f64 = d.iter().map(|x| x * x).sum();
        0.5 * task + 0.5 * self.damping * reg
    }

    /// `max_k |C[k,:] d + c[k]|`, the equality residual at `d` (0 when `p = 0`).
    ///
    /// Returns NaN if the slices are inconsistent with `n = d.len()` and
    /// `p = eq_residual.len()`.
    pub fn equality_residual(&self, d: &[f64]) -> f64 {
        let p = self.eq_residual.len();
        if Some(self.eq_jacobian.len()) != p.checked_mul(d.len()) {
            return f64::NAN;
        }
        let mut worst: f64 = 0.0;
        for (k, &ck) in self.eq_residual.iter().enumerate() {
            let cd: f64 = d
                .iter()
                .enumerate()
                .map(|(j, &dj)| self.eq_jacobian[j * p + k] * dj)
                .sum();
            worst = worst.max((cd + ck).abs());
        }
        worst
    }
}

/// The sparse LDLᵀ factorisation Clarabel uses for its KKT systems.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LinearSolver {
    /// Clarabel's choice (`"auto"`; QDLDL in this build).
    #[default]
    Auto,
    /// QDLDL (`"qdldl"`).
    Qdldl,
}

impl LinearSolver {
    /// Clarabel's name for it.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Auto => "auto",
            Self::Qdldl => "qdldl",
        }
    }
}

/// Options of the Clarabel solves; [`Default`] gives the recommended values (measured in
/// the README).
#[derive(Debug, Clone, PartialEq)]
pub struct QpOptions {
    /// Clarabel `max_iter` (default 100; these small QPs converge in about 8–15).
    pub max_iter: u32,
    /// Clarabel `tol_feas`, `tol_gap_abs`, `tol_gap_rel` (default `1e-11`). Clarabel's
    /// residuals are relative (normalised by `max(1, ‖b‖ + ‖x‖ + ‖s‖)`); the polish step
    /// makes the answer exact whatever this is, so it mostly decides how close to the bounds
    /// the interior point gets before the active set is read.
    pub tolerance: f64,
    /// Clarabel Ruiz equilibration (default `true`). The scaling is computed once, from
    /// the data of the first solve, and re-applied to every in-place update.
    pub equilibrate: bool,
    /// Clarabel presolve (default `false`). The lifted problem encodes an absent bound as
    /// `0·d ≤ 1`, so there is nothing to remove; on, it only costs its check.
    pub presolve: bool,
    /// Clarabel `direct_solve_method` (default [`LinearSolver::Auto`]).
    pub linear_solver: LinearSolver,
    /// Clarabel `static_regularization_constant` (default `1e-8`, Clarabel's).
    pub static_regularization: f64,
    /// Clarabel iterative refinement of each KKT solve (default `true`).
    pub iterative_refinement: bool,
    /// Before Clarabel, try the active-set method from the bounds the closed form crossed
    /// (when the closed form is tried first; default `true`). `false` sends every step
    /// that crosses a bound to Clarabel (to measure it).
    pub active_set: bool,
    /// After Clarabel, fix the bounds it found active and solve the rest exactly; keep that
    /// point when it verifies the QP's optimality conditions (default `true`). Needs a
    /// damping μ > 0 (the closed form divides by it); with μ = 0 Clarabel's answer is kept.
    pub polish: bool,
    /// Accept Clarabel's `AlmostSolved` (reduced accuracy) as a solution, provided the
    /// equality residual of the clamped step is at most
    /// [`almost_solved_tolerance`](Self::almost_solved_tolerance) (default `true`).
    pub accept_almost_solved: bool,
    /// Largest equality residual accepted with `AlmostSolved` (default `1e-8`).
    pub almost_solved_tolerance: f64,
    /// A constraint row counts as part of an infeasibility certificate when its dual value
    /// satisfies `|z_i| > certificate_threshold · max_j |z_j|` (default `1e-6`).
    pub certificate_threshold: f64,
    /// Reduce the rows read from the infeasibility certificate to an irreducible
    /// infeasible set with a deletion filter (a few extra solves, only when infeasible;
    /// default `true`). `false` reports the thresholded certificate rows as they are.
    pub minimize_infeasible_set: bool,
    /// Keep the Clarabel solver alive and update its data in place (default `true`).
    /// `false` rebuilds the solver (and its symbolic factorisation) on every solve; it
    /// exists to measure the difference.
    pub reuse_solver: bool,
}

impl Default for QpOptions {
    fn default() -> Self {
        Self {
            max_iter: 100,
            tolerance: 1e-11,
            equilibrate: true,
            presolve: false,
            linear_solver: LinearSolver::Auto,
            static_regularization: 1e-8,
            iterative_refinement: true,
            active_set: true,
            polish: true,
            accept_almost_solved: true,
            almost_solved_tolerance: 1e-8,
            certificate_threshold: 1e-6,
            minimize_infeasible_set: true,
            reuse_solver: true,
        }
    }
}

impl QpOptions {
    /// Checks every number.
    ///
    /// # Errors
    /// [`QpError::InvalidParameter`] naming the first bad option.
    pub fn validate(&self) -> Result<(), QpError> {
        let bad = |what| QpError::InvalidParameter {
            what,
            reason: "must be finite and > 0 (or >= 0 where noted)",
        };
        if !(self.tolerance.is_finite() && self.tolerance > 0.0) {
            return Err(bad("tolerance"));
        }
        if self.almost_solved_tolerance.is_nan() || self.almost_solved_tolerance < 0.0 {
            return Err(bad("almost_solved_tolerance"));
        }
        if !(self.certificate_threshold.is_finite() && self.certificate_threshold >= 0.0) {
            return Err(bad("certificate_threshold"));
        }
        if !(self.static_regularization.is_finite() && self.static_regularization >= 0.0) {
            return Err(bad("static_regularization"));
        }
        if self.max_iter == 0 {
            return Err(QpError::InvalidParameter {
                what: "max_iter",
                reason: "must be >= 1",
            });
        }
        Ok(())
    }
}

/// Counters of a [`QpStep`], see [`QpStep::stats`].
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct QpStats {
    /// Calls to [`QpStep::solve`] that reached Clarabel.
    pub solves: u64,
    /// Times the Clarabel solver was (re)built (setup, equilibration, symbolic factorisation).
    pub solver_builds: u64,
    /// Times the data was updated in place instead.
    pub in_place_updates: u64,
    /// Solves accepted with Clarabel's `AlmostSolved` status.
    pub almost_solved: u64,
    /// Interior-point iterations of the last solve.
    pub last_iterations: u32,
    /// Interior-point iterations over all solves.
    pub total_iterations: u64,
}

/// A reusable QP differential-IK step for fixed sizes `n`, `m`, `p`.
///
/// The Clarabel solver is built on the first [`solve`](Self::solve) (so that its
/// equilibration sees real data) and kept alive: later solves overwrite `P`, `q`, `A`
/// and `b` in place with Clarabel's data-update methods (presolve is disabled and
/// structural zeros are kept, which is what makes updates legal), reusing the symbolic
/// KKT factorisation. The returned step is clamped to `[lower, upper]`, so bounds hold
/// exactly.
///
/// # Examples
///
/// ```
/// use jointly_qp::{QpProblem, QpStep};
///
/// // 3 joints, a 3-row position task, one coupling constraint d0 - d1 = 0.
/// let (n, m, p) = (3, 3, 1);
/// let mut step = QpStep::new(n, m, p)?;
/// let jacobian = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]; // identity, column-major
/// let problem = QpProblem {
///     jacobian: &jacobian,
///     task_error: &[0.1, 0.0, 0.5],
///     weights: None,
///     eq_jacobian: &[1.0, -1.0, 0.0],
///     eq_residual: &[0.0],
///     lower: &[-0.2; 3],
///     upper: &[0.2; 3],
///     damping: 1e-6,
/// };
/// let d = step.solve(&problem)?;
/// assert!((d[0] - d[1]).abs() < 1e-9); // coupling holds
/// assert!((d[0] - 0.05).abs() < 1e-6); // least-squares compromise
/// assert!(d[2] <= 0.2 && d[2] > 0.2 - 1e-8); // at its upper bound, never beyond
/// # Ok::<(), jointly_qp::QpError>(())
/// ```
pub struct QpStep {
    n: usize,
    m: usize,
    p: usize,
    engine: Engine,
    /// J row-major (m × n) and C row-major (p × n).
    j_rows: Vec<f64>,
    c_rows: Vec<f64>,
    w2: Vec<f64>,
    c_rhs: Vec<f64>,
    last_path: Option<QpPath>,
    exact_first: bool,
}

impl std::fmt::Debug for QpStep {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("QpStep")
            .field("n", &self.n)
            .field("m", &self.m)
            .field("p", &self.p)
            .field("engine", &self.engine)
            .finish_non_exhaustive()
    }
}

impl QpStep {
    /// A step for `n ≥ 1` variables, `m ≥ 1` task rows and `p ≥ 0` equality rows, with
    /// [`QpOptions::default`].
    ///
    /// # Errors
    /// A zero `n` or `m`, or sizes whose buffers overflow.
    pub fn new(n: usize, m: usize, p: usize) -> Result<Self, QpError> {
        Self::with_options(n, m, p, QpOptions::default())
    }

    /// Like [`new`](Self::new) with explicit options.
    ///
    /// # Errors
    /// As [`new`](Self::new), and invalid options.
    pub fn with_options(n: usize, m: usize, p: usize, options: QpOptions) -> Result<Self, QpError> {
        if n == 0 {
            return Err(QpError::Dimension {
                what: "n",
                expected: 1,
                got: 0,
            });
        }
        if m == 0 {
            return Err(QpError::Dimension {
                what: "m",
                expected: 1,
                got: 0,
            });
        }
        let overflow = |what| QpError::InvalidParameter {
            what,
            reason: "size overflows usize",
        };
        let mn = m.checked_mul(n).ok_or(overflow("m*n"))?;
        let pn = p.checked_mul(n).ok_or(overflow("p*n"))?;
        // The KKT buffers hold p² and (p + m)·n entries.
        p.checked_mul(p)
            .and_then(|x| x.checked_add(mn))
            .and_then(|x| x.checked_add(pn))
            .filter(|&x| x < (1usize << 40))
            .ok_or(overflow("(p+m)·n + p²"))?;
        options.validate()?;
        let layout = Layout {
            n,
            dense_soft: vec![true; m],
            p,
            sparse_soft: false,
            pattern: vec![(0..p).collect(); n],
        };
        Ok(Self {
            n,
            m,
            p,
            engine: Engine::new(layout, options),
            j_rows: vec![0.0; mn],
            c_rows: vec![0.0; pn],
            w2: vec![1.0; m],
            c_rhs: vec![0.0; p],
            last_path: None,
            exact_first: false,
        })
    }

    /// Number of variables `n`.
    pub fn n(&self) -> usize {
        self.n
    }

    /// Number of task rows `m`.
    pub fn m(&self) -> usize {
        self.m
    }

    /// Number of equality rows `p`.
    pub fn p(&self) -> usize {
        self.p
    }

    /// Counters (solves, solver builds, in-place updates, iterations).
    pub fn stats(&self) -> QpStats {
        self.engine.stats()
    }

    /// How often the polished (exact) and the interior-point answers were returned.
    pub fn paths(&self) -> PathCounts {
        self.engine.counts()
    }

    /// Tries the closed-form solution first and calls Clarabel only when it leaves the box
    /// (what the IK rules do). Off by default: a `QpStep` is the interior-point reference.
    pub fn with_exact_first(mut self, on: bool) -> Self {
        self.exact_first = on;
        self
    }

    /// How the last successful solve was answered.
    pub fn last_path(&self) -> Option<QpPath> {
        self.last_path
    }

    /// Solves one step and returns `d` (length `n`), valid until the next call.
    ///
    /// `d` lies inside `[lower, upper]` exactly (it is clamped after the solve) and
    /// satisfies `C d = −c` to rounding when polished, to Clarabel's tolerance otherwise.
    /// Never panics; see [`QpError`] for the failures. After a Clarabel `AlmostSolved` the
    /// step is accepted when [`QpOptions::accept_almost_solved`] is set and its equality
    /// residual is at most [`QpOptions::almost_solved_tolerance`].
    ///
    /// # Errors
    /// Bad input (dimensions, non-finite values, negative damping), an empty box or an
    /// infeasible set of rows ([`QpError::Infeasible`], with the rows involved), and
    /// Clarabel's failures.
    pub fn solve(&mut self, problem: &QpProblem<'_>) -> Result<&[f64], QpError> {
        self.validate(problem)?;
        self.check_boxes(problem)?;
        let (n, m, p) = (self.n, self.m, self.p);
        for k in 0..m {
            for j in 0..n {
                self.j_rows[k * n + j] = problem.jacobian[j * m + k];
            }
            let w = problem.weights.map_or(1.0, |w| w[k]);
            self.w2[k] = w * w;
        }
        for k in 0..p {
            for j in 0..n {
                self.c_rows[k * n + j] = problem.eq_jacobian[j * p + k];
            }
            self.c_rhs[k] = -problem.eq_residual[k];
        }
        let (Some(dense), Some(sparse)) =
            (Rows::new(&self.j_rows, m, n), Rows::new(&self.c_rows, p, n))
        else {
            return Err(QpError::Solver("internal buffer sizes".into()));
        };
        let data = crate::lifted::LiftedData {
            dense,
            dense_rhs: problem.task_error,
            dense_weight: &self.w2,
            sparse,
            sparse_rhs: &self.c_rhs,
            sparse_weight: 1.0,
            lower: problem.lower,
            upper: problem.upper,
            damping: problem.damping,
        };
        self.last_path = Some(self.engine.solve(&data, self.exact_first)?);
        Ok(self.engine.d())
    }

    fn validate(&self, pr: &QpProblem<'_>) -> Result<(), QpError> {
        let (n, m, p) = (self.n, self.m, self.p);
        let len = |what, s: &[f64], expected| {
            if s.len() == expected {
                Ok(())
            } else {
                Err(QpError::Dimension {
                    what,
                    expected,
                    got: s.len(),
                })
            }
        };
        len("jacobian", pr.jacobian, self.j_rows.len())?;
        len("task_error", pr.task_error, m)?;
        if let Some(w) = pr.weights {
            len("weights", w, m)?;
        }
        len("eq_jacobian", pr.eq_jacobian, self.c_rows.len())?;
        len("eq_residual", pr.eq_residual, p)?;
        len("lower", pr.lower, n)?;
        len("upper", pr.upper, n)?;

        let finite = |what, s: &[f64]| match s.iter().position(|x| !x.is_finite()) {
            None => Ok(()),
            Some(index) => Err(QpError::NonFinite { what, index }),
        };
        finite("jacobian", pr.jacobian)?;
        finite("task_error", pr.task_error)?;
        if let Some(w) = pr.weights {
            finite("weights", w)?;
        }
        finite("eq_jacobian", pr.eq_jacobian)?;
        finite("eq_residual", pr.eq_residual)?;
        if let Some(index) = pr
            .lower
            .iter()
            .position(|&x| x.is_nan() || x == f64::INFINITY)
        {
            return Err(QpError::NonFinite {
                what: "lower",
                index,
            });
        }
        if let Some(index) = pr
            .upper
            .iter()
            .position(|&x| x.is_nan() || x == f64::NEG_INFINITY)
        {
            return Err(QpError::NonFinite {
                what: "upper",
                index,
            });
        }
        if !pr.damping.is_finite() {
            return Err(QpError::NonFinite {
                what: "damping",
                index: 0,
            });
        }
        if pr.damping < 0.0 {
            return Err(QpError::InvalidParameter {
                what: "damping",
                reason: "must be >= 0",
            });
        }
        Ok(())
    }

    /// Empty boxes are infeasible without asking Clarabel.
    fn check_boxes(&self, pr: &QpProblem<'_>) -> Result<(), QpError> {
        if pr.lower.iter().zip(pr.upper).all(|(lo, hi)| lo <= hi) {
            return Ok(());
        }
        let vars: Vec<usize> = (0..self.n).filter(|&i| pr.lower[i] > pr.upper[i]).collect();
        Err(QpError::Infeasible {
            equality_rows: Vec::new(),
            lower_bound_vars: vars.clone(),
            upper_bound_vars: vars,
        })
    }
}

/// Fills the box `lower = max(q_min − q, −v_max·dt)`, `upper = min(q_max − q, v_max·dt)`
/// for the step `d` of joint positions `q`.
///
/// `q_min` may be `-inf`, `q_max` and `v_max` may be `+inf` (no limit). When `q` lies
/// outside `[q_min, q_max]` by more than `v_max·dt` the formula gives an empty box; it is
/// then collapsed onto the velocity limit pointing back into the range (e.g. `q > q_max`
/// gives `lower = upper = −v_max·dt`), so the QP stays feasible and the joint returns
/// towards its limits as fast as allowed.
#[allow(clippy::too_many_arguments)]
pub fn box_bounds(
    q: &[f64],
    q_min: &[f64],
    q_max: &[f64],
    v_max: &[f64],
    dt: f64,
    lower: &mut [f64],
    upper: &mut [f64],
) -> Result<(), QpError> {
    let n = q.len();
    for (what, len) in [
        ("q_min", q_min.len()),
        ("q_max", q_max.len()),
        ("v_max", v_max.len()),
        ("lower", lower.len()),
        ("upper", upper.len()),
    ] {
        if len != n {
            return Err(QpError::Dimension {
                what,
                expected: n,
                got: len,
            });
        }
    }
    if !(dt.is_finite() && dt > 0.0) {
        return Err(QpError::InvalidParameter {
            what: "dt",
            reason: "must be finite and > 0",
        });
    }
    for i in 0..n {
        if !q[i].is_finite() {
            return Err(QpError::NonFinite {
                what: "q",
                index: i,
            });
        }
        if q_min[i].is_nan() || q_min[i] == f64::INFINITY {
            return Err(QpError::NonFinite {
                what: "q_min",
                index: i,
            });
        }
        if q_max[i].is_nan() || q_max[i] == f64::NEG_INFINITY {
            return Err(QpError::NonFinite {
                what: "q_max",
                index: i,
            });
        }
        if v_max[i].is_nan() || v_max[i] < 0.0 {
            return Err(QpError::InvalidParameter {
                what: "v_max",
                reason: "must be >= 0",
            });
        }
        if q_min[i] > q_max[i] {
            return Err(QpError::InvalidParameter {
                what: "q_min",
                reason: "q_min > q_max",
            });
        }
        let step = v_max[i] * dt;
        let mut lo = (q_min[i] - q[i]).max(-step);
        let mut hi = (q_max[i] - q[i]).min(step);
        if lo > hi {
            if q[i] > q_max[i] {
                hi = lo;
            } else {
                lo = hi;
            }
        }
        lower[i] = lo;
        upper[i] = hi;
    }
    Ok(())
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;

    fn identity_problem<'a>(
        j: &'a [f64],
        dx: &'a [f64],
        lo: &'a [f64],
        hi: &'a [f64],
    ) -> QpProblem<'a> {
        QpProblem {
            jacobian: j,
            task_error: dx,
            weights: None,
            eq_jacobian: &[],
            eq_residual: &[],
            lower: lo,
            upper: hi,
            damping: 0.0,
        }
    }

    const I3: [f64; 9] = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0];

    #[test]
    fn identity_task_returns_task_error() {
        let mut s = QpStep::new(3, 3, 0).unwrap();
        let pr = identity_problem(&I3, &[0.1, -0.2, 0.3], &[-1.0; 3], &[1.0; 3]);
        let d = s.solve(&pr).unwrap();
        for (a, b) in d.iter().zip([0.1, -0.2, 0.3]) {
            assert!((a - b).abs() < 1e-9, "{a} vs {b}");
        }
    }

    #[test]
    fn infinite_bounds_are_accepted() {
        let mut s = QpStep::new(3, 3, 0).unwrap();
        let lo = [f64::NEG_INFINITY, -1e30, -1.0];
        let hi = [f64::INFINITY, 1e30, 0.05];
        let pr = identity_problem(&I3, &[2.0, -3.0, 0.3], &lo, &hi);
        let d = s.solve(&pr).unwrap().to_vec();
        assert!((d[0] - 2.0).abs() < 1e-8 && (d[1] + 3.0).abs() < 1e-8);
        assert!(d[2] <= 0.05 && d[2] > 0.05 - 1e-8);
        // Switch bounds between finite and infinite: layout stays fixed, update in place.
        let pr = identity_problem(&I3, &[2.0, -3.0, 0.3], &[-0.5; 3], &[f64::INFINITY; 3]);
        let d = s.solve(&pr).unwrap();
        assert!((d[0] - 2.0).abs() < 1e-8 && (d[2] - 0.3).abs() < 1e-8);
        assert!(d[1] >= -0.5 && d[1] < -0.5 + 1e-8);
        assert_eq!(s.stats().solver_builds, 1);
        assert_eq!(s.stats().in_place_updates, 1);
    }

    #[test]
    fn rejects_bad_inputs_without_panicking() {
        assert!(matches!(
            QpStep::new(0, 3, 0),
            Err(QpError::Dimension { what: "n", .. })
        ));
        assert!(matches!(
            QpStep::new(3, 0, 0),
            Err(QpError::Dimension { what: "m", .. })
        ));
        assert!(QpStep::new(usize::MAX, 3, 0).is_err());
        let mut s = QpStep::new(3, 3, 1).unwrap();
        let mut pr = identity_problem(&I3, &[0.0; 3], &[-1.0; 3], &[1.0; 3]);
        assert!(matches!(
            s.solve(&pr),
            Err(QpError::Dimension {
                what: "eq_jacobian",
                ..
            })
        ));
        pr.eq_jacobian = &[1.0, 0.0, 0.0];
        assert!(matches!(
            s.solve(&pr),
            Err(QpError::Dimension {
                what: "eq_residual",
                ..
            })
        ));
        pr.eq_residual = &[f64::NAN];
        assert_eq!(
            s.solve(&pr).unwrap_err(),
            QpError::NonFinite {
                what: "eq_residual",
                index: 0
            }
        );
        pr.eq_residual = &[0.0];
        pr.task_error = &[0.0, f64::INFINITY, 0.0];
        assert_eq!(
            s.solve(&pr).unwrap_err(),
            QpError::NonFinite {
                what: "task_error",
                index: 1
            }
        );
        pr.task_error = &[0.0; 3];
        pr.lower = &[-1.0, f64::NAN, 0.0];
        assert_eq!(
            s.solve(&pr).unwrap_err(),
            QpError::NonFinite {
                what: "lower",
                index: 1
            }
        );
        pr.lower = &[-1.0; 3];
        pr.damping = -1.0;
        assert!(matches!(
            s.solve(&pr),
            Err(QpError::InvalidParameter {
                what: "damping",
                ..
            })
        ));
        pr.damping = f64::NAN;
        assert!(matches!(
            s.solve(&pr),
            Err(QpError::NonFinite {
                what: "damping",
                ..
            })
        ));
        pr.damping = 0.0;
        pr.weights = Some(&[1.0]);
        assert!(matches!(
            s.solve(&pr),
            Err(QpError::Dimension {
                what: "weights",
                ..
            })
        ));
        pr.weights = None;
        assert!(s.solve(&pr).is_ok());
    }

    #[test]
    fn empty_box_is_reported_without_solving() {
        let mut s = QpStep::new(3, 3, 0).unwrap();
        let pr = identity_problem(&I3, &[0.0; 3], &[0.0, 0.2, 0.0], &[1.0, 0.1, 1.0]);
        assert_eq!(
            s.solve(&pr).unwrap_err(),
            QpError::Infeasible {
                equality_rows: vec![],
                lower_bound_vars: vec![1],
                upper_bound_vars: vec![1]
            }
        );
        assert_eq!(s.stats().solves, 0);
    }

    #[test]
    fn box_bounds_helper() {
        let q = [0.0, 1.0, -1.0, 0.5];
        let qmin = [-1.0, -0.5, -0.5, f64::NEG_INFINITY];
        let qmax = [0.05, 0.5, 0.5, f64::INFINITY];
        let vmax = [1.0, 1.0, 1.0, f64::INFINITY];
        let (mut lo, mut hi) = ([0.0; 4], [0.0; 4]);
        box_bounds(&q, &qmin, &qmax, &vmax, 0.1, &mut lo, &mut hi).unwrap();
        assert_eq!(lo[0], -0.1);
        assert_eq!(hi[0], 0.05);
        // outside above by more than one step: forced back at full speed
        assert_eq!((lo[1], hi[1]), (-0.1, -0.1));
        assert_eq!((lo[2], hi[2]), (0.1, 0.1));
        assert_eq!((lo[3], hi[3]), (f64::NEG_INFINITY, f64::INFINITY));
        assert!(box_bounds(&q, &qmin, &qmax, &vmax, 0.0, &mut lo, &mut hi).is_err());
        assert!(box_bounds(&q, &qmin[..3], &qmax, &vmax, 0.1, &mut lo, &mut hi).is_err());
    }

    #[test]
    fn objective_and_residual_helpers() {
        let pr = QpProblem {
            jacobian: &I3,
            task_error: &[1.0, 0.0, 0.0],
            weights: Some(&[2.0, 1.0, 1.0]),
            eq_jacobian: &[1.0, 1.0, 0.0],
            eq_residual: &[-1.0],
            lower: &[-1.0; 3],
            upper: &[1.0; 3],
            damping: 0.5,
        };
        // ½·(2·(0−1))² + ½·0.5·0 = 2
        assert!((pr.objective(&[0.0; 3]) - 2.0).abs() < 1e-15);
        assert!((pr.equality_residual(&[1.0, 0.0, 0.0])).abs() < 1e-15);
        assert!(pr.objective(&[0.0; 2]).is_nan());
    }

    #[test]
    fn step_is_send() {
        fn is_send<T: Send>() {}
        is_send::<QpStep>();
    }
}
