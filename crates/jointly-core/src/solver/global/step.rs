//! The Levenberg-Marquardt step of the global solver in the coordinates of
//! the independent joints.
//!
//! Every constraint names one dependent joint (validated distinct), so the
//! linearised couplings `C dθ = −c` split into the dependent block `C_d`
//! (p × p) and the independent columns `C_i`:
//! `dθ_d = −C_d⁻¹ (c + C_i dθ_i)`. Substituted into the task rows
//! `A dθ = e`, the task becomes `B dθ_i = r` with `B = A_i − A_d C_d⁻¹ C_i`
//! and `r = e + A_d C_d⁻¹ c`, solved by damped least squares over the
//! n − p independent joints only:
//!
//! * `m ≤ n − p` rows: `dθ_i = Bᵀ (BBᵀ + λI)⁻¹ r` (an m × m Cholesky);
//! * more rows than joints: `dθ_i = (BᵀB + λI)⁻¹ Bᵀ r`.
//!
//! So a coupled robot costs one p × p elimination and a small reduced
//! problem per iteration, where the prioritised stack orthonormalised the
//! coupling rows and deflated every task row against them. The step holds
//! the linearised couplings exactly (the couplings converge with the task).
//! When `C_d` is singular (a dependent joint the couplings cannot move), the
//! caller falls back to the prioritised stack.

use crate::model::Model;
use crate::solver::linalg::{Rows, cholesky_apply, cholesky_factor};

/// Relative pivot below which the dependent block counts as singular.
const PIVOT_TOL: f64 = 1e-12;
/// Times a step is solved again with more joints locked at their bounds.
pub(crate) const LOCK_ROUNDS: usize = 1;

/// The box of the step (`lo ≤ dθ ≤ hi`, from the joint limits: a joint at
/// its lower limit has `lo ≥ 0`), for locking joints at their bounds.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Bounds<'a> {
    /// Lower bound of each joint's step (−∞ where unlimited).
    pub lo: &'a [f64],
    /// Upper bound of each joint's step (+∞ where unlimited).
    pub hi: &'a [f64],
}

/// Buffers of the reduced step, built once per model.
#[derive(Debug, Clone)]
pub(crate) struct ReducedStep {
    p: usize,
    k: usize,
    /// The dependent variable of each constraint.
    dep: Vec<usize>,
    /// The other variables, ascending.
    ind: Vec<usize>,
    /// `[C_d | C_i | c]`, p × (p + k + 1), row-major; after elimination
    /// the last k + 1 columns of rows hold `X = C_d⁻¹ [C_i | c]`.
    aug: Vec<f64>,
    /// `X`, p × (k + 1).
    x: Vec<f64>,
    /// The reduced task rows B, row-major (rows × k).
    b: Vec<f64>,
    /// The reduced error r.
    r: Vec<f64>,
    /// Gram matrix (s × s, s = min(rows, k)) and its right-hand side.
    gram: Vec<f64>,
    rhs: Vec<f64>,
    /// The step in the independent joints.
    step: Vec<f64>,
    /// Independent joints locked at a bound in this step.
    locked: Vec<bool>,
}

impl ReducedStep {
    /// Buffers for `model` with up to `max_rows` task rows.
    pub(crate) fn new(model: &Model, max_rows: usize) -> Self {
        let dep: Vec<usize> = model.constraints().iter().map(|c| c.dependent()).collect();
        Self::with_dependents(model.dof(), dep, max_rows)
    }

    /// Buffers for `n` variables of which `dep` (one per constraint, in
    /// constraint order) are dependent, with up to `max_rows` task rows.
    fn with_dependents(n: usize, dep: Vec<usize>, max_rows: usize) -> Self {
        let ind: Vec<usize> = (0..n).filter(|j| !dep.contains(j)).collect();
        let p = dep.len();
        let k = ind.len();
        let s = max_rows.max(k).max(1);
        Self {
            p,
            k,
            aug: vec![0.0; p * (p + k + 1)],
            x: vec![0.0; p * (k + 1)],
            b: vec![0.0; max_rows * k],
            r: vec![0.0; max_rows],
            gram: vec![0.0; s * s],
            rhs: vec![0.0; s],
            step: vec![0.0; k],
            locked: vec![false; k],
            dep,
            ind,
        }
    }

