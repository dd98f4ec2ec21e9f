//! The tracking runner allocates per run, never per point: a run of 201
//! points makes as many allocations as one of 21 (the solvers' own loops are
//! allocation-free: jointly-core's and jointly-qp's allocation tests).
//!
//! Before, every point pushed three new heap blocks (its joint values twice,
//! as `Vec<f64>` rows, and its status as a `String`): 1.1k instructions of
//! malloc and free a Harmony point, about 6% of a tracking point.
#![allow(clippy::unwrap_used, clippy::expect_used)]

#[path = "../../jointly-core/tests/common/counting_alloc.rs"]
mod counting_alloc;

mod common;
use common::arm;

#[global_allocator]
static GLOBAL: counting_alloc::Counting = counting_alloc::Counting;

use std::sync::Arc;

use jointly_core::solver::{PriorityIk, PrioritySettings, Settings};
use jointly_core::{MimicMode, Task};
use jointly_eval::SolverName;
use jointly_eval::runner::track_with;
use jointly_eval::trajectory::{Plane, Shape, TrajectorySpec, generate};

#[test]
fn regression_the_runner_allocated_three_times_a_point() {
    for mode in [MimicMode::Eliminate, MimicMode::Constraint] {
        let model = arm(mode, Task::position);
        let home = model.chain().fk(model.home()).unwrap();
        let spec = TrajectorySpec::new(Shape::Circle, Plane::Horizontal, home.translation.into());
        let traj = |points| {
            generate(&TrajectorySpec {
                size: 0.05,
                points,
                ..spec.clone()
            })
            .unwrap()
        };
        let (short, long) = (traj(21), traj(201));
        let mut solver = PriorityIk::new(
            Arc::clone(&model),
            PrioritySettings::default(),
            Settings::default(),
        )
        .unwrap();
        let name = SolverName::new("priority", "Priority");
        let mut count = |t| {
            let before = counting_alloc::allocations();
            let run = track_with(&model, &mut solver, name.clone(), t, &mut || {}).unwrap();
            let made = counting_alloc::allocations() - before;
            assert_eq!(run.data.failed_points(), 0, "{mode:?}");
            assert_eq!(run.data.q.len(), run.joints.len());
            (made, run)
        };
        let _warm = count(&short);
        let (a, short_run) = count(&short);
        let (b, long_run) = count(&long);
        assert_eq!(
            a,
            b,
            "{mode:?}: {a} allocations for 21 points, {b} for 201 (per point: {})",
            b.saturating_sub(a) as f64 / 180.0
        );
        // Every point recorded: its q, its joint values (the eliminated mimic
        // computed from its source) and its status.
        assert_eq!(long_run.data.q.len(), 201);
        assert_eq!(long_run.data.statuses.len(), 201);
        assert_eq!(long_run.joints.width(), 3);
        assert_eq!(short_run.data.q.width(), model.dof());
        for (q, j) in long_run.data.q.iter().zip(&long_run.joints) {
            assert!((j[2] - 0.5 * j[1]).abs() < 1e-12);
            assert_eq!(q[..2], j[..2]);
        }
    }
}
