//! The library side of issues #10 and #12 in jointly-eval: trajectories
//! refuse what they cannot hold instead of panicking, pose shapes hold an
//! orientation, runs record every status and every joint, and the run
//! directory's files say the same as the metrics.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use jointly_core::solver::{PriorityIk, PrioritySettings, Settings, Solver};
use jointly_core::{MimicMode, Task};
use jointly_eval::SolverSpec;
use jointly_eval::output::{run_table, write_track};
use jointly_eval::runner::track;
use jointly_eval::trajectory::{
    MAX_POINTS, Plane, Shape, Trajectory, TrajectoryError, TrajectorySpec, generate,
    path_parameters,
};

mod common;
use common::arm;

#[path = "../../../tests/support/scratch.rs"]
mod scratch;
use scratch::Scratch;

fn priority() -> SolverSpec<'static> {
    SolverSpec::new("priority", "Priority", |model, settings| {
        Ok(Box::new(PriorityIk::new(
            model,
            PrioritySettings::default(),
            settings,
        )?) as Box<dyn Solver>)
    })
}

#[test]
fn huge_point_counts_are_errors_not_allocations() {
    for points in [usize::MAX, 1_000_000_000, MAX_POINTS + 1] {
        let spec = TrajectorySpec {
            points,
            ..TrajectorySpec::default()
        };
        let e = generate(&spec).unwrap_err();
        assert!(matches!(e, TrajectoryError::TooManyPoints { .. }), "{e}");
        assert!(e.to_string().contains("at most 100000"), "{e}");
        assert!(path_parameters(points, jointly_eval::trajectory::Speed::Variable, 1).is_err());
    }
    let ok = TrajectorySpec {
        points: MAX_POINTS,
        ..TrajectorySpec::default()
    };
    assert_eq!(generate(&ok).unwrap().len(), MAX_POINTS);
    for (spec, field) in [
        (
            TrajectorySpec {
                size: 1e308,
                ..TrajectorySpec::default()
            },
            "`size`",
        ),
        (
            TrajectorySpec::default().with_center([1e300, 0.0, 0.0]),
            "`center`",
        ),
        (
            TrajectorySpec {
                duration: 1e-9,
                ..TrajectorySpec::default()
            },
            "time step",
        ),
        (
            TrajectorySpec::default().with_orientation([0.0; 4]),
            "quaternion",
        ),
    ] {
        let e = generate(&spec).unwrap_err().to_string();
        assert!(e.contains(field), "{e}");
    }
}

#[test]
fn trajectories_from_any_source_are_validated_by_sample() {
    let good = Trajectory {
        t: vec![0.0, 0.1],
        positions: vec![[0.0; 3], [0.1, 0.0, 0.0]],
        orientations: None,
    };
    assert!(good.validate().is_ok());
    let cases = [
        (
            Trajectory {
                t: vec![0.0, 1e-9],
                ..good.clone()
            },
            "sample 1: time step",
        ),
        (
            Trajectory {
                positions: vec![[0.0; 3], [1e300, 0.0, 0.0]],
                ..good.clone()
            },
            "sample 1: position",
        ),
        (
            Trajectory {
                orientations: Some(vec![[1.0, 0.0, 0.0, 0.0], [0.0; 4]]),
                ..good.clone()
            },
            "sample 1: the orientation quaternion",
        ),
        (
            Trajectory {
                positions: vec![[0.0; 3]],
                ..good.clone()
            },
            "2 time stamps but 1 positions",
        ),
        (
            Trajectory {
                t: vec![],
                positions: vec![],
                orientations: None,
            },
            "`points` must be at least 1",
        ),
    ];
    for (t, fragment) in cases {
        let e = t.validate().unwrap_err().to_string();
        assert!(e.contains(fragment), "{e}");
    }
}

#[test]
fn pose_shapes_hold_the_orientation_and_runs_record_it() {
    let model = arm(MimicMode::Constraint, Task::pose);
    let home = model.chain().fk(model.home()).unwrap();
    let q = home.quaternion();
    let spec = TrajectorySpec::new(Shape::Circle, Plane::Horizontal, home.translation.into())
        .with_orientation([2.0 * q.w, 2.0 * q.i, 2.0 * q.j, 2.0 * q.k]);
    let traj = generate(&TrajectorySpec {
        size: 0.05,
        points: 41,
        ..spec
    })
    .unwrap();
    let o = traj.orientations.as_ref().unwrap();
    assert_eq!(o.len(), 41);
    assert!(
        o.iter()
            .all(|x| (x[0] - q.w).abs() < 1e-12 && (x[3] - q.k).abs() < 1e-12)
    );
    let run = track(&model, &priority(), Settings::default(), &traj, &mut || {}).unwrap();
    assert_eq!(run.data.tasks[0].orientation_errors.len(), 41);
    let m = run.metrics();
    // Two independent joints cannot hold the orientation around a circle:
    // the failures are counted, not hidden.
    assert!(m.failed_points > 0);
    assert_eq!(m.failed_points, run.data.failed_points());
    assert_eq!(m.statuses.values().sum::<usize>(), 41);
    assert!(m.orientation_error_max_deg.is_some() && m.orientation_error_rms_deg.is_some());
    // A position trajectory on a pose task is the core's error.
    let pos = Trajectory {
        orientations: None,
        ..traj.clone()
    };
    let e = track(&model, &priority(), Settings::default(), &pos, &mut || {}).unwrap_err();
    assert!(e.to_string().contains("give a quaternion"), "{e}");
}

#[test]
fn run_tables_list_every_joint_and_end_with_the_status() {
    let model = arm(MimicMode::Eliminate, Task::position);
    assert_eq!(model.dof(), 2);
    let home = model.chain().fk(model.home()).unwrap();
    let spec = TrajectorySpec::new(Shape::Circle, Plane::Horizontal, home.translation.into());
    let traj = generate(&TrajectorySpec {
        size: 0.05,
        points: 21,
        ..spec
    })
    .unwrap();
    let run = track(&model, &priority(), Settings::default(), &traj, &mut || {}).unwrap();
    let table = run_table(&model, &run);
    let mut lines = table.lines();
    assert_eq!(lines.next(), Some("t,j1,j2,j3,status"));
    for (line, status) in lines.zip(run.statuses()) {
        let f: Vec<&str> = line.split(',').collect();
        assert_eq!(f.len(), 5);
        let (j2, j3): (f64, f64) = (f[2].parse().unwrap(), f[3].parse().unwrap());
        assert!((j3 - 0.5 * j2).abs() < 1e-12, "{line}");
        assert_eq!(f[4], status);
    }
    let dir = std::env::temp_dir().join(format!("jointly-eval-run-table-{}", std::process::id()));
    let _cleanup = Scratch::adopt(dir.clone());
    write_track(&dir, &model, &traj, std::slice::from_ref(&run)).unwrap();
    let metrics: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("metrics.json")).unwrap()).unwrap();
    assert_eq!(metrics["points"], 21);
    assert_eq!(
        metrics["runs"][0]["failed_points"].as_u64().unwrap() as usize,
        run.failed_points()
    );
    assert!(
        std::fs::read_to_string(dir.join("priority.csv"))
            .unwrap()
            .starts_with("t,j1,j2,j3,status\n")
    );
}
