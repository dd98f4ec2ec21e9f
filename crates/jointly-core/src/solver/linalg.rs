//! Small dense linear algebra for the solvers, allocation-free after
//! construction: a cyclic Jacobi eigen-solver for the Gram matrix A·Aᵀ and
//! the (damped or truncated) pseudo-inverse built on it.
//!
//! Working on the r × r Gram matrix (r = task rows, 3 or 6; or the number of
//! constraints) instead of an SVD of the r × n matrix gives the same singular
//! values (σᵢ² = λᵢ) at a fraction of the cost for r ≪ n, and lets one
//! mechanism serve both the exact pseudo-inverse and damped least squares.

use std::ops::Range;

/// A dense row-major matrix view, `rows × cols`: row `i` is
/// `data[i·cols .. (i+1)·cols]`. Task and constraint Jacobians travel as
/// `Rows` (one row per task or constraint equation); the tip Jacobian of a
/// chain is column-major (`nalgebra::Matrix6xX`). The type says which.
#[derive(Debug, Clone, Copy)]
pub struct Rows<'a> {
    data: &'a [f64],
    rows: usize,
    cols: usize,
}

impl<'a> Rows<'a> {
    /// A view of the first `rows · cols` entries of `data`; `None` when
    /// `data` is shorter.
    pub fn new(data: &'a [f64], rows: usize, cols: usize) -> Option<Self> {
        let len = rows.checked_mul(cols)?;
        Some(Self {
            data: data.get(..len)?,
            rows,
            cols,
        })
    }
    /// Number of rows.
    #[inline]
    pub fn rows(&self) -> usize {
        self.rows
    }
    /// Number of columns.
    #[inline]
    pub fn cols(&self) -> usize {
        self.cols
    }
    /// Row `i`.
    ///
    /// # Panics
    /// If `i >= self.rows()`.
    #[inline]
    pub fn row(&self, i: usize) -> &'a [f64] {
        &self.data[i * self.cols..(i + 1) * self.cols]
    }
    /// The rows in `range` (clamped to the view).
    pub fn range(&self, range: Range<usize>) -> Rows<'a> {
        let end = range.end.min(self.rows);
        let start = range.start.min(end);
        Rows {
            data: &self.data[start * self.cols..end * self.cols],
            rows: end - start,
            cols: self.cols,
        }
    }
    /// The entries, row after row.
    #[inline]
    pub fn as_slice(&self) -> &'a [f64] {
        self.data
    }
    /// Entry (i, j).
    #[inline]
    pub fn get(&self, i: usize, j: usize) -> f64 {
        self.data[i * self.cols + j]
    }
    /// `row(i) · v`.
    #[inline]
    pub fn dot_row(&self, i: usize, v: &[f64]) -> f64 {
        dot(self.row(i), v)
    }
}

/// An owned row-major matrix with a fixed capacity of rows (allocated
/// once); the number of rows in use changes without allocating.
#[derive(Debug, Clone, Default)]
pub struct RowMatrix {
    data: Vec<f64>,
    rows: usize,
    cols: usize,
}

impl RowMatrix {
    /// Zeros with room for `capacity` rows of `cols` entries; no rows in use.
    pub fn with_capacity(capacity: usize, cols: usize) -> Self {
        Self {
            data: vec![0.0; capacity * cols],
            rows: 0,
            cols,
        }
    }
    /// Zeros, `rows × cols`, all in use.
    pub fn zeros(rows: usize, cols: usize) -> Self {
        Self {
            data: vec![0.0; rows * cols],
            rows,
            cols,
        }
    }
    /// Sets the number of rows in use (at most the capacity).
    pub fn set_rows(&mut self, rows: usize) {
        self.rows = rows.min(self.capacity());
    }
    /// The capacity in rows.
    pub fn capacity(&self) -> usize {
        self.data.len().checked_div(self.cols).unwrap_or(0)
    }
    /// Rows in use.
    #[inline]
    pub fn rows(&self) -> usize {
        self.rows
    }
    /// Columns.
    #[inline]
    pub fn cols(&self) -> usize {
        self.cols
    }
    /// The rows in use, as a view.
    #[inline]
    pub fn view(&self) -> Rows<'_> {
        Rows {
            data: &self.data[..self.rows * self.cols],
            rows: self.rows,
            cols: self.cols,
        }
    }
    /// Row `i` (within the capacity), mutably.
    #[inline]
    pub fn row_mut(&mut self, i: usize) -> &mut [f64] {
        &mut self.data[i * self.cols..(i + 1) * self.cols]
    }
    /// Every entry of the capacity, mutably (row after row).
    pub fn data_mut(&mut self) -> &mut [f64] {
        &mut self.data
    }
}

