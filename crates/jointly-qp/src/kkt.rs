//! The exact path: equality-constrained damped least squares in closed form.
//!
//! Over the step `d` (n variables, some of them possibly fixed at given values),
//!
//! ```text
//! minimise  ½ μ ‖d‖² + ½ Σ_soft w_i (R_i d − r_i)²      subject to  R_k d = r_k  (hard rows)
//! ```
//!
//! with two groups of rows: *sparse* rows `C` (joint couplings: a few non-zeros each,
//! possibly as many rows as joints) and *dense* rows `J` (task rows: few, every entry set).
//! Each row is hard (an equality) or soft (weight `w`). Lifting the soft residuals
//! `y_i = R_i d − r_i` and eliminating `d = Rᵀ λ̃` gives the (p + m)×(p + m) system
//!
//! ```text
//! (R Rᵀ + D) λ̃ = r,      D = diag(μ / w_i for a soft row, 0 for a hard row),      d = Rᵀ λ̃,
//! ```
//!
//! solved by a block factorisation that puts the sparse rows first: `C Cᵀ + D_C = L Lᵀ`
//! (a sparse Cholesky factorisation on a symbolic pattern, so a banded or block-diagonal
//! coupling Gram matrix costs what its non-zeros cost), `W = L⁻¹ C Jᵀ`, and the small dense
//! Schur complement `J Jᵀ + D_J − Wᵀ W`. Nothing of size n × n is formed. The coupling rows
//! are read once per QP step ([`Kkt::load`], O(p·n): their non-zeros by rows and columns,
//! and the factor's pattern with every variable free, which contains the pattern for every
//! subset of free variables); a solve on a set of free variables (the active-set method
//! runs several per step) then costs O(nnz) for the coupling rows and their factor and
//! O(m²·n) for the task rows, nothing proportional to p·n or p².
//!
//! Hard rows that are linearly dependent (a zero pivot) are dropped, as a truncated
//! pseudo-inverse would; the caller checks the hard residual afterwards. Everything is
//! allocated at construction: a solve allocates nothing.
//!
//! For a fixed variable `j` the unconstrained optimum would move it by `R_{:,j}ᵀ λ̃`
//! ([`Kkt::desired`]); the sign of `R_{:,j}ᵀ λ̃ − d_j` is the sign of the multiplier of the
//! bound that holds it, which is what the active-set checks read.

use jointly_core::solver::Rows;

/// Relative size of a pivot below which a hard row counts as dependent on the rows before.
const DROP: f64 = 1e-12;
/// A hard-row residual (relative to 1 + |rhs|) above which the step is projected back.
const REFINE: f64 = 1e-15;
/// At most this many projections (each reuses the factor: two triangular solves).
const REFINE_STEPS: usize = 2;
/// The dense path pads rows of at most this many entries to 8 or 16 (loops of a width
/// known when compiling); longer rows are read in place, the couplings by their non-zeros.
const PADDED_WIDTH: usize = 16;
/// No entry in the elimination tree.
const NONE: usize = usize::MAX;
/// With at most this many rows (sparse capacity + dense capacity), the rows are solved
/// together by a dense Cholesky factorisation of `R_F R_Fᵀ + D` (Harmony: 2 couplings and
/// 3 task rows; an arm without couplings): the sparse machinery costs more than it saves.
const SMALL_ROWS: usize = 12;

/// Runs `$body` for k = 0, 1, …, `$q` − 1 (or down from `$q` − 1 with `rev`) with k a
/// constant, so that the loops inside, bounded by k and `Q`, unroll; at most
/// [`SMALL_ROWS`] rows.
macro_rules! for_each_row {
    ($q:expr, $k:ident => $body:block) => {
        for_each_row!(@ $q, $k, $body; 0 1 2 3 4 5 6 7 8 9 10 11)
    };
    (rev $q:expr, $k:ident => $body:block) => {
        for_each_row!(@ $q, $k, $body; 11 10 9 8 7 6 5 4 3 2 1 0)
    };
    (@ $q:expr, $k:ident, $body:block; $($n:literal)*) => {
        $(if $n < $q {
            let $k: usize = $n;
            $body
        })*
    };
}

/// The right-hand side of the loaded sparse rows ([`Kkt::load`]) in one solve: `C d = rhs`
/// (hard, `diag = 0`) or soft with `diag = μ / w` on every row.
#[derive(Debug, Clone, Copy)]
pub(crate) struct SparseRows<'a> {
    /// Right-hand side, length p.
    pub rhs: &'a [f64],
    /// Regularisation of every row (0 for hard rows).
    pub diag: f64,
}

/// The dense rows of one solve, each with its own regularisation (0 = hard).
#[derive(Debug, Clone, Copy)]
pub(crate) struct DenseRows<'a> {
    /// The rows, `m × n` row-major.
    pub rows: Rows<'a>,
    /// Right-hand side, length m.
    pub rhs: &'a [f64],
    /// Regularisation per row, length m.
    pub diag: &'a [f64],
}

/// Why the exact path gave no answer.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum KktFailure {
    /// The task block is not positive definite (a hard dense row dependent on the others
    /// beyond the drop threshold, or non-finite data).
    Singular,
}

/// Buffers of the exact solver for up to `cap_sparse` sparse rows and `cap_dense` dense
/// rows on `n` variables (module docs: [`Kkt::load`] once per step, then
/// [`Kkt::solve_loaded`] per set of free variables).
#[derive(Debug, Clone)]
pub(crate) struct Kkt {
    n: usize,
    cap_sparse: usize,
    cap_dense: usize,
    /// The loaded sparse rows by rows: row k holds `row_col/row_val[row_ptr[k]..row_ptr[k+1]]`.
    row_ptr: Vec<usize>,
    row_col: Vec<usize>,
    row_val: Vec<f64>,
    /// ... and by columns (row indices increasing).
    col_ptr: Vec<usize>,
    col_row: Vec<usize>,
    col_val: Vec<f64>,
    /// Next free slot of each column while the column lists are built.
    col_fill: Vec<usize>,
    /// Scratch for `C_F C_Fᵀ + D_C` (lower triangle, `p × p` row-major). Zero outside a
    /// factorisation: the factorisation clears every entry it touched.
    kcc: Vec<f64>,
    /// The strictly lower part of `L` by columns (row indices and values); the pattern is
    /// the symbolic one of [`Kkt::load`], the values those of the last solve.
    l_ptr: Vec<usize>,
    l_row: Vec<usize>,
    l_val: Vec<f64>,
    l_diag: Vec<f64>,
    dropped: Vec<bool>,
    /// Elimination tree while the pattern is built: first child and next sibling.
    child: Vec<usize>,
    sibling: Vec<usize>,
    mark: Vec<usize>,
    /// `W = L⁻¹ C Jᵀ`, one length-p column per dense row.
    w: Vec<f64>,
    /// The dense Schur complement, `m × m` row-major, overwritten by its factor.
    s: Vec<f64>,
    s_dropped: Vec<bool>,
    /// Solution `λ̃` (sparse rows first, then dense rows).
    lam: Vec<f64>,
    y: Vec<f64>,
    rhs: Vec<f64>,
    /// The right-hand side of the last solve.
    rhs0: Vec<f64>,
    /// Sparse rows loaded.
    loaded: usize,
    p: usize,
    m: usize,
    dropped_rows: usize,
    sparse_dropped: usize,
    /// Whether the rows are few enough for the dense path ([`SMALL_ROWS`]); then the
    /// loaded sparse rows are `c_dense` (p × n row-major) and the factor is `gram`.
    small: bool,
    c_dense: Vec<f64>,
    /// `R_F R_Fᵀ + D` over all rows (sparse first), `(p + m)²` row-major, overwritten by
    /// its Cholesky factor.
    gram: Vec<f64>,
    g_dropped: Vec<bool>,
    /// The hard sparse rows' residual ([`Kkt::sparse_residual`]) of the last solve's `d`,
    /// when the solve computed it (the dense path's all-free solve does).
    last_sparse_residual: Option<f64>,
    /// Tests: the dense path's general solve ([`Kkt::solve_small`]).
    force_general: bool,
    /// The dense path with fixed variables: the rows' free columns (`(p + m) × n`) and
    /// the free part of the step.
    compact: Vec<f64>,
    d_compact: Vec<f64>,
    /// The factor and rows of the last solve, kept for [`Kkt::resolve`].
    kept: Kept,
}

/// What [`Kkt::resolve`] reads: the factor `L` of the last dense-path all-free solve
/// (row-major `q × q`, dependent hard rows as identity rows, marked in `dropped`) and its
/// `q` rows (couplings first, row-major `q × n`). Kept only when asked
/// ([`Kkt::keep_next`]): copying them costs about 100 instructions a solve.
#[derive(Debug, Clone, Default)]
struct Kept {
    /// Keep the next solve's factor and rows.
    on: bool,
    /// Whether `l` and `rows` are those of the last solve.
    valid: bool,
    q: usize,
    p: usize,
    /// The coupling rows are hard (projected back onto after the solve).
    hard_sparse: bool,
    l: Box<[[f64; SMALL_ROWS]; SMALL_ROWS]>,
    rows: Vec<f64>,
    dropped: [bool; SMALL_ROWS],
}

impl Kept {
    /// For `n` variables and up to `q` rows of the dense path.
    fn new(n: usize, q: usize) -> Self {
        Self {
            rows: vec![0.0; q.min(SMALL_ROWS) * n],
            ..Self::default()
        }
    }

