//! The second-order step for large task residuals (targets out of reach).
//!
//! Gauss-Newton models ½‖e‖² (e = target − x) with `JᵀJ`, dropping `Σ e_i ∇²x_i`. That term
//! vanishes as the task is met, but out of reach it stays as large as the residual times the
//! arm, and near the optimum (an arm stretched towards the target, a singular posture) it is
//! what the curvature is made of: Gauss-Newton and Levenberg-Marquardt then crawl along
//! the valley (TALOS arm, 1.25 × its reach: 50 iterations left it 10 cm short of the
//! optimum). This module adds it for the position rows of link tasks:
//!
//! ```text
//! ∂²p/∂q_a∂q_b = z_a × (z_b × (p − o_b))   (revolute a ≤ b on the path to p)
//! W_ab = Σ e·∂²p/∂q_a∂q_b = (e × z_a) · J_b
//! ```
//!
//! (prismatic a: 0; a prismatic b has J_b = z_b and the same formula), so `W` costs O(n²),
//! and solves the Newton step `(JᵀJ − W + μI) d = Jᵀe` with the couplings `C d = −c` as a
//! dense KKT system of size n + p, the joints held at a bound they are pushed against kept
//! fixed and the step scaled into the box. Two rules use it, each only when the
//! Gauss-Newton model has proved poor within the current solve: the QP rules of
//! `jointly-qp` (their damping control) and [`super::Priority`] (after two rejected steps).

// Dense index loops over the n × n blocks read as the formulas they implement.
#![allow(clippy::needless_range_loop)]

use super::Workspace;
use super::linalg::{Rows, cholesky_factor, jacobi_eigen, solve_dense};
use crate::LinkId;
use crate::model::Model;
use crate::task::TaskKind;

/// What a second-order step is computed from (a workspace's rows, or a copy of them).
#[derive(Debug, Clone, Copy)]
pub struct NewtonInput<'a> {
    /// Task rows J (one task level), row-major.
    pub rows: Rows<'a>,
    /// Task errors e = target − x.
    pub error: &'a [f64],
    /// Coupling Jacobian C.
    pub crows: Rows<'a>,
    /// Coupling residuals c.
    pub residuals: &'a [f64],
}

/// A bound closer than this (rad or m) counts as reached.
const AT_BOUND: f64 = 1e-12;

/// Buffers of the second-order step (module docs). Built once per model; no allocation
/// after construction.
#[derive(Debug, Clone)]
pub struct Newton {
    n: usize,
    p: usize,
    /// Link tasks whose first three rows are the full position: (task index, link, √weight).
    tasks: Vec<(usize, LinkId, f64)>,
    /// The second-order term `W`, n × n row-major.
    w: Vec<f64>,
    h: Vec<f64>,
    g: Vec<f64>,
    kkt: Vec<f64>,
    rhs: Vec<f64>,
    free: Vec<usize>,
    pen: Vec<f64>,
    vecs: Vec<f64>,
    h_tmp: Vec<f64>,
    g_tmp: Vec<f64>,
    zeros: Vec<f64>,
    dir: Vec<f64>,
}

impl Newton {
    /// `None` when the model has nothing to add (no position task).
    pub fn new(model: &Model) -> Option<Self> {
        let chain = model.chain();
        let (n, p) = (model.dof(), model.constraints().len());
        let tasks: Vec<_> = model
            .link_task_indices()
            .iter()
            .filter_map(|&t| {
                let task = &model.tasks()[t];
                let kind = task.kind();
                let ok = matches!(kind, TaskKind::Position | TaskKind::Pose);
                match (ok, task.link_id()) {
                    (true, Some(link)) if chain.link_id(chain.tip()).is_some() => {
                        Some((t, link, task.weight().sqrt()))
                    }
                    _ => None,
                }
            })
            .collect();
        if tasks.is_empty() {
            return None;
        }
        Some(Self {
            n,
            p,
            tasks,
            w: vec![0.0; n * n],
            h: vec![0.0; n * n],
            g: vec![0.0; n],
            kkt: vec![0.0; (n + p) * (n + p)],
            rhs: vec![0.0; n + p],
            free: Vec::with_capacity(n),
            pen: vec![0.0; n * n],
            vecs: vec![0.0; n * n],
            h_tmp: vec![0.0; n * n],
            g_tmp: vec![0.0; n],
            zeros: vec![0.0; p],
            dir: vec![0.0; n],
        })
    }

