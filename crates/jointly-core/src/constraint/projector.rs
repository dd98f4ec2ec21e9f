//! Moving a posture onto the constraints: Newton on c(q) = 0 over the
//! dependent joints (the independent ones kept as given), falling back to a
//! minimum-norm step over every joint where the dependent block is
//! singular. Allocation-free after construction; the one projection used by
//! model building, random restarts and sampling.

use super::ConstraintSet;
use crate::chain::{Chain, KinematicState};
use crate::solver::linalg::{RowMatrix, cholesky_solve, dot, solve_dense};

/// Buffers for projecting postures onto one constraint set.
#[derive(Debug, Clone)]
pub struct Projector {
    state: KinematicState,
    res: Vec<f64>,
    rows: RowMatrix,
    block: Vec<f64>,
    rhs: Vec<f64>,
    deps: Vec<usize>,
}

impl Projector {
    /// Buffers for `set` on `chain`.
    pub fn new(chain: &Chain, set: &ConstraintSet) -> Self {
        let p = set.len();
        Self {
            state: chain.state(),
            res: vec![0.0; p],
            rows: RowMatrix::zeros(p, chain.dof()),
            block: vec![0.0; p * p],
            rhs: vec![0.0; p],
            deps: set.iter().map(|c| c.dependent()).collect(),
        }
    }

    /// Moves `q` onto the constraints until every |c| < `tol` (at most
    /// `max_iterations` Newton steps). Returns true on success; `q` is left
    /// at the last iterate either way (finite: a step that would make it
    /// non-finite is not taken).
    pub fn project(
        &mut self,
        chain: &Chain,
        set: &ConstraintSet,
        q: &mut [f64],
        tol: f64,
        max_iterations: usize,
    ) -> bool {
        let p = self.res.len();
        if p == 0 {
            return q.len() == chain.dof() && q.iter().all(|v| v.is_finite());
        }
        for _ in 0..=max_iterations {
            if chain.update(&mut self.state, q).is_err() {
                return false;
            }
            set.jacobian_into(chain, &self.state, &mut self.res, &mut self.rows);
            if self.res.iter().all(|r| r.abs() < tol) {
                return true;
            }
            if self.dependent_step() {
                if !self.apply_dependent_step(q, |_, _| true) {
                    return false;
                }
                continue;
            }
            // Singular dependent block: minimum-norm step over all joints,
            // Δ = Cᵀ (CCᵀ + 1e-12 I)⁻¹ c.
            for i in 0..p {
                for j in 0..=i {
                    let rows = self.rows.view();
                    let d = dot(rows.row(i), rows.row(j));
                    self.block[i * p + j] = d;
                    self.block[j * p + i] = d;
                }
                self.block[i * p + i] += 1e-12;
                self.rhs[i] = self.res[i];
            }
            if !cholesky_solve(&mut self.block, &mut self.rhs, p) {
                return false;
            }
            for (j, v) in q.iter_mut().enumerate() {
                let rows = self.rows.view();
                let s: f64 = (0..p).map(|i| rows.get(i, j) * self.rhs[i]).sum();
                if !(*v - s).is_finite() {
                    return false;
                }
                *v -= s;
            }
        }
        false
    }

    /// One Newton step over the dependent joints at `state` (the kinematics
    /// at `q`, which the caller computed), the independent joints kept: the
    /// restoration of the couplings after a solver's step (see
    /// [`crate::solver::StepRule::restoration`]). Nothing is done when
    /// every |c| < `tol` already, when the dependent block is singular, or
    /// when a moved joint's new value fails `keep(variable, value)` (a joint
    /// or velocity limit: then the next step restores the couplings within
    /// its bounds). Returns the largest |c| the step started from when q
    /// moved, `None` when it did not.
    pub fn newton_step(
        &mut self,
        chain: &Chain,
        set: &ConstraintSet,
        state: &KinematicState,
        q: &mut [f64],
        tol: f64,
        keep: impl Fn(usize, f64) -> bool,
    ) -> Option<f64> {
        if self.res.is_empty() {
            return None;
        }
        set.jacobian_into(chain, state, &mut self.res, &mut self.rows);
        let worst = self.res.iter().fold(0.0_f64, |m, r| m.max(r.abs()));
        if worst < tol || !self.dependent_step() || !self.apply_dependent_step(q, keep) {
            return None;
        }
        Some(worst)
    }

    /// Subtracts the dependent step in `rhs` from q when every new value is
    /// finite and passes `keep(variable, value)`; false, q unchanged, when one
    /// does not.
    #[inline]
    fn apply_dependent_step(&self, q: &mut [f64], keep: impl Fn(usize, f64) -> bool) -> bool {
        if self
            .deps
            .iter()
            .zip(&self.rhs)
            .any(|(&d, s)| !(q[d] - s).is_finite() || !keep(d, q[d] - s))
        {
            return false;
        }
        for (&d, s) in self.deps.iter().zip(&self.rhs) {
            q[d] -= s;
        }
        true
    }

