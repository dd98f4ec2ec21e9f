//! The QP solver behind the common API: limits hold at every step, a target
//! past a limit ends at the limit, hard couplings, infeasibility by name.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::sync::Arc;

use jointly_core::constraint::{JointEquality, Linear};
use jointly_core::solver::{Settings, Solver, Status, Target};
use jointly_core::{ConstraintSet, Model};
use jointly_qp::{QpIk, QpSettings};
use proptest::prelude::*;

mod common;

/// A 4-joint planar arm (links 0.4 m) with limits ±1.2 rad and 2 rad/s, and
/// an optional coupling j4 = 0.5·j3 (or a lock of j2 at `lock`).
fn arm(coupled: bool, lock: Option<f64>) -> Arc<Model> {
    let chain = common::chains::planar_arm();
    let mut items: Vec<Box<dyn JointEquality>> = Vec::new();
    if coupled {
        items.push(Box::new(
            Linear::new(&chain, "j4", &[("j3", 0.5)], 0.0).expect("lin"),
        ));
    }
    if let Some(v) = lock {
        items.push(Box::new(Linear::new(&chain, "j2", &[], v).expect("lock")));
    }
    let set = ConstraintSet::new(&chain, items).expect("set");
    let home = if lock.is_some() {
        None
    } else {
        Some(vec![0.1; 4])
    };
    let home = home.map(|mut h| {
        if coupled {
            h[3] = 0.5 * h[2];
        }
        h
    });
    let mut builder = Model::builder(chain).name("arm").constraint_set(set);
    if let Some(h) = home {
        builder = builder.home(h);
    }
    Arc::new(builder.build().expect("model"))
}

/// The QP solver, one-shot (no time step: the velocity box of a time step
/// is tested in `tests/qp_time_step.rs` of the workspace).
fn qp(model: &Arc<Model>) -> QpIk {
    let settings = Settings::default();
    jointly_qp::qp_solver(Arc::clone(model), QpSettings::default(), settings).expect("solver")
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]
    #[test]
    fn joint_limits_hold_at_every_step(x in -1.6f64..1.6, y in -1.6f64..1.6, coupled in any::<bool>()) {
        let model = arm(coupled, None);
        let mut s = qp(&model);
        let mut q = model.home().to_vec();
        let t = Target::position([x, y, 0.0]);
        for _ in 0..40 {
            s.step(&mut q, &t).expect("step");
            for (v, l) in q.iter().zip(model.chain().limits()) {
                prop_assert!(*v >= l.lower && *v <= l.upper, "{v} outside [{}, {}]", l.lower, l.upper);
            }
            if coupled {
                prop_assert!((q[3] - 0.5 * q[2]).abs() < 1e-8);
            }
        }
    }
}

#[test]
fn a_target_needing_a_joint_past_its_limit_ends_at_the_limit() {
    // Only j1 can turn the arm; a target behind the base needs j1 ≈ π.
    let model = arm(false, None);
    let mut s = qp(&model);
    let mut q = model.home().to_vec();
    let rep = s
        .solve(&mut q, &Target::position([-1.5, 0.1, 0.0]))
        .expect("solve");
    assert!(!rep.status.is_converged());
    assert!(q.iter().all(|v| *v <= 1.2 && *v >= -1.2), "{q:?}");
    assert!(
        (q[0] - 1.2).abs() < 1e-6,
        "j1 stops at its upper limit: {q:?}"
    );
}

#[test]
fn hard_coupling_holds_and_tracks() {
    let model = arm(true, None);
    let mut s = qp(&model);
    let mut q = model.home().to_vec();
    let rep = s
        .solve(&mut q, &Target::position([1.0, 0.6, 0.0]))
        .expect("solve");
    assert!(rep.status.is_converged(), "{rep:?}");
    assert!(rep.position_error < 1e-5);
    assert!(rep.constraint_errors.max_abs() < 1e-9);
}

#[test]
fn infeasible_lock_past_a_limit_names_the_rows() {
    // j2 locked at 1.5 rad but limited to 1.2: C dθ = −c cannot meet the box.
    let model = arm(false, Some(1.5));
    let mut s = qp(&model);
    let mut q = vec![0.1, 1.15, 0.1, 0.1];
    let rep = s
        .solve(&mut q, &Target::position([1.0, 0.5, 0.0]))
        .expect("solve");
    match &rep.status {
        Status::Infeasible(inf) => {
            assert_eq!(inf.equalities, vec!["j2".to_string()], "{inf:?}");
            assert!(inf.upper_bounds.contains(&"j2".to_string()), "{inf:?}");
        }
        other => panic!("expected Infeasible, got {other:?}"),
    }
    assert!(q.iter().all(|v| v.is_finite()));
}