    /// Writes the step for task rows `a` with error `e`, coupling rows `c`
    /// with residuals `res`, and damping `lambda` into `dq`. An independent
    /// joint at a bound of its step's box that the step would push
    /// further out is locked (its column removed) and the rest solved again,
    /// so the other joints make up for it instead of the clamp cutting the
    /// step (at most [`LOCK_ROUNDS`] times). False when the dependent block
    /// is singular or the reduced system is not positive definite (`dq` is
    /// then unspecified).
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn compute(
        &mut self,
        a: Rows<'_>,
        e: &[f64],
        c: Rows<'_>,
        res: &[f64],
        lambda: f64,
        bounds: Bounds<'_>,
        dq: &mut [f64],
    ) -> bool {
        let (p, k) = (self.p, self.k);
        let m = a.rows();
        if m > self.r.len() || e.len() < m {
            return false;
        }
        // p == 0: B = A and r = e, copied only when a joint gets locked.
        let mut own = p > 0;
        if own {
            if c.rows() != p || res.len() < p || !self.eliminate(c, res) {
                return false;
            }
            self.reduce(a, e);
        }
        self.locked.fill(false);
        let lock_rounds = LOCK_ROUNDS;
        for round in 0..=lock_rounds {
            let (b, r) = if own {
                (&self.b[..m * k], &self.r[..m])
            } else {
                (a.as_slice(), &e[..m])
            };
            if !damped_solve(
                b,
                r,
                m,
                k,
                lambda,
                &mut self.gram,
                &mut self.rhs,
                &mut self.step,
            ) {
                return false;
            }
            if round == lock_rounds {
                break;
            }
            // (without branches: the signs of steps and bounds are not
            // predictable)
            let mut locked_now = false;
            let joints = self.ind.iter().zip(&self.step).zip(self.locked.iter_mut());
            for ((&j, &x), locked) in joints {
                let (Some(&lo), Some(&hi)) = (bounds.lo.get(j), bounds.hi.get(j)) else {
                    continue;
                };
                let out = ((x < 0.0) & (lo >= 0.0)) | ((x > 0.0) & (hi <= 0.0));
                locked_now |= out & !*locked;
                *locked |= out;
            }
            if !locked_now {
                break;
            }
            if !own {
                for row in 0..m {
                    self.b[row * k..(row + 1) * k].copy_from_slice(a.row(row));
                }
                self.r[..m].copy_from_slice(&e[..m]);
                own = true;
            }
            for row in self.b[..m * k].chunks_exact_mut(k) {
                for (v, l) in row.iter_mut().zip(&self.locked) {
                    if *l {
                        *v = 0.0;
                    }
                }
            }
        }
        for (&j, s) in self.ind.iter().zip(&self.step) {
            dq[j] = *s;
        }
        let w = k + 1;
        for (jd, &d) in self.dep.iter().enumerate() {
            let xr = &self.x[jd * w..(jd + 1) * w];
            let mut v = -xr[k];
            for (xv, s) in xr.iter().zip(&self.step) {
                v -= xv * s;
            }
            dq[d] = v;
        }
        true
    }

    /// B = A_i − A_d X_i and r = e + A_d X_c (after [`Self::eliminate`]).
    fn reduce(&mut self, a: Rows<'_>, e: &[f64]) {
        let k = self.k;
        let w = k + 1;
        for (row, &er) in e.iter().enumerate().take(a.rows()) {
            let ar = a.row(row);
            let br = &mut self.b[row * k..(row + 1) * k];
            for (bv, &j) in br.iter_mut().zip(&self.ind) {
                *bv = ar[j];
            }
            let mut rv = er;
            for (jd, &d) in self.dep.iter().enumerate() {
                let f = ar[d];
                if f == 0.0 {
                    continue;
                }
                let xr = &self.x[jd * w..(jd + 1) * w];
                for (bv, xv) in br.iter_mut().zip(xr) {
                    *bv -= f * xv;
                }
                rv += f * xr[k];
            }
            self.r[row] = rv;
        }
    }