    /// The Newton step over the dependent joints, C_dep Δ = c, into `rhs`
    /// (from the residuals and rows in the buffers); false when C_dep is
    /// singular.
    fn dependent_step(&mut self) -> bool {
        let p = self.res.len();
        for i in 0..p {
            for (j, &d) in self.deps.iter().enumerate() {
                self.block[i * p + j] = self.rows.view().get(i, d);
            }
            self.rhs[i] = self.res[i];
        }
        solve_dense(&mut self.block, &mut self.rhs, p)
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]

    use super::super::test_chain;
    use super::*;
    use crate::constraint::{Input, JointEquality, Linear, Polynomial, Units};

    /// j2 = 0.5 j1 + 0.3 j1² (rad), nonlinear; j4 = -j3, affine.
    fn set(chain: &Chain) -> ConstraintSet {
        let items: Vec<Box<dyn JointEquality>> = vec![
            Box::new(
                Polynomial::new(
                    chain,
                    "j2",
                    &[0.0, 0.5, 0.3],
                    Units::Radians,
                    Input::joint(chain, "j1").unwrap(),
                )
                .unwrap(),
            ),
            Box::new(Linear::new(chain, "j4", &[("j3", -1.0)], 0.0).unwrap()),
        ];
        ConstraintSet::new(chain, items).unwrap()
    }

    fn residuals(chain: &Chain, set: &ConstraintSet, q: &[f64]) -> Vec<f64> {
        let mut state = chain.state();
        chain.update(&mut state, q).unwrap();
        let mut r = vec![0.0; set.len()];
        set.residuals_into(chain, &state, &mut r);
        r
    }

    #[test]
    fn a_newton_step_moves_only_the_dependent_joints_onto_the_couplings() {
        let chain = test_chain();
        let set = set(&chain);
        assert!(!set.is_affine(), "a polynomial of degree 2 is not affine");
        let mut p = Projector::new(&chain, &set);
        // On the couplings at j1 = 0.4, then j1 stepped by 0.01 (the second-order
        // residual a linearised step leaves: 0.3 · 0.01² = 3e-5) and j4 off by 1e-6.
        let j1 = 0.4_f64;
        let on = [j1, 0.5 * j1 + 0.3 * j1 * j1, 0.2, -0.2];
        let mut q = [j1 + 0.01, on[1] + (0.5 + 0.6 * j1) * 0.01, 0.2, -0.2 + 1e-6];
        let before = residuals(&chain, &set, &q);
        assert!((before[0].abs() - 3e-5).abs() < 1e-9, "{before:?}");
        let original = q;
        let mut state = chain.state();
        chain.update(&mut state, &q).unwrap();
        let started = p.newton_step(&chain, &set, &state, &mut q, 1e-10, |_, _| true);
        assert_eq!(started, Some(before[0].abs().max(before[1].abs())));
        assert_eq!(
            (q[0], q[2]),
            (original[0], original[2]),
            "independents kept"
        );
        assert_ne!(q[1], original[1]);
        let after = residuals(&chain, &set, &q);
        // Newton over the dependent joint: exact for the affine coupling, and the
        // polynomial's residual is a function of j1 only (dc/dj2 = 1): exact too.
        assert!(after.iter().all(|r| r.abs() < 1e-15), "{after:?}");
    }

    #[test]
    fn a_newton_step_does_nothing_within_tolerance_or_when_a_joint_may_not_move() {
        let chain = test_chain();
        let set = set(&chain);
        let mut p = Projector::new(&chain, &set);
        let mut state = chain.state();
        let j1 = -0.3_f64;
        let on = [j1, 0.5 * j1 + 0.3 * j1 * j1, 0.1, -0.1];
        chain.update(&mut state, &on).unwrap();
        let mut q = on;
        assert_eq!(
            p.newton_step(&chain, &set, &state, &mut q, 1e-10, |_, _| true),
            None
        );
        assert_eq!(q, on);
        // Off the couplings, but the dependent j2 (variable 1) may not take its new
        // value (a limit): nothing moves, not even j4.
        let off = [j1, on[1] + 1e-4, 0.1, -0.1 + 1e-4];
        chain.update(&mut state, &off).unwrap();
        let mut q = off;
        let keep = |i: usize, v: f64| {
            assert!(v.is_finite());
            i != 1
        };
        assert_eq!(
            p.newton_step(&chain, &set, &state, &mut q, 1e-10, keep),
            None
        );
        assert_eq!(q, off);
        // Allowed, both move back on.
        assert!(
            p.newton_step(&chain, &set, &state, &mut q, 1e-10, |_, _| true)
                .is_some()
        );
        assert!(residuals(&chain, &set, &q).iter().all(|r| r.abs() < 1e-15));
    }
}
