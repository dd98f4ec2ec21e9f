//! Out of reach, `priority` and every QP formulation end at a least-squares optimum of the
//! task error with the couplings held, and say `unreachable` only there (issue #11).
//!
//! The reference is independent of the solvers: the couplings of both robots are linear,
//! so the posture is an affine function of the independent joints, q = A u + b, and the
//! problem becomes min ½‖x(q(u)) − t‖² over the box of u. The test solves that with its own
//! dense projected Gauss-Newton with an Armijo line search (bounds by an active set on the
//! projected gradient), from the solver's answer (is it a local optimum?) and from many
//! random starts (the best optimum found).
#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]

use std::sync::Arc;

use jointly::constraint::Linear;
use jointly::qp::QpKind;
use jointly::solver::{Settings, SplitMix64, Status, Target, sample_within_limits};
use jointly::{LoadOptions, Model, SolverKind};
use nalgebra::{DMatrix, DVector, Vector3};

/// The shipped human arm: 10 shoulder-girdle joints linear in `shoulder_elv`.
fn human_arm() -> Arc<Model> {
    Arc::new(
        jointly::load("human-arm", &LoadOptions::default())
            .unwrap()
            .model,
    )
}

/// The left arm of TALOS (public URDF, tests/data) from the base through the torso to the
/// gripper, with two couplings added: torso_2 = 0.15·torso_1 and arm_left_6 = −0.4·arm_left_5
/// (chosen so that the source's range maps inside the dependent joint's limits: the
/// reference's box on the independent joints is then the whole feasible set).
fn talos() -> Arc<Model> {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/talos-reduced.urdf");
    let options = LoadOptions {
        base: Some("base_link".into()),
        tip: Some("gripper_left_base_link".into()),
        ..LoadOptions::default()
    };
    let loaded = jointly::load(path, &options).unwrap();
    let chain = loaded.model.chain().clone();
    let c1 = Linear::new(&chain, "torso_2_joint", &[("torso_1_joint", 0.15)], 0.0).unwrap();
    let c2 = Linear::new(
        &chain,
        "arm_left_6_joint",
        &[("arm_left_5_joint", -0.4)],
        0.0,
    )
    .unwrap();
    Arc::new(
        Model::builder(chain)
            .name("talos-left-arm")
            .constraint(c1)
            .constraint(c2)
            .build()
            .unwrap(),
    )
}

/// q = A u + b over the independent joints (the couplings are linear).
struct Reduced {
    indep: Vec<usize>,
    a: DMatrix<f64>,
    b: DVector<f64>,
    lo: DVector<f64>,
    hi: DVector<f64>,
}

fn constraint_jacobian(model: &Model, q: &[f64]) -> (DMatrix<f64>, DVector<f64>) {
    let (n, p) = (model.dof(), model.constraints().len());
    let mut state = model.chain().state();
    model.chain().update(&mut state, q).unwrap();
    let mut res = vec![0.0; p];
    let mut rows = jointly::solver::RowMatrix::zeros(p, n);
    model
        .constraints()
        .jacobian_into(model.chain(), &state, &mut res, &mut rows);
    (
        DMatrix::from_row_slice(p, n, rows.view().as_slice()),
        DVector::from_vec(res),
    )
}

