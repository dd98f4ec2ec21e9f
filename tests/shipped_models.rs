//! Every shipped model loads, checks and tracks a circle with its couplings
//! held (issue 5 item 2).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::sync::Arc;

use jointly::eval::runner::track;
use jointly::eval::trajectory::{Plane, Shape, TrajectorySpec, generate};
use jointly::qp::QpKind;
use jointly::solver::Settings;
use jointly::{LoadOptions, SolverConfig, SolverKind, TaskKind};

/// (name, circle diameter in m: grippers only move millimetres)
const MODELS: [(&str, f64); 8] = [
    ("harmony", 0.15),
    ("harmony-right", 0.15),
    ("harmony-left", 0.15),
    ("panda", 0.15),
    ("iiwa14", 0.15),
    ("dobot-magician", 0.10),
    ("human-arm", 0.10),
    ("robotiq-2f85", 0.01),
];

#[test]
fn every_shipped_name_is_listed_and_loads() {
    let names = jointly::urdf::shipped_names();
    for (m, _) in MODELS {
        assert!(names.contains(&m), "{m} not shipped");
    }
    for name in names {
        let loaded = jointly::load(name, &Default::default()).expect(name);
        let m = &loaded.model;
        assert!(m.dof() > 0, "{name}");
        assert!(
            m.constraints().max_abs_residual(m.chain(), &{
                let mut s = m.chain().state();
                m.chain().update(&mut s, m.home()).expect("home");
                s
            }) < 1e-9,
            "{name}: home not on the constraints"
        );
    }
}

#[test]
fn robotiq_limit_contradiction_is_flagged() {
    let loaded = jointly::load("robotiq-2f85", &Default::default()).expect("load");
    assert!(
        loaded.warnings.iter().any(|w| {
            let w = w.to_string();
            w.contains("left_inner_finger_joint") && w.contains("-1")
        }),
        "{:?}",
        loaded.warnings
    );
}

#[test]
fn every_model_tracks_a_circle_with_its_constraints_held() {
    // position tasks (panda and iiwa14 ship with pose tasks): the circle
    // gives positions only
    let options = LoadOptions {
        task: Some(TaskKind::Position),
        ..Default::default()
    };
    for (name, size) in MODELS {
        let model = Arc::new(jointly::load(name, &options).expect(name).model);
        let start = model
            .chain()
            .fk(model.home())
            .expect("fk")
            .translation
            .into();
        let mut spec = TrajectorySpec::new(Shape::Circle, Plane::Frontal, start);
        spec.size = size;
        spec.points = 101;
        let traj = generate(&spec).expect("trajectory");
        for solver in [SolverKind::Priority, SolverKind::Qp(QpKind::Qp)] {
            let spec = solver.spec(&SolverConfig::default());
            let run = track(&model, &spec, Settings::default(), &traj, &mut || {}).expect(name);
            let m = run.metrics();
            // robotiq's inner-finger limits contradict its mimic multiplier
            // (the flagged warning; its home is outside them): coupling and
            // limits cannot both hold, so no point may say converged, and the
            // limits hold (until 2026-12-16 the home came back unchanged,
            // outside its limits, as converged)
            if name == "robotiq-2f85" {
                assert_eq!(run.failed_points(), traj.len(), "{name} {solver}");
                for q in &run.data.q {
                    for (v, l) in q.iter().zip(model.chain().limits()) {
                        assert!(l.contains(*v), "{name} {solver}: {v} outside its limits");
                    }
                }
                continue;
            }
            for (c, v) in &m.constraint_errors_deg {
                assert!(*v < 1e-6, "{name} {solver}: constraint {c} error {v}");
            }
            assert!(m.e3d_mm < 0.02, "{name} {solver}: E3D {} mm", m.e3d_mm);
            for row in &run.data.q {
                for (v, lim) in row.iter().zip(model.chain().limits()) {
                    assert!(
                        v.is_finite() && *v >= lim.lower - 1e-12 && *v <= lim.upper + 1e-12,
                        "{name} {solver}: limit"
                    );
                }
            }
        }
    }
}