    /// Keeps the factor `g` of [`fixed_kernel`] and `rows` (each at least `n` long;
    /// their first `n` entries are kept).
    fn store<const Q: usize, R: AsRef<[f64]>>(
        &mut self,
        g: &[[f64; Q]; Q],
        dropped: &[bool; Q],
        rows: &[R; Q],
        n: usize,
        p: usize,
        hard_sparse: bool,
    ) {
        if Q > SMALL_ROWS || self.rows.len() < Q * n {
            self.valid = false;
            return;
        }
        for (a, row) in g.iter().enumerate() {
            self.l[a][..Q].copy_from_slice(row);
        }
        for (a, row) in rows.iter().enumerate() {
            self.rows[a * n..(a + 1) * n].copy_from_slice(&row.as_ref()[..n]);
        }
        self.dropped[..Q].copy_from_slice(dropped);
        (self.q, self.p, self.hard_sparse) = (Q, p, hard_sparse);
        self.valid = true;
    }
}

impl Kkt {
    /// Buffers for `n` variables, up to `cap_sparse` sparse and `cap_dense` dense rows.
    pub(crate) fn new(n: usize, cap_sparse: usize, cap_dense: usize) -> Self {
        let small = cap_sparse + cap_dense <= SMALL_ROWS;
        let (cap_sparse_lists, cap_tri) = if small {
            (0, 0)
        } else {
            (cap_sparse, cap_sparse * cap_sparse.saturating_sub(1) / 2)
        };
        let tri = cap_tri;
        let q = cap_sparse + cap_dense;
        Self {
            small,
            c_dense: vec![0.0; if small { cap_sparse * n } else { 0 }],
            gram: vec![0.0; if small { q * q } else { 0 }],
            g_dropped: vec![false; if small { q } else { 0 }],
            n,
            cap_sparse,
            cap_dense,
            // (the dense path keeps the rows' non-zeros too, for its all-free solve)
            row_ptr: vec![0; cap_sparse + 1],
            row_col: vec![0; cap_sparse * n],
            row_val: vec![0.0; cap_sparse * n],
            col_ptr: vec![0; n + 1],
            col_row: vec![0; cap_sparse_lists * n],
            col_val: vec![0.0; cap_sparse_lists * n],
            col_fill: vec![0; n],
            kcc: vec![0.0; cap_sparse_lists * cap_sparse_lists],
            l_ptr: vec![0; cap_sparse_lists + 1],
            l_row: vec![0; tri],
            l_val: vec![0.0; tri],
            l_diag: vec![0.0; cap_sparse],
            dropped: vec![false; cap_sparse],
            child: vec![NONE; cap_sparse],
            sibling: vec![NONE; cap_sparse],
            mark: vec![NONE; cap_sparse],
            w: vec![0.0; cap_sparse * cap_dense],
            s: vec![0.0; cap_dense * cap_dense],
            s_dropped: vec![false; cap_dense],
            lam: vec![0.0; cap_sparse + cap_dense],
            y: vec![0.0; cap_sparse],
            rhs: vec![0.0; cap_sparse + cap_dense],
            rhs0: vec![0.0; cap_sparse + cap_dense],
            loaded: 0,
            p: 0,
            m: 0,
            dropped_rows: 0,
            sparse_dropped: 0,
            last_sparse_residual: None,
            force_general: false,
            compact: vec![0.0; if small { q * n } else { 0 }],
            d_compact: vec![0.0; if small { n } else { 0 }],
            kept: if small {
                Kept::new(n, q)
            } else {
                Kept::default()
            },
        }
    }

    /// Keep the factor and rows of the next solves (while `on`) for [`Kkt::resolve`].
    /// Only the dense path's solves with every variable free keep them.
    pub(crate) fn keep_next(&mut self, on: bool) {
        self.kept.on = on;
    }

    /// Forgets the kept factor (the step it gave was not used as it was).
    pub(crate) fn forget_kept(&mut self) {
        self.kept.valid = false;
    }

    /// A chord step: the solution of the last kept solve's system (its factor and rows,
    /// [`Kkt::keep_next`]) for the new right-hand sides `sparse_rhs` (p) and `dense_rhs`
    /// (m), projected back onto the hard coupling rows of that system as the solve does,
    /// into `d[..n]`. No factorisation: about 150 instructions for Harmony's 5 × 8.
    ///
    /// # Errors
    /// [`KktFailure::Singular`] when nothing is kept, a right-hand side is too short or
    /// the step is not finite.
    pub(crate) fn resolve(
        &self,
        sparse_rhs: &[f64],
        dense_rhs: &[f64],
        d: &mut [f64],
    ) -> Result<(), KktFailure> {
        let k = &self.kept;
        let (q, n) = (k.q.min(SMALL_ROWS), self.n);
        let p = k.p.min(q);
        if !k.valid || sparse_rhs.len() < p || dense_rhs.len() < q - p || d.len() < n {
            return Err(KktFailure::Singular);
        }
        let mut lam = [0.0; SMALL_ROWS];
        lam[..p].copy_from_slice(&sparse_rhs[..p]);
        lam[p..q].copy_from_slice(&dense_rhs[..q - p]);
        fixed_solve(&k.l, &k.dropped, &mut lam, q);
        let d = &mut d[..n];
        let row = |a: usize| &k.rows[a * n..(a + 1) * n];
        let add_row = |d: &mut [f64], a: usize, s: f64| {
            for (dj, v) in d.iter_mut().zip(row(a)) {
                *dj += v * s;
            }
        };
        d.fill(0.0);
        for (a, &la) in lam[..q].iter().enumerate() {
            if la != 0.0 {
                add_row(d, a, la);
            }
        }
        if p > 0 && k.hard_sparse {
            let mut y = [0.0; SMALL_ROWS];
            for _ in 0..REFINE_STEPS {
                let mut worst = 0.0_f64;
                for a in 0..p {
                    let r = sparse_rhs[a] - dot(row(a), d);
                    worst = worst.max(r.abs() / (1.0 + sparse_rhs[a].abs()));
                    y[a] = r;
                }
                if worst <= REFINE {
                    break;
                }
                fixed_solve(&k.l, &k.dropped, &mut y, p);
                for (a, &ya) in y[..p].iter().enumerate() {
                    add_row(d, a, ya);
                }
            }
        }
        all_finite(d)
    }

    /// Hard rows dropped as dependent in the last solve.
    #[cfg(test)]
    pub(crate) fn dropped_rows(&self) -> usize {
        self.dropped_rows
    }

    /// Sparse rows dropped as dependent in the last solve.
    pub(crate) fn sparse_dropped(&self) -> usize {
        self.sparse_dropped
    }

    /// Whether sparse row k was dropped as dependent in the last solve.
    pub(crate) fn is_dropped(&self, k: usize) -> bool {
        k < self.p
            && if self.small {
                self.g_dropped[k]
            } else {
                self.dropped[k]
            }
    }

    /// The columns where loaded sparse row k has a non-zero, into `out` (cleared first).
    pub(crate) fn row_columns_into(&self, k: usize, out: &mut Vec<usize>) {
        out.clear();
        if k >= self.loaded {
            return;
        }
        if self.small {
            let row = &self.c_dense[k * self.n..(k + 1) * self.n];
            out.extend((0..self.n).filter(|&j| row[j] != 0.0));
        } else {
            out.extend_from_slice(&self.row_col[self.row_ptr[k]..self.row_ptr[k + 1]]);
        }
    }

    /// Loaded sparse rows with a non-zero in column j.
    pub(crate) fn column_count(&self, j: usize) -> usize {
        if self.small {
            (0..self.loaded)
                .filter(|&k| self.c_dense[k * self.n + j] != 0.0)
                .count()
        } else {
            self.col_ptr[j + 1] - self.col_ptr[j]
        }
    }

    /// Largest `|C_k d − rhs_k| / (1 + |rhs_k|)` over the loaded sparse rows.
    pub(crate) fn sparse_residual(&self, rhs: &[f64], d: &[f64]) -> f64 {
        let mut worst = 0.0_f64;
        for k in 0..self.loaded.min(rhs.len()) {
            let mut r = -rhs[k];
            if self.small {
                r += dot(&self.c_dense[k * self.n..(k + 1) * self.n], d);
            } else {
                for t in self.row_ptr[k]..self.row_ptr[k + 1] {
                    r += self.row_val[t] * d[self.row_col[t]];
                }
            }
            worst = worst.max(r.abs() / (1.0 + rhs[k].abs()));
        }
        worst
    }