    /// `X = C_d⁻¹ [C_i | c]` by Gaussian elimination with partial pivoting.
    fn eliminate(&mut self, c: Rows<'_>, res: &[f64]) -> bool {
        let (p, k) = (self.p, self.k);
        let wa = p + k + 1;
        let mut scale = 0.0_f64;
        for (i, &ri) in res.iter().enumerate().take(p) {
            let cr = c.row(i);
            let out = &mut self.aug[i * wa..(i + 1) * wa];
            for (o, &d) in out.iter_mut().zip(&self.dep) {
                *o = cr[d];
                scale = scale.max(o.abs());
            }
            for (o, &j) in out[p..].iter_mut().zip(&self.ind) {
                *o = cr[j];
            }
            out[p + k] = ri;
        }
        if !(scale > 0.0 && scale.is_finite()) {
            return false;
        }
        let tiny = PIVOT_TOL * scale;
        for col in 0..p {
            let mut piv = col;
            let mut best = self.aug[col * wa + col].abs();
            for i in col + 1..p {
                let v = self.aug[i * wa + col].abs();
                if v > best {
                    best = v;
                    piv = i;
                }
            }
            // also false for a NaN pivot
            if best.partial_cmp(&tiny) != Some(std::cmp::Ordering::Greater) {
                return false;
            }
            if piv != col {
                for j in col..wa {
                    self.aug.swap(col * wa + j, piv * wa + j);
                }
            }
            let d = self.aug[col * wa + col];
            for i in col + 1..p {
                let f = self.aug[i * wa + col] / d;
                if f != 0.0 {
                    let (top, bottom) = self.aug.split_at_mut(i * wa);
                    let src = &top[col * wa + col..col * wa + wa];
                    for (t, s) in bottom[col..wa].iter_mut().zip(src) {
                        *t -= f * s;
                    }
                }
            }
        }
        // Back substitution, one row of X (k + 1 entries) at a time.
        let w = k + 1;
        for i in (0..p).rev() {
            let d = self.aug[i * wa + i];
            let (x_top, x_rest) = self.x.split_at_mut((i + 1) * w);
            let xi = &mut x_top[i * w..];
            xi.copy_from_slice(&self.aug[i * wa + p..(i + 1) * wa]);
            for j in i + 1..p {
                let u = self.aug[i * wa + j];
                if u != 0.0 {
                    let xj = &x_rest[(j - i - 1) * w..(j - i) * w];
                    for (a, b) in xi.iter_mut().zip(xj) {
                        *a -= u * b;
                    }
                }
            }
            for a in xi.iter_mut() {
                *a /= d;
            }
        }
        self.x.iter().all(|v| v.is_finite())
    }
}

/// Damped least squares `min ‖B x − r‖² + λ‖x‖²` for the row-major m × k
/// `b`, through the smaller Gram matrix (its lower triangle). False when
/// not positive definite.
#[allow(clippy::too_many_arguments)]
fn damped_solve(
    b: &[f64],
    r: &[f64],
    m: usize,
    k: usize,
    lambda: f64,
    gram: &mut [f64],
    rhs: &mut [f64],
    x: &mut [f64],
) -> bool {
    let x = &mut x[..k];
    if m == 0 || k == 0 {
        x.fill(0.0);
        return true;
    }
    if let Some(ok) = dispatch_fixed(b, r, m, k, lambda, x) {
        return ok;
    }
    let row = |i: usize| &b[i * k..(i + 1) * k];
    if m <= k {
        // (BBᵀ + λI) w = r, x = Bᵀ w.
        let s = m;
        for i in 0..s {
            for j in 0..=i {
                let v = dot(row(i), row(j));
                gram[i * s + j] = v;
            }
        }
        if !factor_lower(gram, s, lambda) {
            return false;
        }
        let w = &mut rhs[..s];
        w.copy_from_slice(&r[..s]);
        cholesky_apply(&gram[..s * s], w, s);
        x.fill(0.0);
        for (i, wi) in w.iter().enumerate() {
            for (xv, bv) in x.iter_mut().zip(row(i)) {
                *xv += bv * wi;
            }
        }
    } else {
        // (BᵀB + λI) x = Bᵀ r.
        let s = k;
        gram[..s * s].fill(0.0);
        let h = &mut rhs[..s];
        h.fill(0.0);
        for (i, &ri) in r.iter().enumerate().take(m) {
            let bi = row(i);
            for a in 0..s {
                let ba = bi[a];
                if ba == 0.0 {
                    continue;
                }
                h[a] += ba * ri;
                for (g, bb) in gram[a * s..a * s + a + 1].iter_mut().zip(bi) {
                    *g += ba * bb;
                }
            }
        }
        if !factor_lower(gram, s, lambda) {
            return false;
        }
        cholesky_apply(&gram[..s * s], h, s);
        x.copy_from_slice(h);
    }
    x.iter().all(|v| v.is_finite())
}