    /// The second-order term `W` of the last [`Newton::second_order`], n × n row-major.
    pub fn w(&self) -> &[f64] {
        &self.w
    }

    /// `W` at the evaluated workspace (module docs), on the variables.
    pub fn second_order(&mut self, model: &Model, ws: &Workspace) {
        let n = self.n;
        let chain = model.chain();
        let state = ws.state();
        let joints = chain.joints();
        self.w.fill(0.0);
        let error = ws.task_error();
        for &(t, link, sqrt_w) in &self.tasks {
            let range = ws.task_range(t);
            let kind = model.tasks()[t].kind();
            // The full position must be the first three rows of the task.
            let full = match kind {
                TaskKind::Position => range.len() == 3,
                TaskKind::Pose => range.len() == 3 || range.len() == 6,
                _ => false,
            };
            if !full {
                continue;
            }
            let e = nalgebra::Vector3::new(
                error[range.start],
                error[range.start + 1],
                error[range.start + 2],
            );
            let is_tip = chain.link_id(chain.tip()) == Some(link);
            let pt = if is_tip {
                state.tip().translation
            } else {
                chain.link_origin(state, link)
            };
            let above = chain.joints_above(link).min(joints.len());
            for a in 0..above {
                let ja = &joints[a];
                if !ja.is_angular() {
                    continue;
                }
                let u = e.cross(state.joint_axis(a)) * sqrt_w;
                for b in a..above {
                    let jb = &joints[b];
                    let zb = state.joint_axis(b);
                    let col = if jb.is_angular() {
                        zb.cross(&(pt - state.joint_frame(b).translation))
                    } else {
                        *zb
                    };
                    let v = u.dot(&col) * ja.multiplier * jb.multiplier;
                    let (va, vb) = (ja.variable, jb.variable);
                    if va < n && vb < n {
                        self.w[va * n + vb] += v;
                        if va != vb || a != b {
                            self.w[vb * n + va] += v;
                        }
                    }
                }
            }
        }
    }