    /// Reads the sparse rows (their non-zeros by rows and by columns) and the pattern of
    /// the factor of `C Cᵀ`; every [`Kkt::solve_loaded`] until the next load uses them.
    pub(crate) fn load(&mut self, rows: Rows<'_>) {
        let n = self.n;
        let p = rows.rows().min(self.cap_sparse);
        self.loaded = p;
        if self.small {
            self.c_dense[..p * n].copy_from_slice(&rows.as_slice()[..p * n]);
            if n <= PADDED_WIDTH {
                // (rows this short are read densely, unrolled: no lists)
                return;
            }
            // The non-zeros by rows, branch-free (each entry is written, the next one
            // overwrites it unless it is a non-zero).
            let mut t = 0;
            self.row_ptr[0] = 0;
            let (cols, vals) = (&mut self.row_col[..p * n], &mut self.row_val[..p * n]);
            for k in 0..p {
                for (j, &v) in self.c_dense[k * n..(k + 1) * n].iter().enumerate() {
                    if let (Some(c), Some(x)) = (cols.get_mut(t), vals.get_mut(t)) {
                        *c = j;
                        *x = v;
                    }
                    t += usize::from(v != 0.0);
                }
                self.row_ptr[k + 1] = t;
            }
            return;
        }
        // By rows.
        let mut t = 0;
        self.row_ptr[0] = 0;
        self.col_ptr[..=n].fill(0);
        for k in 0..p {
            for (j, &v) in rows.row(k).iter().enumerate().take(n) {
                if v != 0.0 {
                    self.row_col[t] = j;
                    self.row_val[t] = v;
                    self.col_ptr[j + 1] += 1;
                    t += 1;
                }
            }
            self.row_ptr[k + 1] = t;
        }
        // By columns (rows increasing).
        for j in 0..n {
            self.col_ptr[j + 1] += self.col_ptr[j];
            self.col_fill[j] = self.col_ptr[j];
        }
        for k in 0..p {
            for t in self.row_ptr[k]..self.row_ptr[k + 1] {
                let j = self.row_col[t];
                let at = self.col_fill[j];
                self.col_row[at] = k;
                self.col_val[at] = self.row_val[t];
                self.col_fill[j] += 1;
            }
        }
        // The factor's pattern, column by column: the rows below k that share a column
        // with row k, and those of the children of k in the elimination tree.
        self.child[..p].fill(NONE);
        self.mark[..p].fill(NONE);
        let mut nnz = 0;
        self.l_ptr[0] = 0;
        for k in 0..p {
            self.mark[k] = k;
            for t in self.row_ptr[k]..self.row_ptr[k + 1] {
                let j = self.row_col[t];
                for u in self.col_ptr[j]..self.col_ptr[j + 1] {
                    let i = self.col_row[u];
                    if i > k && self.mark[i] != k {
                        self.mark[i] = k;
                        self.l_row[nnz] = i;
                        nnz += 1;
                    }
                }
            }
            let mut c = self.child[k];
            while c != NONE {
                for x in self.l_ptr[c]..self.l_ptr[c + 1] {
                    let i = self.l_row[x];
                    if i > k && self.mark[i] != k {
                        self.mark[i] = k;
                        self.l_row[nnz] = i;
                        nnz += 1;
                    }
                }
                c = self.sibling[c];
            }
            self.l_ptr[k + 1] = nnz;
            let parent = self.l_row[self.l_ptr[k]..nnz].iter().copied().min();
            if let Some(parent) = parent {
                self.sibling[k] = self.child[parent];
                self.child[parent] = k;
            }
        }
    }

    /// Loads `rows` ([`Kkt::load`]) and solves ([`Kkt::solve_loaded`]).
    ///
    /// # Errors
    /// As [`Kkt::solve_loaded`].
    #[cfg(test)]
    pub(crate) fn solve(
        &mut self,
        rows: Rows<'_>,
        sparse: SparseRows<'_>,
        dense: DenseRows<'_>,
        free: &[bool],
        d: &mut [f64],
    ) -> Result<(), KktFailure> {
        self.load(rows);
        self.solve_loaded(sparse, dense, free, d)
    }

    /// Solves the problem of the module docs on the sparse rows of the last [`Kkt::load`]
    /// (with `sparse`'s right-hand side and regularisation).
    /// `free[j] = false` keeps `d[j]` at the value it holds on entry; the free entries of
    /// `d` are overwritten.
    ///
    /// # Errors
    /// [`KktFailure::Singular`] when the dense block cannot be factored.
    pub(crate) fn solve_loaded(
        &mut self,
        sparse: SparseRows<'_>,
        dense: DenseRows<'_>,
        free: &[bool],
        d: &mut [f64],
    ) -> Result<(), KktFailure> {
        let n = self.n;
        let p = self.loaded;
        let m = dense.rows.rows().min(self.cap_dense);
        if sparse.rhs.len() < p || dense.rhs.len() < m || dense.diag.len() < m {
            return Err(KktFailure::Singular);
        }
        self.p = p;
        self.m = m;
        self.dropped_rows = 0;
        self.sparse_dropped = 0;
        self.last_sparse_residual = None;
        self.kept.valid = false;
        let all_free = free.iter().all(|f| *f);

        if self.small {
            if self.force_general {
                return self.solve_small(sparse, dense, free, all_free, d);
            }
            return self.solve_small_fixed(sparse, dense, free, all_free, d);
        }
        // Right-hand sides minus the fixed variables' share.
        for k in 0..p {
            let mut r = sparse.rhs[k];
            if !all_free {
                for t in self.row_ptr[k]..self.row_ptr[k + 1] {
                    let j = self.row_col[t];
                    if !free[j] {
                        r -= self.row_val[t] * d[j];
                    }
                }
            }
            self.rhs[k] = r;
        }
        for i in 0..m {
            let mut r = dense.rhs[i];
            if !all_free {
                let row = dense.rows.row(i);
                for j in 0..n {
                    if !free[j] {
                        r -= row[j] * d[j];
                    }
                }
            }
            self.rhs[p + i] = r;
        }

        if p > 0 {
            self.factor_sparse(sparse.diag, free);
            self.schur_columns(dense, free);
        }
        self.factor_dense(dense, free, all_free)?;

        self.rhs0[..p + m].copy_from_slice(&self.rhs[..p + m]);
        self.apply();
        self.expand(dense, free, d);
        // Projection back onto the hard coupling rows while they are not met to rounding:
        // d = Rᵀλ̃ cancels when λ̃ is large (more task rows than free joints and a small μ:
        // λ̃ grows like 1/μ), which leaves C d off by ~1e-16/μ. The minimum-norm
        // correction δ = C_Fᵀ (C_F C_Fᵀ)⁻¹ (r − C d) uses the factor L Lᵀ = C_F C_Fᵀ.
        if p > 0 && sparse.diag == 0.0 {
            // (λ̃ is kept for `desired`: the corrections go through `lam` and are undone.)
            self.rhs[..p].copy_from_slice(&self.lam[..p]);
            for _ in 0..REFINE_STEPS {
                let mut worst = 0.0_f64;
                for k in 0..p {
                    let mut r = self.rhs0[k];
                    for t in self.row_ptr[k]..self.row_ptr[k + 1] {
                        let j = self.row_col[t];
                        if free[j] {
                            r -= self.row_val[t] * d[j];
                        }
                    }
                    worst = worst.max(r.abs() / (1.0 + self.rhs0[k].abs()));
                    self.y[k] = r;
                }
                if worst <= REFINE {
                    break;
                }
                self.forward();
                self.backward();
                for j in 0..n {
                    if free[j] {
                        for t in self.col_ptr[j]..self.col_ptr[j + 1] {
                            d[j] += self.col_val[t] * self.lam[self.col_row[t]];
                        }
                    }
                }
            }
            self.lam[..p].copy_from_slice(&self.rhs[..p]);
        }
        if d.iter().all(|v| v.is_finite()) {
            Ok(())
        } else {
            Err(KktFailure::Singular)
        }
    }

    /// The hard sparse rows' residual of the last solve's `d` (as
    /// [`Kkt::sparse_residual`] with that solve's right-hand side), when the solve computed
    /// it on its final `d`.
    pub(crate) fn last_sparse_residual(&self) -> Option<f64> {
        self.last_sparse_residual
    }

    /// Tests: whether the dense path's solves go through the general
    /// [`Kkt::solve_small`] instead of [`Kkt::solve_small_fixed`].
    #[cfg(test)]
    pub(crate) fn set_force_general(&mut self, on: bool) {
        self.force_general = on;
    }

    /// The dense path on fixed-size arrays for the `p + m` rows (one instance per row
    /// count up to [`SMALL_ROWS`]: the factorisation and the triangular solves unrolled,
    /// nothing bounds-checked): the arithmetic of [`Kkt::solve_small`] in the same order,
    /// so the same step to the last bit (up to the sign of a zero). Rows of at most
    /// [`PADDED_WIDTH`] entries (or their free columns, in the active-set rounds) are
    /// copied into zero-padded arrays of width 8 or 16, so every loop over a row unrolls;
    /// longer rows are read in place, the couplings by their non-zeros (a mirror coupling
    /// has two), and with fixed variables the free columns are copied out first.
    fn solve_small_fixed(
        &mut self,
        sparse: SparseRows<'_>,
        dense: DenseRows<'_>,
        free: &[bool],
        all_free: bool,
        d: &mut [f64],
    ) -> Result<(), KktFailure> {
        macro_rules! by_rows {
            ($($q:literal)*) => {
                match self.p + self.m {
                    $($q => self.small_fixed::<$q>(sparse, dense, free, all_free, d),)*
                    _ => self.solve_small(sparse, dense, free, all_free, d),
                }
            };
        }
        // (one arm per row count the dense path takes)
        const _: () = assert!(SMALL_ROWS == 12);
        by_rows!(0 1 2 3 4 5 6 7 8 9 10 11 12)
    }

    /// [`Kkt::solve_small_fixed`] for `Q = p + m` rows.
    fn small_fixed<const Q: usize>(
        &mut self,
        sparse: SparseRows<'_>,
        dense: DenseRows<'_>,
        free: &[bool],
        all_free: bool,
        d: &mut [f64],
    ) -> Result<(), KktFailure> {
        let (n, p, m) = (self.n, self.p.min(Q), self.m);
        if p + m != Q || d.len() < n || dense.rows.cols() != n || (!all_free && free.len() < n) {
            return Err(KktFailure::Singular);
        }
        let d = &mut d[..n];
        const _: () = assert!(PADDED_WIDTH == 16);
        let out = if n <= 8 {
            self.small_padded::<Q, 8>(sparse, dense, free, all_free, d)?
        } else if n <= 16 {
            self.small_padded::<Q, 16>(sparse, dense, free, all_free, d)?
        } else {
            self.small_slices::<Q>(sparse, dense, free, all_free, d)?
        };
        self.dropped_rows += out.rows_dropped;
        self.sparse_dropped += out.sparse_dropped;
        self.lam[..Q].copy_from_slice(&out.lam);
        self.g_dropped[..Q].copy_from_slice(&out.dropped);
        Ok(())
    }

