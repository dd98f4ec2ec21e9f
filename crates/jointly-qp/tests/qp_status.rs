//! How a QP step ends, through the `Solver` API: an infeasible set of couplings and bounds
//! is `Status::Infeasible` naming them, a Clarabel failure is
//! `Status::Failed { solver: "clarabel", reason }`, and NaN or infinite data is a typed
//! `SolveError` naming its origin, never a status.
#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]

use std::sync::Arc;

use jointly_core::constraint::{JointEquality, Linear};
use jointly_core::solver::{Settings, Solver, Status, Target};
use jointly_core::{Chain, ConstraintSet, KinematicState, Model, SolveError};
use jointly_qp::{QpKind, QpOptions, QpSettings, qp_solver_of};

mod common;

/// A 4-joint planar arm (links 0.4 m), limits ±1.2 rad, and the given couplings.
fn arm(couplings: impl FnOnce(&Chain) -> Vec<Box<dyn JointEquality>>) -> Arc<Model> {
    let chain = common::chains::planar_arm();
    let set = ConstraintSet::new(&chain, couplings(&chain)).unwrap();
    Arc::new(Model::builder(chain).constraint_set(set).build().unwrap())
}

/// j2 locked at 2 rad, outside its ±1.2 rad limits.
fn locked_outside() -> Arc<Model> {
    arm(|c| vec![Box::new(Linear::new(c, "j2", &[], 2.0).unwrap())])
}

#[test]
fn a_coupling_beyond_a_joint_limit_is_infeasible_and_names_both() {
    let model = locked_outside();
    for kind in [QpKind::Qp, QpKind::QpSoft] {
        let mut s = qp_solver_of(
            kind,
            Arc::clone(&model),
            QpSettings::default(),
            Settings::default(),
        )
        .unwrap();
        let mut q = vec![0.1, 0.0, 0.1, 0.1];
        let report = s.solve(&mut q, &Target::position([0.8, 0.4, 0.0])).unwrap();
        match (&report.status, kind) {
            (Status::Infeasible(inf), QpKind::Qp) => {
                assert_eq!(inf.equalities, vec!["j2".to_string()]);
                assert_eq!(inf.upper_bounds, vec!["j2".to_string()]);
                assert!(inf.lower_bounds.is_empty());
            }
            // Soft couplings cannot be infeasible: j2 goes to its limit and stays there.
            (s, QpKind::QpSoft) => {
                assert!(!matches!(s, Status::Infeasible(_)), "{s}");
                assert!((q[1] - 1.2).abs() < 1e-9, "{q:?}");
            }
            (s, _) => panic!("{kind}: {s}"),
        }
        for (v, l) in q.iter().zip(model.chain().limits()) {
            assert!(*v >= l.lower && *v <= l.upper);
        }
    }
}

/// hqp puts the couplings first as a least-squares level: when they cannot hold within the
/// box it holds them as well as the box allows (j2 at its limit) and still serves the task
/// with the other joints.
#[test]
fn hqp_relaxes_infeasible_couplings_to_their_best_within_the_box() {
    let model = locked_outside();
    let mut s = qp_solver_of(
        QpKind::Hqp,
        Arc::clone(&model),
        QpSettings::default(),
        Settings::default(),
    )
    .unwrap();
    let mut q = vec![0.1, 0.0, 0.1, 0.1];
    let target = Target::position([0.5, 0.8, 0.0]);
    let report = s.solve(&mut q, &target).unwrap();
    assert!(
        !matches!(report.status, Status::Infeasible(_)),
        "{}",
        report.status
    );
    assert!((q[1] - 1.2).abs() < 1e-9, "{q:?}");
    // The task is met with j2 held at its limit (the target is reachable so).
    assert!(report.position_error < 1e-5, "{}", report.position_error);
}

#[test]
fn clarabel_iteration_limit_is_a_failure_named_clarabel() {
    let model = arm(|c| vec![Box::new(Linear::new(c, "j4", &[("j3", 0.5)], 0.0).unwrap())]);
    let rule = QpSettings {
        options: QpOptions {
            max_iter: 1,
            // Straight to Clarabel when a bound is crossed (the active-set method would
            // answer this one without it).
            active_set: false,
            ..QpOptions::default()
        },
        ..QpSettings::default()
    };
    for kind in QpKind::ALL {
        // Clarabel only runs when a bound is active: start at j1's upper limit, pushed up.
        let mut s =
            qp_solver_of(kind, Arc::clone(&model), rule.clone(), Settings::default()).unwrap();
        let mut q = vec![1.2, 0.3, 0.2, 0.1];
        let report = s
            .solve(&mut q, &Target::position([-0.2, 1.1, 0.0]))
            .unwrap();
        match &report.status {
            Status::Failed { solver, reason } => {
                assert_eq!(solver, "clarabel");
                assert!(reason.contains("iteration limit"), "{reason}");
            }
            other => panic!("{kind}: {other}"),
        }
        assert!(s.rule().last_error().is_some());
    }
}

/// A user constraint whose residual is NaN past q0 = 0.5.
#[derive(Debug)]
struct Broken {
    sources: [usize; 1],
    nan_gradient: bool,
}

