//! `jointly bench`: the JSON shape, the text summary, --targets files with
//! 3 and 7 columns (answers checked by FK), and bad files (exit 1, one line
//! naming the file and the line).
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;
mod support;

use common::{floats, jointly, ok_json};
use jointly::urdf::load;
use support::Scratch;

/// A fresh directory of the test `tag`, removed when dropped.
fn tmp_dir(tag: &str) -> Scratch {
    Scratch::dir(&format!("jointly-bench-{}-{tag}", std::process::id()))
}

/// `text` written to `name` in `dir`, as a path.
fn tmp(dir: &Scratch, name: &str, text: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p.to_string_lossy().into_owned()
}

/// (w, x, y, z) of the rotation of a frame (Shepperd's method).
fn quaternion(r: &impl std::ops::Index<(usize, usize), Output = f64>) -> [f64; 4] {
    let m = |i: usize, j: usize| r[(i, j)];
    let tr = m(0, 0) + m(1, 1) + m(2, 2);
    if tr > 0.0 {
        let s = (tr + 1.0).sqrt() * 2.0;
        [
            0.25 * s,
            (m(2, 1) - m(1, 2)) / s,
            (m(0, 2) - m(2, 0)) / s,
            (m(1, 0) - m(0, 1)) / s,
        ]
    } else if m(0, 0) > m(1, 1) && m(0, 0) > m(2, 2) {
        let s = (1.0 + m(0, 0) - m(1, 1) - m(2, 2)).sqrt() * 2.0;
        [
            (m(2, 1) - m(1, 2)) / s,
            0.25 * s,
            (m(0, 1) + m(1, 0)) / s,
            (m(0, 2) + m(2, 0)) / s,
        ]
    } else if m(1, 1) > m(2, 2) {
        let s = (1.0 + m(1, 1) - m(0, 0) - m(2, 2)).sqrt() * 2.0;
        [
            (m(0, 2) - m(2, 0)) / s,
            (m(0, 1) + m(1, 0)) / s,
            0.25 * s,
            (m(1, 2) + m(2, 1)) / s,
        ]
    } else {
        let s = (1.0 + m(2, 2) - m(0, 0) - m(1, 1)).sqrt() * 2.0;
        [
            (m(1, 0) - m(0, 1)) / s,
            (m(0, 2) + m(2, 0)) / s,
            (m(1, 2) + m(2, 1)) / s,
            0.25 * s,
        ]
    }
}

#[test]
fn json_shape_of_random_targets() {
    // a 10 s budget: only success or the restart cap end a search, so the
    // answers cannot depend on timing (a loaded machine made this flaky)
    let v = ok_json(&[
        "bench",
        "iiwa14",
        "--n",
        "20",
        "--json",
        "--threads",
        "2",
        "--timeout-us",
        "10000000",
        "--allow-failures",
    ]);
    let obj = v.as_object().unwrap();
    let mut keys: Vec<&str> = obj.keys().map(String::as_str).collect();
    keys.sort_unstable();
    assert_eq!(
        keys,
        [
            "budget",
            "failed",
            "n",
            "over_budget",
            "solutions",
            "success_rate",
            "t_fkj_fastest_ns",
            "t_fkj_ns",
            "t_fkj_rounds",
            "time_fkj",
            "time_us"
        ]
    );
    assert_eq!(v["n"], 20);
    // 15 rounds before and 15 after the 20 solves (one more every 128)
    assert_eq!(v["t_fkj_rounds"], 30);
    let (median, fastest) = (
        v["t_fkj_ns"].as_f64().unwrap(),
        v["t_fkj_fastest_ns"].as_f64().unwrap(),
    );
    assert!(fastest > 0.0 && fastest <= median, "{fastest} {median}");
    let rate = v["success_rate"].as_f64().unwrap();
    assert!((0.9..=1.0).contains(&rate), "{rate}");
    let mut tk: Vec<&str> = v["time_us"]
        .as_object()
        .unwrap()
        .keys()
        .map(String::as_str)
        .collect();
    tk.sort_unstable();
    assert_eq!(tk, ["max", "mean", "p50", "p95", "p99"]);
    let t = &v["time_us"];
    let (p50, p95, p99) = (
        t["p50"].as_f64().unwrap(),
        t["p95"].as_f64().unwrap(),
        t["p99"].as_f64().unwrap(),
    );
    assert!(0.0 < p50 && p50 <= p95 && p95 <= p99);
    let sols = v["solutions"].as_array().unwrap();
    assert_eq!(sols.len(), 20);
    let ok = sols.iter().filter(|s| s["success"] == true).count();
    assert!((rate - ok as f64 / 20.0).abs() < 1e-12);
    assert_eq!(v["failed"].as_u64().unwrap() as usize, 20 - ok);
    for s in sols {
        let mut sk: Vec<&str> = s.as_object().unwrap().keys().map(String::as_str).collect();
        sk.sort_unstable();
        assert_eq!(
            sk,
            [
                "constraint_error",
                "iterations",
                "orientation_error",
                "position_error",
                "q",
                "restarts",
                "status",
                "success",
                "time_us"
            ]
        );
        assert_eq!(s["success"] == true, s["status"] == "converged", "{s}");
        assert_eq!(floats(&s["q"]).len(), 7);
        assert!(s["time_us"].as_f64().unwrap() > 0.0);
        assert!(s["iterations"].is_u64() && s["restarts"].is_u64());
    }
    // the answers do not depend on the thread count
    let one = ok_json(&[
        "bench",
        "iiwa14",
        "--n",
        "20",
        "--json",
        "--threads",
        "1",
        "--timeout-us",
        "10000000",
        "--allow-failures",
    ]);
    for (a, b) in sols.iter().zip(one["solutions"].as_array().unwrap()) {
        assert_eq!(floats(&a["q"]), floats(&b["q"]));
    }
}

