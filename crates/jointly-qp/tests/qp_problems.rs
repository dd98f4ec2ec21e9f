//! One test per problem class with a known solution (in the style of Clarabel.rs's own
//! tests): closed-form least squares, KKT solutions, active bounds, infeasibility
//! certificates, in-place update correctness, and a property test on random problems.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::needless_range_loop)]

use jointly_qp::{QpError, QpOptions, QpProblem, QpStep};
use nalgebra::{DMatrix, DVector};
use proptest::prelude::*;

/// Small deterministic xorshift generator (no `rand` dependency).
struct Rng(u64);

impl Rng {
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        lo + (hi - lo) * ((self.0 >> 11) as f64 / (1u64 << 53) as f64)
    }
    fn vec(&mut self, len: usize, lo: f64, hi: f64) -> Vec<f64> {
        (0..len).map(|_| self.uniform(lo, hi)).collect()
    }
}

/// Owned data of a problem, for building `QpProblem`s.
#[derive(Debug, Clone)]
struct Data {
    n: usize,
    m: usize,
    p: usize,
    j: Vec<f64>,
    dx: Vec<f64>,
    w: Option<Vec<f64>>,
    c_mat: Vec<f64>,
    c: Vec<f64>,
    lo: Vec<f64>,
    hi: Vec<f64>,
    mu: f64,
}

impl Data {
    fn random(rng: &mut Rng, n: usize, m: usize, p: usize) -> Self {
        Self {
            n,
            m,
            p,
            j: rng.vec(m * n, -1.0, 1.0),
            dx: rng.vec(m, -0.2, 0.2),
            w: Some(rng.vec(m, 0.5, 2.0)),
            c_mat: rng.vec(p * n, -1.0, 1.0),
            c: rng.vec(p, -0.05, 0.05),
            lo: vec![f64::NEG_INFINITY; n],
            hi: vec![f64::INFINITY; n],
            mu: 1e-3,
        }
    }
    fn problem(&self) -> QpProblem<'_> {
        QpProblem {
            jacobian: &self.j,
            task_error: &self.dx,
            weights: self.w.as_deref(),
            eq_jacobian: &self.c_mat,
            eq_residual: &self.c,
            lower: &self.lo,
            upper: &self.hi,
            damping: self.mu,
        }
    }
    /// Hessian H = JᵀW²J + μI and gradient term g = JᵀW²dx.
    fn normal_equations(&self) -> (DMatrix<f64>, DVector<f64>) {
        let j = DMatrix::from_column_slice(self.m, self.n, &self.j);
        let w2 = DMatrix::from_diagonal(&DVector::from_iterator(
            self.m,
            (0..self.m).map(|k| self.w.as_ref().map_or(1.0, |w| w[k] * w[k])),
        ));
        let h = j.transpose() * &w2 * &j + DMatrix::identity(self.n, self.n) * self.mu;
        let g = j.transpose() * &w2 * DVector::from_column_slice(&self.dx);
        (h, g)
    }
    /// Solves min ½dᵀHd − gᵀd s.t. E d = e through the KKT system.
    fn kkt(&self, e_mat: &DMatrix<f64>, e: &DVector<f64>) -> DVector<f64> {
        let (h, g) = self.normal_equations();
        let (n, r) = (self.n, e_mat.nrows());
        let mut k = DMatrix::zeros(n + r, n + r);
        k.view_mut((0, 0), (n, n)).copy_from(&h);
        k.view_mut((n, 0), (r, n)).copy_from(e_mat);
        k.view_mut((0, n), (n, r)).copy_from(&e_mat.transpose());
        let mut rhs = DVector::zeros(n + r);
        rhs.rows_mut(0, n).copy_from(&g);
        rhs.rows_mut(n, r).copy_from(e);
        let sol = k.lu().solve(&rhs).expect("KKT system is regular");
        sol.rows(0, n).into_owned()
    }
    fn eq_system(&self) -> (DMatrix<f64>, DVector<f64>) {
        (
            DMatrix::from_column_slice(self.p, self.n, &self.c_mat),
            -DVector::from_column_slice(&self.c),
        )
    }
}

fn assert_close(d: &[f64], expected: &DVector<f64>, tol: f64) {
    for (i, (a, b)) in d.iter().zip(expected.iter()).enumerate() {
        assert!((a - b).abs() < tol, "d[{i}] = {a}, expected {b}");
    }
}

