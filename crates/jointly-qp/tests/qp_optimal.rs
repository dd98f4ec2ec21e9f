//! The step is the QP's optimum, by every path: against a brute force over every active
//! set (each joint free, at its lower or at its upper bound; each face solved by a dense
//! KKT system in nalgebra; the best feasible face is the optimum of this strictly convex
//! QP), for Clarabel + polish and for the closed form first.
#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]

use jointly_qp::{QpPath, QpProblem, QpStep};
use nalgebra::{DMatrix, DVector};
use proptest::prelude::*;

#[derive(Debug, Clone)]
struct Case {
    n: usize,
    m: usize,
    p: usize,
    j: Vec<f64>,
    dx: Vec<f64>,
    c_mat: Vec<f64>,
    c: Vec<f64>,
    lo: Vec<f64>,
    hi: Vec<f64>,
    mu: f64,
}

impl Case {
    fn problem(&self) -> QpProblem<'_> {
        QpProblem {
            jacobian: &self.j,
            task_error: &self.dx,
            weights: None,
            eq_jacobian: &self.c_mat,
            eq_residual: &self.c,
            lower: &self.lo,
            upper: &self.hi,
            damping: self.mu,
        }
    }

    /// The optimum over all 3ⁿ faces of the box.
    fn brute_force(&self) -> (f64, Vec<f64>) {
        let (n, m, p) = (self.n, self.m, self.p);
        let jm = DMatrix::from_column_slice(m, n, &self.j);
        let h = jm.transpose() * &jm + DMatrix::identity(n, n) * self.mu;
        let g = jm.transpose() * DVector::from_column_slice(&self.dx);
        let cm = DMatrix::from_column_slice(p, n, &self.c_mat);
        let mut best = (f64::INFINITY, vec![0.0; n]);
        for code in 0..3usize.pow(n as u32) {
            let mut side = vec![0usize; n];
            let mut x = code;
            for s in side.iter_mut() {
                *s = x % 3;
                x /= 3;
            }
            let fixed: Vec<(usize, f64)> = (0..n)
                .filter(|&i| side[i] != 0)
                .map(|i| (i, if side[i] == 1 { self.lo[i] } else { self.hi[i] }))
                .collect();
            let k = n + p + fixed.len();
            let mut a = DMatrix::zeros(k, k);
            let mut b = DVector::zeros(k);
            a.view_mut((0, 0), (n, n)).copy_from(&h);
            b.rows_mut(0, n).copy_from(&g);
            for r in 0..p {
                for i in 0..n {
                    a[(n + r, i)] = cm[(r, i)];
                    a[(i, n + r)] = cm[(r, i)];
                }
                b[n + r] = -self.c[r];
            }
            for (f, &(i, v)) in fixed.iter().enumerate() {
                a[(n + p + f, i)] = 1.0;
                a[(i, n + p + f)] = 1.0;
                b[n + p + f] = v;
            }
            let Some(sol) = a.lu().solve(&b) else {
                continue;
            };
            let d: Vec<f64> = sol.rows(0, n).iter().copied().collect();
            let feasible = (0..n).all(|i| d[i] >= self.lo[i] - 1e-12 && d[i] <= self.hi[i] + 1e-12)
                && self.problem().equality_residual(&d) < 1e-10;
            if feasible {
                let f = self.problem().objective(&d);
                if f < best.0 {
                    best = (f, d);
                }
            }
        }
        best
    }
}

fn case() -> impl Strategy<Value = Case> {
    (
        2usize..=6,
        prop_oneof![Just(3usize), Just(6usize)],
        0usize..=2,
        any::<u64>(),
    )
        .prop_filter("p < n", |(n, _, p, _)| p < n)
        .prop_map(|(n, m, p, seed)| {
            let mut s = seed | 1;
            let mut next = move || {
                s ^= s << 13;
                s ^= s >> 7;
                s ^= s << 17;
                (s >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
            };
            let j: Vec<f64> = (0..m * n).map(|_| next()).collect();
            let dx: Vec<f64> = (0..m).map(|_| next()).collect();
            let c_mat: Vec<f64> = (0..p * n).map(|_| next()).collect();
            let feasible: Vec<f64> = (0..n).map(|_| 0.3 * next()).collect();
            let lo: Vec<f64> = feasible.iter().map(|f| f - 0.15 * (1.0 + next())).collect();
            let hi: Vec<f64> = feasible.iter().map(|f| f + 0.15 * (1.0 + next())).collect();
            let c: Vec<f64> = (0..p)
                .map(|k| -(0..n).map(|i| c_mat[i * p + k] * feasible[i]).sum::<f64>())
                .collect();
            let mu = 10f64.powf(-6.0 + 5.0 * (next() + 1.0) / 2.0);
            Case {
                n,
                m,
                p,
                j,
                dx,
                c_mat,
                c,
                lo,
                hi,
                mu,
            }
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]
    #[test]
    fn every_path_gives_the_optimum(case in case()) {
        let (f_best, d_best) = case.brute_force();
        prop_assume!(f_best.is_finite());
        for exact_first in [false, true] {
            let mut step = QpStep::new(case.n, case.m, case.p).unwrap().with_exact_first(exact_first);
            let d = step.solve(&case.problem()).unwrap().to_vec();
            let path = step.last_path().unwrap();
            let f = case.problem().objective(&d);
            prop_assert!(
                (f - f_best).abs() <= 1e-10 * (1.0 + f_best.abs()),
                "{path:?}: objective {f} vs optimum {f_best}"
            );
            for i in 0..case.n {
                prop_assert!(case.lo[i] <= d[i] && d[i] <= case.hi[i]);
                // Exact paths agree with the brute force to rounding, Clarabel's to its tolerance.
                let tol = if path == QpPath::Interior { 1e-6 } else { 1e-9 };
                prop_assert!((d[i] - d_best[i]).abs() <= tol, "{path:?}: d[{i}] {} vs {}", d[i], d_best[i]);
            }
            prop_assert!(case.problem().equality_residual(&d) < 1e-10);
        }
    }
}

/// The polish turns Clarabel's interior point into the exact optimum on these problems.
#[test]
fn the_polish_verifies_on_random_problems() {
    use proptest::strategy::ValueTree;
    let mut runner = proptest::test_runner::TestRunner::deterministic();
    let (mut polished, mut interior) = (0, 0);
    for _ in 0..300 {
        let case = case().new_tree(&mut runner).unwrap().current();
        let mut step = QpStep::new(case.n, case.m, case.p).unwrap();
        if step.solve(&case.problem()).is_err() {
            continue;
        }
        match step.last_path() {
            Some(QpPath::Polished) => polished += 1,
            _ => interior += 1,
        }
    }
    println!("polished {polished}, interior {interior}");
    assert_eq!(interior, 0, "polished {polished}, interior {interior}");
}
