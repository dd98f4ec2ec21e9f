//! Global IK (`GlobalSolver`, `solve_batch`): every reported success is
//! checked by FK against its target, limits hold, the constraints of the
//! coupled models hold at the answer, batch equals sequential bit for bit,
//! and unreachable targets end `Deadline` within the time budget
//! (`Unreachable` only on the restart cap).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::sync::Arc;

use jointly::solver::{
    Budget, GlobalReport, GlobalSettings, GlobalSolver, Goal, PostureTable, Seeds, Settings,
    Status, Target, random_reachable_targets, solve_batch, solve_sequential,
};
use jointly::{LoadOptions, Model, TaskKind};

/// A shipped model with the given task kind (random targets follow the
/// model's task: pose goals for pose models).
fn shipped(name: &str, task: TaskKind) -> Arc<Model> {
    let options = LoadOptions {
        task: Some(task),
        ..Default::default()
    };
    Arc::new(jointly::load(name, &options).expect("shipped").model)
}

/// Global settings with a time budget per target (µs).
fn budget(us: u64) -> GlobalSettings {
    GlobalSettings {
        budget: Budget::Time(us),
        ..GlobalSettings::default()
    }
}

/// FK at the answer against the target, the limits and the constraints.
fn check_answer(model: &Model, target: &Target, r: &GlobalReport, tol: f64) {
    for (v, l) in r.q.iter().zip(model.chain().limits()) {
        assert!(
            l.contains(*v),
            "{}: q {v} outside [{}, {}]",
            model.name(),
            l.lower,
            l.upper
        );
    }
    if !r.success {
        return;
    }
    let f = model.chain().fk(&r.q).unwrap();
    let goal = target.first();
    let dp = (f.translation - goal.position).norm();
    assert!(
        dp < tol,
        "{}: position error {dp} at a reported success",
        model.name()
    );
    assert!((dp - r.position_error).abs() < 1e-12);
    if let Some(rt) = goal.orientation {
        let rel = rt * f.rotation.transpose();
        let angle = (0.5 * (rel.trace() - 1.0)).clamp(-1.0, 1.0).acos();
        assert!(
            angle < tol,
            "{}: orientation error {angle} at a reported success",
            model.name()
        );
    }
    let mut state = model.chain().state();
    model.chain().update(&mut state, &r.q).unwrap();
    let c = model.constraints().max_abs_residual(model.chain(), &state);
    assert!(
        c < 1e-9,
        "{}: constraint residual {c} at a reported success",
        model.name()
    );
}

fn success_rate(rs: &[GlobalReport]) -> f64 {
    rs.iter().filter(|r| r.success).count() as f64 / rs.len() as f64
}

#[test]
fn full_pose_on_panda_and_iiwa14_checked_by_fk() {
    for name in ["panda", "iiwa14"] {
        let model = shipped(name, TaskKind::Pose);
        let targets = random_reachable_targets(&model, 300, 7).unwrap();
        // generous budget: this test checks answers, not speed (tests run in parallel)
        let rs = solve_batch(
            &model,
            &targets,
            Seeds::MidRange,
            budget(50_000),
            Settings::default(),
            &|| {},
        )
        .unwrap();
        for (t, r) in targets.iter().zip(&rs) {
            check_answer(&model, t, r, 1e-5);
        }
        let rate = success_rate(&rs);
        assert!(rate >= 0.99, "{name}: success rate {rate}");
    }
}

#[test]
fn position_only_targets() {
    let model = shipped("panda", TaskKind::Position);
    let targets = random_reachable_targets(&model, 100, 3).unwrap();
    assert!(targets.iter().all(|t| t.first().orientation.is_none()));
    let rs = solve_sequential(
        &model,
        &targets,
        Seeds::Home,
        budget(50_000),
        Settings::default(),
        &|| {},
    )
    .unwrap();
    for (t, r) in targets.iter().zip(&rs) {
        check_answer(&model, t, r, 1e-5);
        assert_eq!(r.orientation_error, 0.0);
    }
    assert!(success_rate(&rs) >= 0.99);
}

