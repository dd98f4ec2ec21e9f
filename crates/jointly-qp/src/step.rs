//! The QP differential-IK step on Clarabel.
//!
//! Clarabel solves `min ½xᵀPx + qᵀx  s.t.  Ax + s = b, s ∈ K`. This module maps
//!
//! ```text
//! minimise ½‖W(J d − dx)‖² + ½μ‖d‖²   s.t.  C d = −c,  lo ≤ d ≤ hi
//! ```
//!
//! onto it with
//!
//! * `P = JᵀW²J + μI` (upper triangle, dense pattern, `n(n+1)/2` stored entries),
//! * `q = −JᵀW²dx`,
//! * `A = [C; −I; I]`, `b = [−c; −lo; hi]`, `K = {0}ᵖ × ℝ₊²ⁿ`.
//!
//! The row layout is fixed: row `k < p` is equality row `k`, row `p + i` is the
//! lower bound of variable `i`, row `p + n + i` its upper bound. An infinite bound
//! keeps its row but with a zero coefficient and `b = 1` (`0·d ≤ 1`, always
//! satisfied), so that the sparsity pattern of `A` never changes and Clarabel's
//! in-place data updates (`update_P`, `update_q`, `update_A`, `update_b`) stay valid.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};

use crate::error::QpError;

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

/// Options of a [`QpStep`]; [`Default`] gives the recommended values.
#[derive(Debug, Clone, PartialEq)]
pub struct QpOptions {
    /// Clarabel `max_iter` (default 100; these small QPs converge in about 8–15).
    pub max_iter: u32,
    /// Clarabel `tol_feas`, `tol_gap_abs`, `tol_gap_rel` (default `1e-11`), so that
    /// `|C d + c| < 1e-10` on well-conditioned problems. Clarabel's relative
    /// residual is normalised by `max(1, ‖b‖ + ‖x‖ + ‖s‖)`.
    pub tolerance: f64,
    /// Clarabel Ruiz equilibration (default `true`). The scaling is computed once, from
    /// the data of the first solve, and re-applied to every in-place update.
    pub equilibrate: bool,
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
            accept_almost_solved: true,
            almost_solved_tolerance: 1e-8,
            certificate_threshold: 1e-6,
            minimize_infeasible_set: true,
            reuse_solver: true,
        }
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
    options: QpOptions,
    solver: Option<DefaultSolver<f64>>,
    stats: QpStats,
    // CSC structure (fixed) and values (rewritten every solve).
    p_colptr: Vec<usize>,
    p_rowval: Vec<usize>,
    p_nz: Vec<f64>,
    q: Vec<f64>,
    a_colptr: Vec<usize>,
    a_rowval: Vec<usize>,
    a_nz: Vec<f64>,
    b: Vec<f64>,
    cones: Vec<SupportedConeT<f64>>,
    // scratch
    wj: Vec<f64>,
    wdx: Vec<f64>,
    d: Vec<f64>,
}

impl std::fmt::Debug for QpStep {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("QpStep")
            .field("n", &self.n)
            .field("m", &self.m)
            .field("p", &self.p)
            .field("options", &self.options)
            .field("solver_built", &self.solver.is_some())
            .field("stats", &self.stats)
            .finish_non_exhaustive()
    }
}

impl QpStep {
    /// A step for `n ≥ 1` variables, `m ≥ 1` task rows and `p ≥ 0` equality rows, with
    /// [`QpOptions::default`].
    pub fn new(n: usize, m: usize, p: usize) -> Result<Self, QpError> {
        Self::with_options(n, m, p, QpOptions::default())
    }

    /// Like [`new`](Self::new) with explicit options.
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
        let wj_len = m.checked_mul(n).ok_or(overflow("m*n"))?;
        let p_nnz = n
            .checked_add(1)
            .and_then(|n1| n1.checked_mul(n))
            .map(|x| x / 2)
            .ok_or(overflow("n(n+1)/2"))?;
        let rows = n
            .checked_mul(2)
            .and_then(|x| x.checked_add(p))
            .ok_or(overflow("p+2n"))?;
        let a_nnz = p
            .checked_add(2)
            .and_then(|x| x.checked_mul(n))
            .ok_or(overflow("(p+2)n"))?;
        let opt_ok = options.tolerance.is_finite()
            && options.tolerance > 0.0
            && options.almost_solved_tolerance >= 0.0
            && options.certificate_threshold.is_finite()
            && options.certificate_threshold >= 0.0;
        if !opt_ok {
            return Err(QpError::InvalidParameter {
                what: "options",
                reason: "tolerances must be finite and non-negative (tolerance > 0)",
            });
        }

