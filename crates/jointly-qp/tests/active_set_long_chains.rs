//! Regression tests for issue #11's bounded long-chain steps: the active-set method used
//! to stop after 8 single changes, each a full re-solve, and hand the mimic chains of 48
//! and 200 joints over to Clarabel (6 ms at 200 joints, against 2.3 ms for Clarabel
//! alone). Its rounds now cost O(non-zeros + m·n), a group of mimic joints at a bound is
//! one active bound instead of four degenerate ones, and after a few bulk rounds it is a
//! primal active-set method that cannot cycle: every size settles without Clarabel, at
//! Clarabel's (polished) optimum.
#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]

use std::sync::Arc;

use jointly_core::solver::{Settings, Solver, Target};
use jointly_qp::{QpKind, QpOptions, QpSettings, qp_solver_of};

mod common;

/// One step of `qp` from the home posture towards a far target with a ±0.01 rad box
/// (most joints end at a bound), with or without the active-set method.
fn bounded_step(n: usize, active_set: bool) -> (Vec<f64>, jointly_qp::PathCounts) {
    let model = common::chains::mimic_chain(n);
    let far = Target::position(common::chains::target_near_home(&model, 0.05));
    let rule = QpSettings {
        options: QpOptions {
            active_set,
            ..QpOptions::default()
        },
        ..QpSettings::default()
    };
    let settings = Settings::default().with_max_step(0.01);
    let mut s = qp_solver_of(QpKind::Qp, Arc::clone(&model), rule, settings).unwrap();
    let mut q = model.home().to_vec();
    s.step(&mut q, &far).unwrap();
    let d = q.iter().zip(model.home()).map(|(a, b)| a - b).collect();
    (d, s.rule().paths())
}

#[test]
fn bounded_mimic_steps_settle_in_the_active_set_at_clarabels_optimum() {
    for n in [24, 48, 100, 200] {
        let (d, paths) = bounded_step(n, true);
        assert_eq!(paths.active_set, 1, "{n} joints: {paths:?}");
        assert_eq!(paths.polished + paths.interior, 0, "{n} joints: {paths:?}");
        let at_bound = d.iter().filter(|v| (v.abs() - 0.01).abs() < 1e-12).count();
        assert!(at_bound > n / 2, "{n} joints: {at_bound} at a bound");
        let (reference, paths) = bounded_step(n, false);
        assert_eq!(paths.polished, 1, "{n} joints: {paths:?}");
        for (j, (a, b)) in d.iter().zip(&reference).enumerate() {
            assert!(
                (a - b).abs() < 1e-9,
                "{n} joints, joint {j}: {a} vs Clarabel's {b}"
            );
        }
    }
}