fn reduced(model: &Model) -> Reduced {
    let n = model.dof();
    let deps: Vec<usize> = model.constraints().iter().map(|c| c.dependent()).collect();
    let indep: Vec<usize> = (0..n).filter(|j| !deps.contains(j)).collect();
    let q0 = vec![0.0; n];
    let (c, c0) = constraint_jacobian(model, &q0); // c(q) = C q + c0 (linear couplings)
    let p = deps.len();
    let cd = DMatrix::from_fn(p, p, |k, i| c[(k, deps[i])]);
    let ci = DMatrix::from_fn(p, indep.len(), |k, i| c[(k, indep[i])]);
    let inv = cd.try_inverse().unwrap();
    let dep_a = -(&inv * ci);
    let dep_b = -(&inv * c0);
    let mut a = DMatrix::zeros(n, indep.len());
    let mut b = DVector::zeros(n);
    for (i, &j) in indep.iter().enumerate() {
        a[(j, i)] = 1.0;
    }
    for (k, &j) in deps.iter().enumerate() {
        a.set_row(j, &dep_a.row(k));
        b[j] = dep_b[k];
    }
    let limits = model.chain().limits();
    let lo = DVector::from_iterator(indep.len(), indep.iter().map(|&j| limits[j].lower));
    let hi = DVector::from_iterator(indep.len(), indep.iter().map(|&j| limits[j].upper));
    Reduced {
        indep,
        a,
        b,
        lo,
        hi,
    }
}

impl Reduced {
    fn q(&self, u: &DVector<f64>) -> Vec<f64> {
        (&self.a * u + &self.b).iter().copied().collect()
    }
    fn u(&self, q: &[f64]) -> DVector<f64> {
        DVector::from_iterator(self.indep.len(), self.indep.iter().map(|&j| q[j]))
    }
    fn project(&self, u: &DVector<f64>) -> DVector<f64> {
        DVector::from_fn(u.len(), |i, _| u[i].max(self.lo[i]).min(self.hi[i]))
    }
}

/// ½‖x(q(u)) − t‖², its residual and its Jacobian in u.
fn evaluate(
    model: &Model,
    r: &Reduced,
    u: &DVector<f64>,
    t: &Vector3<f64>,
) -> (f64, DVector<f64>, DMatrix<f64>) {
    let q = r.q(u);
    let x = model.chain().fk(&q).unwrap().translation;
    let jq = model.chain().jacobian(&q).unwrap();
    let jpos = DMatrix::from_fn(3, q.len(), |i, j| jq[(i, j)]);
    let res = DVector::from_vec(vec![x.x - t.x, x.y - t.y, x.z - t.z]);
    (0.5 * res.norm_squared(), res, jpos * &r.a)
}

/// Projected Gauss-Newton with an Armijo line search from u0; returns the distance to the
/// target at the optimum and the optimum.
fn reference_from(
    model: &Model,
    r: &Reduced,
    u0: DVector<f64>,
    t: &Vector3<f64>,
) -> (f64, DVector<f64>) {
    let mut u = r.project(&u0);
    let (mut f, mut res, mut j) = evaluate(model, r, &u, t);
    for _ in 0..300 {
        let g = j.transpose() * &res;
        let at_lo = |i: usize| u[i] <= r.lo[i] + 1e-13;
        let at_hi = |i: usize| u[i] >= r.hi[i] - 1e-13;
        let free: Vec<usize> = (0..u.len())
            .filter(|&i| !((at_lo(i) && g[i] > 0.0) || (at_hi(i) && g[i] < 0.0)))
            .collect();
        let pg = (r.project(&(&u - &g)) - &u).norm();
        if pg < 1e-15 {
            break;
        }
        // Newton on the free variables with the Hessian of ½‖r‖² by central differences of
        // the gradient; Gauss-Newton (tiny Levenberg term) where it is not positive definite.
        let jf = DMatrix::from_fn(3, free.len(), |a, b| j[(a, free[b])]);
        let gf = DVector::from_fn(free.len(), |i, _| g[free[i]]);
        let mut hn = DMatrix::zeros(free.len(), free.len());
        for (b, &i) in free.iter().enumerate() {
            let h = 1e-6;
            let mut up = u.clone();
            let mut dn = u.clone();
            up[i] += h;
            dn[i] -= h;
            let (_, ru, ju) = evaluate(model, r, &up, t);
            let (_, rd, jd) = evaluate(model, r, &dn, t);
            let gu = ju.transpose() * ru;
            let gd = jd.transpose() * rd;
            for (a, &k) in free.iter().enumerate() {
                hn[(a, b)] = (gu[k] - gd[k]) / (2.0 * h);
            }
        }
        let hn = 0.5 * (&hn + hn.transpose());
        let mut h = jf.transpose() * &jf;
        let scale = h.diagonal().max().max(1e-12);
        for i in 0..free.len() {
            h[(i, i)] += 1e-10 * scale;
        }
        let sf = hn
            .cholesky()
            .map(|c| c.solve(&(-&gf)))
            .or_else(|| h.cholesky().map(|c| c.solve(&(-&gf))))
            .unwrap_or(-gf);
        let mut s = DVector::zeros(u.len());
        for (k, &i) in free.iter().enumerate() {
            s[i] = sf[k];
        }
        // Armijo along the projected Newton path, else along the projected gradient.
        let mut moved = false;
        for dir in [s, -g.clone()] {
            let mut alpha = 1.0;
            while alpha > 1e-16 && !moved {
                let un = r.project(&(&u + alpha * &dir));
                let (fn_, resn, jn) = evaluate(model, r, &un, t);
                if fn_ < f && fn_ <= f + 1e-4 * g.dot(&(&un - &u)) {
                    moved = true;
                    u = un;
                    f = fn_;
                    res = resn;
                    j = jn;
                }
                alpha *= 0.5;
            }
            if moved {
                break;
            }
        }
        if !moved {
            break;
        }
    }
    ((2.0 * f).sqrt(), u)
}

