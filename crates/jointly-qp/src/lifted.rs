//! The bounded path: the QP on Clarabel in lifted form.
//!
//! Clarabel solves `min ½xᵀPx + qᵀx  s.t.  Ax + s = b, s ∈ K`. The step QP
//!
//! ```text
//! minimise ½ μ ‖d‖² + ½ Σ_soft w_i (R_i d − r_i)²   s.t.  R_k d = r_k (hard rows),  lo ≤ d ≤ hi
//! ```
//!
//! is given to it with one extra variable per soft row, `y_i = R_i d − r_i`:
//!
//! * `x = [d; y]`, `P = diag(μ·1, w)` (diagonal), `q = 0`;
//! * zero-cone rows `R_i d − y_i = r_i` (soft) and `R_k d = r_k` (hard): the dense task
//!   rows first, then the sparse coupling rows with only their structural non-zeros;
//! * non-negative-cone rows `−d ≤ −lo`, `d ≤ hi` (an absent bound keeps its row with a zero
//!   coefficient and `b = 1`, so the sparsity pattern never changes and Clarabel's in-place
//!   updates stay valid).
//!
//! With `P` diagonal and `A` as sparse as the couplings, Clarabel's sparse LDLᵀ costs what
//! the non-zeros cost, instead of the dense n × n `JᵀJ` block of the plain formulation.
//!
//! The coupling pattern is given at construction; a non-zero outside it (a constraint whose
//! gradient reaches a joint it did not reach before) widens the pattern and rebuilds the
//! solver once.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};
use jointly_core::solver::Rows;

use crate::error::QpError;
use crate::step::{INFINITE_BOUND, QpOptions, QpStats};

/// Which rows of a [`Lifted`] QP are soft (lifted with a weight) and where the couplings
/// have non-zeros.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Layout {
    /// Variables.
    pub n: usize,
    /// Per dense row: soft (true) or hard.
    pub dense_soft: Vec<bool>,
    /// Sparse rows.
    pub p: usize,
    /// Whether the sparse rows are soft.
    pub sparse_soft: bool,
    /// `pattern[j]`: the sparse rows with a (structural) non-zero in column j, increasing.
    pub pattern: Vec<Vec<usize>>,
}

impl Layout {
    /// Dense rows.
    pub fn md(&self) -> usize {
        self.dense_soft.len()
    }
}

/// The data of one bounded solve.
#[derive(Debug, Clone, Copy)]
pub(crate) struct LiftedData<'a> {
    /// Dense rows (at most `layout.md()`; missing rows are zero rows).
    pub dense: Rows<'a>,
    /// Their right-hand sides.
    pub dense_rhs: &'a [f64],
    /// The weight of each soft dense row (entries of hard rows are ignored).
    pub dense_weight: &'a [f64],
    /// Sparse rows, `p × n`.
    pub sparse: Rows<'a>,
    /// Their right-hand sides.
    pub sparse_rhs: &'a [f64],
    /// The weight of the sparse rows when soft.
    pub sparse_weight: f64,
    /// Lower bounds of d.
    pub lower: &'a [f64],
    /// Upper bounds of d.
    pub upper: &'a [f64],
    /// μ.
    pub damping: f64,
}

/// Clarabel on the lifted QP, one solver kept alive and updated in place.
pub(crate) struct Lifted {
    layout: Layout,
    options: QpOptions,
    solver: Option<DefaultSolver<f64>>,
    stats: QpStats,
    ns: usize,
    rows: usize,
    p_colptr: Vec<usize>,
    p_rowval: Vec<usize>,
    p_nz: Vec<f64>,
    q: Vec<f64>,
    a_colptr: Vec<usize>,
    a_rowval: Vec<usize>,
    a_nz: Vec<f64>,
    b: Vec<f64>,
    cones: Vec<SupportedConeT<f64>>,
    /// Index into `a_nz` of dense entry (i, j): `dense_idx[j * md + i]`.
    dense_idx: Vec<usize>,
    /// Index into `a_nz` of the sparse entries of column j, in `layout.pattern[j]` order.
    sparse_idx: Vec<Vec<usize>>,
    lo_idx: Vec<usize>,
    hi_idx: Vec<usize>,
    /// The soft variable of each dense row (`usize::MAX` for a hard row) and of each sparse row.
    dense_y: Vec<usize>,
    sparse_y: Vec<usize>,
    x: Vec<f64>,
    /// Whether the structure above is built (at the first solve: most QP solvers
    /// never call Clarabel).
    built: bool,
}

