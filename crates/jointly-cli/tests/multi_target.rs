//! Issue #17 "stack of tasks", CLI part: one goal per link task on the
//! command line (`solve --target link=…`, `track --trajectory link=…`), and
//! per-task errors in every output. Every error is recomputed here from the
//! forward kinematics of the joint values the CLI wrote.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod support;

use jointly::LoadOptions;
use jointly::core::{KinematicState, Model};
use support::{expect, floats, read_csv, scratch};

const BIMANUAL: &str = "harmony-bimanual";

fn model() -> Model {
    jointly::load(BIMANUAL, &LoadOptions::default())
        .unwrap()
        .model
}

/// The position of link task `k` at the joint values of every movable joint
/// (`state.joint_values()` order, what the CLI writes).
fn link_position(model: &Model, joints: &[f64], k: usize) -> [f64; 3] {
    let chain = model.chain();
    // The variables are the joints minus eliminated mimics; this model has
    // none, so q = joints.
    assert_eq!(chain.dof(), joints.len());
    let mut state: KinematicState = chain.state();
    chain.update(&mut state, joints).unwrap();
    let link = model.link_tasks()[k].link_id().unwrap();
    chain.link_frame(&state, link).translation.into()
}

fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    (0..3).map(|i| (a[i] - b[i]).powi(2)).sum::<f64>().sqrt()
}

/// The home position of each link task, from `fk --json`.
fn home_positions() -> Vec<[f64; 3]> {
    let v = expect(&["fk", BIMANUAL, "--json"], 0).json();
    v["tasks"]
        .as_array()
        .unwrap()
        .iter()
        .map(|t| {
            let p = floats(&t["position"]);
            [p[0], p[1], p[2]]
        })
        .collect()
}

fn target_arg(link: &str, p: [f64; 3]) -> String {
    format!("{link}={},{},{}", p[0], p[1], p[2])
}

#[test]
fn solve_takes_one_named_target_per_link_task_and_reports_each() {
    let home = home_positions();
    assert_eq!(home.len(), 2);
    let right = [home[0][0] + 0.03, home[0][1] + 0.02, home[0][2] - 0.03];
    let left = [home[1][0] - 0.02, home[1][1] + 0.01, home[1][2] + 0.02];
    // Given in the other order than the model's: matched by name.
    let v = expect(
        &[
            "solve",
            BIMANUAL,
            "--target",
            &target_arg("left_hand", left),
            "--target",
            &target_arg("right_hand", right),
            "--json",
        ],
        0,
    )
    .json();
    assert_eq!(v["status"], "converged");
    let q = floats(&v["q"]);
    let m = model();
    // Each hand at its own target, within the solver's tolerance (1e-5 m), and each
    // reported error the distance recomputed here.
    let tol = jointly::core::solver::Settings::default().task_tolerance;
    let reached = [
        dist(link_position(&m, &q, 0), right),
        dist(link_position(&m, &q, 1), left),
    ];
    let tasks = v["tasks"].as_array().unwrap();
    assert_eq!(tasks.len(), 2);
    assert_eq!(tasks[0]["link"], "right_hand");
    assert_eq!(tasks[1]["link"], "left_hand");
    for (t, d) in tasks.iter().zip(reached) {
        let reported = t["position_error"].as_f64().unwrap();
        assert!(d < tol, "{t}: {d}");
        assert!((reported - d).abs() < 1e-12, "{t}: {d}");
    }
}

#[test]
fn solve_names_the_missing_unknown_or_repeated_link_task() {
    let home = home_positions();
    let r = target_arg("right_hand", home[0]);
    let l = target_arg("left_hand", home[1]);
    let missing = expect(&["solve", BIMANUAL, "--target", &r], 2);
    assert!(
        missing.stderr.contains("left_hand") && missing.stderr.contains("no value"),
        "{}",
        missing.stderr
    );
    let unknown = expect(
        &[
            "solve",
            BIMANUAL,
            "--target",
            &r,
            "--target",
            "lefthand=0,0,0",
        ],
        2,
    );
    assert!(
        unknown.stderr.contains("'lefthand'") && unknown.stderr.contains("right_hand, left_hand"),
        "{}",
        unknown.stderr
    );
    let twice = expect(
        &[
            "solve", BIMANUAL, "--target", &r, "--target", &r, "--target", &l,
        ],
        2,
    );
    assert!(twice.stderr.contains("twice"), "{}", twice.stderr);
    let bare = expect(&["solve", BIMANUAL, "--target=0.3,0,0.5"], 2);
    assert!(bare.stderr.contains("2 link tasks"), "{}", bare.stderr);
    // A single-tip model takes a bare target or its own link's name.
    let one = expect(&["fk", "harmony", "--json"], 0).json();
    let p = floats(&one["position"]);
    let named = format!(
        "{}={},{},{}",
        one["tasks"][0]["link"].as_str().unwrap(),
        p[0],
        p[1],
        p[2]
    );
    expect(&["solve", "harmony", "--target", &named], 0);
}