/// `a · b` over the shorter of the two.
#[inline]
pub fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// How a pseudo-inverse is regularised.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum Pinv {
    /// Moore-Penrose pseudo-inverse: singular values below `threshold` are
    /// dropped (truncated SVD).
    Svd {
        /// Singular values below this are treated as zero.
        threshold: f64,
    },
    /// Damped least squares `Aᵀ(AAᵀ + μ²I)⁻¹` with adaptive damping
    /// (Nakamura-Hanafusa, Chiaverini): μ² = 0 while σ_min ≥ ε, and
    /// μ² = (1 − (σ_min/ε)²)·μ_max² below.
    Dls {
        /// μ_max.
        max_damping: f64,
        /// ε: the smallest singular value at which damping starts.
        threshold: f64,
    },
    /// Damped least squares with a constant damping μ.
    Fixed {
        /// μ.
        damping: f64,
    },
}

impl Pinv {
    /// Checks the parameters: finite and ≥ 0.
    ///
    /// # Errors
    /// [`crate::ModelError::InvalidSetting`] naming the parameter.
    pub fn validate(&self) -> Result<(), crate::ModelError> {
        use super::settings::non_negative;
        match *self {
            Pinv::Svd { threshold } => non_negative("pinv.threshold", threshold),
            Pinv::Dls {
                max_damping,
                threshold,
            } => {
                non_negative("pinv.max_damping", max_damping)?;
                non_negative("pinv.threshold", threshold)
            }
            Pinv::Fixed { damping } => non_negative("pinv.damping", damping),
        }
    }
}

impl Default for Pinv {
    fn default() -> Self {
        Pinv::Dls {
            max_damping: 0.05,
            threshold: 0.02,
        }
    }
}

/// Pseudo-inverse of a row-major r × n matrix A, factored once and applied
/// to many right-hand sides.
#[derive(Debug, Clone)]
pub struct GramPinv {
    cap: usize,
    r: usize,
    n: usize,
    gram: Vec<f64>,
    vecs: Vec<f64>,
    weights: Vec<f64>,
    tmp: Vec<f64>,
    tmp2: Vec<f64>,
    sigma_min: f64,
    damping: f64,
    /// The last factorisation is a Cholesky factor of AAᵀ + μ²I in `gram`
    /// (fixed damping), not an eigen-decomposition.
    cholesky: bool,
}

impl GramPinv {
    /// Workspace for up to `max_rows` rows.
    pub fn new(max_rows: usize) -> Self {
        let cap = max_rows.max(1);
        Self {
            cap,
            r: 0,
            n: 0,
            gram: vec![0.0; cap * cap],
            vecs: vec![0.0; cap * cap],
            weights: vec![0.0; cap],
            tmp: vec![0.0; cap],
            tmp2: vec![0.0; cap],
            sigma_min: 0.0,
            damping: 0.0,
            cholesky: false,
        }
    }

    /// Smallest singular value of the last factored matrix (NaN after a
    /// Cholesky factorisation: fixed damping, or the fast path that showed
    /// every singular value above the threshold, neither computes it).
    pub fn sigma_min(&self) -> f64 {
        self.sigma_min
    }

    /// Damping μ used by the last factorisation.
    pub fn damping(&self) -> f64 {
        self.damping
    }

    /// Factors A. Rows beyond the capacity given to [`GramPinv::new`] are
    /// ignored. `Pinv::Fixed` is a Cholesky factorisation of AAᵀ + μ²I
    /// (with a relative 1e-12 ridge), falling back to the eigen-decomposition
    /// when that is not positive definite; the other modes decompose AAᵀ.
    pub fn factor(&mut self, a: Rows<'_>, mode: Pinv) {
        self.factor_capped(a, mode, f64::INFINITY);
    }

