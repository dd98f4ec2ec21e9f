//! The posture table of global IK's restarts (`PostureTable`): its postures
//! hold the couplings (Harmony's mirror and nonlinear SHR polynomial, the
//! human arm's linear ones) within the limits, their keys are their FK
//! poses, the k-d tree's nearest neighbours are within the documented slack
//! of a brute-force search (each quaternion up to sign), and
//! `PostureTable::shared` builds one table per model while it is held.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::sync::Arc;

use jointly::solver::{Neighbours, PostureTable, Target, random_reachable_targets};
use jointly::{LoadOptions, Model, TaskKind};

fn shipped(name: &str) -> Arc<Model> {
    let options = LoadOptions {
        task: Some(TaskKind::Pose),
        ..Default::default()
    };
    Arc::new(jointly::load(name, &options).expect("shipped").model)
}

/// Squared weighted distance of two keys with each quaternion block (the
/// last 4 of 7 entries of a pose key) up to sign.
fn brute(a: &[f64], b: &[f64]) -> f64 {
    let pos: f64 = (0..3).map(|i| (a[i] - b[i]).powi(2)).sum();
    let plus: f64 = (3..7).map(|i| (a[i] - b[i]).powi(2)).sum();
    let minus: f64 = (3..7).map(|i| (a[i] + b[i]).powi(2)).sum();
    pos + plus.min(minus)
}

#[test]
fn postures_hold_the_couplings_within_the_limits_and_keys_are_their_poses() {
    for name in ["harmony", "human-arm", "panda"] {
        let model = shipped(name);
        let table = PostureTable::build(&model, 2000, 9);
        assert_eq!(table.len(), 2000, "{name}");
        assert_eq!(table.key_dim(), 7);
        let chain = model.chain();
        let mut state = chain.state();
        let mut key = vec![0.0; 7];
        for i in 0..table.len() {
            let q = table.posture(i);
            for (v, l) in q.iter().zip(chain.limits()) {
                assert!(
                    l.contains(*v),
                    "{name}: {v} outside [{}, {}]",
                    l.lower,
                    l.upper
                );
            }
            chain.update(&mut state, q).unwrap();
            let c = model.constraints().max_abs_residual(chain, &state);
            assert!(c < 1e-10, "{name}: posture {i} has |c| = {c}");
            table.posture_key(&model, &state, &mut key);
            assert_eq!(key.as_slice(), table.key(i), "{name}: key of posture {i}");
        }
    }
}

#[test]
fn nearest_neighbours_are_within_the_slack_of_brute_force() {
    let model = shipped("harmony");
    let table = PostureTable::build(&model, 4000, 2);
    let targets = random_reachable_targets(&model, 200, 4).unwrap();
    let mut found = Neighbours::new(8, table.key_dim());
    for (t, target) in targets.iter().enumerate() {
        table.set_target(&model, target, &mut found);
        table.nearest(&mut found);
        assert_eq!(found.len(), 8);
        // the query key, recovered as the distance to itself is 0
        let mut all: Vec<f64> = (0..table.len())
            .map(|i| table.distance2(table.key(i), &found))
            .collect();
        all.sort_by(f64::total_cmp);
        for k in 1..found.len() {
            assert!(found.distance2(k - 1) <= found.distance2(k), "sorted");
        }
        // approximate search with ε = 1: within (1 + ε)² of the true k-th
        for (k, best) in all.iter().enumerate().take(found.len()) {
            assert!(
                found.distance2(k) <= 4.0 * best + 1e-15,
                "target {t}, neighbour {k}: {} vs brute force {best}",
                found.distance2(k),
            );
        }
        // the reported distances are those of the reported postures
        for k in 0..found.len() {
            let q = table.neighbour(&found, k).unwrap();
            let i = (0..table.len()).find(|&i| table.posture(i) == q).unwrap();
            let d = table.distance2(table.key(i), &found);
            assert!((d - found.distance2(k)).abs() < 1e-12);
        }
    }
    // brute() agrees with the table's metric on a pose key
    let a = table.key(0).to_vec();
    let b = table.key(1).to_vec();
    let target = Target::frame(&{
        let mut state = model.chain().state();
        model.chain().update(&mut state, table.posture(1)).unwrap();
        *state.tip()
    });
    table.set_target(&model, &target, &mut found);
    assert!((table.distance2(&a, &found) - brute(&a, &b)).abs() < 1e-9);
}