impl std::fmt::Debug for Lifted {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Lifted")
            .field("layout", &self.layout)
            .field("solver_built", &self.solver.is_some())
            .field("stats", &self.stats)
            .finish_non_exhaustive()
    }
}

/// Rows in the Clarabel problem of the lifted layout.
pub(crate) enum Row {
    /// A dense row.
    Dense,
    /// Sparse row k.
    Sparse(usize),
    /// Lower bound of variable j.
    Lower(usize),
    /// Upper bound of variable j.
    Upper(usize),
}

impl Lifted {
    /// The QP for `layout`.
    pub(crate) fn new(layout: Layout, options: QpOptions) -> Self {
        Self {
            layout,
            options,
            solver: None,
            stats: QpStats::default(),
            ns: 0,
            rows: 0,
            p_colptr: Vec::new(),
            p_rowval: Vec::new(),
            p_nz: Vec::new(),
            q: Vec::new(),
            a_colptr: Vec::new(),
            a_rowval: Vec::new(),
            a_nz: Vec::new(),
            b: Vec::new(),
            cones: Vec::new(),
            dense_idx: Vec::new(),
            sparse_idx: Vec::new(),
            lo_idx: Vec::new(),
            hi_idx: Vec::new(),
            dense_y: Vec::new(),
            sparse_y: Vec::new(),
            x: Vec::new(),
            built: false,
        }
    }

    /// Counters.
    pub(crate) fn stats(&self) -> QpStats {
        self.stats
    }

    /// The layout.
    pub(crate) fn layout(&self) -> &Layout {
        &self.layout
    }

    /// Builds the fixed CSC structure of P and A for the layout.
    fn structure(&mut self) {
        self.built = true;
        let l = &self.layout;
        let (n, md, p) = (l.n, l.md(), l.p);
        self.dense_y = vec![usize::MAX; md];
        self.sparse_y = vec![usize::MAX; p];
        let mut ns = 0;
        for (i, soft) in l.dense_soft.iter().enumerate() {
            if *soft {
                self.dense_y[i] = n + ns;
                ns += 1;
            }
        }
        if l.sparse_soft {
            for k in 0..p {
                self.sparse_y[k] = n + ns;
                ns += 1;
            }
        }
        self.ns = ns;
        let nv = n + ns;
        let eq = md + p;
        self.rows = eq + 2 * n;
        self.p_colptr = (0..=nv).collect();
        self.p_rowval = (0..nv).collect();
        self.p_nz = vec![0.0; nv];
        self.q = vec![0.0; nv];
        self.a_colptr = Vec::with_capacity(nv + 1);
        self.a_rowval = Vec::new();
        self.dense_idx = vec![0; md * n];
        self.sparse_idx = vec![Vec::new(); n];
        self.lo_idx = vec![0; n];
        self.hi_idx = vec![0; n];
        self.a_colptr.push(0);
        for j in 0..n {
            for i in 0..md {
                self.dense_idx[j * md + i] = self.a_rowval.len();
                self.a_rowval.push(i);
            }
            for &k in &l.pattern[j] {
                self.sparse_idx[j].push(self.a_rowval.len());
                self.a_rowval.push(md + k);
            }
            self.lo_idx[j] = self.a_rowval.len();
            self.a_rowval.push(eq + j);
            self.hi_idx[j] = self.a_rowval.len();
            self.a_rowval.push(eq + n + j);
            self.a_colptr.push(self.a_rowval.len());
        }
        for (i, &y) in self.dense_y.iter().enumerate() {
            if y != usize::MAX {
                self.a_rowval.push(i);
                self.a_colptr.push(self.a_rowval.len());
            }
        }
        for (k, &y) in self.sparse_y.iter().enumerate() {
            if y != usize::MAX {
                self.a_rowval.push(md + k);
                self.a_colptr.push(self.a_rowval.len());
            }
        }
        self.a_nz = vec![0.0; self.a_rowval.len()];
        // The y columns: −1 each (they come after every d column).
        let first_y = self.a_colptr[n];
        for v in &mut self.a_nz[first_y..] {
            *v = -1.0;
        }
        self.b = vec![0.0; self.rows];
        self.cones.clear();
        if eq > 0 {
            self.cones.push(SupportedConeT::ZeroConeT(eq));
        }
        self.cones.push(SupportedConeT::NonnegativeConeT(2 * n));
        self.x = vec![0.0; n];
        self.solver = None;
    }