    /// As [`GramPinv::factor`], with the damping μ² of the DLS modes capped
    /// at `cap²` (error-scaled damping: `cap` = ‖e‖ damps a step far from
    /// its target and leaves the last steps near it undamped, so that
    /// convergence near a singular posture stays quadratic).
    pub fn factor_capped(&mut self, a: Rows<'_>, mode: Pinv, cap: f64) {
        let n = a.cols();
        let r = a.rows().min(self.cap);
        self.r = r;
        self.n = n;
        self.cholesky = false;
        if r == 0 {
            return;
        }
        self.fill_gram(a, r);
        if let Pinv::Fixed { damping } = mode {
            let trace: f64 = (0..r).map(|i| self.gram[i * r + i]).sum();
            let ridge = damping * damping + 1e-12 * trace / r as f64;
            for i in 0..r {
                self.gram[i * r + i] += ridge;
            }
            if cholesky_factor(&mut self.gram[..r * r], r) {
                self.cholesky = true;
                self.damping = damping;
                self.sigma_min = f64::NAN;
                return;
            }
            self.fill_gram(a, r);
        }
        // Fast path: when every singular value is above the mode's threshold
        // the answer is the undamped pseudo-inverse Aᵀ(AAᵀ)⁻¹, a Cholesky
        // solve. σ_min > t exactly when AAᵀ − t²I is positive definite: one
        // Cholesky tells, no eigen-decomposition needed.
        let threshold = match mode {
            Pinv::Dls { threshold, .. } => Some(threshold),
            Pinv::Svd { threshold } => Some(threshold),
            Pinv::Fixed { .. } => None,
        };
        if let Some(t) = threshold {
            let scratch = &mut self.vecs[..r * r];
            scratch.copy_from_slice(&self.gram[..r * r]);
            let lmax_bound: f64 = (0..r).map(|i| scratch[i * r + i]).sum();
            // margin: t² plus a relative 1e-9 of the trace, so that the
            // plain solve stays well conditioned
            let shift = t * t + 1e-9 * lmax_bound;
            for i in 0..r {
                scratch[i * r + i] -= shift;
            }
            if shift > 0.0 && cholesky_factor(scratch, r) {
                if cholesky_factor(&mut self.gram[..r * r], r) {
                    self.cholesky = true;
                    self.damping = 0.0;
                    self.sigma_min = f64::NAN;
                    return;
                }
                self.fill_gram(a, r);
            }
        }
        jacobi_eigen(&mut self.gram[..r * r], &mut self.vecs[..r * r], r);
        let mut lmin = f64::INFINITY;
        let mut lmax: f64 = 0.0;
        for i in 0..r {
            let l = self.gram[i * r + i].max(0.0);
            lmin = lmin.min(l);
            lmax = lmax.max(l);
        }
        self.sigma_min = lmin.sqrt();
        let mu2 = match mode {
            Pinv::Svd { .. } => 0.0,
            Pinv::Fixed { damping } => damping * damping,
            Pinv::Dls {
                max_damping,
                threshold,
            } => {
                if self.sigma_min >= threshold {
                    0.0
                } else {
                    let x = self.sigma_min / threshold;
                    (1.0 - x * x) * max_damping * max_damping
                }
            }
        };
        let mu2 = mu2.min(cap * cap);
        self.damping = mu2.sqrt();
        // Relative floor so that exactly singular directions never divide by zero.
        let floor = (lmax * 1e-24).max(1e-300);
        for i in 0..r {
            let l = self.gram[i * r + i].max(0.0);
            self.weights[i] = match mode {
                Pinv::Svd { threshold } => {
                    if l.sqrt() > threshold.max(1e-12 * lmax.sqrt()) {
                        1.0 / l
                    } else {
                        0.0
                    }
                }
                _ => {
                    let d = l + mu2;
                    if d > floor { 1.0 / d } else { 0.0 }
                }
            };
        }
    }

    fn fill_gram(&mut self, a: Rows<'_>, r: usize) {
        for i in 0..r {
            for j in i..r {
                let d = dot(a.row(i), a.row(j));
                self.gram[i * r + j] = d;
                self.gram[j * r + i] = d;
            }
        }
    }