#[test]
fn a_target_at_a_table_posture_finds_it_at_distance_zero() {
    let model = shipped("panda");
    let table = PostureTable::build(&model, 3000, 1);
    let mut found = Neighbours::new(1, table.key_dim());
    let mut state = model.chain().state();
    for i in (0..table.len()).step_by(97) {
        model.chain().update(&mut state, table.posture(i)).unwrap();
        let target = Target::frame(state.tip());
        table.set_target(&model, &target, &mut found);
        table.nearest(&mut found);
        assert!(
            found.distance2(0) < 1e-20,
            "posture {i}: {}",
            found.distance2(0)
        );
    }
}

#[test]
fn shared_tables_are_built_once_per_model_while_held() {
    let model = shipped("human-arm");
    let a = PostureTable::shared(&model, 500, 3);
    let b = PostureTable::shared(&model, 500, 3);
    assert!(Arc::ptr_eq(&a, &b));
    let other = PostureTable::shared(&model, 501, 3);
    assert!(!Arc::ptr_eq(&a, &other));
    let twin = shipped("human-arm");
    let c = PostureTable::shared(&twin, 500, 3);
    assert!(!Arc::ptr_eq(&a, &c), "another model, another table");
    assert_eq!(a.posture(0), c.posture(0), "same model file, same draws");
}

#[test]
fn a_leaf_budget_scans_fewer_cells_but_reports_exact_sorted_distances() {
    let model = shipped("panda");
    let table = PostureTable::build(&model, 4000, 5);
    let targets = random_reachable_targets(&model, 200, 6).unwrap();
    let mut full = Neighbours::new(4, table.key_dim());
    let mut budget = Neighbours::new(4, table.key_dim()).with_leaf_budget(1);
    let mut coarser = 0;
    for target in &targets {
        table.set_target(&model, target, &mut full);
        table.nearest(&mut full);
        table.set_target(&model, target, &mut budget);
        table.nearest(&mut budget);
        assert!(!budget.is_empty());
        for k in 0..budget.len() {
            if k > 0 {
                assert!(budget.distance2(k - 1) <= budget.distance2(k), "sorted");
            }
            let q = table.neighbour(&budget, k).unwrap();
            let i = (0..table.len()).find(|&i| table.posture(i) == q).unwrap();
            let d = table.distance2(table.key(i), &budget);
            assert!((d - budget.distance2(k)).abs() < 1e-12, "exact distance");
        }
        // one leaf is a subset of what the full search may scan: never
        // nearer than the full search's slack allows, often farther
        assert!(budget.distance2(0) * 4.0 + 1e-15 >= full.distance2(0));
        if budget.distance2(0) > full.distance2(0) {
            coarser += 1;
        }
    }
    assert!(coarser > 0, "a one-leaf budget never changed the answer");
    // a target at a table posture is in the query's own leaf
    let mut state = model.chain().state();
    for i in (0..table.len()).step_by(101) {
        model.chain().update(&mut state, table.posture(i)).unwrap();
        table.set_target(&model, &Target::frame(state.tip()), &mut budget);
        table.nearest(&mut budget);
        assert!(budget.distance2(0) < 1e-20, "posture {i}");
    }
}

/// Squared weighted distance of two keys whose quaternion blocks start at
/// `blocks` (4 entries each), each block up to sign.
fn brute_blocks(a: &[f64], b: &[f64], blocks: &[usize]) -> f64 {
    let mut s = 0.0;
    let mut i = 0;
    while i < a.len() {
        if blocks.contains(&i) {
            let plus: f64 = (i..i + 4).map(|j| (a[j] - b[j]).powi(2)).sum();
            let minus: f64 = (i..i + 4).map(|j| (a[j] + b[j]).powi(2)).sum();
            s += plus.min(minus);
            i += 4;
        } else {
            s += (a[i] - b[i]).powi(2);
            i += 1;
        }
    }
    s
}