    /// [`Kkt::small_fixed`] for rows of at most `N` entries: the rows (or their free
    /// columns) are copied into arrays of width `N` padded with zeros, so that every loop
    /// over a row is unrolled (the padding adds `+0` terms: the same sums).
    fn small_padded<const Q: usize, const N: usize>(
        &mut self,
        sparse: SparseRows<'_>,
        dense: DenseRows<'_>,
        free: &[bool],
        all_free: bool,
        d: &mut [f64],
    ) -> Result<FixedOut<Q>, KktFailure> {
        let (n, p) = (self.n.min(N), self.p.min(Q));
        let c = &self.c_dense[..p * n];
        let full_row = |a: usize| {
            if a < p {
                &c[a * n..(a + 1) * n]
            } else {
                &dense.rows.row(a - p)[..n]
            }
        };
        let mut f = FixedRows::<Q, [f64; N]> {
            rows: [[0.0; N]; Q],
            nz: [(&[], &[]); Q],
            sparse_row: [false; Q],
            rhs: [0.0; Q],
            diag: [0.0; Q],
            p,
            hard_sparse: sparse.diag == 0.0,
        };
        f.load_rhs(sparse, dense);
        let mut dp = [0.0; N];
        if all_free {
            // (every row read densely: with the width known, a dense read costs about what
            // the non-zeros of a mirror coupling cost through their indices)
            for a in 0..Q {
                f.rows[a][..n].copy_from_slice(full_row(a));
            }
            let keep = self.kept.on.then_some(&mut self.kept);
            let out = fixed_kernel::<Q, false, _, _>(&f, &mut dp, keep.map(|k| (k, n)))?;
            self.last_sparse_residual = out.residual;
            // (the padding stays 0, or not finite with the rest)
            all_finite(&dp)?;
            d[..n].copy_from_slice(&dp[..n]);
            return Ok(out);
        }
        // The free columns of every row, and the right-hand sides minus the fixed
        // variables' share.
        for a in 0..Q {
            f.rhs[a] = gather_free(full_row(a), &free[..n], d, &mut f.rows[a], f.rhs[a]);
        }
        let out = fixed_kernel::<Q, false, _, _>(&f, &mut dp, None)?;
        scatter_free(&free[..n], &dp, d);
        all_finite(d)?;
        Ok(out)
    }

    /// [`Kkt::small_fixed`] for longer rows, read in place.
    fn small_slices<const Q: usize>(
        &mut self,
        sparse: SparseRows<'_>,
        dense: DenseRows<'_>,
        free: &[bool],
        all_free: bool,
        d: &mut [f64],
    ) -> Result<FixedOut<Q>, KktFailure> {
        let (n, p) = (self.n, self.p.min(Q));
        let c = &self.c_dense[..p * n];
        let full_row = |a: usize| {
            if a < p {
                &c[a * n..(a + 1) * n]
            } else {
                dense.rows.row(a - p)
            }
        };
        let mut f = FixedRows::<Q, &[f64]> {
            rows: [&[]; Q],
            nz: [(&[], &[]); Q],
            sparse_row: [false; Q],
            rhs: [0.0; Q],
            diag: [0.0; Q],
            p,
            hard_sparse: sparse.diag == 0.0,
        };
        f.load_rhs(sparse, dense);
        let out = if all_free {
            let ptr = &self.row_ptr[..=p];
            let (col, val) = (&self.row_col[..], &self.row_val[..]);
            for a in 0..Q {
                f.rows[a] = full_row(a);
                if a < p {
                    let (s, e) = (ptr[a], ptr[a + 1]);
                    f.nz[a] = (&col[s..e], &val[s..e]);
                    // Read by its non-zeros when they are at most half of the row (a dense
                    // read then costs less than the indirection).
                    f.sparse_row[a] = 2 * (e - s) <= n;
                }
            }
            let mut d = &mut *d;
            let keep = self.kept.on.then_some(&mut self.kept);
            let out = fixed_kernel::<Q, true, _, _>(&f, &mut d, keep.map(|k| (k, n)))?;
            self.last_sparse_residual = out.residual;
            out
        } else {
            // The free columns of every row, and the right-hand sides minus the fixed
            // variables' share.
            let nf = free[..n].iter().filter(|f| **f).count();
            let buf = &mut self.compact[..Q * nf];
            for a in 0..Q {
                let out = &mut buf[a * nf..(a + 1) * nf];
                f.rhs[a] = gather_free(full_row(a), &free[..n], d, out, f.rhs[a]);
            }
            let buf = &self.compact[..Q * nf];
            for a in 0..Q {
                f.rows[a] = &buf[a * nf..(a + 1) * nf];
            }
            let mut dc = &mut self.d_compact[..nf];
            let out = fixed_kernel::<Q, false, _, _>(&f, &mut dc, None)?;
            scatter_free(&free[..n], dc, d);
            out
        };
        all_finite(d)?;
        Ok(out)
    }

    /// The dense path ([`SMALL_ROWS`]): `R_F R_Fᵀ + D = L Lᵀ` over all rows at once (the
    /// same factor as the block one: the sparse rows first), the same dropping of
    /// dependent hard rows and the same projection back onto the hard couplings.
    fn solve_small(
        &mut self,
        sparse: SparseRows<'_>,
        dense: DenseRows<'_>,
        free: &[bool],
        all_free: bool,
        d: &mut [f64],
    ) -> Result<(), KktFailure> {
        let (n, p, m) = (self.n, self.p, self.m);
        let q = p + m;
        for a in 0..q {
            let ra = small_row(&self.c_dense, n, p, &dense, a);
            let mut r = if a < p {
                sparse.rhs[a]
            } else {
                dense.rhs[a - p]
            };
            if !all_free {
                for j in 0..n {
                    if !free[j] {
                        r -= ra[j] * d[j];
                    }
                }
            }
            self.rhs[a] = r;
            for b in 0..=a {
                let rb = small_row(&self.c_dense, n, p, &dense, b);
                let v = if all_free {
                    dot(ra, rb)
                } else {
                    masked_dot(ra, rb, free)
                };
                self.gram[a * q + b] = v;
            }
        }
        let (rows_dropped, sparse_dropped) = small_cholesky(
            &mut self.gram[..q * q],
            q,
            p,
            sparse.diag,
            &dense.diag[..m],
            &mut self.g_dropped[..q],
        )?;
        self.dropped_rows += rows_dropped;
        self.sparse_dropped += sparse_dropped;
        self.rhs0[..q].copy_from_slice(&self.rhs[..q]);
        self.lam[..q].copy_from_slice(&self.rhs[..q]);
        dense_solve_strided(&self.gram, q, &self.g_dropped, &mut self.lam[..q], q);
        if all_free {
            d[..n].fill(0.0);
        } else {
            for j in 0..n {
                if free[j] {
                    d[j] = 0.0;
                }
            }
        }
        for a in 0..q {
            let la = self.lam[a];
            if la == 0.0 {
                continue;
            }
            let ra = small_row(&self.c_dense, n, p, &dense, a);
            if all_free {
                for (dj, &rj) in d.iter_mut().zip(ra) {
                    *dj += rj * la;
                }
            } else {
                for ((dj, &rj), &f) in d.iter_mut().zip(ra).zip(free) {
                    if f {
                        *dj += rj * la;
                    }
                }
            }
        }
        // Projection back onto the hard couplings (see `solve_loaded`), with the leading
        // p × p block of the factor, which is that of C_F C_Fᵀ.
        if p > 0 && sparse.diag == 0.0 {
            for _ in 0..REFINE_STEPS {
                let mut worst = 0.0_f64;
                for k in 0..p {
                    let row = &self.c_dense[k * n..(k + 1) * n];
                    let cd = if all_free {
                        dot(row, d)
                    } else {
                        masked_dot(row, d, free)
                    };
                    let r = self.rhs0[k] - cd;
                    worst = worst.max(r.abs() / (1.0 + self.rhs0[k].abs()));
                    self.y[k] = r;
                }
                if worst <= REFINE {
                    break;
                }
                dense_solve_strided(&self.gram, q, &self.g_dropped, &mut self.y[..p], p);
                for k in 0..p {
                    let yk = self.y[k];
                    let row = &self.c_dense[k * n..(k + 1) * n];
                    for ((dj, &rj), &f) in d.iter_mut().zip(row).zip(free) {
                        if f {
                            *dj += rj * yk;
                        }
                    }
                }
            }
        }
        if d.iter().all(|v| v.is_finite()) {
            Ok(())
        } else {
            Err(KktFailure::Singular)
        }
    }

    /// `λ ← (R Rᵀ + D)⁻¹ rhs` with the factors of the last solve (`rhs` is overwritten).
    fn apply(&mut self) {
        let (p, m) = (self.p, self.m);
        // Forward: y_C = L⁻¹ r_C; r_D −= Wᵀ y_C.
        if p > 0 {
            self.y[..p].copy_from_slice(&self.rhs[..p]);
            self.forward();
            for i in 0..m {
                let wi = &self.w[i * p..(i + 1) * p];
                self.rhs[p + i] -= dot(wi, &self.y[..p]);
            }
        }
        // Dense: S λ_D = r_D.
        self.lam[p..p + m].copy_from_slice(&self.rhs[p..p + m]);
        dense_solve(
            &self.s[..m * m],
            &self.s_dropped[..m],
            &mut self.lam[p..p + m],
            m,
        );
        // Back: λ_C = L⁻ᵀ (y_C − W λ_D).
        if p > 0 {
            for i in 0..m {
                let li = self.lam[p + i];
                if li != 0.0 {
                    for (yk, wk) in self.y[..p].iter_mut().zip(&self.w[i * p..(i + 1) * p]) {
                        *yk -= wk * li;
                    }
                }
            }
            self.backward();
        }
    }

