//! Issue #13, feature `serde`: a solve's `Report`, the loop `Settings`, a
//! `Target` and every `Status` survive a JSON round trip unchanged, so a
//! user can log and replay solves.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::sync::Arc;

use jointly::core::solver::{Goal, Infeasibility, Report, Settings, Status, Target};
use jointly::{LoadOptions, SolverKind};

fn round<T: serde::Serialize + serde::de::DeserializeOwned>(v: &T) -> T {
    let text = serde_json::to_string(v).expect("serialise");
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{e}: {text}"))
}

#[test]
fn report_settings_target_and_status_round_trip_through_json() {
    let model = Arc::new(
        jointly::load("harmony", &LoadOptions::default())
            .unwrap()
            .model,
    );
    let home = model.chain().fk(model.home()).unwrap();
    let mut p: [f64; 3] = home.translation.into();
    p[1] += 0.03;
    let target = Target::position(p);
    let settings = Settings {
        max_iterations: 77,
        ..Settings::default()
    }
    .with_dt(Some(0.05));
    let mut solver = SolverKind::Priority
        .build(Arc::clone(&model), settings)
        .unwrap();
    let mut q = model.home().to_vec();
    let report: Report = solver.solve(&mut q, &target).unwrap();
    assert!(report.status.is_converged());
    assert_eq!(round(&report), report);
    assert_eq!(round(&settings), settings);
    assert_eq!(round(&target), target);
    let two = Target::from_goals(vec![
        Goal::pose(p, [0.0, 1.0, 0.0, 0.0]).with_mask([true, true, false, true, true, true]),
        Goal::position([0.1, 0.2, 0.3]),
    ])
    .unwrap();
    assert_eq!(round(&two), two);
    // An unreachable solve reports its status and best iterate; it too
    // round-trips.
    let far = Target::position([5.0, 0.0, 0.0]);
    let mut q = model.home().to_vec();
    let r = solver.solve(&mut q, &far).unwrap();
    assert!(!r.status.is_converged());
    assert_eq!(round(&r), r);
    let statuses = [
        Status::Converged,
        Status::MaxIterations,
        Status::Unreachable,
        Status::Deadline,
        Status::Infeasible(Infeasibility {
            equalities: vec!["E_theta1".into()],
            lower_bounds: vec!["shoulder".into()],
            upper_bounds: vec![],
        }),
        Status::Failed {
            solver: "clarabel".into(),
            reason: "NumericalError".into(),
        },
    ];
    for s in statuses {
        assert_eq!(round(&s), s);
    }
}