fn assert_in_box(d: &[f64], data: &Data) {
    for i in 0..data.n {
        assert!(
            data.lo[i] <= d[i] && d[i] <= data.hi[i],
            "d[{i}] = {} outside box",
            d[i]
        );
    }
}

#[test]
fn unconstrained_least_squares_matches_closed_form() {
    let mut rng = Rng(0x1234_5678);
    for &(n, m) in &[(7, 6), (8, 3), (3, 3), (2, 6)] {
        let data = Data::random(&mut rng, n, m, 0);
        let (h, g) = data.normal_equations();
        let expected = h.cholesky().expect("SPD").solve(&g);
        let mut step = QpStep::new(n, m, 0).unwrap();
        let d = step.solve(&data.problem()).unwrap();
        assert_close(d, &expected, 1e-8);
        // wide finite bounds must not change the answer
        let mut wide = data.clone();
        wide.lo = vec![-10.0; n];
        wide.hi = vec![10.0; n];
        let d = step.solve(&wide.problem()).unwrap();
        assert_close(d, &expected, 1e-8);
    }
}

#[test]
fn equality_constrained_matches_kkt_solution() {
    let mut rng = Rng(0xdead_beef);
    for &(n, m, p) in &[(8, 3, 2), (7, 6, 3), (4, 3, 1), (10, 6, 3)] {
        let data = Data::random(&mut rng, n, m, p);
        let (c_mat, e) = data.eq_system();
        let expected = data.kkt(&c_mat, &e);
        let mut step = QpStep::new(n, m, p).unwrap();
        let d = step.solve(&data.problem()).unwrap().to_vec();
        assert_close(&d, &expected, 1e-8);
        let residual = data.problem().equality_residual(&d);
        assert!(
            residual < 1e-10,
            "|C d + c| = {residual:e} for n={n} m={m} p={p}"
        );
    }
}

#[test]
fn active_box_bound_matches_kkt_with_bound_as_equality() {
    let mut rng = Rng(42);
    let (n, m, p) = (6, 3, 1);
    let mut data = Data::random(&mut rng, n, m, p);
    let (c_mat, e) = data.eq_system();
    let free = data.kkt(&c_mat, &e);
    // cap the largest free component at half its value: that bound becomes active
    let i = free.iamax();
    let bound = 0.5 * free[i];
    if bound > 0.0 {
        data.hi[i] = bound;
    } else {
        data.lo[i] = bound;
    }
    let mut e_mat = DMatrix::zeros(p + 1, n);
    e_mat.view_mut((0, 0), (p, n)).copy_from(&c_mat);
    e_mat[(p, i)] = 1.0;
    let mut e_ext = DVector::zeros(p + 1);
    e_ext.rows_mut(0, p).copy_from(&e);
    e_ext[p] = bound;
    let expected = data.kkt(&e_mat, &e_ext);

    let mut step = QpStep::new(n, m, p).unwrap();
    let d = step.solve(&data.problem()).unwrap().to_vec();
    assert_close(&d, &expected, 1e-8);
    assert_in_box(&d, &data);
    assert!((d[i] - bound).abs() < 1e-9);
}

#[test]
fn active_bound_with_coupling_moves_both_joints() {
    // J = I, dx = (0.3, 0.3, 0), d0 = d1 coupled, hi_0 = 0.1 => d0 = d1 = 0.1
    let mut step = QpStep::new(3, 3, 1).unwrap();
    let j = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0];
    let problem = QpProblem {
        jacobian: &j,
        task_error: &[0.3, 0.3, 0.0],
        weights: None,
        eq_jacobian: &[1.0, -1.0, 0.0],
        eq_residual: &[0.0],
        lower: &[-1.0; 3],
        upper: &[0.1, 1.0, 1.0],
        damping: 0.0,
    };
    let d = step.solve(&problem).unwrap();
    assert!(d[0] <= 0.1 && (d[0] - 0.1).abs() < 1e-9, "{d:?}");
    assert!((d[1] - d[0]).abs() < 1e-10 && d[2].abs() < 1e-9, "{d:?}");
}