    /// `out = A⁺ y` (A as factored; `y` has `rows` entries, `out` has n).
    pub fn apply(&mut self, a: Rows<'_>, y: &[f64], out: &mut [f64]) {
        let (r, n) = (self.r, self.n);
        out[..n].fill(0.0);
        if r == 0 {
            return;
        }
        if self.cholesky {
            self.tmp2[..r].copy_from_slice(&y[..r]);
            cholesky_apply(&self.gram[..r * r], &mut self.tmp2[..r], r);
            for i in 0..r {
                let w = self.tmp2[i];
                if w != 0.0 {
                    for (o, x) in out[..n].iter_mut().zip(a.row(i)) {
                        *o += x * w;
                    }
                }
            }
            return;
        }
        // tmp = W Vᵀ y
        for k in 0..r {
            let mut s = 0.0;
            for (i, yi) in y[..r].iter().enumerate() {
                s += self.vecs[i * r + k] * yi;
            }
            self.tmp[k] = s * self.weights[k];
        }
        // tmp2 = V tmp
        for i in 0..r {
            let mut s = 0.0;
            for k in 0..r {
                s += self.vecs[i * r + k] * self.tmp[k];
            }
            self.tmp2[i] = s;
        }
        // out = Aᵀ tmp2
        for i in 0..r {
            let w = self.tmp2[i];
            if w != 0.0 {
                for (o, x) in out[..n].iter_mut().zip(a.row(i)) {
                    *o += x * w;
                }
            }
        }
    }
}

/// Cyclic Jacobi eigen-decomposition of the symmetric r × r matrix `a`
/// (row-major). On return the diagonal of `a` holds the eigenvalues and the
/// columns of `v` the eigenvectors.
pub fn jacobi_eigen(a: &mut [f64], v: &mut [f64], r: usize) {
    v.fill(0.0);
    for i in 0..r {
        v[i * r + i] = 1.0;
    }
    let scale: f64 = a.iter().map(|x| x * x).sum::<f64>();
    if scale == 0.0 || !scale.is_finite() {
        return;
    }
    for _sweep in 0..60 {
        let mut off = 0.0;
        for p in 0..r {
            for q in p + 1..r {
                off += a[p * r + q] * a[p * r + q];
            }
        }
        if off <= 1e-32 * scale {
            break;
        }
        for p in 0..r {
            for q in p + 1..r {
                let apq = a[p * r + q];
                if apq.abs() <= 1e-300 {
                    continue;
                }
                let app = a[p * r + p];
                let aqq = a[q * r + q];
                let theta = (aqq - app) / (2.0 * apq);
                let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
                let t = if theta == 0.0 { 1.0 } else { t };
                let c = 1.0 / (t * t + 1.0).sqrt();
                let s = t * c;
                for k in 0..r {
                    let akp = a[k * r + p];
                    let akq = a[k * r + q];
                    a[k * r + p] = c * akp - s * akq;
                    a[k * r + q] = s * akp + c * akq;
                }
                for k in 0..r {
                    let apk = a[p * r + k];
                    let aqk = a[q * r + k];
                    a[p * r + k] = c * apk - s * aqk;
                    a[q * r + k] = s * apk + c * aqk;
                }
                for k in 0..r {
                    let vkp = v[k * r + p];
                    let vkq = v[k * r + q];
                    v[k * r + p] = c * vkp - s * vkq;
                    v[k * r + q] = s * vkp + c * vkq;
                }
            }
        }
    }
}

/// Gaussian elimination with partial pivoting on the row-major p × p `a`;
/// the solution replaces `b`. False when singular.
pub fn solve_dense(a: &mut [f64], b: &mut [f64], p: usize) -> bool {
    for k in 0..p {
        let mut piv = k;
        for i in k + 1..p {
            if a[i * p + k].abs() > a[piv * p + k].abs() {
                piv = i;
            }
        }
        if a[piv * p + k].abs() < 1e-14 {
            return false;
        }
        if piv != k {
            for j in 0..p {
                a.swap(k * p + j, piv * p + j);
            }
            b.swap(k, piv);
        }
        let d = a[k * p + k];
        for i in k + 1..p {
            let f = a[i * p + k] / d;
            if f != 0.0 {
                for j in k..p {
                    a[i * p + j] -= f * a[k * p + j];
                }
                b[i] -= f * b[k];
            }
        }
    }
    for k in (0..p).rev() {
        let mut s = b[k];
        for j in k + 1..p {
            s -= a[k * p + j] * b[j];
        }
        b[k] = s / a[k * p + k];
    }
    true
}