impl JointEquality for Broken {
    fn name(&self) -> &str {
        "broken"
    }
    fn kind(&self) -> &'static str {
        "broken"
    }
    fn dependent(&self) -> usize {
        3
    }
    fn sources(&self) -> &[usize] {
        &self.sources
    }
    fn residual(&self, _c: &Chain, s: &KinematicState) -> f64 {
        let q = s.q();
        if q[0] > 0.5 && !self.nan_gradient {
            f64::NAN
        } else {
            q[3] - 0.5 * q[0]
        }
    }
    fn residual_gradient(&self, c: &Chain, s: &KinematicState, g: &mut [f64]) -> f64 {
        g.fill(0.0);
        g[3] = 1.0;
        g[0] = if s.q()[0] > 0.5 && self.nan_gradient {
            f64::NAN
        } else {
            -0.5
        };
        self.residual(c, s)
    }
    fn describe(&self, _c: &Chain) -> String {
        "j4 = 0.5·j1, NaN past j1 = 0.5".into()
    }
}

#[test]
fn non_finite_data_is_an_error_naming_its_origin_never_a_status() {
    for nan_gradient in [false, true] {
        let model = arm(|_| {
            vec![Box::new(Broken {
                sources: [0],
                nan_gradient,
            })]
        });
        for kind in QpKind::ALL {
            let mut s = qp_solver_of(
                kind,
                Arc::clone(&model),
                QpSettings::default(),
                Settings::default(),
            )
            .unwrap();
            let mut q = vec![0.8, 0.1, 0.1, 0.4];
            let err = s
                .solve(&mut q, &Target::position([0.5, 0.5, 0.0]))
                .unwrap_err();
            let text = err.to_string();
            assert!(
                matches!(err, SolveError::NonFiniteData { .. }),
                "{kind}: {err:?}"
            );
            assert!(text.contains("constraint 'broken'"), "{text}");
            if nan_gradient {
                assert!(
                    text.contains("gradient") && text.contains("joint 'j1'"),
                    "{text}"
                );
            } else {
                assert!(text.contains("residual"), "{text}");
            }
            // The same through `step`.
            let err = s
                .step(&mut q, &Target::position([0.5, 0.5, 0.0]))
                .unwrap_err();
            assert!(matches!(err, SolveError::NonFiniteData { .. }), "{err:?}");
        }
    }
}

#[test]
fn non_finite_targets_are_input_errors_and_huge_ones_are_handled() {
    let model = arm(|c| vec![Box::new(Linear::new(c, "j4", &[("j3", 0.5)], 0.0).unwrap())]);
    for kind in QpKind::ALL {
        let mut s = qp_solver_of(
            kind,
            Arc::clone(&model),
            QpSettings::default(),
            Settings::default(),
        )
        .unwrap();
        let mut q = vec![0.1, 0.2, 0.2, 0.1];
        let err = s
            .solve(&mut q, &Target::position([f64::NAN, 0.0, 0.0]))
            .unwrap_err();
        assert!(matches!(err, SolveError::NonFiniteInput { .. }), "{err:?}");
        assert!(err.to_string().contains("target"), "{err}");
        // 1e300 m away: finite, so a solve; the QP sees the error scaled down.
        let report = s
            .solve(&mut q, &Target::position([1e300, 1e300, 0.0]))
            .unwrap();
        assert!(q.iter().all(|v| v.is_finite()), "{q:?}");
        assert!(
            !matches!(report.status, Status::Failed { .. }),
            "{}",
            report.status
        );
        assert!((q[3] - 0.5 * q[2]).abs() < 1e-9);
    }
}

/// Clarabel's numerical failures come back typed: an infeasible problem (d0 + d1 = −1e-3
/// with |d| ≤ 1e-9) scaled to 1e12 with equilibration, regularisation and refinement off
/// and a 1e-15 tolerance makes it give up (`InsufficientProgress`); the solver then reports
/// `Status::Failed { solver: "clarabel", reason }` with that text.
#[test]
fn a_numerically_hopeless_problem_is_a_typed_clarabel_failure() {
    let scale = 1e12;
    let options = QpOptions {
        tolerance: 1e-15,
        static_regularization: 0.0,
        iterative_refinement: false,
        equilibrate: false,
        ..QpOptions::default()
    };
    let mut step = jointly_qp::QpStep::with_options(3, 3, 1, options).unwrap();
    let j = [
        scale,
        1.0 / scale,
        0.0,
        0.0,
        scale,
        1.0,
        1.0,
        0.0,
        1.0 / scale,
    ];
    let problem = jointly_qp::QpProblem {
        jacobian: &j,
        task_error: &[scale, -1.0, 1.0 / scale],
        weights: None,
        eq_jacobian: &[1.0, 1.0 + 1e-15, 0.0],
        eq_residual: &[1e-3],
        lower: &[-1e-9, -1e-9, 0.0],
        upper: &[1e-9, 1e-9, 1e-12],
        damping: 1e-12,
    };
    let err = step.solve(&problem).unwrap_err();
    assert!(
        matches!(
            err,
            jointly_qp::QpError::InsufficientProgress { .. }
                | jointly_qp::QpError::NumericalError { .. }
        ),
        "{err:?}"
    );
    // The same problem at a sane scale is proved infeasible, with the rows involved.
    let mut step = jointly_qp::QpStep::new(3, 3, 1).unwrap();
    let j = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0];
    let problem = jointly_qp::QpProblem {
        jacobian: &j,
        task_error: &[0.1, -0.1, 0.0],
        weights: None,
        eq_jacobian: &[1.0, 1.0, 0.0],
        eq_residual: &[1e-3],
        lower: &[-1e-4, -1e-4, -1.0],
        upper: &[1e-4, 1e-4, 1.0],
        damping: 1e-6,
    };
    assert_eq!(
        step.solve(&problem).unwrap_err(),
        jointly_qp::QpError::Infeasible {
            equality_rows: vec![0],
            lower_bound_vars: vec![0, 1],
            upper_bound_vars: vec![],
        }
    );
}