fn identity_with(
    n: usize,
    eq: &[f64],
    c: &[f64],
    lo: &[f64],
    hi: &[f64],
) -> Result<Vec<f64>, QpError> {
    let mut j = vec![0.0; 3 * n];
    for k in 0..3.min(n) {
        j[k * 3 + k] = 1.0;
    }
    let problem = QpProblem {
        jacobian: &j,
        task_error: &[0.0; 3],
        weights: None,
        eq_jacobian: eq,
        eq_residual: c,
        lower: lo,
        upper: hi,
        damping: 1e-3,
    };
    let mut step = QpStep::new(n, 3, c.len())?;
    step.solve(&problem).map(<[f64]>::to_vec)
}

#[test]
fn infeasible_equality_against_upper_bound_names_both_rows() {
    // d0 = 1 (C = e0, c = -1) but hi_0 = 0.5
    let err =
        identity_with(3, &[1.0, 0.0, 0.0], &[-1.0], &[-1.0; 3], &[0.5, 1.0, 1.0]).unwrap_err();
    assert_eq!(
        err,
        QpError::Infeasible {
            equality_rows: vec![0],
            lower_bound_vars: vec![],
            upper_bound_vars: vec![0],
        }
    );
    let msg = err.to_string();
    assert!(msg.contains("equality rows [0]") && msg.contains("upper bounds of variables [0]"));
}

#[test]
fn infeasible_sum_against_two_bounds_names_all_three() {
    // row 0 is harmless (d2 = 0); row 1: d0 + d1 = 1 with d0, d1 <= 0.4 and d1 >= -inf
    let eq = [0.0, 1.0, 0.0, 1.0, 1.0, 0.0]; // C (2×3, column-major) = [[0,0,1],[1,1,0]]
    let lo = [f64::NEG_INFINITY, -0.4, -1.0];
    let err = identity_with(3, &eq, &[0.0, -1.0], &lo, &[0.4, 0.4, 1.0]).unwrap_err();
    assert_eq!(
        err,
        QpError::Infeasible {
            equality_rows: vec![1],
            lower_bound_vars: vec![],
            upper_bound_vars: vec![0, 1],
        }
    );
}

#[test]
fn infeasible_conflicting_equalities_name_both_rows() {
    // d0 + d1 = 1 and d0 + d1 = 2
    let eq = [1.0, 1.0, 1.0, 1.0, 0.0, 0.0];
    let err = identity_with(3, &eq, &[-1.0, -2.0], &[-5.0; 3], &[5.0; 3]).unwrap_err();
    assert_eq!(
        err,
        QpError::Infeasible {
            equality_rows: vec![0, 1],
            lower_bound_vars: vec![],
            upper_bound_vars: vec![],
        }
    );
}

#[test]
fn lower_bound_infeasibility_is_reported_as_lower() {
    // d1 = -1 with lo_1 = -0.2
    let err =
        identity_with(3, &[0.0, 1.0, 0.0], &[1.0], &[-1.0, -0.2, -1.0], &[1.0; 3]).unwrap_err();
    assert_eq!(
        err,
        QpError::Infeasible {
            equality_rows: vec![0],
            lower_bound_vars: vec![1],
            upper_bound_vars: vec![],
        }
    );
}

#[test]
fn repeated_solves_match_fresh_solver() {
    let mut rng = Rng(7);
    let (n, m, p) = (8, 6, 2);
    let mut kept = QpStep::new(n, m, p).unwrap();
    let rounds: u64 = 30;
    for round in 0..rounds {
        let mut data = Data::random(&mut rng, n, m, p);
        data.mu = rng.uniform(1e-6, 1e-1);
        for i in 0..n {
            // mix of active, inactive and absent bounds; the layout must not care
            match (round as usize + i) % 4 {
                0 => {}
                1 => data.hi[i] = rng.uniform(0.0, 0.05),
                2 => data.lo[i] = rng.uniform(-0.05, 0.0),
                _ => {
                    data.lo[i] = -0.1;
                    data.hi[i] = 0.1;
                }
            }
        }
        let d_kept = kept.solve(&data.problem()).unwrap().to_vec();
        let mut fresh = QpStep::new(n, m, p).unwrap();
        let d_fresh = fresh.solve(&data.problem()).unwrap();
        assert_close(&d_kept, &DVector::from_column_slice(d_fresh), 1e-7);
        assert_in_box(&d_kept, &data);
        assert!(data.problem().equality_residual(&d_kept) < 1e-10);
    }
    let stats = kept.stats();
    assert_eq!(stats.solver_builds, 1);
    assert_eq!(stats.in_place_updates, rounds - 1);
}