        // P: upper triangle, column j holds rows 0..=j.
        let mut p_colptr = Vec::with_capacity(n + 1);
        let mut p_rowval = Vec::with_capacity(p_nnz);
        p_colptr.push(0);
        for j in 0..n {
            p_rowval.extend(0..=j);
            p_colptr.push(p_rowval.len());
        }
        // A = [C; -I; I]: column j holds rows 0..p, p+j, p+n+j.
        let mut a_colptr = Vec::with_capacity(n + 1);
        let mut a_rowval = Vec::with_capacity(a_nnz);
        a_colptr.push(0);
        for j in 0..n {
            a_rowval.extend(0..p);
            a_rowval.push(p + j);
            a_rowval.push(p + n + j);
            a_colptr.push(a_rowval.len());
        }
        let mut cones = Vec::with_capacity(2);
        if p > 0 {
            cones.push(SupportedConeT::ZeroConeT(p));
        }
        cones.push(SupportedConeT::NonnegativeConeT(2 * n));

        Ok(Self {
            n,
            m,
            p,
            options,
            solver: None,
            stats: QpStats::default(),
            p_colptr,
            p_rowval,
            p_nz: vec![0.0; p_nnz],
            q: vec![0.0; n],
            a_colptr,
            a_rowval,
            a_nz: vec![0.0; a_nnz],
            b: vec![0.0; rows],
            cones,
            wj: vec![0.0; wj_len],
            wdx: vec![0.0; m],
            d: vec![0.0; n],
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

    /// The options in use.
    pub fn options(&self) -> &QpOptions {
        &self.options
    }

    /// Counters (solves, solver builds, in-place updates, iterations).
    pub fn stats(&self) -> QpStats {
        self.stats
    }

    /// Drops the Clarabel solver: the next solve rebuilds it (and recomputes the
    /// equilibration from that solve's data). Useful after the data scale changed a lot.
    pub fn reset(&mut self) {
        self.solver = None;
    }

    /// Solves one step and returns `d` (length `n`), valid until the next call.
    ///
    /// `d` lies inside `[lower, upper]` exactly (it is clamped after the solve) and
    /// satisfies `C d = −c` to Clarabel's tolerance. Never panics; see [`QpError`] for the
    /// failures. After a Clarabel `AlmostSolved` the step is accepted when
    /// [`QpOptions::accept_almost_solved`] is set and its equality residual is at most
    /// [`QpOptions::almost_solved_tolerance`].
    ///
    /// Heap use: in-place solves allocate nothing in this crate; Clarabel itself
    /// allocates a small, fixed number of blocks per solve (see the crate docs).
    pub fn solve(&mut self, problem: &QpProblem<'_>) -> Result<&[f64], QpError> {
        self.validate(problem)?;
        self.check_boxes(problem)?;
        self.assemble(problem);

        let updated = match (&mut self.solver, self.options.reuse_solver) {
            (Some(solver), true) => {
                let r = solver
                    .update_P(&self.p_nz)
                    .and_then(|()| solver.update_q(&self.q))
                    .and_then(|()| solver.update_A(&self.a_nz))
                    .and_then(|()| solver.update_b(&self.b));
                match r {
                    Ok(()) => true,
                    // Cannot happen with our settings; fall back to a rebuild.
                    Err(_) => false,
                }
            }
            _ => false,
        };
        if updated {
            self.stats.in_place_updates += 1;
        } else {
            self.solver = None;
            let settings = self.settings()?;
            let pm = CscMatrix::new(
                self.n,
                self.n,
                self.p_colptr.clone(),
                self.p_rowval.clone(),
                self.p_nz.clone(),
            );
            let am = CscMatrix::new(
                self.b.len(),
                self.n,
                self.a_colptr.clone(),
                self.a_rowval.clone(),
                self.a_nz.clone(),
            );
            let solver = DefaultSolver::new(&pm, &self.q, &am, &self.b, &self.cones, settings)
                .map_err(|e| QpError::Solver(format!("setup failed: {e}")))?;
            self.solver = Some(solver);
            self.stats.solver_builds += 1;
        }
        let Some(solver) = self.solver.as_mut() else {
            return Err(QpError::Solver("solver missing after setup".into()));
        };

        solver.solve();
        self.stats.solves += 1;
        let iterations = solver.solution.iterations;
        self.stats.last_iterations = iterations;
        self.stats.total_iterations += u64::from(iterations);

        let status = solver.solution.status;
        match status {
            SolverStatus::Solved | SolverStatus::AlmostSolved => {}
            SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
                return Err(self.certificate(problem));
            }
            SolverStatus::DualInfeasible | SolverStatus::AlmostDualInfeasible => {
                return Err(QpError::Unbounded);
            }
            SolverStatus::MaxIterations => return Err(QpError::MaxIterations { iterations }),
            SolverStatus::NumericalError => return Err(QpError::NumericalError { iterations }),
            SolverStatus::InsufficientProgress => {
                return Err(QpError::InsufficientProgress { iterations });
            }
            other => return Err(QpError::Solver(format!("unexpected status {other:?}"))),
        }

        for (i, (di, &xi)) in self.d.iter_mut().zip(&solver.solution.x).enumerate() {
            if !xi.is_finite() {
                return Err(QpError::NumericalError { iterations });
            }
            // max/min (not clamp): never panics; infinite bounds are no-ops.
            *di = xi.max(problem.lower[i]).min(problem.upper[i]);
        }
        if status == SolverStatus::AlmostSolved {
            let equality_residual = problem.equality_residual(&self.d);
            if !self.options.accept_almost_solved
                || equality_residual.is_nan()
                || equality_residual > self.options.almost_solved_tolerance
            {
                return Err(QpError::AlmostSolved { equality_residual });
            }
            self.stats.almost_solved += 1;
        }
        Ok(&self.d)
    }

    fn settings(&self) -> Result<DefaultSettings<f64>, QpError> {
        let tol = self.options.tolerance;
        DefaultSettingsBuilder::default()
            .verbose(false)
            .presolve_enable(false)
            .input_sparse_dropzeros(false)
            .equilibrate_enable(self.options.equilibrate)
            .max_iter(self.options.max_iter)
            .tol_feas(tol)
            .tol_gap_abs(tol)
            .tol_gap_rel(tol)
            .build()
            .map_err(|e| QpError::Solver(format!("settings rejected: {e}")))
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
        len("jacobian", pr.jacobian, self.wj.len())?;
        len("task_error", pr.task_error, m)?;
        if let Some(w) = pr.weights {
            len("weights", w, m)?;
        }
        len("eq_jacobian", pr.eq_jacobian, self.a_nz.len() - 2 * n)?;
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

    fn assemble(&mut self, pr: &QpProblem<'_>) {
        let (n, m, p) = (self.n, self.m, self.p);
        // W J and W dx.
        for k in 0..m {
            let w = pr.weights.map_or(1.0, |w| w[k]);
            self.wdx[k] = w * pr.task_error[k];
            for j in 0..n {
                self.wj[j * m + k] = w * pr.jacobian[j * m + k];
            }
        }
        // P = (WJ)ᵀ(WJ) + μI, upper triangle by columns; q = −(WJ)ᵀ(W dx).
        let mut idx = 0;
        for j in 0..n {
            let cj = &self.wj[j * m..(j + 1) * m];
            for i in 0..=j {
                let ci = &self.wj[i * m..(i + 1) * m];
                let mut v: f64 = ci.iter().zip(cj).map(|(a, b)| a * b).sum();
                if i == j {
                    v += pr.damping;
                }
                self.p_nz[idx] = v;
                idx += 1;
            }
            self.q[j] = -cj.iter().zip(&self.wdx).map(|(a, b)| a * b).sum::<f64>();
        }
        // A = [C; −I; I] and b = [−c; −lo; hi]; absent bounds become 0·d ≤ 1.
        let mut idx = 0;
        for j in 0..n {
            self.a_nz[idx..idx + p].copy_from_slice(&pr.eq_jacobian[j * p..(j + 1) * p]);
            idx += p;
            let lo = pr.lower[j];
            let hi = pr.upper[j];
            let (a_lo, b_lo) = if lo > -INFINITE_BOUND {
                (-1.0, -lo)
            } else {
                (0.0, 1.0)
            };
            let (a_hi, b_hi) = if hi < INFINITE_BOUND {
                (1.0, hi)
            } else {
                (0.0, 1.0)
            };
            self.a_nz[idx] = a_lo;
            self.a_nz[idx + 1] = a_hi;
            idx += 2;
            self.b[p + j] = b_lo;
            self.b[p + n + j] = b_hi;
        }
        for (bk, ck) in self.b[..p].iter_mut().zip(pr.eq_residual) {
            *bk = -ck;
        }
    }

    /// Reads the rows involved in a primal-infeasibility certificate from the duals `z`.
    ///
    /// 1. Rows of absent bounds are ignored, and for each variable the common part
    ///    `min(z_lo, z_hi)` of its two bound multipliers is removed (it cancels in `Aᵀz`
    ///    and only weakens `bᵀz`, so the reduced vector is still a certificate).
    /// 2. Rows with `|z_i| > certificate_threshold · max|z|` are the candidates.
    /// 3. With [`QpOptions::minimize_infeasible_set`], a deletion filter re-solves with
    ///    only the candidate rows enabled, then drops each candidate whose removal keeps
    ///    the problem infeasible (bounds first, smallest multiplier first), leaving an
    ///    irreducible infeasible set. This costs a few extra solves, on the error path only.
    fn certificate(&mut self, pr: &QpProblem<'_>) -> QpError {
        let (n, p) = (self.n, self.p);
        let rows = p + 2 * n;
        let mut z: Vec<f64> = match self.solver.as_ref() {
            Some(s) => s.solution.z.clone(),
            None => Vec::new(),
        };
        z.resize(rows, 0.0);
        for zr in &mut z {
            if !zr.is_finite() {
                *zr = 0.0;
            }
        }
        for i in 0..n {
            if pr.lower[i] <= -INFINITE_BOUND {
                z[p + i] = 0.0;
            }
            if pr.upper[i] >= INFINITE_BOUND {
                z[p + n + i] = 0.0;
            }
            let common = z[p + i].min(z[p + n + i]).max(0.0);
            z[p + i] -= common;
            z[p + n + i] -= common;
        }
        let zmax = z.iter().fold(0.0_f64, |acc, zr| acc.max(zr.abs()));
        let thr = self.options.certificate_threshold * zmax;
        let mut keep: Vec<bool> = z.iter().map(|zr| zmax > 0.0 && zr.abs() > thr).collect();

        if self.options.minimize_infeasible_set && zmax > 0.0 {
            // Disable all non-candidates; the candidates alone must still be infeasible.
            for (r, &k) in keep.iter().enumerate() {
                if !k {
                    self.set_row_enabled(r, false, pr);
                }
            }
            if self.resolve_is_infeasible() {
                let mut order: Vec<usize> = (0..rows).filter(|&r| keep[r]).collect();
                // bounds before equality rows, each by increasing multiplier
                order.sort_by(|&a, &b| {
                    (a < p)
                        .cmp(&(b < p))
                        .then(z[a].abs().total_cmp(&z[b].abs()))
                });
                for r in order {
                    self.set_row_enabled(r, false, pr);
                    if self.resolve_is_infeasible() {
                        keep[r] = false;
                    } else {
                        self.set_row_enabled(r, true, pr);
                    }
                }
            }
        }
        QpError::Infeasible {
            equality_rows: (0..p).filter(|&k| keep[k]).collect(),
            lower_bound_vars: (0..n).filter(|&i| keep[p + i]).collect(),
            upper_bound_vars: (0..n).filter(|&i| keep[p + n + i]).collect(),
        }
    }

    /// Enables (with the data of `pr`) or disables (`0·d = 0`, resp. `0·d ≤ 1`) row `r`
    /// in the assembled `A`, `b`.
    fn set_row_enabled(&mut self, r: usize, enabled: bool, pr: &QpProblem<'_>) {
        let (n, p) = (self.n, self.p);
        let stride = p + 2;
        if r < p {
            for j in 0..n {
                self.a_nz[j * stride + r] = if enabled {
                    pr.eq_jacobian[j * p + r]
                } else {
                    0.0
                };
            }
            self.b[r] = if enabled { -pr.eq_residual[r] } else { 0.0 };
        } else if r < p + n {
            let i = r - p;
            let on = enabled && pr.lower[i] > -INFINITE_BOUND;
            self.a_nz[i * stride + p] = if on { -1.0 } else { 0.0 };
            self.b[r] = if on { -pr.lower[i] } else { 1.0 };
        } else if r < p + 2 * n {
            let i = r - p - n;
            let on = enabled && pr.upper[i] < INFINITE_BOUND;
            self.a_nz[i * stride + p + 1] = if on { 1.0 } else { 0.0 };
            self.b[r] = if on { pr.upper[i] } else { 1.0 };
        }
    }

    /// Pushes the current `A`, `b` into the solver, solves, and reports whether Clarabel
    /// proved primal infeasibility (any failure counts as "not proven").
    fn resolve_is_infeasible(&mut self) -> bool {
        let Some(solver) = self.solver.as_mut() else {
            return false;
        };
        if solver
            .update_A(&self.a_nz)
            .and_then(|()| solver.update_b(&self.b))
            .is_err()
        {
            return false;
        }
        solver.solve();
        matches!(
            solver.solution.status,
            SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible
        )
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