/// Checks the k-d search against brute force over every posture: within
/// the ε = 1 slack, sorted, exact reported distances up to sign, no
/// posture twice (a posture is in the tree once per sign combination of
/// its quaternions near w = 0).
fn check_against_brute_force(model: &Arc<Model>, table: &PostureTable, k: usize) {
    let targets = random_reachable_targets(model, 150, 11).unwrap();
    let mut found = Neighbours::new(k, table.key_dim());
    let mut key = vec![0.0; table.key_dim()];
    let mut state = model.chain().state();
    for (t, target) in targets.iter().enumerate() {
        table.set_target(model, target, &mut found);
        table.nearest(&mut found);
        assert_eq!(found.len(), k, "target {t}");
        let mut all: Vec<(f64, usize)> = (0..table.len())
            .map(|i| (table.distance2(table.key(i), &found), i))
            .collect();
        all.sort_by(|a, b| a.0.total_cmp(&b.0));
        for (j, (best, _)) in all.iter().enumerate().take(k) {
            assert!(
                found.distance2(j) <= 4.0 * best + 1e-15,
                "target {t}, neighbour {j}: {} vs brute force {best}",
                found.distance2(j)
            );
        }
        let mut seen = Vec::new();
        for j in 0..k {
            if j > 0 {
                assert!(found.distance2(j - 1) <= found.distance2(j), "sorted");
            }
            let q = table.neighbour(&found, j).unwrap();
            let i = (0..table.len()).find(|&i| table.posture(i) == q).unwrap();
            assert!(!seen.contains(&i), "target {t}: posture {i} twice");
            seen.push(i);
            // the reported distance is the distance up to sign, recomputed
            // independently from the posture's FK
            model.chain().update(&mut state, q).unwrap();
            table.posture_key(model, &state, &mut key);
            let d = table.distance2(&key, &found);
            assert!(
                (d - found.distance2(j)).abs() < 1e-9,
                "target {t}: {d} vs {}",
                found.distance2(j)
            );
        }
    }
}

#[test]
fn two_pose_tasks_and_a_position_task_search_within_the_slack_each_posture_once() {
    // (the sign copies and the second search are per quaternion block: a key
    // with two blocks and a key with none)
    let panda = shipped("panda");
    let chain0 = panda.chain().clone();
    // two pose tasks: two quaternion blocks (keys of 14: 3 + 4 + 3 + 4)
    let two = Arc::new(
        Model::builder(chain0.clone())
            .task(jointly::Task::pose("panda_link5"))
            .task(jointly::Task::pose("panda_hand_tcp"))
            .build()
            .unwrap(),
    );
    let table = PostureTable::build(&two, 3000, 7);
    assert_eq!(table.key_dim(), 14);
    check_against_brute_force(&two, &table, 8);
    check_against_brute_force(&two, &table, 1);
    // the table's metric is brute_blocks (both blocks up to sign): a target
    // at posture i's FK has posture i's key as its query key
    let mut found = Neighbours::new(1, 14);
    let mut state = two.chain().state();
    let chain = two.chain();
    for i in (0..table.len()).step_by(97) {
        chain.update(&mut state, table.posture(i)).unwrap();
        let goals: Vec<jointly::solver::Goal> = ["panda_link5", "panda_hand_tcp"]
            .iter()
            .map(|l| {
                jointly::solver::Goal::frame(&chain.link_frame(&state, chain.link_id(l).unwrap()))
            })
            .collect();
        table.set_target(&two, &Target::from_goals(goals).unwrap(), &mut found);
        for j in (0..table.len()).step_by(31) {
            let (a, b) = (table.key(j), table.key(i));
            let d = table.distance2(a, &found);
            assert!((d - brute_blocks(a, b, &[3, 10])).abs() < 1e-9, "{i} {j}");
        }
        table.nearest(&mut found);
        assert!(
            found.distance2(0) < 1e-20,
            "posture {i}: {}",
            found.distance2(0)
        );
    }
    // a position task: no quaternion, no copies
    let position = Arc::new(
        Model::builder(chain0)
            .task(jointly::Task::position("panda_hand_tcp"))
            .build()
            .unwrap(),
    );
    let table = PostureTable::build(&position, 3000, 8);
    assert_eq!(table.key_dim(), 3);
    check_against_brute_force(&position, &table, 8);
}

#[test]
fn restart_neighbours_are_distinct_postures() {
    // UR5-like single pose task: many postures near w = 0 are in the tree
    // twice; the 16 restart seeds must still be 16 postures
    let model = shipped("panda");
    let table = PostureTable::build(&model, 4000, 12);
    let targets = random_reachable_targets(&model, 300, 13).unwrap();
    let mut more = Neighbours::new(16, table.key_dim()).with_leaf_budget(4);
    for (t, target) in targets.iter().enumerate() {
        table.set_target(&model, target, &mut more);
        table.nearest(&mut more);
        let mut seen: Vec<&[f64]> = Vec::new();
        for j in 0..more.len() {
            let q = table.neighbour(&more, j).unwrap();
            assert!(
                !seen.contains(&q),
                "target {t}: a posture twice among the restart seeds"
            );
            seen.push(q);
        }
    }
}