    /// `d = Rᵀ λ` on the free variables.
    fn expand(&self, dense: DenseRows<'_>, free: &[bool], d: &mut [f64]) {
        let (p, m) = (self.p, self.m);
        for j in 0..self.n {
            if free[j] {
                d[j] = 0.0;
            }
        }
        for i in 0..m {
            let li = self.lam[p + i];
            for ((dj, &rj), &f) in d.iter_mut().zip(dense.rows.row(i)).zip(free) {
                if f {
                    *dj += rj * li;
                }
            }
        }
        if p > 0 {
            for j in 0..self.n {
                if free[j] {
                    let mut v = 0.0;
                    for t in self.col_ptr[j]..self.col_ptr[j + 1] {
                        v += self.col_val[t] * self.lam[self.col_row[t]];
                    }
                    d[j] += v;
                }
            }
        }
    }

    /// `R_{:,j}ᵀ λ̃` of the last solve: how far the optimum without variable j's bound would
    /// move it (module docs). The dense rows must be those of the last solve.
    pub(crate) fn desired(&self, dense: Rows<'_>, j: usize) -> f64 {
        let mut v = 0.0;
        if self.small {
            for k in 0..self.p {
                v += self.c_dense[k * self.n + j] * self.lam[k];
            }
        } else if self.p > 0 {
            for t in self.col_ptr[j]..self.col_ptr[j + 1] {
                v += self.col_val[t] * self.lam[self.col_row[t]];
            }
        }
        for i in 0..self.m {
            v += dense.get(i, j) * self.lam[self.p + i];
        }
        v
    }

    /// `C_F C_Fᵀ + D_C` and its factor on the pattern of [`Kkt::load`].
    fn factor_sparse(&mut self, diag: f64, free: &[bool]) {
        let (n, p) = (self.n, self.p);
        // K = C_F C_Fᵀ + D (lower triangle; a column's rows increase).
        for j in 0..n {
            if !free[j] {
                continue;
            }
            let (a, b) = (self.col_ptr[j], self.col_ptr[j + 1]);
            for x in a..b {
                let (rx, vx) = (self.col_row[x], self.col_val[x]);
                for y in a..=x {
                    self.kcc[rx * p + self.col_row[y]] += vx * self.col_val[y];
                }
            }
        }
        // Right-looking Cholesky on the symbolic pattern, clearing `kcc` as it goes.
        for k in 0..p {
            let piv = self.kcc[k * p + k] + diag;
            self.kcc[k * p + k] = 0.0;
            let (a, b) = (self.l_ptr[k], self.l_ptr[k + 1]);
            let mut reference = 0.0;
            for t in self.row_ptr[k]..self.row_ptr[k + 1] {
                if free[self.row_col[t]] {
                    reference += self.row_val[t] * self.row_val[t];
                }
            }
            let reference = reference.max(f64::MIN_POSITIVE) + diag;
            if !piv.is_finite() || piv <= DROP * reference {
                self.dropped[k] = true;
                self.dropped_rows += 1;
                self.sparse_dropped += 1;
                self.l_diag[k] = 1.0;
                for x in a..b {
                    self.kcc[self.l_row[x] * p + k] = 0.0;
                    self.l_val[x] = 0.0;
                }
                continue;
            }
            self.dropped[k] = false;
            let l = piv.sqrt();
            self.l_diag[k] = l;
            for x in a..b {
                let at = self.l_row[x] * p + k;
                self.l_val[x] = self.kcc[at] / l;
                self.kcc[at] = 0.0;
            }
            for x in a..b {
                let (ix, vx) = (self.l_row[x], self.l_val[x]);
                if vx == 0.0 {
                    continue;
                }
                for y in a..=x {
                    let iy = self.l_row[y];
                    let (hi, lo) = if ix >= iy { (ix, iy) } else { (iy, ix) };
                    self.kcc[hi * p + lo] -= vx * self.l_val[y];
                }
            }
        }
    }

    /// `W = L⁻¹ C Jᵀ` (one column per dense row).
    fn schur_columns(&mut self, dense: DenseRows<'_>, free: &[bool]) {
        let (n, p, m) = (self.n, self.p, self.m);
        for i in 0..m {
            let row = dense.rows.row(i);
            self.y[..p].fill(0.0);
            for j in 0..n {
                if !free[j] || row[j] == 0.0 {
                    continue;
                }
                let rj = row[j];
                for t in self.col_ptr[j]..self.col_ptr[j + 1] {
                    self.y[self.col_row[t]] += self.col_val[t] * rj;
                }
            }
            self.forward();
            self.w[i * p..(i + 1) * p].copy_from_slice(&self.y[..p]);
        }
    }

    /// `S = J Jᵀ + D_J − Wᵀ W` and its Cholesky factor (dependent hard rows dropped).
    fn factor_dense(
        &mut self,
        dense: DenseRows<'_>,
        free: &[bool],
        all_free: bool,
    ) -> Result<(), KktFailure> {
        let (p, m) = (self.p, self.m);
        for a in 0..m {
            let ra = dense.rows.row(a);
            for b in 0..=a {
                let rb = dense.rows.row(b);
                let mut v = if all_free {
                    dot(ra, rb)
                } else {
                    masked_dot(ra, rb, free)
                };
                if p > 0 {
                    v -= dot(&self.w[a * p..(a + 1) * p], &self.w[b * p..(b + 1) * p]);
                }
                self.s[a * m + b] = v;
            }
            self.s[a * m + a] += dense.diag[a];
        }
        for k in 0..m {
            let row = dense.rows.row(k);
            let norm = if all_free {
                dot(row, row)
            } else {
                masked_dot(row, row, free)
            };
            let reference = norm.max(f64::MIN_POSITIVE) + dense.diag[k];
            let piv = self.s[k * m + k];
            if !piv.is_finite() {
                return Err(KktFailure::Singular);
            }
            // `piv` is finite here, and so is `reference` (finite rows, finite damping).
            if piv <= DROP * reference {
                if dense.diag[k] > 0.0 {
                    // A soft row always has a positive pivot; anything else is rounding gone wrong.
                    return Err(KktFailure::Singular);
                }
                self.s_dropped[k] = true;
                self.dropped_rows += 1;
                for i in k..m {
                    self.s[i * m + k] = 0.0;
                }
                self.s[k * m + k] = 1.0;
                continue;
            }
            self.s_dropped[k] = false;
            let l = piv.sqrt();
            self.s[k * m + k] = l;
            for i in k + 1..m {
                self.s[i * m + k] /= l;
            }
            for i in k + 1..m {
                let lik = self.s[i * m + k];
                if lik == 0.0 {
                    continue;
                }
                for j in k + 1..=i {
                    self.s[i * m + j] -= lik * self.s[j * m + k];
                }
            }
        }
        Ok(())
    }

    /// `y ← L⁻¹ y` over the sparse rows (dropped rows give 0).
    fn forward(&mut self) {
        for k in 0..self.p {
            if self.dropped[k] {
                self.y[k] = 0.0;
                continue;
            }
            let yk = self.y[k] / self.l_diag[k];
            self.y[k] = yk;
            if yk != 0.0 {
                for t in self.l_ptr[k]..self.l_ptr[k + 1] {
                    self.y[self.l_row[t]] -= self.l_val[t] * yk;
                }
            }
        }
    }

    /// `λ_C ← L⁻ᵀ y` (dropped rows give 0).
    fn backward(&mut self) {
        for k in (0..self.p).rev() {
            if self.dropped[k] {
                self.lam[k] = 0.0;
                continue;
            }
            let mut v = self.y[k];
            for t in self.l_ptr[k]..self.l_ptr[k + 1] {
                v -= self.l_val[t] * self.lam[self.l_row[t]];
            }
            self.lam[k] = v / self.l_diag[k];
        }
    }
}

/// Solves `L Lᵀ x = b` in place with the dense factor of [`Kkt::factor_dense`].
fn dense_solve(l: &[f64], dropped: &[bool], b: &mut [f64], m: usize) {
    dense_solve_strided(l, m, dropped, b, m);
}

/// [`dense_solve`] on the leading `m × m` block of a factor stored with row stride
/// `stride`.
fn dense_solve_strided(l: &[f64], stride: usize, dropped: &[bool], b: &mut [f64], m: usize) {
    for k in 0..m {
        if dropped[k] {
            b[k] = 0.0;
            continue;
        }
        let row = &l[k * stride..k * stride + k + 1];
        let mut v = b[k];
        for (lj, bj) in row[..k].iter().zip(&b[..k]) {
            v -= lj * bj;
        }
        b[k] = v / row[k];
    }
    for k in (0..m).rev() {
        if dropped[k] {
            b[k] = 0.0;
            continue;
        }
        let mut v = b[k];
        for i in k + 1..m {
            v -= l[i * stride + k] * b[i];
        }
        b[k] = v / l[k * stride + k];
    }
}

/// The free entries of `src` (where `free`), in order, into `out`; returns `rhs` minus
/// the fixed entries' share `src_j · d_j` (subtracted in the order of j).
#[inline]
fn gather_free(src: &[f64], free: &[bool], d: &[f64], out: &mut [f64], rhs: f64) -> f64 {
    let mut r = rhs;
    let mut t = 0;
    for ((&v, &f), &dj) in src.iter().zip(free).zip(d) {
        if f {
            out[t] = v;
            t += 1;
        } else {
            r -= v * dj;
        }
    }
    r
}