/// The best optimum of `reference_from` over the home posture and 40 random starts.
fn reference_global(model: &Model, r: &Reduced, t: &Vector3<f64>) -> f64 {
    let mut rng = SplitMix64::new(11);
    let mut q = model.home().to_vec();
    let mut best = f64::INFINITY;
    for k in 0..41 {
        if k > 0 {
            sample_within_limits(model.chain().limits(), &mut rng, &mut q);
        }
        best = best.min(reference_from(model, r, r.u(&q), t).0);
    }
    best
}

/// Five targets out of reach: from the first joint, along five directions, 1.25 × the
/// largest distance the tip reaches over 4000 random postures.
fn far_targets(model: &Model) -> Vec<Vector3<f64>> {
    let chain = model.chain();
    let mut state = chain.state();
    let r = reduced(model);
    let mut rng = SplitMix64::new(3);
    let mut q = model.home().to_vec();
    chain.update(&mut state, &q).unwrap();
    let origin = chain.link_origin(&state, chain.link_id(chain.base()).unwrap());
    let mut reach = 0.0_f64;
    for _ in 0..4000 {
        sample_within_limits(chain.limits(), &mut rng, &mut q);
        let q = r.q(&r.u(&q));
        reach = reach.max((chain.fk(&q).unwrap().translation - origin).norm());
    }
    let dirs = [
        [1.0, 0.0, 0.0],
        [0.0, -1.0, 0.0],
        [0.0, 0.0, -1.0],
        [0.6, -0.6, 0.5],
        [-0.3, -0.8, -0.5],
    ];
    dirs.iter()
        .map(|d| origin + Vector3::from(*d).normalize() * 1.25 * reach)
        .collect()
}

/// How far the solver's answer is from the reference optima.
struct Outcome {
    status: Status,
    error: f64,
    coupling: f64,
    /// The reference started from the solver's answer (is the answer a local optimum?).
    local: f64,
    /// The best reference optimum over 41 starts.
    best: f64,
}

fn outcomes(model: &Arc<Model>, kind: SolverKind) -> Vec<Outcome> {
    let r = reduced(model);
    far_targets(model)
        .iter()
        .map(|t| {
            let mut solver = kind.build(Arc::clone(model), Settings::default()).unwrap();
            let mut q = model.home().to_vec();
            let report = solver.solve(&mut q, &Target::position([t.x, t.y, t.z])).unwrap();
            let (local, _) = reference_from(model, &r, r.u(&q), t);
            let best = reference_global(model, &r, t);
            let o = Outcome {
                status: report.status.clone(),
                error: report.position_error,
                coupling: report.constraint_errors.max_abs(),
                local,
                best,
            };
            eprintln!(
                "{} {kind}: {} after {} iterations, error {:.7} m, local optimum {:.7} m, best of 41 starts {:.7} m, |c| {:.1e}",
                model.name(),
                o.status,
                report.iterations,
                o.error,
                o.local,
                o.best,
                o.coupling
            );
            o
        })
        .collect()
}