/// In-place Cholesky of the row-major r × r SPD `a`, then `b ← a⁻¹ b`.
/// False when not positive definite.
pub fn cholesky_solve(a: &mut [f64], b: &mut [f64], r: usize) -> bool {
    if !cholesky_factor(a, r) {
        return false;
    }
    cholesky_apply(a, b, r);
    true
}

/// In-place Cholesky factor `L` (lower triangle) of the row-major r × r SPD
/// `a`. False when not positive definite.
pub fn cholesky_factor(a: &mut [f64], r: usize) -> bool {
    for j in 0..r {
        let mut d = a[j * r + j];
        for k in 0..j {
            d -= a[j * r + k] * a[j * r + k];
        }
        if d <= 0.0 || !d.is_finite() {
            return false;
        }
        let d = d.sqrt();
        a[j * r + j] = d;
        for i in j + 1..r {
            let mut s = a[i * r + j];
            for k in 0..j {
                s -= a[i * r + k] * a[j * r + k];
            }
            a[i * r + j] = s / d;
        }
    }
    true
}

/// `b ← (LLᵀ)⁻¹ b` with the factor from [`cholesky_factor`].
pub fn cholesky_apply(l: &[f64], b: &mut [f64], r: usize) {
    for i in 0..r {
        let mut s = b[i];
        for k in 0..i {
            s -= l[i * r + k] * b[k];
        }
        b[i] = s / l[i * r + i];
    }
    for i in (0..r).rev() {
        let mut s = b[i];
        for k in i + 1..r {
            s -= l[k * r + i] * b[k];
        }
        b[i] = s / l[i * r + i];
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use nalgebra::DMatrix;

    #[test]
    fn jacobi_matches_nalgebra_eigenvalues() {
        let m = DMatrix::from_row_slice(
            4,
            4,
            &[
                4.0, 1.0, 0.5, 0.2, 1.0, 3.0, 0.1, 0.0, 0.5, 0.1, 2.0, 0.3, 0.2, 0.0, 0.3, 1.0,
            ],
        );
        let mut a = m.as_slice().to_vec(); // symmetric: row/col major agree
        let mut v = vec![0.0; 16];
        jacobi_eigen(&mut a, &mut v, 4);
        let mut ours: Vec<f64> = (0..4).map(|i| a[i * 4 + i]).collect();
        ours.sort_by(f64::total_cmp);
        let mut theirs: Vec<f64> = m.symmetric_eigenvalues().iter().copied().collect();
        theirs.sort_by(f64::total_cmp);
        for (x, y) in ours.iter().zip(&theirs) {
            assert!((x - y).abs() < 1e-12, "{x} vs {y}");
        }
    }

    #[test]
    fn svd_pinv_matches_nalgebra() {
        let a = DMatrix::from_row_slice(
            3,
            5,
            &[
                1.0, 2.0, 0.0, -1.0, 0.5, 0.0, 1.0, 1.0, 0.3, -0.2, 2.0, 0.0, 1.0, 0.0, 1.0,
            ],
        );
        let rows: Vec<f64> = (0..3)
            .flat_map(|i| (0..5).map(move |j| (i, j)))
            .map(|(i, j)| a[(i, j)])
            .collect();
        let mut p = GramPinv::new(3);
        let view = Rows::new(&rows, 3, 5).unwrap();
        p.factor(view, Pinv::Svd { threshold: 1e-12 });
        let y = [0.3, -1.0, 2.0];
        let mut out = [0.0; 5];
        p.apply(view, &y, &mut out);
        let expected = a
            .pseudo_inverse(1e-12)
            .unwrap_or_else(|_| DMatrix::zeros(5, 3))
            * nalgebra::DVector::from_column_slice(&y);
        for (x, e) in out.iter().zip(expected.iter()) {
            assert!((x - e).abs() < 1e-10);
        }
    }

    #[test]
    fn singular_matrix_gives_finite_output() {
        let rows = [1.0, 0.0, 2.0, 0.0, 0.0, 0.0];
        let mut p = GramPinv::new(2);
        let view = Rows::new(&rows, 2, 3).unwrap();
        p.factor(view, Pinv::default());
        let mut out = [0.0; 3];
        p.apply(view, &[1.0, 1.0], &mut out);
        assert!(out.iter().all(|v| v.is_finite()));
        assert!(p.damping() > 0.0);
    }
}