/// `$body` for `$k` = 0, 1, …, `$s` − 1 (or downwards with `rev`), each
/// `$k` a literal: loops bounded by `$k` inside have constant lengths and
/// unroll. `$s` ≤ 10, the sizes of [`dispatch_fixed`].
macro_rules! for_each {
    ($s:expr, $k:ident => $body:block) => {
        for_each!(@ $s, $k, $body; 0 1 2 3 4 5 6 7 8 9)
    };
    (rev $s:expr, $k:ident => $body:block) => {
        for_each!(@ $s, $k, $body; 9 8 7 6 5 4 3 2 1 0)
    };
    (@ $s:expr, $k:ident, $body:block; $($n:literal)*) => {
        $(if $n < $s {
            let $k: usize = $n;
            $body
        })*
    };
}

/// `x = Bᵀ (BBᵀ + λI)⁻¹ r` (M ≤ K) or `x = (BᵀB + λI)⁻¹ Bᵀ r` (M > K)
/// for the row-major M × K `b`, on stack arrays whose loops have constant
/// lengths (unrolled by the compiler). False when not positive definite.
///
/// Written out rather than through nalgebra's fixed-size Cholesky: that
/// one is not inlined and moves its matrices by value (a `memcpy` each),
/// which made a third of a UR5 global solve's step (measured under
/// callgrind: 1.17 k of 2.0 k instructions per step).
#[allow(clippy::needless_range_loop)]
fn fixed_solve<const M: usize, const K: usize>(
    b: &[f64],
    r: &[f64],
    lambda: f64,
    x: &mut [f64],
) -> bool {
    // (`for_each!` unrolls up to 10 rows)
    const { assert!(M <= 10) };
    let b = &b[..M * K];
    let x = &mut x[..K];
    if M <= K {
        // (BBᵀ + λI) w = r, x = Bᵀ w: the lower triangle only.
        let mut g = [[0.0; M]; M];
        let mut w = [0.0; M];
        for_each!(M, i => {
            let bi = &b[i * K..(i + 1) * K];
            for j in 0..=i {
                let bj = &b[j * K..(j + 1) * K];
                // two sums, of the even and the odd columns: one chain of
                // pairs, which the compiler computes two wide
                let mut s = [0.0; 2];
                for c in 0..K {
                    s[c % 2] += bi[c] * bj[c];
                }
                g[i][j] = s[0] + s[1];
            }
            g[i][i] += lambda;
            w[i] = r[i];
        });
        if !ldlt_solve_fixed(&mut g, &mut w) {
            return false;
        }
        for c in 0..K {
            let mut s = 0.0;
            for i in 0..M {
                s += b[i * K + c] * w[i];
            }
            x[c] = s;
        }
    } else {
        // (BᵀB + λI) x = Bᵀ r.
        let mut g = [[0.0; K]; K];
        let mut h = [0.0; K];
        for i in 0..M {
            let bi = &b[i * K..(i + 1) * K];
            for a in 0..K {
                h[a] += bi[a] * r[i];
                for c in 0..=a {
                    g[a][c] += bi[a] * bi[c];
                }
            }
        }
        for a in 0..K {
            g[a][a] += lambda;
        }
        if !ldlt_solve_fixed(&mut g, &mut h) {
            return false;
        }
        x.copy_from_slice(&h);
    }
    x.iter().all(|v| v.is_finite())
}

/// Solves `G y = w` in place for the symmetric S × S `g` (S ≤ 10) whose
/// lower triangle is filled: `G = L D Lᵀ` (unit L over g's strict lower
/// triangle, D positive), then the two unit triangular substitutions. No
/// square roots: one division per pivot, where Cholesky's L Lᵀ waits for a
/// square root and a division in turn. False when a pivot is not positive
/// (or NaN).
// (unused_assignments: unrolled, the last pivot's d is stored but not read)
#[allow(clippy::needless_range_loop, unused_assignments)]
fn ldlt_solve_fixed<const S: usize>(g: &mut [[f64; S]; S], w: &mut [f64; S]) -> bool {
    // (`for_each!` unrolls up to 10 rows)
    const { assert!(S <= 10) };
    let mut d = [0.0; S];
    let mut inv = [0.0; S];
    // u[..j] = L[j][..j] · D, written for each column before it is read
    let mut u = [0.0; S];
    let mut ok = true;
    for_each!(S, j => {
        let mut dj = g[j][j];
        for k in 0..j {
            u[k] = g[j][k] * d[k];
            dj -= g[j][k] * u[k];
        }
        ok &= dj > 0.0;
        let ij = 1.0 / dj;
        d[j] = dj;
        inv[j] = ij;
        for i in j + 1..S {
            let mut s = g[i][j];
            for k in 0..j {
                s -= g[i][k] * u[k];
            }
            g[i][j] = s * ij;
        }
    });
    if !ok {
        return false;
    }
    for_each!(S, i => {
        let mut s = w[i];
        for k in 0..i {
            s -= g[i][k] * w[k];
        }
        w[i] = s;
    });
    for i in 0..S {
        w[i] *= inv[i];
    }
    for_each!(rev S, i => {
        let mut s = w[i];
        for k in i + 1..S {
            s -= g[k][i] * w[k];
        }
        w[i] = s;
    });
    true
}