    /// Widens the coupling pattern with every non-zero of `sparse` outside it; true when
    /// it changed (the structure is then rebuilt).
    fn widen(&mut self, sparse: Rows<'_>) -> bool {
        let (n, p) = (self.layout.n, self.layout.p);
        let mut changed = false;
        for j in 0..n {
            for k in 0..p.min(sparse.rows()) {
                if sparse.get(k, j) != 0.0 && self.layout.pattern[j].binary_search(&k).is_err() {
                    let at = self.layout.pattern[j].partition_point(|&r| r < k);
                    self.layout.pattern[j].insert(at, k);
                    changed = true;
                }
            }
        }
        if changed || !self.built {
            self.structure();
        }
        changed
    }

    /// Writes P, A, b for `data`.
    fn assemble(&mut self, data: &LiftedData<'_>) {
        let l = &self.layout;
        let (n, md, p) = (l.n, l.md(), l.p);
        let eq = md + p;
        for v in &mut self.p_nz[..n] {
            *v = data.damping;
        }
        for (i, &y) in self.dense_y.iter().enumerate() {
            if y != usize::MAX {
                self.p_nz[y] = data.dense_weight.get(i).copied().unwrap_or(1.0);
            }
        }
        for &y in &self.sparse_y {
            if y != usize::MAX {
                self.p_nz[y] = data.sparse_weight;
            }
        }
        let dr = data.dense.rows().min(md);
        for j in 0..n {
            for i in 0..md {
                self.a_nz[self.dense_idx[j * md + i]] =
                    if i < dr { data.dense.get(i, j) } else { 0.0 };
            }
            for (t, &k) in l.pattern[j].iter().enumerate() {
                self.a_nz[self.sparse_idx[j][t]] = data.sparse.get(k, j);
            }
            let (lo, hi) = (data.lower[j], data.upper[j]);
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
            self.a_nz[self.lo_idx[j]] = a_lo;
            self.a_nz[self.hi_idx[j]] = a_hi;
            self.b[eq + j] = b_lo;
            self.b[eq + n + j] = b_hi;
        }
        for i in 0..md {
            self.b[i] = if i < dr { data.dense_rhs[i] } else { 0.0 };
        }
        for k in 0..p {
            self.b[md + k] = data.sparse_rhs[k];
        }
    }

    fn settings(&self) -> Result<DefaultSettings<f64>, QpError> {
        let o = &self.options;
        let tol = o.tolerance;
        DefaultSettingsBuilder::default()
            .verbose(false)
            .presolve_enable(o.presolve)
            .input_sparse_dropzeros(false)
            .equilibrate_enable(o.equilibrate)
            .max_iter(o.max_iter)
            .tol_feas(tol)
            .tol_gap_abs(tol)
            .tol_gap_rel(tol)
            .direct_solve_method(o.linear_solver.as_str().to_string())
            .static_regularization_constant(o.static_regularization)
            .iterative_refinement_enable(o.iterative_refinement)
            .build()
            .map_err(|e| QpError::Solver(format!("settings rejected: {e}")))
    }