#[test]
fn rebuild_option_gives_the_same_answers() {
    let mut rng = Rng(99);
    let options = QpOptions {
        reuse_solver: false,
        ..QpOptions::default()
    };
    let mut rebuilt = QpStep::with_options(5, 3, 1, options).unwrap();
    let mut kept = QpStep::new(5, 3, 1).unwrap();
    for _ in 0..5 {
        let data = Data::random(&mut rng, 5, 3, 1);
        let a = rebuilt.solve(&data.problem()).unwrap().to_vec();
        let b = kept.solve(&data.problem()).unwrap();
        assert_close(&a, &DVector::from_column_slice(b), 1e-8);
    }
    assert_eq!(rebuilt.stats().solver_builds, 5);
    assert_eq!(rebuilt.stats().in_place_updates, 0);
}

#[test]
fn infeasible_then_feasible_recovers() {
    let mut rng = Rng(5);
    let (n, m, p) = (4, 3, 1);
    let mut step = QpStep::new(n, m, p).unwrap();
    let mut data = Data::random(&mut rng, n, m, p);
    data.c_mat = vec![1.0, 0.0, 0.0, 0.0];
    data.c = vec![-1.0];
    data.hi = vec![0.5; n];
    assert!(matches!(
        step.solve(&data.problem()),
        Err(QpError::Infeasible { .. })
    ));
    data.c = vec![-0.25];
    let d = step.solve(&data.problem()).unwrap();
    assert!((d[0] - 0.25).abs() < 1e-10);
}

/// A random problem together with a point that satisfies all its constraints.
fn feasible_problem() -> impl Strategy<Value = (Data, Vec<f64>)> {
    (
        2usize..=10,
        prop_oneof![Just(3usize), Just(6usize)],
        0usize..=3,
        any::<u64>(),
    )
        .prop_filter("p < n", |(n, _, p, _)| p < n)
        .prop_map(|(n, m, p, seed)| {
            let mut rng = Rng(seed | 1);
            let mut data = Data::random(&mut rng, n, m, p);
            data.dx = rng.vec(m, -1.0, 1.0);
            data.mu = if seed % 3 == 0 {
                0.0
            } else {
                rng.uniform(1e-6, 0.1)
            };
            let feasible = rng.vec(n, -0.5, 0.5);
            for i in 0..n {
                data.lo[i] = feasible[i] - rng.uniform(0.0, 0.3);
                data.hi[i] = feasible[i] + rng.uniform(0.0, 0.3);
                if seed % 5 == 0 && i == 0 {
                    data.hi[i] = f64::INFINITY;
                }
            }
            for k in 0..p {
                let ck: f64 = (0..n).map(|j| data.c_mat[j * p + k] * feasible[j]).sum();
                data.c[k] = -ck;
            }
            (data, feasible)
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]
    #[test]
    fn random_feasible_problems((data, feasible) in feasible_problem()) {
        let mut step = QpStep::new(data.n, data.m, data.p).unwrap();
        let problem = data.problem();
        let d = step.solve(&problem).unwrap();
        for i in 0..data.n {
            prop_assert!(data.lo[i] <= d[i] && d[i] <= data.hi[i]);
        }
        let residual = problem.equality_residual(d);
        prop_assert!(residual < 1e-8, "equality residual {residual:e}");
        let f = problem.objective(d);
        let f_feasible = problem.objective(&feasible);
        prop_assert!(f <= f_feasible + 1e-9 * (1.0 + f_feasible.abs()), "{f} > {f_feasible}");
    }
}

#[test]
fn raw_certificate_contains_the_irreducible_set() {
    let options = QpOptions {
        minimize_infeasible_set: false,
        ..QpOptions::default()
    };
    let mut step = QpStep::with_options(3, 3, 1, options).unwrap();
    let j = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0];
    let problem = QpProblem {
        jacobian: &j,
        task_error: &[0.0; 3],
        weights: None,
        eq_jacobian: &[1.0, 0.0, 0.0],
        eq_residual: &[-1.0],
        lower: &[-1.0; 3],
        upper: &[0.5, 1.0, 1.0],
        damping: 1e-3,
    };
    match step.solve(&problem).unwrap_err() {
        QpError::Infeasible {
            equality_rows,
            upper_bound_vars,
            ..
        } => {
            assert_eq!(equality_rows, vec![0]);
            assert!(upper_bound_vars.contains(&0));
        }
        other => panic!("expected Infeasible, got {other:?}"),
    }
}