/// [`fixed_solve`] for the sizes of the usual tasks (3 or 6 rows) and
/// chains (up to 10 independent joints); `None` for other sizes.
fn dispatch_fixed(
    b: &[f64],
    r: &[f64],
    m: usize,
    k: usize,
    lambda: f64,
    x: &mut [f64],
) -> Option<bool> {
    macro_rules! sizes {
        ($m:literal: $($k:literal),*) => {
            match k {
                $($k => Some(fixed_solve::<$m, $k>(b, r, lambda, x)),)*
                _ => None,
            }
        };
    }
    match m {
        6 => sizes!(6: 1, 2, 3, 4, 5, 6, 7, 8, 9, 10),
        3 => sizes!(3: 1, 2, 3, 4, 5, 6, 7, 8, 9, 10),
        _ => None,
    }
}

/// Adds `lambda` to the diagonal of the s × s matrix whose lower triangle
/// is filled and factors it in place (Cholesky, lower triangle). False
/// when not positive definite (λ = 0 on a rank-deficient B): the caller
/// then falls back to the eigen-decomposed stack.
fn factor_lower(gram: &mut [f64], s: usize, lambda: f64) -> bool {
    for i in 0..s {
        gram[i * s + i] += lambda;
    }
    cholesky_factor(&mut gram[..s * s], s)
}

