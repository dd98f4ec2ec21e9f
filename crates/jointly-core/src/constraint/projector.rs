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
            // Newton over the dependent joints: C_dep Δ = c.
            for i in 0..p {
                for (j, &d) in self.deps.iter().enumerate() {
                    self.block[i * p + j] = self.rows.view().get(i, d);
                }
                self.rhs[i] = self.res[i];
            }
            let dependent = solve_dense(&mut self.block, &mut self.rhs, p);
            if dependent {
                if self
                    .deps
                    .iter()
                    .zip(&self.rhs)
                    .any(|(&d, s)| !(q[d] - s).is_finite())
                {
                    return false;
                }
                for (&d, s) in self.deps.iter().zip(&self.rhs) {
                    q[d] -= s;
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
}