    /// Solves; on success the step is [`Lifted::x`] (clamped into the box).
    ///
    /// # Errors
    /// Clarabel's statuses as [`QpError`] (see [`map_status`]).
    pub(crate) fn solve(&mut self, data: &LiftedData<'_>) -> Result<(), QpError> {
        self.widen(data.sparse);
        self.assemble(data);
        let reuse = self.options.reuse_solver;
        let updated = match (&mut self.solver, reuse) {
            (Some(solver), true) => solver
                .update_P(&self.p_nz)
                .and_then(|()| solver.update_A(&self.a_nz))
                .and_then(|()| solver.update_b(&self.b))
                .is_ok(),
            _ => false,
        };
        if updated {
            self.stats.in_place_updates += 1;
        } else {
            self.build()?;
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
        map_status(status, iterations)?;
        let n = self.layout.n;
        for (j, (xj, &v)) in self.x.iter_mut().zip(&solver.solution.x[..n]).enumerate() {
            if !v.is_finite() {
                return Err(QpError::NumericalError { iterations });
            }
            *xj = v.max(data.lower[j]).min(data.upper[j]);
        }
        if status == SolverStatus::AlmostSolved {
            self.stats.almost_solved += 1;
        }
        Ok(())
    }

    /// Whether the last solve was `AlmostSolved` (reduced accuracy).
    pub(crate) fn almost(&self) -> bool {
        self.solver
            .as_ref()
            .is_some_and(|s| s.solution.status == SolverStatus::AlmostSolved)
    }

    fn build(&mut self) -> Result<(), QpError> {
        self.solver = None;
        let settings = self.settings()?;
        let nv = self.layout.n + self.ns;
        let pm = CscMatrix::new(
            nv,
            nv,
            self.p_colptr.clone(),
            self.p_rowval.clone(),
            self.p_nz.clone(),
        );
        let am = CscMatrix::new(
            self.rows,
            nv,
            self.a_colptr.clone(),
            self.a_rowval.clone(),
            self.a_nz.clone(),
        );
        let solver = DefaultSolver::new(&pm, &self.q, &am, &self.b, &self.cones, settings)
            .map_err(|e| QpError::Solver(format!("setup failed: {e}")))?;
        self.solver = Some(solver);
        self.stats.solver_builds += 1;
        Ok(())
    }

    /// The step of the last successful solve.
    pub(crate) fn x(&self) -> &[f64] {
        &self.x
    }

    /// Whether bound row `row` (a [`Row::Lower`] or [`Row::Upper`]) is active in the last
    /// solution: its dual exceeds its slack (strict complementarity).
    pub(crate) fn bound_active(&self, row: Row) -> bool {
        let (n, eq) = (self.layout.n, self.layout.md() + self.layout.p);
        let r = match row {
            Row::Lower(j) => eq + j,
            Row::Upper(j) => eq + n + j,
            _ => return false,
        };
        let Some(s) = self.solver.as_ref() else {
            return false;
        };
        match (s.solution.z.get(r), s.solution.s.get(r)) {
            (Some(z), Some(sl)) => z.is_finite() && sl.is_finite() && *z > *sl,
            _ => false,
        }
    }

    /// The dual (multiplier) of bound row `row` in the last solution (0 for other rows or
    /// before a solve).
    pub(crate) fn bound_dual(&self, row: Row) -> f64 {
        let (n, eq) = (self.layout.n, self.layout.md() + self.layout.p);
        let r = match row {
            Row::Lower(j) => eq + j,
            Row::Upper(j) => eq + n + j,
            _ => return 0.0,
        };
        self.solver
            .as_ref()
            .and_then(|s| s.solution.z.get(r).copied())
            .filter(|z| z.is_finite())
            .unwrap_or(0.0)
    }

    /// The rows of an infeasibility certificate of the last solve (see
    /// [`crate::QpStep`]'s documentation): thresholded duals, reduced to an irreducible
    /// set with a deletion filter when [`QpOptions::minimize_infeasible_set`] is set.
    pub(crate) fn certificate(&mut self, data: &LiftedData<'_>) -> Vec<Row> {
        let l = &self.layout;
        let (n, md, p) = (l.n, l.md(), l.p);
        let eq = md + p;
        let rows = self.rows;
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
        // Soft rows cannot take part (their y is free); absent bounds neither.
        for (i, &y) in self.dense_y.iter().enumerate() {
            if y != usize::MAX {
                z[i] = 0.0;
            }
        }
        if l.sparse_soft {
            z[md..eq].fill(0.0);
        }
        for j in 0..n {
            if data.lower[j] <= -INFINITE_BOUND {
                z[eq + j] = 0.0;
            }
            if data.upper[j] >= INFINITE_BOUND {
                z[eq + n + j] = 0.0;
            }
            let common = z[eq + j].min(z[eq + n + j]).max(0.0);
            z[eq + j] -= common;
            z[eq + n + j] -= common;
        }
        let zmax = z.iter().fold(0.0_f64, |acc, zr| acc.max(zr.abs()));
        let thr = self.options.certificate_threshold * zmax;
        let mut keep: Vec<bool> = z.iter().map(|zr| zmax > 0.0 && zr.abs() > thr).collect();
        if self.options.minimize_infeasible_set && zmax > 0.0 {
            for (r, &k) in keep.iter().enumerate() {
                if !k {
                    self.set_row_enabled(r, false, data);
                }
            }
            if self.resolve_is_infeasible() {
                let mut order: Vec<usize> = (0..rows).filter(|&r| keep[r]).collect();
                // bounds before equality rows, each by increasing multiplier
                order.sort_by(|&a, &b| {
                    (a < eq)
                        .cmp(&(b < eq))
                        .then(z[a].abs().total_cmp(&z[b].abs()))
                });
                for r in order {
                    self.set_row_enabled(r, false, data);
                    if self.resolve_is_infeasible() {
                        keep[r] = false;
                    } else {
                        self.set_row_enabled(r, true, data);
                    }
                }
            }
        }
        (0..rows)
            .filter(|&r| keep[r])
            .map(|r| {
                if r < md {
                    Row::Dense
                } else if r < eq {
                    Row::Sparse(r - md)
                } else if r < eq + n {
                    Row::Lower(r - eq)
                } else {
                    Row::Upper(r - eq - n)
                }
            })
            .collect()
    }

    /// Enables (with `data`) or disables (`0·d = 0`, resp. `0·d ≤ 1`) row `r` of A, b.
    fn set_row_enabled(&mut self, r: usize, enabled: bool, data: &LiftedData<'_>) {
        let l = &self.layout;
        let (n, md, p) = (l.n, l.md(), l.p);
        let eq = md + p;
        if r < md {
            for j in 0..n {
                self.a_nz[self.dense_idx[j * md + r]] = if enabled && r < data.dense.rows() {
                    data.dense.get(r, j)
                } else {
                    0.0
                };
            }
            self.b[r] = if enabled && r < data.dense.rows() {
                data.dense_rhs[r]
            } else {
                0.0
            };
        } else if r < eq {
            let k = r - md;
            for j in 0..n {
                if let Ok(t) = l.pattern[j].binary_search(&k) {
                    self.a_nz[self.sparse_idx[j][t]] =
                        if enabled { data.sparse.get(k, j) } else { 0.0 };
                }
            }
            self.b[r] = if enabled { data.sparse_rhs[k] } else { 0.0 };
        } else if r < eq + n {
            let j = r - eq;
            let on = enabled && data.lower[j] > -INFINITE_BOUND;
            self.a_nz[self.lo_idx[j]] = if on { -1.0 } else { 0.0 };
            self.b[r] = if on { -data.lower[j] } else { 1.0 };
        } else if r < eq + 2 * n {
            let j = r - eq - n;
            let on = enabled && data.upper[j] < INFINITE_BOUND;
            self.a_nz[self.hi_idx[j]] = if on { 1.0 } else { 0.0 };
            self.b[r] = if on { data.upper[j] } else { 1.0 };
        }
    }

    /// Pushes the current A, b, solves, and reports whether Clarabel proved primal
    /// infeasibility (any failure counts as "not proven").
    fn resolve_is_infeasible(&mut self) -> bool {
        if self.solver.is_none() || !self.options.reuse_solver {
            if self.build().is_err() {
                return false;
            }
        } else if let Some(solver) = self.solver.as_mut()
            && solver
                .update_A(&self.a_nz)
                .and_then(|()| solver.update_b(&self.b))
                .is_err()
        {
            return false;
        }
        let Some(solver) = self.solver.as_mut() else {
            return false;
        };
        solver.solve();
        matches!(
            solver.solution.status,
            SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible
        )
    }
}

/// Maps a Clarabel status: `Ok` for `Solved` and `AlmostSolved` (the caller checks the
/// accuracy of the latter), `PrimalInfeasible`/`AlmostPrimalInfeasible` to
/// [`QpError::Infeasible`] with no rows yet (the caller reads the certificate), the rest to
/// the matching failure.
///
/// # Errors
/// Every status but `Solved` and `AlmostSolved`.
pub(crate) fn map_status(status: SolverStatus, iterations: u32) -> Result<(), QpError> {
    match status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => Ok(()),
        SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
            Err(QpError::Infeasible {
                equality_rows: Vec::new(),
                lower_bound_vars: Vec::new(),
                upper_bound_vars: Vec::new(),
            })
        }
        SolverStatus::DualInfeasible | SolverStatus::AlmostDualInfeasible => {
            Err(QpError::Unbounded)
        }
        SolverStatus::MaxIterations => Err(QpError::MaxIterations { iterations }),
        SolverStatus::MaxTime => Err(QpError::Solver(format!(
            "time limit reached after {iterations} iterations"
        ))),
        SolverStatus::NumericalError => Err(QpError::NumericalError { iterations }),
        SolverStatus::InsufficientProgress => Err(QpError::InsufficientProgress { iterations }),
        SolverStatus::CallbackTerminated => Err(QpError::Solver(format!(
            "stopped by a callback after {iterations} iterations"
        ))),
        SolverStatus::Unsolved => Err(QpError::Solver("Clarabel did not run".into())),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_clarabel_status_maps_to_its_meaning() {
        use SolverStatus as S;
        assert!(map_status(S::Solved, 5).is_ok());
        assert!(map_status(S::AlmostSolved, 5).is_ok());
        for s in [S::PrimalInfeasible, S::AlmostPrimalInfeasible] {
            assert!(matches!(map_status(s, 5), Err(QpError::Infeasible { .. })));
        }
        for s in [S::DualInfeasible, S::AlmostDualInfeasible] {
            assert_eq!(map_status(s, 5), Err(QpError::Unbounded));
        }
        assert_eq!(
            map_status(S::MaxIterations, 7),
            Err(QpError::MaxIterations { iterations: 7 })
        );
        assert_eq!(
            map_status(S::NumericalError, 7),
            Err(QpError::NumericalError { iterations: 7 })
        );
        assert_eq!(
            map_status(S::InsufficientProgress, 7),
            Err(QpError::InsufficientProgress { iterations: 7 })
        );
        for (s, text) in [
            (S::MaxTime, "time limit"),
            (S::CallbackTerminated, "callback"),
            (S::Unsolved, "did not run"),
        ] {
            match map_status(s, 7) {
                Err(QpError::Solver(m)) => assert!(m.contains(text), "{m}"),
                other => panic!("{s:?}: {other:?}"),
            }
        }
    }
}