#[test]
fn text_summary() {
    // an iteration budget: a loaded machine cannot cut a solve (exit 3)
    let o = jointly(&[
        "bench",
        "panda",
        "--n",
        "10",
        "--task",
        "position",
        "--budget-iterations",
        "5000",
    ]);
    assert_eq!(o.status.code(), Some(0));
    let s = String::from_utf8_lossy(&o.stdout);
    for needle in [
        "success:",
        "p50",
        "p95",
        "p99",
        "mean",
        "iterations:",
        "restarts:",
        "task: position",
    ] {
        assert!(s.contains(needle), "{needle} missing in {s}");
    }
}

#[test]
fn targets_file_with_3_and_7_columns() {
    let dir = tmp_dir("columns");
    let model = load("panda", &Default::default()).unwrap().model;
    let q1 = [0.3, -0.4, 0.2, -2.0, 0.1, 1.5, 0.5];
    let q2 = [-0.5, 0.2, -0.3, -1.5, 0.4, 2.0, -0.7];
    let f1 = model.chain().fk(&q1).unwrap();
    let f2 = model.chain().fk(&q2).unwrap();
    let quat = quaternion(&f2.rotation);
    let p1 = f1.translation;
    let p2 = f2.translation;
    // A position row needs a position task (`--task position`): a position
    // goal on the Panda's pose task is an error that says so.
    let text = format!(
        "# x,y,z[,qw,qx,qy,qz]\n{},{},{}\n\n{},{},{},{},{},{},{}\n",
        p1.x, p1.y, p1.z, p2.x, p2.y, p2.z, quat[0], quat[1], quat[2], quat[3]
    );
    let mixed = tmp(&dir, "targets.csv", &text);
    // each task refuses the rows that do not fit it, naming file and line
    let o = jointly(&["bench", "panda", "--targets", &mixed]);
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains(&format!("{mixed}:2: this row has no orientation")),
        "{err}"
    );
    assert!(err.contains("--task position"), "{err}");
    let o = jointly(&["bench", "panda", "--task", "position", "--targets", &mixed]);
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains(&format!("{mixed}:4: this row has an orientation")),
        "{err}"
    );
    let position = tmp(
        &dir,
        "position.csv",
        &format!("{},{},{}\n", p1.x, p1.y, p1.z),
    );
    let v = ok_json(&[
        "bench",
        "panda",
        "--task",
        "position",
        "--targets",
        &position,
        "--json",
        "--budget-iterations",
        "5000",
    ]);
    assert_eq!(v["n"], 1);
    let sols = v["solutions"].as_array().unwrap();
    assert_eq!(sols[0]["success"], true);
    let a = model.chain().fk(&floats(&sols[0]["q"])).unwrap();
    assert!((a.translation - p1).norm() < 1e-5);
    let pose = tmp(
        &dir,
        "pose.csv",
        &format!(
            "{},{},{},{},{},{},{}\n",
            p2.x, p2.y, p2.z, quat[0], quat[1], quat[2], quat[3]
        ),
    );
    let v = ok_json(&[
        "bench",
        "panda",
        "--targets",
        &pose,
        "--json",
        "--budget-iterations",
        "5000",
    ]);
    let sols = v["solutions"].as_array().unwrap();
    assert_eq!(sols[0]["success"], true);
    let b = model.chain().fk(&floats(&sols[0]["q"])).unwrap();
    assert!((b.translation - p2).norm() < 1e-5);
    let rel = f2.rotation * b.rotation.transpose();
    let angle = (0.5 * (rel.trace() - 1.0)).clamp(-1.0, 1.0).acos();
    assert!(angle < 1e-5, "orientation error {angle}");
}

#[test]
fn bad_targets_file_names_file_and_line() {
    let dir = tmp_dir("bad");
    for (name, text, needle) in [
        ("cols.csv", "0.3,0.0,0.5\n0.1,0.2\n", ":2:"),
        ("nan.csv", "# header\n0.3,0.0,0.5\n\n0.1,abc,0.3\n", ":4:"),
        ("quat.csv", "0.3,0.0,0.5,0,0,0,0\n", ":1:"),
    ] {
        let file = tmp(&dir, name, text);
        let o = jointly(&["bench", "panda", "--targets", &file]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{name}: {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{err}");
        assert!(err.contains(&format!("{file}{needle}")), "{name}: {err}");
        assert!(!err.contains("panicked"));
    }
    let o = jointly(&["bench", "panda", "--targets", "/nonexistent/t.csv"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("/nonexistent/t.csv"));
    let empty = tmp(&dir, "empty.csv", "# nothing\n");
    let o = jointly(&["bench", "panda", "--targets", &empty]);
    assert_eq!(o.status.code(), Some(1));
}

/// t_FKJ is timed during the solves too (one round every 128 solved targets,
/// besides 15 before and 15 after), and the unit is the median round.
#[test]
fn t_fkj_is_timed_before_during_and_after_the_solves() {
    let v = ok_json(&[
        "bench",
        "iiwa14",
        "--n",
        "300",
        "--json",
        "--threads",
        "1",
        "--budget-iterations",
        "5000",
    ]);
    assert_eq!(v["t_fkj_rounds"], 32);
    let median = v["t_fkj_ns"].as_f64().unwrap();
    let p50_us = v["time_us"]["p50"].as_f64().unwrap();
    let p50_fkj = v["time_fkj"]["p50"].as_f64().unwrap();
    assert!((p50_us * 1e3 / median - p50_fkj).abs() <= 1e-9 * p50_fkj.max(1.0));
}