/// The inverse of [`gather_free`]'s packing: the free entries of `d` from `packed`.
#[inline]
fn scatter_free(free: &[bool], packed: &[f64], d: &mut [f64]) {
    let mut t = 0;
    for (dj, &f) in d.iter_mut().zip(free) {
        if f {
            *dj = packed[t];
            t += 1;
        }
    }
}

/// Cholesky factor of the dense path's `R Rᵀ + D` (`gram`, `q × q` row-major, lower
/// triangle; the first `p` rows sparse with regularisation `sparse_diag`, then the dense
/// rows with `dense_diag`) in place, with the drops of the block factorisation: a dependent
/// hard row gives way (its row and column of the factor become those of the identity, and
/// `dropped` marks it); a soft task row that does is an error, as is a non-finite task
/// pivot. Returns (rows dropped, sparse rows dropped).
fn small_cholesky(
    gram: &mut [f64],
    q: usize,
    p: usize,
    sparse_diag: f64,
    dense_diag: &[f64],
    dropped: &mut [bool],
) -> Result<(usize, usize), KktFailure> {
    let (mut rows_dropped, mut sparse_dropped) = (0, 0);
    for k in 0..q {
        let diag = if k < p {
            sparse_diag
        } else {
            dense_diag[k - p]
        };
        let (_, tail) = gram.split_at_mut(k * q);
        let (row_k, below) = tail.split_at_mut(q);
        let gkk = row_k[k];
        let reference = gkk.max(f64::MIN_POSITIVE) + diag;
        let mut piv = gkk + diag;
        for &v in &row_k[..k] {
            piv -= v * v;
        }
        let drop = !piv.is_finite() || piv <= DROP * reference;
        if drop && k >= p && (!piv.is_finite() || diag > 0.0) {
            return Err(KktFailure::Singular);
        }
        dropped[k] = drop;
        if drop {
            rows_dropped += 1;
            if k < p {
                sparse_dropped += 1;
            }
            for row_i in below.chunks_exact_mut(q) {
                row_i[k] = 0.0;
            }
            row_k[..k].fill(0.0);
            row_k[k] = 1.0;
            continue;
        }
        let l = piv.sqrt();
        row_k[k] = l;
        let lk = &row_k[..k];
        for row_i in below.chunks_exact_mut(q) {
            let mut v = row_i[k];
            for (a, b) in row_i[..k].iter().zip(lk) {
                v -= a * b;
            }
            row_i[k] = v / l;
        }
    }
    Ok((rows_dropped, sparse_dropped))
}

/// The rows of one dense-path solve on fixed-size arrays ([`Kkt::small_fixed`]).
struct FixedRows<'a, const Q: usize, R> {
    /// Each row over the variables solved for (all of the same length): slices, or
    /// arrays of a fixed width padded with zeros (then every loop over a row has a
    /// length known when compiling).
    rows: [R; Q],
    /// A coupling row's non-zeros (columns into `rows`), read instead of the row where
    /// `sparse_row`.
    nz: [(&'a [usize], &'a [f64]); Q],
    sparse_row: [bool; Q],
    rhs: [f64; Q],
    /// Regularisation of each row (0 = hard).
    diag: [f64; Q],
    /// The first `p` rows are the couplings ...
    p: usize,
    /// ... and hard.
    hard_sparse: bool,
}

impl<const Q: usize, R> FixedRows<'_, Q, R> {
    /// The right-hand sides and regularisations of the rows (couplings first).
    fn load_rhs(&mut self, sparse: SparseRows<'_>, dense: DenseRows<'_>) {
        let p = self.p;
        for a in 0..Q {
            (self.rhs[a], self.diag[a]) = if a < p {
                (sparse.rhs[a], sparse.diag)
            } else {
                (dense.rhs[a - p], dense.diag[a - p])
            };
        }
    }
}

/// What [`fixed_kernel`] found besides the step.
struct FixedOut<const Q: usize> {
    lam: [f64; Q],
    dropped: [bool; Q],
    rows_dropped: usize,
    sparse_dropped: usize,
    /// The hard couplings' residual of the step, when the projection measured it last.
    residual: Option<f64>,
}

/// The dense path's solve ([`Kkt::solve_small`]'s arithmetic) on fixed-size arrays, into
/// `d` (the length of the rows).
/// With `keep` (and the number of variables), the factor and the rows are kept there
/// for [`Kkt::resolve`].
fn fixed_kernel<const Q: usize, const SPARSE: bool, R: AsRef<[f64]>, D: AsMut<[f64]>>(
    f: &FixedRows<'_, Q, R>,
    d: &mut D,
    keep: Option<(&mut Kept, usize)>,
) -> Result<FixedOut<Q>, KktFailure> {
    let d = d.as_mut();
    let p = f.p.min(Q);
    // `row · x` by the row's non-zeros or densely (the same sum up to the sign of a zero).
    let row_dot = |k: usize, x: &[f64]| {
        if SPARSE && f.sparse_row[k] {
            sparse_dot(f.nz[k].0, f.nz[k].1, x)
        } else {
            dot(f.rows[k].as_ref(), x)
        }
    };
    let mut g = [[0.0; Q]; Q];
    for_each_row!(Q, a => {
        for b in 0..=a {
            g[a][b] = if SPARSE && f.sparse_row[b] {
                row_dot(b, f.rows[a].as_ref())
            } else {
                row_dot(a, f.rows[b].as_ref())
            };
        }
    });
    let mut dropped = [false; Q];
    let (rows_dropped, sparse_dropped) = fixed_cholesky(&mut g, p, &f.diag, &mut dropped)?;
    if let Some((kept, n)) = keep {
        kept.store(&g, &dropped, &f.rows, n, p, f.hard_sparse);
    }
    let mut lam = f.rhs;
    fixed_solve(&g, &dropped, &mut lam, Q);
    // d = Rᵀ λ (row by row: the order of the general path).
    let add_row = |d: &mut [f64], k: usize, s: f64| {
        if SPARSE && f.sparse_row[k] {
            for (&j, &v) in f.nz[k].0.iter().zip(f.nz[k].1) {
                d[j] += v * s;
            }
        } else {
            for (dj, &v) in d.iter_mut().zip(f.rows[k].as_ref()) {
                *dj += v * s;
            }
        }
    };
    d.fill(0.0);
    for (a, &la) in lam.iter().enumerate() {
        if la != 0.0 {
            add_row(d, a, la);
        }
    }
    // Projection back onto the hard couplings (see `solve_loaded`).
    let mut residual = None;
    if p > 0 && f.hard_sparse {
        let mut y = [0.0; Q];
        for _ in 0..REFINE_STEPS {
            let mut worst = 0.0_f64;
            for k in 0..p {
                let r = f.rhs[k] - row_dot(k, d);
                worst = worst.max(r.abs() / (1.0 + f.rhs[k].abs()));
                y[k] = r;
            }
            if worst <= REFINE {
                residual = Some(worst);
                break;
            }
            fixed_solve(&g, &dropped, &mut y, p);
            for k in 0..p {
                add_row(d, k, y[k]);
            }
        }
    }
    Ok(FixedOut {
        lam,
        dropped,
        rows_dropped,
        sparse_dropped,
        residual,
    })
}

/// [`small_cholesky`] on a fixed-size matrix (`diag`: each row's regularisation), the
/// same operations in the same order, unrolled.
fn fixed_cholesky<const Q: usize>(
    g: &mut [[f64; Q]; Q],
    p: usize,
    diag: &[f64; Q],
    dropped: &mut [bool; Q],
) -> Result<(usize, usize), KktFailure> {
    const _: () = assert!(SMALL_ROWS == 12);
    let (mut rows_dropped, mut sparse_dropped) = (0, 0);
    for_each_row!(Q, k => {
        let drop = cholesky_row(g, k, p, diag)?;
        dropped[k] = drop;
        if drop {
            rows_dropped += 1;
            sparse_dropped += usize::from(k < p);
        }
    });
    Ok((rows_dropped, sparse_dropped))
}

/// Row k of [`fixed_cholesky`]; true when it is dropped.
#[inline(always)]
fn cholesky_row<const Q: usize>(
    g: &mut [[f64; Q]; Q],
    k: usize,
    p: usize,
    diag: &[f64; Q],
) -> Result<bool, KktFailure> {
    let gkk = g[k][k];
    let reference = gkk.max(f64::MIN_POSITIVE) + diag[k];
    let mut piv = gkk + diag[k];
    for t in 0..k {
        piv -= g[k][t] * g[k][t];
    }
    let drop = !piv.is_finite() || piv <= DROP * reference;
    if drop && k >= p && (!piv.is_finite() || diag[k] > 0.0) {
        return Err(KktFailure::Singular);
    }
    if drop {
        for i in k + 1..Q {
            g[i][k] = 0.0;
        }
        for t in 0..k {
            g[k][t] = 0.0;
        }
        g[k][k] = 1.0;
        return Ok(true);
    }
    let l = piv.sqrt();
    g[k][k] = l;
    for i in k + 1..Q {
        let mut v = g[i][k];
        for t in 0..k {
            v -= g[i][t] * g[k][t];
        }
        g[i][k] = v / l;
    }
    Ok(false)
}

/// [`dense_solve_strided`] on the leading `m × m` block of a fixed-size factor (unrolled
/// for the whole factor, `m = Q`).
fn fixed_solve<const Q: usize>(l: &[[f64; Q]; Q], dropped: &[bool; Q], b: &mut [f64; Q], m: usize) {
    if m >= Q {
        for_each_row!(Q, k => {
            forward_row(l, dropped, b, k);
        });
        for_each_row!(rev Q, k => {
            backward_row(l, dropped, b, k, Q);
        });
    } else {
        for k in 0..m {
            forward_row(l, dropped, b, k);
        }
        for k in (0..m).rev() {
            backward_row(l, dropped, b, k, m);
        }
    }
}