/// The acceptance: `unreachable`, couplings within the solver's tolerance, and an error
/// within 1e-6 m of the reference optimum from the answer (the answer is a local optimum).
/// Which local optimum a local method ends in depends on its path; the best one the
/// reference finds from 41 starts is printed, and the answer is asserted within 1 mm of
/// it (on these targets it is within 0.04 mm, or better than the 41 starts found).
fn check(model: Arc<Model>, kind: SolverKind, coupling_tolerance: f64) {
    check_with(model, kind, coupling_tolerance, true);
}

/// As [`check`]; `near_best` false asserts the local optimum only (the best of the 41
/// starts is printed).
fn check_with(model: Arc<Model>, kind: SolverKind, coupling_tolerance: f64, near_best: bool) {
    for (i, o) in outcomes(&model, kind).iter().enumerate() {
        let what = format!("{} target {i} {kind}", model.name());
        assert!(
            matches!(o.status, Status::Unreachable),
            "{what}: {}",
            o.status
        );
        assert!(
            o.coupling <= coupling_tolerance,
            "{what}: |c| {:e}",
            o.coupling
        );
        assert!(
            (o.error - o.local).abs() <= 1e-6,
            "{what}: error {} but a local optimum from there is {}",
            o.error,
            o.local
        );
        assert!(
            !near_best || o.error <= o.best + 1e-3,
            "{what}: error {} > best {}",
            o.error,
            o.best
        );
    }
}

#[test]
fn qp_is_optimal_out_of_reach() {
    check(human_arm(), SolverKind::Qp(QpKind::Qp), 1e-10);
    check(talos(), SolverKind::Qp(QpKind::Qp), 1e-10);
}

#[test]
fn hqp_is_optimal_out_of_reach() {
    check(human_arm(), SolverKind::Qp(QpKind::Hqp), 1e-10);
    check(talos(), SolverKind::Qp(QpKind::Hqp), 1e-10);
}

/// qp-soft holds the couplings only as a weighted task: out of reach they give way by
/// ~1e-7 rad (its tolerance is 1e-6), and its optimum is within 1e-6 m of the hard one.
#[test]
fn qp_soft_is_optimal_out_of_reach() {
    check(human_arm(), SolverKind::Qp(QpKind::QpSoft), 1e-6);
    check(talos(), SolverKind::Qp(QpKind::QpSoft), 1e-6);
}

/// Priority out of reach: from the fifth iteration the loop rejects a step that makes the
/// task worse and the rule damps the level (Levenberg-Marquardt); after two rejections it
/// goes second order (the residual's curvature, as the QP). Before, the rule took every
/// damped Gauss-Newton step at the 0.5 rad cap and oscillated between two postures until
/// the stall detector stopped it above a local optimum (human-arm target 2: 0.43290 ↔
/// 0.43646 m, the answer 0.41865 m against 0.41742 m from there). Its free first four
/// steps choose the basin: every answer is a local optimum (within 1e-6 m), but on TALOS
/// target 2 not the best of the 41 starts (1.0863 m against 1.0590 m), so only local
/// optimality is asserted here.
#[test]
fn priority_is_optimal_out_of_reach() {
    check_with(human_arm(), SolverKind::Priority, 1e-10, false);
    check_with(talos(), SolverKind::Priority, 1e-10, false);
}