#[test]
fn coupled_models_keep_their_constraints() {
    for name in ["dobot-magician", "harmony"] {
        let model = shipped(name, TaskKind::Position);
        assert!(!model.constraints().is_empty(), "{name} has constraints");
        let targets = random_reachable_targets(&model, 100, 11).unwrap();
        let rs = solve_batch(
            &model,
            &targets,
            Seeds::MidRange,
            budget(50_000),
            Settings::default(),
            &|| {},
        )
        .unwrap();
        for (t, r) in targets.iter().zip(&rs) {
            check_answer(&model, t, r, 1e-5);
            if r.success {
                assert!(
                    r.constraint_error < 1e-9,
                    "{name}: |c| = {}",
                    r.constraint_error
                );
            }
        }
        let rate = success_rate(&rs);
        assert!(rate >= 0.95, "{name}: success rate {rate}");
    }
}

#[test]
fn batch_equals_sequential_bit_for_bit() {
    let model = shipped("panda", TaskKind::Pose);
    let mut targets = random_reachable_targets(&model, 200, 5).unwrap();
    // a few unreachable ones (position rows only): they end on the restart
    // cap, not the clock
    for k in 0..3 {
        let goal = Goal::pose([3.0, 0.0, f64::from(k as u8)], [1.0, 0.0, 0.0, 0.0])
            .with_mask([true, true, true, false, false, false]);
        targets.insert(k * 50, Target::single(goal));
    }
    // no clock in the stopping rule: only the restart cap ends a search
    let global = GlobalSettings {
        max_restarts: 20,
        rng_seed: 99,
        ..budget(u64::MAX)
    };
    let settings = Settings::default();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    let par = pool.install(|| {
        solve_batch(&model, &targets, Seeds::MidRange, global, settings, &|| {}).unwrap()
    });
    let seq =
        solve_sequential(&model, &targets, Seeds::MidRange, global, settings, &|| {}).unwrap();
    assert_eq!(par.len(), seq.len());
    for (i, (a, b)) in par.iter().zip(&seq).enumerate() {
        let qa: Vec<u64> = a.q.iter().map(|v| v.to_bits()).collect();
        let qb: Vec<u64> = b.q.iter().map(|v| v.to_bits()).collect();
        assert_eq!(qa, qb, "target {i}: q differs");
        assert_eq!(a.status, b.status, "target {i}");
        assert_eq!(a.iterations, b.iterations, "target {i}");
        assert_eq!(a.restarts, b.restarts, "target {i}");
        assert_eq!(a.position_error.to_bits(), b.position_error.to_bits());
        assert_eq!(a.orientation_error.to_bits(), b.orientation_error.to_bits());
    }
    assert_eq!(par[0].status, Status::Unreachable);
    assert_eq!(par[0].restarts, 20);
    // another RNG seed gives other restarts on the unreachable targets
    // (random restarts only: the posture table's seeds, tried first, do
    // not depend on the RNG seed)
    let random_only = |rng_seed| {
        solve_sequential(
            &model,
            &targets[..1],
            Seeds::MidRange,
            GlobalSettings {
                rng_seed,
                table_size: 0,
                ..global
            },
            settings,
            &|| {},
        )
        .unwrap()
    };
    assert_ne!(random_only(99)[0].q, random_only(100)[0].q);
}

#[test]
fn same_rng_seed_same_answer() {
    let model = shipped("panda", TaskKind::Pose);
    let targets = random_reachable_targets(&model, 20, 8).unwrap();
    let g = GlobalSettings {
        max_restarts: 50,
        ..budget(u64::MAX)
    };
    let s = Settings::default();
    let a = solve_sequential(&model, &targets, Seeds::Home, g, s, &|| {}).unwrap();
    let b = solve_sequential(&model, &targets, Seeds::Home, g, s, &|| {}).unwrap();
    assert_eq!(
        a.iter().map(|r| r.q.clone()).collect::<Vec<_>>(),
        b.iter().map(|r| r.q.clone()).collect::<Vec<_>>()
    );
}