#[test]
fn track_follows_one_trajectory_per_link_task_and_writes_per_task_metrics() {
    let dir = scratch("multi-track");
    let home = home_positions();
    // The left hand follows a CSV line; the right hand the built-in circle.
    let csv = dir.join("left.csv");
    let mut text = String::from("t,x,y,z\n");
    let n = 41;
    for k in 0..n {
        let s = k as f64 / (n - 1) as f64;
        let p = [home[1][0], home[1][1] + 0.04 * s, home[1][2] - 0.03 * s];
        text.push_str(&format!("{},{},{},{}\n", 0.05 * k as f64, p[0], p[1], p[2]));
    }
    std::fs::write(&csv, text).unwrap();
    let out = dir.join("out");
    let v = expect(
        &[
            "track",
            BIMANUAL,
            "--trajectory",
            "right_hand=circle",
            "--trajectory",
            &format!("left_hand={}", csv.display()),
            "--points",
            "41",
            "--duration",
            "2",
            "--size",
            "0.08",
            "--solver",
            "priority,qp",
            "--out",
            out.to_str().unwrap(),
            "--json",
        ],
        0,
    )
    .json();
    for run in v["runs"].as_array().unwrap() {
        let tasks = run["tasks"].as_object().unwrap();
        assert_eq!(tasks.len(), 2, "{run}");
        for (name, t) in tasks {
            assert!(t["e3d_mm"].as_f64().unwrap() < 1e-3, "{name}: {t}");
        }
    }
    // Recompute every point of every task from the joints written.
    let m = model();
    for (k, task) in ["right_hand", "left_hand"].iter().enumerate() {
        let (_, targets) = read_csv(&out.join(format!("target-{task}.csv")));
        assert_eq!(targets.len(), n);
        for solver in ["priority", "qp"] {
            let (head, rows) = read_csv(&out.join(format!("{solver}.csv")));
            assert_eq!(head.last().map(String::as_str), Some("status"));
            for (row, target) in rows.iter().zip(&targets) {
                assert_eq!(row.last().map(String::as_str), Some("converged"));
                let joints: Vec<f64> = row[1..row.len() - 1]
                    .iter()
                    .map(|c| c.parse().unwrap())
                    .collect();
                let t: Vec<f64> = target[1..4].iter().map(|c| c.parse().unwrap()).collect();
                let d = dist(link_position(&m, &joints, k), [t[0], t[1], t[2]]);
                assert!(d < 1e-6, "{solver} {task}: {d} m");
            }
        }
    }
    // `target.csv` is the first task's, for the viewer.
    assert_eq!(
        std::fs::read_to_string(out.join("target.csv")).unwrap(),
        std::fs::read_to_string(out.join("target-right_hand.csv")).unwrap()
    );
    // One trajectory for two tasks is a usage error naming them.
    let r = expect(
        &[
            "track",
            BIMANUAL,
            "--trajectory",
            "circle",
            "--out",
            dir.join("bad").to_str().unwrap(),
        ],
        2,
    );
    assert!(r.stderr.contains("right_hand, left_hand"), "{}", r.stderr);
}

#[test]
fn compare_on_a_two_tip_model_reports_each_link_task() {
    let dir = scratch("multi-compare");
    let out = dir.join("out");
    let r = expect(
        &[
            "compare",
            BIMANUAL,
            "--solver",
            "priority",
            "--points",
            "21",
            "--size",
            "0.08",
            "--out",
            out.to_str().unwrap(),
        ],
        0,
    );
    assert!(
        r.stdout
            .contains("E3D per link task (mm): Priority: left_hand"),
        "{}",
        r.stdout
    );
    let metrics =
        std::fs::read_to_string(out.join("circle-constant/frontal/metrics.json")).unwrap();
    let v: serde_json::Value = serde_json::from_str(&metrics).unwrap();
    assert_eq!(v["runs"][0]["tasks"].as_object().unwrap().len(), 2);
}