/// Harmony's SHR coupling is nonlinear, so the reduced reference above does not apply:
/// the answer is checked against a descent of the test's own from it, on the couplings
/// (dependent joints projected back, within the limits).
///
/// Before the solvers restored the couplings after every step, `priority`, `qp` and `hqp`
/// returned the seed unchanged on these targets (a 0.5 rad step-cap oscillation that never
/// held the couplings, so the exactly coupled seed stayed the best iterate): 0.258 m and
/// 1.161 m where 0.0658 m and 0.962 m are reachable. `qp-soft`, whose weighted couplings
/// were never restored, did so until its iterates beyond the holding band were restored
/// too (decided from the evaluation: nothing more is computed within the band); its
/// couplings are held within that band (10 × its 1e-6 rad tolerance), its answer is the
/// hard formulations' or slightly below it (the weight's give).
#[test]
fn regression_harmony_far_targets_returned_the_seed() {
    let model = Arc::new(
        jointly::load("harmony", &LoadOptions::default())
            .unwrap()
            .model,
    );
    let chain = model.chain();
    let error_at = |q: &[f64], t: &Vector3<f64>| (chain.fk(q).unwrap().translation - t).norm();
    let deps: Vec<usize> = model.constraints().iter().map(|c| c.dependent()).collect();
    let targets = [
        Vector3::new(0.7, -0.25, 1.0),
        Vector3::new(1.5, -0.2, 0.58),
        Vector3::new(0.45, -1.0, 1.1),
    ];
    // (kind, bound on |c|): the hard formulations' tolerance, `qp-soft`'s holding band
    // (measured: 1.4e-9 to 9.4e-7, and its answers at the descent's optimum).
    for (kind, coupling_bound) in [
        (SolverKind::Priority, 1e-10),
        (SolverKind::Qp(QpKind::Qp), 1e-10),
        (SolverKind::Qp(QpKind::Hqp), 1e-10),
        (SolverKind::Qp(QpKind::QpSoft), 1e-5),
    ] {
        for (i, t) in targets.iter().enumerate() {
            let mut solver = kind.build(Arc::clone(&model), Settings::default()).unwrap();
            let mut q = model.home().to_vec();
            let seed_error = error_at(&q, t);
            let report = solver
                .solve(&mut q, &Target::position([t.x, t.y, t.z]))
                .unwrap();
            let what = format!("target {i} {kind}");
            eprintln!(
                "{what}: {} after {} iterations, error {:.6} m (seed {:.6} m), |c| {:.1e}",
                report.status,
                report.iterations,
                report.position_error,
                seed_error,
                report.constraint_errors.max_abs()
            );
            assert!(matches!(report.status, Status::Unreachable), "{what}");
            assert!(
                report.constraint_errors.max_abs() < coupling_bound,
                "{what}"
            );
            assert!(
                report.position_error < seed_error - 0.05,
                "{what}: seed kept"
            );
            let e = error_at(&q, t);
            assert!((e - report.position_error).abs() < 1e-12, "{what}");
            // A descent of its own from the answer (coordinate steps on the independent
            // joints, projected onto the couplings, halved when none helps).
            let mut p = q.clone();
            let mut best = e;
            let mut h = 1e-2;
            while h > 1e-7 {
                let mut moved = false;
                for j in (0..model.dof()).filter(|j| !deps.contains(j)) {
                    for step in [h, -h] {
                        let mut trial = p.clone();
                        trial[j] += step;
                        if model
                            .constraints()
                            .project(chain, &mut trial, 1e-13)
                            .is_err()
                            || trial
                                .iter()
                                .zip(chain.limits())
                                .any(|(v, l)| !l.contains(*v))
                        {
                            continue;
                        }
                        let et = error_at(&trial, t);
                        if et < best {
                            best = et;
                            p = trial;
                            moved = true;
                        }
                    }
                }
                if !moved {
                    h *= 0.5;
                }
            }
            eprintln!("  {what}: a descent from the answer reaches {best:.7} m");
            // Measured: 0.6 µm to 0.35 mm above it (the stall test ends the slow
            // descent along the SHR valley first; README "Limitations").
            assert!(e - best < 1e-3, "{what}: {e} but {best} below it");
        }
    }
}