#[test]
fn bad_seeds_are_errors() {
    let model = shipped("panda", TaskKind::Pose);
    let targets = random_reachable_targets(&model, 2, 1).unwrap();
    let short = vec![0.0; 3];
    let (g, s) = (GlobalSettings::default(), Settings::default());
    assert!(solve_batch(&model, &targets, Seeds::Same(&short), g, s, &|| {}).is_err());
    let one = vec![model.home().to_vec()];
    assert!(solve_batch(&model, &targets, Seeds::PerTarget(&one), g, s, &|| {}).is_err());
}

/// Regression (2026-12-14): `IkSolver` cloned the model's `Arc` on every
/// iteration, so two threads solving with the same model kept writing its
/// shared reference count (the cache line that also holds the start of the
/// model): each thread ran ~60% slower and a 2-thread batch gave 1.5x, not
/// 2x. No solver may clone the `Arc` while it solves. A watcher thread reads
/// the count throughout; a clone held across a step or a solve shows up as
/// a higher count (this cannot fail spuriously: without clones the count
/// never changes; a clone per iteration is held for most of the run, so
/// sampling finds it).
#[test]
fn two_threads_do_not_share_a_written_cache_line() {
    use jointly::solver::{Method, MethodSettings, Solver};
    use std::sync::atomic::{AtomicBool, Ordering};
    let model = shipped("harmony", TaskKind::Position);
    let mut diff: Vec<Box<dyn Solver>> = Method::ALL
        .into_iter()
        .map(|m| {
            m.build(
                Arc::clone(&model),
                &MethodSettings::default(),
                Settings::default(),
            )
            .unwrap()
        })
        .collect();
    let mut qp = jointly::qp::qp_solver(
        Arc::clone(&model),
        jointly::qp::QpSettings::default(),
        Settings::default(),
    )
    .unwrap();
    let mut global = GlobalSolver::new(
        Arc::clone(&model),
        GlobalSettings::default(),
        Settings::default(),
    )
    .unwrap();
    let stop = Arc::new(AtomicBool::new(false));
    let watcher = {
        let (model, stop) = (Arc::clone(&model), Arc::clone(&stop));
        std::thread::spawn(move || {
            let mut seen = Arc::strong_count(&model);
            // sample every ~20 µs rather than spin: a spinning watcher took
            // a core from the wall-clock budget test running beside it
            while !stop.load(Ordering::Relaxed) {
                seen = seen.max(Arc::strong_count(&model));
                std::thread::sleep(std::time::Duration::from_micros(20));
            }
            seen
        })
    };
    // the watcher holds one handle; the main thread's `model` one more
    let expected = Arc::strong_count(&model);
    let targets = random_reachable_targets(&model, 200, 3).unwrap();
    let mut report = jointly::solver::Report::for_model(&model);
    let mut global_report = GlobalReport::default();
    for t in &targets {
        for s in diff.iter_mut() {
            let mut q = model.home().to_vec();
            s.solve_into(&mut q, t, &mut report).unwrap();
            s.step(&mut q, t).unwrap();
        }
        let mut q = model.home().to_vec();
        qp.solve_into(&mut q, t, &mut report).unwrap();
        global
            .solve_into(model.home(), t, 1, &mut global_report)
            .unwrap();
    }
    stop.store(true, Ordering::Relaxed);
    let seen = watcher.join().unwrap();
    assert_eq!(
        seen, expected,
        "a solver cloned the model's Arc while solving"
    );
}