    /// The Newton step into `d` (module docs): `soft = Some(w)` puts the couplings in the
    /// objective with weight w instead of holding them. Where the model has negative
    /// curvature along the couplings, the Hessian is shifted by its most negative
    /// eigenvalue (the trust-region step of Moré and Sorensen); at a point where the
    /// gradient vanishes there too (a saddle, or a maximum such as an arm pointing away from
    /// the target, where Gauss-Newton sees a minimum), the step follows the most negative
    /// curvature direction downhill for a length `escape`. False when the KKT system is
    /// singular or the step is not a descent direction.
    #[allow(clippy::too_many_arguments)]
    pub fn step(
        &mut self,
        ws: &NewtonInput<'_>,
        lower: &[f64],
        upper: &[f64],
        soft: Option<f64>,
        mu: f64,
        escape: f64,
        d: &mut [f64],
    ) -> bool {
        let n = self.n;
        let rows = ws.rows;
        let e = ws.error;
        let crows = ws.crows;
        let c = ws.residuals;
        let hard = soft.is_none();
        // H = JᵀJ (+ w CᵀC) − W + μI, g = Jᵀe (− w Cᵀc).
        for a in 0..n {
            for b in 0..=a {
                let mut v = 0.0;
                for i in 0..rows.rows() {
                    v += rows.get(i, a) * rows.get(i, b);
                }
                if let Some(w) = soft {
                    for k in 0..crows.rows() {
                        v += w * crows.get(k, a) * crows.get(k, b);
                    }
                }
                v -= self.w[a * n + b];
                self.h[a * n + b] = v;
                self.h[b * n + a] = v;
            }
            self.h[a * n + a] += mu;
            let mut g = 0.0;
            for i in 0..rows.rows() {
                g += rows.get(i, a) * e[i];
            }
            if let Some(w) = soft {
                for k in 0..crows.rows() {
                    g -= w * crows.get(k, a) * c[k];
                }
            }
            self.g[a] = g;
        }
        // Joints at a bound they are pushed against stay there.
        self.free.clear();
        for j in 0..n {
            let blocked = (lower[j] >= -AT_BOUND && self.g[j] < 0.0)
                || (upper[j] <= AT_BOUND && self.g[j] > 0.0);
            if !blocked {
                self.free.push(j);
            }
        }
        let mut shift;
        let mut curvature;
        // Solve on the free joints; a free joint the step pushes through a bound it already
        // sits on is held too, and the system solved again.
        loop {
            curvature = self.negative_curvature(ws, hard);
            shift = curvature.map_or(0.0, |(l, _)| -1.01 * l + 1e-12);
            if !self.solve_free(ws, hard, shift, c, d) {
                return false;
            }
            let pushed = self.free.iter().position(|&j| {
                (d[j] > upper[j] && upper[j] <= AT_BOUND)
                    || (d[j] < lower[j] && lower[j] >= -AT_BOUND)
            });
            match pushed {
                Some(at) => {
                    self.free.remove(at);
                }
                None => break,
            }
        }
        let gd: f64 = self.g.iter().zip(d.iter()).map(|(g, d)| g * d).sum();
        let small = d.iter().fold(0.0_f64, |m, v| m.max(v.abs())) < 1e-3 * escape;
        if let (Some((_, k)), true) = (curvature, small) {
            // A stationary point of a model with negative curvature: leave it downhill.
            if !self.escape_direction(ws, hard, k, escape, d) {
                return false;
            }
        } else if gd.is_nan() || gd <= 0.0 {
            return false;
        }
        self.scale_into_box(lower, upper, d)
    }

    /// The negative-curvature direction `k` of the last eigen-decomposition, projected
    /// onto the couplings' null space, scaled to `escape` and turned downhill, added to `d`.
    fn escape_direction(
        &mut self,
        ws: &NewtonInput<'_>,
        hard: bool,
        k: usize,
        escape: f64,
        d: &mut [f64],
    ) -> bool {
        let n = self.n;
        let nf = self.free.len();
        // Project v on null(C): min ‖x − v‖ s.t. C x = 0, as a KKT system with H = I.
        // (`zeros` stays all zeros: the right-hand side of C x = 0.)
        let zeros = std::mem::take(&mut self.zeros);
        for (a, &j) in self.free.iter().enumerate() {
            self.g_tmp[j] = self.vecs[a * nf + k];
        }
        self.h_tmp.fill(0.0);
        for j in 0..n {
            self.h_tmp[j * n + j] = 1.0;
        }
        std::mem::swap(&mut self.h, &mut self.h_tmp);
        std::mem::swap(&mut self.g, &mut self.g_tmp);
        let mut v = std::mem::take(&mut self.dir);
        let ok = self.solve_free(ws, hard, 0.0, &zeros, &mut v);
        self.zeros = zeros;
        std::mem::swap(&mut self.h, &mut self.h_tmp);
        std::mem::swap(&mut self.g, &mut self.g_tmp);
        if !ok {
            self.dir = v;
            return false;
        }
        let norm = v.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
        let gv: f64 = self.g.iter().zip(&v).map(|(g, x)| g * x).sum();
        if norm.is_nan() || norm <= 0.0 {
            self.dir = v;
            return false;
        }
        let s = if gv < 0.0 {
            -escape / norm
        } else {
            escape / norm
        };
        for (dj, vj) in d.iter_mut().zip(&v) {
            *dj += s * vj;
        }
        self.dir = v;
        true
    }

