//! The time budget of global IK (wall-clock), in its own test binary: cargo
//! runs test binaries one after another, so no sibling test (the rayon
//! batches of `tests/global.rs`) competes with it for the two cores.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::sync::Arc;

use jointly::solver::{GlobalSettings, GlobalSolver, Settings, Status, Target};
use jointly::{LoadOptions, TaskKind};

#[test]
fn an_unreachable_target_ends_with_the_deadline_within_the_budget() {
    // iiwa14 for a position target and for a pose target (each target on the
    // model with its task kind)
    for (task, target) in [
        (TaskKind::Position, Target::position([5.0, 0.0, 0.0])),
        (
            TaskKind::Pose,
            Target::pose([0.0, 0.0, 3.0], [1.0, 0.0, 0.0, 0.0]),
        ),
    ] {
        let options = LoadOptions {
            task: Some(task),
            ..Default::default()
        };
        let model = Arc::new(jointly::load("iiwa14", &options).expect("shipped").model);
        // the default budget: 5 ms per target
        let mut solver = GlobalSolver::new(
            Arc::clone(&model),
            GlobalSettings::default(),
            Settings::default(),
        )
        .unwrap();
        let seed = model.home().to_vec();
        // The budget is wall-clock time and the machine may preempt a run
        // after the solver's last check (a time slice is ms here): the
        // budget must hold, to 20%, on at least one of up to 30 runs.
        let mut best = f64::INFINITY;
        for k in 0..30 {
            if best <= 0.005 * 1.2 {
                break;
            }
            let r = solver.solve(&seed, &target, k).unwrap();
            // the clock ended it: `Deadline` (a budget says nothing about reach)
            assert_eq!(r.status, Status::Deadline);
            assert!(!r.success);
            assert!(r.restarts > 0);
            for (v, l) in r.q.iter().zip(model.chain().limits()) {
                assert!(l.contains(*v), "q {v} outside [{}, {}]", l.lower, l.upper);
            }
            best = best.min(r.time.as_secs_f64());
        }
        assert!(best >= 0.005 * 0.99, "gave up early: {best} s");
        assert!(best <= 0.005 * 1.2, "over budget: {best} s");
    }
}