/// On a loaded machine a solve preempted for longer than its time budget
/// before its first iteration ended `Deadline` after 0 iterations on easy
/// targets (`jointly bench panda --n 200` exited 3 in 3 of 10 runs). The
/// budget no longer cuts the first attempt (at most `attempt_iterations`
/// iterations): with a budget of 1 µs, every target the first attempt from
/// the table's nearest posture solves is solved, the same ones whatever the
/// load, and the others end `Deadline` after that attempt.
#[test]
fn regression_a_preempted_solve_ended_deadline_after_0_iterations() {
    let model = Arc::new(
        jointly::load("panda", &LoadOptions::default())
            .expect("shipped")
            .model,
    );
    let targets = jointly::solver::random_reachable_targets(&model, 200, 3).unwrap();
    let settings = GlobalSettings {
        budget: jointly::solver::Budget::Time(1),
        ..GlobalSettings::default()
    };
    let mut solver = GlobalSolver::new(Arc::clone(&model), settings, Settings::default()).unwrap();
    let seed = jointly::solver::mid_range(&model);
    let mut solved = Vec::new();
    for (k, t) in targets.iter().enumerate() {
        let r = solver.solve(&seed, t, k as u64).unwrap();
        assert!(r.iterations > 0, "target {k}: no iteration");
        if r.success {
            solved.push(k);
        } else {
            assert_eq!(r.status, Status::Deadline, "target {k}");
            assert_eq!(
                r.restarts, 1,
                "target {k}: the budget stops after the first attempt"
            );
        }
    }
    assert!(solved.len() >= 120, "{} of 200 solved", solved.len());
    // the same targets again: the same ones solved (no clock in the first attempt)
    let again: Vec<usize> = targets
        .iter()
        .enumerate()
        .filter(|(k, t)| solver.solve(&seed, t, *k as u64).unwrap().success)
        .map(|(k, _)| k)
        .collect();
    assert_eq!(again, solved);
}

/// The posture table was cached only while a solver held it, so every
/// `solve_batch` / `solve_sequential` call (and the Python
/// `Model.solve_batch`) built its own: 40-80 ms of a 10-target Panda batch
/// that solves in 0.2 ms. Now one table lives as long as its model.
#[test]
fn regression_solve_batch_rebuilt_the_posture_table_on_every_call() {
    let model = shipped("panda", TaskKind::Pose);
    let targets = random_reachable_targets(&model, 3, 5).unwrap();
    let (g, s) = (GlobalSettings::default(), Settings::default());
    let first = GlobalSolver::new(Arc::clone(&model), g, s).unwrap();
    let built = Arc::downgrade(first.table().expect("a table"));
    drop(first);
    solve_sequential(&model, &targets, Seeds::MidRange, g, s, &|| {}).unwrap();
    solve_batch(&model, &targets, Seeds::MidRange, g, s, &|| {}).unwrap();
    // Every solver is gone and the first table is still alive (cached) ...
    let cached = built
        .upgrade()
        .expect("the table was freed with its last solver");
    // ... and it is the one a new solver gets, not a new build.
    let solver = GlobalSolver::new(Arc::clone(&model), g, s).unwrap();
    let table = solver.table().expect("a table");
    assert!(Arc::ptr_eq(table, &cached));
    drop(cached);
    assert_eq!(Arc::strong_count(table), 2, "this solver's and the cache's");
    // A table with `table_size` 0 is none at all.
    let none = GlobalSettings {
        table_size: 0,
        ..GlobalSettings::default()
    };
    assert!(
        GlobalSolver::new(Arc::clone(&model), none, s)
            .unwrap()
            .table()
            .is_none()
    );
    // Dropping the model frees its table.
    let weak = Arc::downgrade(table);
    drop((solver, model));
    PostureTable::release_unused();
    assert!(weak.upgrade().is_none(), "the table outlived its model");
}

/// Before the global solver restored the couplings after each step (as the
/// tracking solvers do), a coupled solve spent its last iterations on the SHR
/// polynomial's second-order residual: Harmony's random reachable targets took
/// 3.3 iterations on average, now 2.3 (`jointly bench harmony --n 3000`).
#[test]
fn regression_coupled_global_solves_spent_iterations_on_the_shr_residual() {
    let model = shipped("harmony", TaskKind::Position);
    let targets = random_reachable_targets(&model, 500, 3).unwrap();
    let global = GlobalSettings {
        budget: Budget::Iterations(5000),
        ..GlobalSettings::default()
    };
    let rs = solve_sequential(
        &model,
        &targets,
        Seeds::MidRange,
        global,
        Settings::default(),
        &|| {},
    )
    .unwrap();
    for (t, r) in targets.iter().zip(&rs) {
        check_answer(&model, t, r, 1e-5);
        assert!(r.success && r.constraint_error < 1e-10, "{r:?}");
    }
    let mean = rs.iter().map(|r| r.iterations as f64).sum::<f64>() / rs.len() as f64;
    println!("harmony: {:.2} iterations a target", mean);
    assert!(mean < 2.8, "{mean} iterations a target");
}