/// Row k of the forward substitution of [`fixed_solve`].
#[inline(always)]
fn forward_row<const Q: usize>(l: &[[f64; Q]; Q], dropped: &[bool; Q], b: &mut [f64; Q], k: usize) {
    if dropped[k] {
        b[k] = 0.0;
        return;
    }
    let mut v = b[k];
    for t in 0..k {
        v -= l[k][t] * b[t];
    }
    b[k] = v / l[k][k];
}

/// Row k of the back substitution of [`fixed_solve`] on the leading `m` rows.
#[inline(always)]
fn backward_row<const Q: usize>(
    l: &[[f64; Q]; Q],
    dropped: &[bool; Q],
    b: &mut [f64; Q],
    k: usize,
    m: usize,
) {
    if dropped[k] {
        b[k] = 0.0;
        return;
    }
    let mut v = b[k];
    for i in k + 1..m.min(Q) {
        v -= l[i][k] * b[i];
    }
    b[k] = v / l[k][k];
}

/// [`KktFailure::Singular`] unless every entry of `d` is finite (`d · 0` is 0 exactly
/// then; no branch per entry).
#[inline]
fn all_finite(d: &[f64]) -> Result<(), KktFailure> {
    if d.iter().fold(0.0, |s, v| s + v * 0.0) == 0.0 {
        Ok(())
    } else {
        Err(KktFailure::Singular)
    }
}

/// `Σ_t vals[t] · x[cols[t]]` in the order of `cols` (a row's non-zeros, columns
/// increasing: the order of [`dot`] on the dense row, without its zero terms).
#[inline]
fn sparse_dot(cols: &[usize], vals: &[f64], x: &[f64]) -> f64 {
    let mut s = -0.0;
    for (&j, &v) in cols.iter().zip(vals) {
        s += v * x[j];
    }
    s
}

#[inline]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// Row `a` of `R = [C; J]` on the dense path (`c`: the p sparse rows, n wide).
#[inline]
fn small_row<'r>(c: &'r [f64], n: usize, p: usize, dense: &DenseRows<'r>, a: usize) -> &'r [f64] {
    if a < p {
        &c[a * n..(a + 1) * n]
    } else {
        dense.rows.row(a - p)
    }
}

