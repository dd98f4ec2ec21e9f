//! Small dense linear algebra for the solvers, allocation-free after
//! construction: a cyclic Jacobi eigen-solver for the Gram matrix A·Aᵀ and
//! the (damped or truncated) pseudo-inverse built on it.
//!
//! Working on the r × r Gram matrix (r = task rows, 3 or 6; or the number of
//! constraints) instead of an SVD of the r × n matrix gives the same singular
//! values (σᵢ² = λᵢ) at a fraction of the cost for r ≪ n, and lets one
//! mechanism serve both the exact pseudo-inverse and damped least squares.

/// How a pseudo-inverse is regularised.
#[derive(Debug, Clone, Copy, PartialEq)]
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
        }
    }

    /// Smallest singular value of the last factored matrix.
    pub fn sigma_min(&self) -> f64 {
        self.sigma_min
    }

    /// Damping μ used by the last factorisation.
    pub fn damping(&self) -> f64 {
        self.damping
    }

    /// Factors A (row-major, `rows` × `n`). `rows` must not exceed the
    /// capacity given to [`GramPinv::new`].
    pub fn factor(&mut self, a: &[f64], rows: usize, n: usize, mode: Pinv) {
        let r = rows.min(self.cap);
        self.r = r;
        self.n = n;
        if r == 0 {
            return;
        }
        for i in 0..r {
            for j in i..r {
                let ri = &a[i * n..(i + 1) * n];
                let rj = &a[j * n..(j + 1) * n];
                let d: f64 = ri.iter().zip(rj).map(|(x, y)| x * y).sum();
                self.gram[i * r + j] = d;
                self.gram[j * r + i] = d;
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

    /// `out = A⁺ y` (A as factored; `y` has `rows` entries, `out` has n).
    pub fn apply(&mut self, a: &[f64], y: &[f64], out: &mut [f64]) {
        let (r, n) = (self.r, self.n);
        out[..n].fill(0.0);
        if r == 0 {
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
                for (o, x) in out[..n].iter_mut().zip(&a[i * n..(i + 1) * n]) {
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

#[cfg(test)]
mod tests {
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
        p.factor(&rows, 3, 5, Pinv::Svd { threshold: 1e-12 });
        let y = [0.3, -1.0, 2.0];
        let mut out = [0.0; 5];
        p.apply(&rows, &y, &mut out);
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
        p.factor(&rows, 2, 3, Pinv::default());
        let mut out = [0.0; 3];
        p.apply(&rows, &[1.0, 1.0], &mut out);
        assert!(out.iter().all(|v| v.is_finite()));
        assert!(p.damping() > 0.0);
    }
}