#[inline]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use nalgebra::{DMatrix, DVector};

    use super::*;
    use crate::rng::SplitMix64;

    fn random(rng: &mut SplitMix64, len: usize) -> Vec<f64> {
        (0..len).map(|_| rng.range(-1.0, 1.0)).collect()
    }

    /// min ‖B x − r‖² + λ‖x‖² by the normal equations in nalgebra.
    fn reference(b: &DMatrix<f64>, r: &DVector<f64>, lambda: f64) -> DVector<f64> {
        let k = b.ncols();
        let g = b.transpose() * b + DMatrix::identity(k, k) * lambda;
        g.cholesky().unwrap().solve(&(b.transpose() * r))
    }

    const FREE: Bounds<'static> = Bounds {
        lo: &[f64::NEG_INFINITY; 16],
        hi: &[f64::INFINITY; 16],
    };

    #[test]
    fn uncoupled_step_is_damped_least_squares_for_every_shape() {
        let mut rng = SplitMix64::new(3);
        // every fixed size (3 or 6 rows, 1 to 10 joints) and the general path
        let fixed = [3, 6]
            .into_iter()
            .flat_map(|m| (1..=10).map(move |n| (m, n)));
        let general = [(6, 12), (4, 3), (9, 5), (2, 7)];
        for (m, n) in fixed.chain(general) {
            let mut step = ReducedStep::with_dependents(n, Vec::new(), m);
            let a = random(&mut rng, m * n);
            let e = random(&mut rng, m);
            let lambda = 1e-3;
            let mut dq = vec![f64::NAN; n];
            let rows = Rows::new(&a, m, n).unwrap();
            let empty = Rows::new(&[], 0, n).unwrap();
            assert!(step.compute(rows, &e, empty, &[], lambda, FREE, &mut dq));
            let want = reference(
                &DMatrix::from_row_slice(m, n, &a),
                &DVector::from_column_slice(&e),
                lambda,
            );
            for (x, w) in dq.iter().zip(want.iter()) {
                assert!((x - w).abs() < 1e-9, "{m}x{n}: {x} vs {w}");
            }
        }
    }

    #[test]
    fn a_singular_gram_matrix_without_damping_is_refused_in_every_fixed_size() {
        let mut rng = SplitMix64::new(11);
        for (m, n) in [3, 6]
            .into_iter()
            .flat_map(|m| (1..=10).map(move |n| (m, n)))
        {
            let mut b = random(&mut rng, m * n);
            // a zero last row (m ≤ n: BBᵀ singular, its last pivot exactly 0)
            // or a zero first column (m > n: BᵀB, its first pivot)
            if m <= n {
                b[(m - 1) * n..].fill(0.0);
            } else {
                for row in b.chunks_exact_mut(n) {
                    row[0] = 0.0;
                }
            }
            let r = random(&mut rng, m);
            let mut x = vec![f64::NAN; n];
            let ok = dispatch_fixed(&b, &r, m, n, 0.0, &mut x);
            assert_eq!(ok, Some(false), "{m}x{n}");
            // damped, the same rows solve
            assert_eq!(
                dispatch_fixed(&b, &r, m, n, 1e-6, &mut x),
                Some(true),
                "{m}x{n}"
            );
        }
    }

    #[test]
    fn coupled_step_holds_the_linearised_couplings_and_is_optimal_in_the_rest() {
        let mut rng = SplitMix64::new(5);
        let (m, n) = (6, 9);
        let dep = vec![7, 2, 8];
        let p = dep.len();
        let mut step = ReducedStep::with_dependents(n, dep.clone(), m);
        let a = random(&mut rng, m * n);
        let e = random(&mut rng, m);
        let mut c = random(&mut rng, p * n);
        // a well-conditioned dependent block
        for (i, &d) in dep.iter().enumerate() {
            c[i * n + d] += 3.0;
        }
        let res = random(&mut rng, p);
        let lambda = 1e-4;
        let mut dq = vec![f64::NAN; n];
        let ok = step.compute(
            Rows::new(&a, m, n).unwrap(),
            &e,
            Rows::new(&c, p, n).unwrap(),
            &res,
            lambda,
            FREE,
            &mut dq,
        );
        assert!(ok);
        let cm = DMatrix::from_row_slice(p, n, &c);
        let dv = DVector::from_column_slice(&dq);
        let held = &cm * &dv + DVector::from_column_slice(&res);
        assert!(held.amax() < 1e-12, "C dθ + c = {held}");
        // the reduced problem by hand: B = A_i − A_d C_d⁻¹ C_i,
        // r = e + A_d C_d⁻¹ c
        let ind: Vec<usize> = (0..n).filter(|j| !dep.contains(j)).collect();
        let am = DMatrix::from_row_slice(m, n, &a);
        let cols = |mat: &DMatrix<f64>, js: &[usize]| {
            DMatrix::from_fn(mat.nrows(), js.len(), |i, j| mat[(i, js[j])])
        };
        let cd_inv = cols(&cm, &dep).try_inverse().unwrap();
        let b = cols(&am, &ind) - cols(&am, &dep) * &cd_inv * cols(&cm, &ind);
        let r = DVector::from_column_slice(&e)
            + cols(&am, &dep) * &cd_inv * DVector::from_column_slice(&res);
        let want = reference(&b, &r, lambda);
        for (w, &j) in want.iter().zip(&ind) {
            assert!((dq[j] - w).abs() < 1e-9, "joint {j}: {} vs {w}", dq[j]);
        }
    }

    #[test]
    fn a_dependent_block_the_couplings_cannot_move_is_refused() {
        let n = 3;
        let mut step = ReducedStep::with_dependents(n, vec![1], 3);
        let a = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0];
        let c = [1.0, 0.0, 0.0]; // ∂c/∂q₁ = 0
        let mut dq = vec![0.0; n];
        let ok = step.compute(
            Rows::new(&a, 3, n).unwrap(),
            &[0.1, 0.1, 0.1],
            Rows::new(&c, 1, n).unwrap(),
            &[0.0],
            1e-6,
            FREE,
            &mut dq,
        );
        assert!(!ok);
    }

    #[test]
    fn a_joint_pushed_out_of_its_box_is_locked_and_the_others_make_up() {
        // two joints move the same row; joint 0 is at its upper bound
        let n = 2;
        let mut step = ReducedStep::with_dependents(n, Vec::new(), 1);
        let a = [1.0, 1.0];
        let lo = [-1.0, -1.0];
        let hi = [0.0, 1.0];
        let bounds = Bounds { lo: &lo, hi: &hi };
        let mut dq = vec![0.0; n];
        let empty = Rows::new(&[], 0, n).unwrap();
        assert!(step.compute(
            Rows::new(&a, 1, n).unwrap(),
            &[0.5],
            empty,
            &[],
            1e-12,
            bounds,
            &mut dq,
        ));
        assert_eq!(dq[0], 0.0);
        assert!((dq[1] - 0.5).abs() < 1e-9, "{dq:?}");
    }
}