#[inline]
fn masked_dot(a: &[f64], b: &[f64], free: &[bool]) -> f64 {
    a.iter()
        .zip(b)
        .zip(free)
        .map(|((x, y), f)| if *f { x * y } else { 0.0 })
        .sum()
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;
    use nalgebra::{DMatrix, DVector};

    struct Rng(u64);
    impl Rng {
        fn next(&mut self) -> f64 {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 7;
            self.0 ^= self.0 << 17;
            (self.0 >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        }
    }

    /// Dense reference: the full KKT system of min ½μ‖d‖² + ½Σ w (J d − e)² s.t. C d = c,
    /// d_fixed = given.
    #[allow(clippy::too_many_arguments)]
    fn reference(
        n: usize,
        c: &[f64],
        c_rhs: &[f64],
        c_soft: Option<f64>,
        j: &[f64],
        j_rhs: &[f64],
        j_diag: &[f64],
        mu: f64,
        fixed: &[(usize, f64)],
    ) -> DVector<f64> {
        let p = c_rhs.len();
        let m = j_rhs.len();
        // Objective ½ dᵀ H d − gᵀ d.
        let mut h = DMatrix::<f64>::identity(n, n) * mu;
        let mut g = DVector::<f64>::zeros(n);
        let mut eq: Vec<(Vec<f64>, f64)> = Vec::new();
        let add_soft = |row: &[f64], r: f64, w: f64, h: &mut DMatrix<f64>, g: &mut DVector<f64>| {
            for a in 0..n {
                g[a] += w * row[a] * r;
                for b in 0..n {
                    h[(a, b)] += w * row[a] * row[b];
                }
            }
        };
        for k in 0..p {
            let row = &c[k * n..(k + 1) * n];
            match c_soft {
                Some(w) => add_soft(row, c_rhs[k], w, &mut h, &mut g),
                None => eq.push((row.to_vec(), c_rhs[k])),
            }
        }
        for i in 0..m {
            let row = &j[i * n..(i + 1) * n];
            if j_diag[i] > 0.0 {
                add_soft(row, j_rhs[i], mu / j_diag[i], &mut h, &mut g);
            } else {
                eq.push((row.to_vec(), j_rhs[i]));
            }
        }
        for &(jj, v) in fixed {
            let mut row = vec![0.0; n];
            row[jj] = 1.0;
            eq.push((row, v));
        }
        let ne = eq.len();
        let mut k = DMatrix::<f64>::zeros(n + ne, n + ne);
        let mut rhs = DVector::<f64>::zeros(n + ne);
        k.view_mut((0, 0), (n, n)).copy_from(&h);
        rhs.rows_mut(0, n).copy_from(&g);
        for (e, (row, r)) in eq.iter().enumerate() {
            for a in 0..n {
                k[(n + e, a)] = row[a];
                k[(a, n + e)] = row[a];
            }
            rhs[n + e] = *r;
        }
        let sol = k.lu().solve(&rhs).unwrap();
        sol.rows(0, n).into_owned()
    }

    fn run(n: usize, p: usize, m: usize, soft: Option<f64>, fixed: &[(usize, f64)], seed: u64) {
        let mut rng = Rng(seed);
        let mu = 1e-3;
        // sparse-ish C: each row couples two or three joints
        let mut c = vec![0.0; p * n];
        for k in 0..p {
            c[k * n + (k + 1) % n] = 1.0;
            c[k * n + k % n] = -0.7 + 0.2 * rng.next();
            if k % 3 == 0 {
                c[k * n + (k + 3) % n] = rng.next();
            }
        }
        let c_rhs: Vec<f64> = (0..p).map(|_| 0.01 * rng.next()).collect();
        let j: Vec<f64> = (0..m * n).map(|_| rng.next()).collect();
        let j_rhs: Vec<f64> = (0..m).map(|_| 0.1 * rng.next()).collect();
        let j_diag = vec![mu; m];
        let expected = reference(n, &c, &c_rhs, soft, &j, &j_rhs, &j_diag, mu, fixed);
        let mut kkt = Kkt::new(n, p, m);
        let mut free = vec![true; n];
        let mut d = vec![0.0; n];
        for &(jj, v) in fixed {
            free[jj] = false;
            d[jj] = v;
        }
        let c_rows = Rows::new(&c, p, n).unwrap();
        let sparse = SparseRows {
            rhs: &c_rhs,
            diag: soft.map_or(0.0, |w| mu / w),
        };
        let dense = DenseRows {
            rows: Rows::new(&j, m, n).unwrap(),
            rhs: &j_rhs,
            diag: &j_diag,
        };
        kkt.solve(c_rows, sparse, dense, &free, &mut d).unwrap();
        for a in 0..n {
            assert!(
                (d[a] - expected[a]).abs() < 1e-9 * (1.0 + expected[a].abs()),
                "n {n} p {p} m {m}: d[{a}] = {} vs {}",
                d[a],
                expected[a]
            );
        }
    }

    /// The chord step of [`Kkt::resolve`] is the solution of the kept system for the new
    /// right-hand sides: against the dense reference, hard and soft couplings, padded
    /// (n ≤ 16) and in-place rows (n > 16), and with a dependent hard row dropped.
    #[test]
    fn a_resolve_solves_the_kept_system_for_new_right_hand_sides() {
        for (n, p, m, soft, dependent) in [
            (8, 2, 3, None, false),
            (8, 2, 3, Some(1e4), false),
            (7, 3, 6, None, false),
            (20, 2, 3, None, false),
            (8, 3, 3, None, true),
        ] {
            for seed in 1..8 {
                let mut rng = Rng(seed);
                let mu = 1e-3;
                let mut c: Vec<f64> = (0..p * n).map(|_| rng.next()).collect();
                if dependent {
                    // row 2 = row 0 + row 1: dropped as dependent
                    for j in 0..n {
                        c[2 * n + j] = c[j] + c[n + j];
                    }
                }
                let j: Vec<f64> = (0..m * n).map(|_| rng.next()).collect();
                let j_diag = vec![mu; m];
                let rhs = |rng: &mut Rng, k: usize| -> Vec<f64> {
                    (0..k).map(|_| 0.01 * rng.next()).collect()
                };
                let (mut c1, j1) = (rhs(&mut rng, p), rhs(&mut rng, m));
                let (mut c2, j2) = (rhs(&mut rng, p), rhs(&mut rng, m));
                if dependent {
                    c1[2] = c1[0] + c1[1];
                    c2[2] = c2[0] + c2[1];
                }
                let diag = soft.map_or(0.0, |w| mu / w);
                let c_rows = Rows::new(&c, p, n).unwrap();
                fn dense<'a>(
                    j: &'a [f64],
                    m: usize,
                    n: usize,
                    rhs: &'a [f64],
                    diag: &'a [f64],
                ) -> DenseRows<'a> {
                    DenseRows {
                        rows: Rows::new(j, m, n).unwrap(),
                        rhs,
                        diag,
                    }
                }
                let free = vec![true; n];
                let mut kkt = Kkt::new(n, p, m);
                kkt.keep_next(true);
                let mut d = vec![0.0; n];
                let sparse1 = SparseRows { rhs: &c1, diag };
                kkt.solve(
                    c_rows,
                    sparse1,
                    dense(&j, m, n, &j1, &j_diag),
                    &free,
                    &mut d,
                )
                .unwrap();
                let mut chord = vec![0.0; n];
                kkt.resolve(&c2, &j2, &mut chord).unwrap();
                // (the dense reference cannot take a dependent row: the fresh solve below
                // is the check there)
                let expected: Vec<f64> = if dependent {
                    Vec::new()
                } else {
                    reference(n, &c, &c2, soft, &j, &j2, &j_diag, mu, &[])
                        .iter()
                        .copied()
                        .collect()
                };
                for a in 0..expected.len() {
                    assert!(
                        (chord[a] - expected[a]).abs() < 1e-9 * (1.0 + expected[a].abs()),
                        "n {n} p {p} m {m} soft {soft:?} seed {seed}: d[{a}] = {} vs {}",
                        chord[a],
                        expected[a]
                    );
                }
                // Not kept: nothing to resolve with.
                let mut other = Kkt::new(n, p, m);
                let sparse2 = SparseRows { rhs: &c2, diag };
                other
                    .solve(
                        c_rows,
                        sparse2,
                        dense(&j, m, n, &j2, &j_diag),
                        &free,
                        &mut d,
                    )
                    .unwrap();
                assert!(other.resolve(&c2, &j2, &mut chord).is_err());
                // ... and the same step as that fresh solve (the same factor).
                for a in 0..n {
                    assert!(
                        (chord[a] - d[a]).abs() < 1e-12 * (1.0 + d[a].abs()),
                        "n {n} p {p} m {m} soft {soft:?} seed {seed}: chord d[{a}] = {} vs {}",
                        chord[a],
                        d[a]
                    );
                }
            }
        }
    }

    #[test]
    fn matches_the_dense_kkt_system() {
        for seed in 1..20 {
            run(8, 2, 3, None, &[], seed);
            run(8, 0, 3, None, &[], seed);
            run(12, 5, 6, None, &[], seed);
            run(12, 5, 6, Some(1e4), &[], seed);
            run(10, 4, 3, None, &[(2, 0.05), (7, -0.02)], seed);
            run(40, 30, 3, None, &[(0, 0.01)], seed);
        }
    }

    #[test]
    fn dependent_hard_rows_are_dropped() {
        // Two identical coupling rows: the second is dropped, the first still holds. A
        // sparse capacity of 2 takes the dense path, 13 the sparse block path.
        let n = 4;
        let c = [1.0, -1.0, 0.0, 0.0, 1.0, -1.0, 0.0, 0.0];
        let c_rhs = [0.1, 0.1];
        let j = [0.0, 0.0, 1.0, 1.0];
        for cap in [2, SMALL_ROWS + 1] {
            let mut kkt = Kkt::new(n, cap, 1);
            assert_eq!(kkt.small, cap == 2);
            let mut d = vec![0.0; n];
            kkt.solve(
                Rows::new(&c, 2, n).unwrap(),
                SparseRows {
                    rhs: &c_rhs,
                    diag: 0.0,
                },
                DenseRows {
                    rows: Rows::new(&j, 1, n).unwrap(),
                    rhs: &[0.2],
                    diag: &[1e-6],
                },
                &[true; 4],
                &mut d,
            )
            .unwrap();
            assert_eq!(kkt.dropped_rows(), 1, "capacity {cap}");
            assert_eq!(kkt.sparse_dropped(), 1, "capacity {cap}");
            assert!(kkt.is_dropped(1) && !kkt.is_dropped(0), "capacity {cap}");
            assert!((d[0] - d[1] - 0.1).abs() < 1e-12, "capacity {cap}: {d:?}");
        }
    }

    #[test]
    fn the_dense_and_the_sparse_path_agree() {
        // The same problems (some variables fixed) through both paths: the same step and
        // the same multiplier signs of the fixed variables.
        let (n, p, m) = (9, 3, 3);
        for seed in 1..30u64 {
            let mut rng = Rng(seed);
            let mut c = vec![0.0; p * n];
            for k in 0..p {
                c[k * n + 2 * k] = 1.0;
                c[k * n + 2 * k + 1] = rng.next();
                c[k * n + 8] = 0.3 * rng.next();
            }
            let c_rhs: Vec<f64> = (0..p).map(|_| 0.01 * rng.next()).collect();
            let j: Vec<f64> = (0..m * n).map(|_| rng.next()).collect();
            let j_rhs: Vec<f64> = (0..m).map(|_| 0.1 * rng.next()).collect();
            let diag = [1e-4; 3];
            let mut free = [true; 9];
            free[(seed % 9) as usize] = false;
            free[((seed + 4) % 9) as usize] = false;
            let mut out = Vec::new();
            for cap in [p, SMALL_ROWS + 1] {
                let mut kkt = Kkt::new(n, cap, m);
                let mut d = vec![0.02; n];
                let dense = DenseRows {
                    rows: Rows::new(&j, m, n).unwrap(),
                    rhs: &j_rhs,
                    diag: &diag,
                };
                kkt.solve(
                    Rows::new(&c, p, n).unwrap(),
                    SparseRows {
                        rhs: &c_rhs,
                        diag: 0.0,
                    },
                    dense,
                    &free,
                    &mut d,
                )
                .unwrap();
                let want: Vec<f64> = (0..n).map(|v| kkt.desired(dense.rows, v)).collect();
                out.push((d, want));
            }
            for v in 0..n {
                let (a, b) = (out[0].0[v], out[1].0[v]);
                assert!(
                    (a - b).abs() < 1e-10 * (1.0 + a.abs()),
                    "seed {seed}: d[{v}] {a} vs {b}"
                );
                let (a, b) = (out[0].1[v], out[1].1[v]);
                assert!(
                    (a - b).abs() < 1e-8 * (1.0 + a.abs()),
                    "seed {seed}: want[{v}] {a} vs {b}"
                );
            }
        }
    }

    #[test]
    fn the_fixed_size_dense_solve_is_the_general_one_to_the_bit() {
        // Random problems on the dense path (hard and soft couplings, a repeated coupling
        // row that is dropped, couplings with few non-zeros, some variables fixed): the
        // fixed-size solve gives the general solve's step, drops and multipliers exactly,
        // on rows padded to 8 or 16 entries and on longer rows read in place.
        for (n, seed) in [5, 8, 12, 20]
            .into_iter()
            .flat_map(|n| (1..60u64).map(move |seed| (n, seed)))
        {
            let mut rng = Rng(seed);
            let p = 1 + (seed % 3) as usize;
            let m = (seed % 4) as usize + usize::from(seed % 7 == 0) * 5;
            let mut c = vec![0.0; p * n];
            for k in 0..p {
                c[k * n + (2 * k + 1) % n] = 1.0;
                c[k * n + (3 * k + 4) % n] = rng.next();
                if seed % 2 == 0 {
                    for j in 0..n {
                        if rng.next() > 0.3 {
                            c[k * n + j] = rng.next();
                        }
                    }
                }
            }
            if seed % 5 == 0 && p > 1 {
                let (first, rest) = c.split_at_mut(n);
                rest[..n].copy_from_slice(first);
            }
            let c_rhs: Vec<f64> = (0..p).map(|_| 0.01 * rng.next()).collect();
            let j: Vec<f64> = (0..m * n).map(|_| rng.next()).collect();
            let j_rhs: Vec<f64> = (0..m).map(|_| 0.1 * rng.next()).collect();
            let diag = vec![1e-4 * (1.0 + rng.next().abs()); m];
            let sparse_diag = if seed % 3 == 0 { 1e-10 } else { 0.0 };
            let free: Vec<bool> = (0..n)
                .map(|v| seed % 4 == 1 || !(v + seed as usize).is_multiple_of(3))
                .collect();
            let mut out = Vec::new();
            for general in [false, true] {
                let mut kkt = Kkt::new(n, p, m);
                assert!(kkt.small);
                kkt.set_force_general(general);
                let mut d = vec![0.5; n];
                let dense = DenseRows {
                    rows: Rows::new(&j, m, n).unwrap(),
                    rhs: &j_rhs,
                    diag: &diag,
                };
                kkt.solve(
                    Rows::new(&c, p, n).unwrap(),
                    SparseRows {
                        rhs: &c_rhs,
                        diag: sparse_diag,
                    },
                    dense,
                    &free,
                    &mut d,
                )
                .unwrap();
                let want: Vec<f64> = (0..n).map(|v| kkt.desired(dense.rows, v)).collect();
                let drops: Vec<bool> = (0..p).map(|k| kkt.is_dropped(k)).collect();
                if !general && sparse_diag == 0.0 {
                    let r = kkt.sparse_residual(&c_rhs, &d);
                    if let Some(cached) = kkt.last_sparse_residual() {
                        assert_eq!(cached, r, "seed {seed}");
                    }
                }
                out.push((d, want, drops, kkt.dropped_rows()));
            }
            assert_eq!(out[0], out[1], "seed {seed}");
        }
    }

    #[test]
    fn desired_gives_the_multiplier_sign_of_a_fixed_variable() {
        // min ½μ‖d‖² + ½(d0 + d1 − 1)², d0 fixed at 0: the free optimum pushes d0 up.
        let n = 2;
        let j = [1.0, 1.0];
        let mu = 1e-6;
        let mut kkt = Kkt::new(n, 0, 1);
        let mut d = vec![0.0, 0.0];
        let dense = DenseRows {
            rows: Rows::new(&j, 1, n).unwrap(),
            rhs: &[1.0],
            diag: &[mu],
        };
        let none = SparseRows {
            rhs: &[],
            diag: 0.0,
        };
        kkt.solve(
            Rows::new(&[], 0, n).unwrap(),
            none,
            dense,
            &[false, true],
            &mut d,
        )
        .unwrap();
        assert!((d[1] - 1.0).abs() < 1e-5);
        let want = kkt.desired(dense.rows, 0);
        assert!(want > 0.5, "{want}");
    }
}