    /// Scales `d` into the box; true.
    fn scale_into_box(&self, lower: &[f64], upper: &[f64], d: &mut [f64]) -> bool {
        let n = self.n;
        let mut alpha: f64 = 1.0;
        for j in 0..n {
            if d[j] > upper[j] && d[j] > 0.0 {
                alpha = alpha.min(upper[j].max(0.0) / d[j]);
            } else if d[j] < lower[j] && d[j] < 0.0 {
                alpha = alpha.min(lower[j].min(0.0) / d[j]);
            }
        }
        for v in d.iter_mut() {
            *v *= alpha;
        }
        true
    }

    /// `None` when the Hessian is positive definite on the couplings' null space (over the
    /// free joints); else its most negative eigenvalue there and the index of its
    /// eigenvector in `vecs`.
    fn negative_curvature(&mut self, ws: &NewtonInput<'_>, hard: bool) -> Option<(f64, usize)> {
        let n = self.n;
        let nf = self.free.len();
        if nf == 0 {
            return None;
        }
        let crows = ws.crows;
        // H + ρ CᵀC is positive definite for a large ρ exactly when H is on null(C).
        let mut big = 1.0_f64;
        for &j in &self.free {
            big = big.max(self.h[j * n + j].abs());
        }
        let rho = if hard { 1e4 * big } else { 0.0 };
        let pen = &mut self.pen[..nf * nf];
        for (a, &ja) in self.free.iter().enumerate() {
            for (b, &jb) in self.free.iter().enumerate() {
                let mut v = self.h[ja * n + jb];
                if hard {
                    for k in 0..crows.rows() {
                        v += rho * crows.get(k, ja) * crows.get(k, jb);
                    }
                }
                pen[a * nf + b] = v;
            }
        }
        self.kkt[..nf * nf].copy_from_slice(pen);
        if cholesky_factor(&mut self.kkt[..nf * nf], nf) {
            return None;
        }
        jacobi_eigen(pen, &mut self.vecs[..nf * nf], nf);
        let (mut k_min, mut l_min) = (0, f64::INFINITY);
        for k in 0..nf {
            let l = pen[k * nf + k];
            if l < l_min {
                l_min = l;
                k_min = k;
            }
        }
        (l_min < 0.0).then_some((l_min, k_min))
    }

    /// The KKT system `[H + shift·I, Cᵀ; C, 0] [d; λ] = [g; −c]` on the free joints into `d`
    /// (the others 0); without `hard` the couplings are not rows.
    fn solve_free(
        &mut self,
        ws: &NewtonInput<'_>,
        hard: bool,
        shift: f64,
        c: &[f64],
        d: &mut [f64],
    ) -> bool {
        let n = self.n;
        let crows = ws.crows;
        let nf = self.free.len();
        let pc = if hard { self.p } else { 0 };
        let size = nf + pc;
        let k = &mut self.kkt[..size * size];
        k.fill(0.0);
        for (a, &ja) in self.free.iter().enumerate() {
            for (b, &jb) in self.free.iter().enumerate() {
                k[a * size + b] = self.h[ja * n + jb];
            }
            k[a * size + a] += shift;
            self.rhs[a] = self.g[ja];
            for r in 0..pc {
                let v = crows.get(r, ja);
                k[(nf + r) * size + a] = v;
                k[a * size + nf + r] = v;
            }
        }
        for r in 0..pc {
            self.rhs[nf + r] = -c[r];
        }
        if !solve_dense(k, &mut self.rhs[..size], size) {
            return false;
        }
        d.fill(0.0);
        for (a, &j) in self.free.iter().enumerate() {
            d[j] = self.rhs[a];
        }
        d.iter().all(|v| v.is_finite())
    }
}
