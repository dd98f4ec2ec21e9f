//! Property tests of the joint equality constraints on random chains with
//! random constraints of every built-in kind (Linear with 0-3 sources,
//! Mirror, Polynomial of a joint in deg/rad, Polynomial of an Elevation).

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use common::{ConstraintSpec, build_all, constrained_case, random_constraints};
use jointly_core::solver::RowMatrix;
use jointly_core::{ConstraintSet, MimicMode};
use proptest::prelude::*;

const H: f64 = 1e-6;

/// Elevations closer than this to 0 or π are skipped by the finite-difference
/// check: at the cone tip the gradient is set to zero by design and nearby the
/// third derivative is too large for central differences.
const KINK: f64 = 1e-3;

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    /// The analytic gradient row equals central finite differences of the
    /// residual, and `residual_gradient` returns exactly `residual`.
    #[test]
    fn gradient_matches_finite_differences((arm, q, seed) in constrained_case()) {
        let chain = arm.chain(MimicMode::Constraint);
        let specs = random_constraints(&chain, seed, false);
        let items = build_all(&chain, &specs);
        let n = chain.dof();
        let mut state = chain.state();
        chain.update(&mut state, &q).unwrap();
        let mut plus = chain.state();
        let mut minus = chain.state();
        let mut qp = q.clone();
        let mut g = vec![f64::NAN; n];
        let mut checked = 0;
        for (spec, c) in specs.iter().zip(&items) {
            let r = c.residual(&chain, &state);
            let rg = c.residual_gradient(&chain, &state, &mut g);
            prop_assert!(g.iter().all(|v| v.is_finite()), "{spec:?}: gradient {g:?}");
            prop_assert_eq!(r, rg, "{:?}", spec);
            if let Some(e) = spec.elevation(&chain) {
                let beta = e.value(&chain, &state);
                if !(KINK..=std::f64::consts::PI - KINK).contains(&beta) {
                    continue;
                }
            }
            checked += 1;
            for i in 0..n {
                qp[i] = q[i] + H;
                chain.update(&mut plus, &qp).unwrap();
                qp[i] = q[i] - H;
                chain.update(&mut minus, &qp).unwrap();
                qp[i] = q[i];
                let fd = (c.residual(&chain, &plus) - c.residual(&chain, &minus)) / (2.0 * H);
                prop_assert!((fd - g[i]).abs() <= 1e-6,
                    "{}: d/dq{i}: analytic {} vs FD {fd} ({spec:?})",
                    c.describe(&chain), g[i]);
            }
        }
        // Not vacuous: almost every case checks something.
        prop_assume!(checked > 0);
    }

    /// For explicit constraints θ_dep = f(other joints), substituting
    /// q[dep] = target() zeroes the residual.
    #[test]
    fn target_zeroes_explicit_residuals((arm, q, seed) in constrained_case()) {
        let chain = arm.chain(MimicMode::Constraint);
        let specs = random_constraints(&chain, seed, false);
        let items = build_all(&chain, &specs);
        let mut state = chain.state();
        chain.update(&mut state, &q).unwrap();
        let mut s2 = chain.state();
        for (spec, c) in specs.iter().zip(&items) {
            if !spec.is_explicit(&chain) {
                continue;
            }
            let t = c.target(&chain, &state);
            prop_assert!(t.is_finite());
            let mut q2 = q.clone();
            q2[spec.dep()] = t;
            chain.update(&mut s2, &q2).unwrap();
            let r = c.residual(&chain, &s2);
            prop_assert!(r.abs() <= 1e-12 * t.abs().max(1.0),
                "{}: residual {r:e} after substituting target {t}", c.describe(&chain));
            // The target did not depend on q[dep].
            prop_assert!((c.target(&chain, &s2) - t).abs() <= 1e-12 * t.abs().max(1.0));
        }
    }

    /// Random sets validate, and `project` reaches |c| < 1e-10 changing only
    /// the dependent joints.
    #[test]
    fn project_satisfies_and_keeps_independent_joints((arm, q, seed) in constrained_case()) {
        let chain = arm.chain(MimicMode::Constraint);
        let specs = random_constraints(&chain, seed, true);
        let set = ConstraintSet::new(&chain, build_all(&chain, &specs)).unwrap();
        prop_assert_eq!(set.len(), specs.len());
        let mut projected = q.clone();
        set.project(&chain, &mut projected, 1e-11).unwrap();
        let mut state = chain.state();
        chain.update(&mut state, &projected).unwrap();
        let worst = set.max_abs_residual(&chain, &state);
        prop_assert!(worst < 1e-10, "max |c| = {worst:e}");
        let deps: Vec<usize> = specs.iter().map(ConstraintSpec::dep).collect();
        for i in 0..q.len() {
            if !deps.contains(&i) {
                prop_assert_eq!(projected[i].to_bits(), q[i].to_bits(), "independent joint {} moved", i);
            }
        }
    }

    /// `ConstraintSet::jacobian_into` stacks each constraint's residual and
    /// gradient row (row-major).
    #[test]
    fn set_jacobian_stacks_rows((arm, q, seed) in constrained_case()) {
        let chain = arm.chain(MimicMode::Constraint);
        let specs = random_constraints(&chain, seed, false);
        let set = ConstraintSet::new(&chain, build_all(&chain, &specs)).unwrap();
        let n = chain.dof();
        let mut state = chain.state();
        chain.update(&mut state, &q).unwrap();
        let mut res = vec![f64::NAN; set.len()];
        let mut rows = RowMatrix::zeros(set.len(), n);
        rows.data_mut().fill(f64::NAN);
        set.jacobian_into(&chain, &state, &mut res, &mut rows);
        let mut res2 = vec![f64::NAN; set.len()];
        set.residuals_into(&chain, &state, &mut res2);
        prop_assert_eq!(&res, &res2);
        let mut g = vec![0.0; n];
        for (k, c) in set.iter().enumerate() {
            c.residual_gradient(&chain, &state, &mut g);
            prop_assert_eq!(rows.view().row(k), &g[..]);
            prop_assert_eq!(c.dependent(), specs[k].dep());
        }
    }
}
