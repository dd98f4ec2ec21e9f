//! The exact path allocates nothing: once a QP solver is built and has run once, a
//! `solve_into` or `step` whose steps are all closed-form (no bound active; chord steps
//! included) or settled by
//! the active-set method makes no heap allocation, on Harmony's circles, on a 100-joint
//! mimic chain, and on the mimic chains' bounded steps. Steps that reach Clarabel are
//! measured and printed (`--nocapture`): Clarabel allocates inside.
#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]

use std::sync::Arc;

use jointly_core::solver::{Report, Settings, Solver, Target};
use jointly_eval::experiment::{Experiment, ExperimentSpec, trajectory};
use jointly_eval::runner::time_step;
use jointly_eval::trajectory::Plane;
use jointly_qp::{QpKind, QpSettings, qp_solver_of};

mod common;
#[path = "../../jointly-core/tests/common/counting_alloc.rs"]
mod counting_alloc;

#[global_allocator]
static GLOBAL: counting_alloc::Counting = counting_alloc::Counting;

#[test]
fn tracking_harmony_on_the_exact_path_allocates_nothing() {
    let model = Arc::new(
        jointly_urdf::load("harmony", &Default::default())
            .unwrap()
            .model,
    );
    let spec = ExperimentSpec::default();
    for kind in QpKind::ALL {
        // Chord steps (the second step of a point, from the first one's factor) are among
        // the steps measured.
        let mut chords = 0;
        // (the square's corners take two steps: chord steps)
        for (experiment, plane) in [
            (Experiment::CircleConstant, Plane::Frontal),
            (Experiment::CircleConstant, Plane::Sagittal),
            (Experiment::SquareConstant, Plane::Frontal),
        ] {
            let traj = trajectory(&model, experiment, plane, &spec).unwrap();
            let settings = Settings::default().with_dt(time_step(&traj));
            let mut s =
                qp_solver_of(kind, Arc::clone(&model), QpSettings::default(), settings).unwrap();
            let mut q = model.home().to_vec();
            let mut report = Report::for_model(&model);
            let targets: Vec<Target> = traj
                .positions
                .iter()
                .map(|p| Target::position(*p))
                .collect();
            // One pass to build everything (Clarabel included where a bound is active).
            for t in &targets {
                s.solve_into(&mut q, t, &mut report).unwrap();
            }
            q.copy_from_slice(model.home());
            let (mut exact_points, mut exact_allocs, mut bounded_points, mut bounded_allocs) =
                (0, 0, 0, 0);
            for t in &targets {
                let before_paths = s.rule().paths();
                let a = counting_alloc::allocations();
                s.solve_into(&mut q, t, &mut report).unwrap();
                let used = counting_alloc::allocations() - a;
                let after = s.rule().paths();
                chords += after.chord - before_paths.chord;
                if after.polished == before_paths.polished
                    && after.interior == before_paths.interior
                {
                    exact_points += 1;
                    exact_allocs += used;
                } else {
                    bounded_points += 1;
                    bounded_allocs += used;
                }
            }
            println!(
                "{kind} {} {plane:?}: {exact_points} closed-form points, {exact_allocs} allocations; \
                 {bounded_points} points through Clarabel, {:.1} allocations each",
                experiment.as_str(),
                bounded_allocs as f64 / bounded_points.max(1) as f64
            );
            assert!(exact_points > 150, "{kind} {plane:?}: {exact_points}");
            assert_eq!(exact_allocs, 0, "{kind} {plane:?}");
        }
        println!("{kind}: {chords} chord steps among them");
        assert!(chords > 20, "{kind}: {chords} chord steps");
    }
}

#[test]
fn a_step_of_the_100_joint_mimic_chain_allocates_nothing() {
    let model = common::chains::mimic_chain(100);
    let target = Target::position(common::chains::target_near_home(&model, 0.002));
    for kind in QpKind::ALL {
        let mut s = qp_solver_of(
            kind,
            Arc::clone(&model),
            QpSettings::default(),
            Settings::default(),
        )
        .unwrap();
        let mut q = model.home().to_vec();
        s.step(&mut q, &target).unwrap();
        let steps = 20;
        let a = counting_alloc::allocations();
        for _ in 0..steps {
            q.copy_from_slice(model.home());
            s.step(&mut q, &target).unwrap();
        }
        let used = counting_alloc::allocations() - a;
        assert_eq!(s.rule().paths().polished + s.rule().paths().interior, 0);
        assert_eq!(used, 0, "{kind}: {used} allocations in {steps} steps");
        let mut report = Report::for_model(&model);
        q.copy_from_slice(model.home());
        s.solve_into(&mut q, &target, &mut report).unwrap();
        q.copy_from_slice(model.home());
        let a = counting_alloc::allocations();
        s.solve_into(&mut q, &target, &mut report).unwrap();
        let used = counting_alloc::allocations() - a;
        println!(
            "{kind}: solve_into {} in {} iterations, {used} allocations, paths {:?}",
            report.status,
            report.iterations,
            s.rule().paths()
        );
        assert!(report.status.is_converged(), "{kind}: {}", report.status);
        assert_eq!(used, 0, "{kind}: solve_into");
    }
}

#[test]
fn a_bounded_step_of_the_mimic_chains_allocates_nothing_in_the_active_set() {
    for n in [48, 200] {
        let model = common::chains::mimic_chain(n);
        let far = Target::position(common::chains::target_near_home(&model, 0.05));
        let settings = Settings::default().with_max_step(0.01);
        let mut s = qp_solver_of(
            QpKind::Qp,
            Arc::clone(&model),
            QpSettings::default(),
            settings,
        )
        .unwrap();
        let mut q = model.home().to_vec();
        s.step(&mut q, &far).unwrap();
        let steps = 10;
        let a = counting_alloc::allocations();
        for _ in 0..steps {
            q.copy_from_slice(model.home());
            s.step(&mut q, &far).unwrap();
        }
        let used = counting_alloc::allocations() - a;
        let paths = s.rule().paths();
        assert_eq!(paths.active_set, steps as u64 + 1, "{n} joints: {paths:?}");
        assert_eq!(used, 0, "{n} joints: {used} allocations in {steps} steps");
    }
}
