//! `jointly solve`, `track`, `compare` and `reproduce` through the binary.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;
mod support;

use std::time::Instant;

use common::{jointly, ok_json};
use support::Scratch;

/// A path of this test (not created: `--out` creates it), removed when
/// dropped.
fn tmp(name: &str) -> Scratch {
    Scratch::new(&format!("jointly-cli-{}-{name}", std::process::id()))
}

#[test]
fn solve_json_has_the_documented_keys_and_holds_the_constraints() {
    let v = ok_json(&[
        "solve",
        "harmony",
        "--target=0.45,-0.25,1.10",
        "--solver",
        "qp",
        "--json",
    ]);
    for key in [
        "status",
        "q",
        "joints",
        "iterations",
        "task_error",
        "constraint_errors",
        "time_us",
    ] {
        assert!(v.get(key).is_some(), "missing {key}: {v}");
    }
    assert_eq!(v["status"], "converged");
    assert_eq!(v["q"].as_array().unwrap().len(), 8);
    assert_eq!(v["joints"][0], "right_scapular_elevation");
    assert!(v["task_error"].as_f64().unwrap() < 1e-5);
    for (_, c) in v["constraint_errors"].as_object().unwrap() {
        assert!(c.as_f64().unwrap().abs() < 1e-9);
    }
    // every solver by name, negative numbers in both syntaxes, a pose target
    for s in ["jik", "pg", "cpg", "priority", "qp"] {
        let v = ok_json(&[
            "solve",
            "harmony",
            "--target",
            "0.45,-0.25,1.10",
            "--solver",
            s,
            "--json",
        ]);
        assert!(
            v["q"]
                .as_array()
                .unwrap()
                .iter()
                .all(|x| x.as_f64().unwrap().is_finite()),
            "{s}"
        );
    }
    let v = ok_json(&["solve", "panda", "--target=0.4,-0.1,0.5,0,1,0,0", "--json"]);
    assert_eq!(v["status"], "converged", "{v}");
}

#[test]
fn solve_reports_unreachable_and_bad_targets() {
    // A solve that does not converge exits 3 (issue #10 item 3).
    let o = jointly(&["solve", "harmony", "--target=10,0,1", "--json"]);
    assert_eq!(o.status.code(), Some(3));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(
        ["unreachable", "max_iterations"].contains(&v["status"].as_str().unwrap()),
        "{v}"
    );
    for (args, needle) in [
        (vec!["solve", "harmony", "--target=1,2"], "expected 3"),
        (vec!["solve", "harmony", "--target=1,x,2"], "'x'"),
        (vec!["solve", "harmony", "--target=1,2,nan"], "not a finite"),
        (
            vec!["solve", "harmony", "--target=1,2,3", "--seed-q=0,0"],
            "expected 8",
        ),
        (
            vec!["solve", "panda", "--target=0.4,0,0.5,0,0,0,0"],
            "quaternion",
        ),
    ] {
        // Argument errors are usage errors (exit 2, issue #12 item 12).
        let o = jointly(&args);
        let err = String::from_utf8_lossy(&o.stderr).to_string();
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.starts_with("error: "), "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err}");
    }
    let o = jointly(&["solve", "harmony", "--target=1,2,3", "--solver", "magic"]);
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn track_writes_csvs_and_metrics() {
    let out = tmp("track");
    let o = out.to_str().unwrap();
    let v = ok_json(&[
        "track",
        "harmony",
        "--trajectory",
        "circle",
        "--plane",
        "sagittal",
        "--speed",
        "variable",
        "--points",
        "60",
        "--solver",
        "jik,cpg,priority",
        "--out",
        o,
        "--json",
    ]);
    let runs = v["runs"].as_array().unwrap();
    assert_eq!(runs.len(), 3);
    for r in runs {
        for key in [
            "solver",
            "iterations_median",
            "iterations_iqr",
            "e3d_mm",
            "constraint_errors_deg",
            "smoothness",
        ] {
            assert!(r.get(key).is_some(), "{key}: {r}");
        }
    }
    let target = std::fs::read_to_string(out.join("target.csv")).unwrap();
    assert!(target.starts_with("t,x,y,z\n"));
    assert_eq!(target.lines().count(), 61);
    let cpg = std::fs::read_to_string(out.join("cpg.csv")).unwrap();
    assert!(
        cpg.starts_with("t,right_scapular_elevation,"),
        "{}",
        &cpg[..60]
    );
    assert!(out.join("metrics.json").exists());
    // a CSV trajectory file round-trips through track
    let csv = out.join("target.csv");
    let out2 = tmp("track-csv");
    let v = ok_json(&[
        "track",
        "harmony",
        "--trajectory",
        csv.to_str().unwrap(),
        "--solver",
        "qp",
        "--out",
        out2.to_str().unwrap(),
        "--json",
    ]);
    assert!(v["runs"][0]["e3d_mm"].as_f64().unwrap() < 0.02);
    // a bad CSV names the file and the line
    let bad = out.join("bad.csv");
    std::fs::write(&bad, "t,x,y,z\n0,0.4,-0.2,1.0\n0.1,0.4,oops,1.0\n").unwrap();
    let o = jointly(&[
        "track",
        "harmony",
        "--trajectory",
        bad.to_str().unwrap(),
        "--out",
        out2.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("bad.csv") && err.contains(":3"), "{err}");
}

#[test]
fn compare_writes_table_csvs_and_plots() {
    let out = tmp("compare");
    let o = jointly(&[
        "compare",
        "dobot-magician",
        "--solvers",
        "pg,priority",
        "--points",
        "40",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let table = String::from_utf8_lossy(&o.stdout).to_string();
    assert!(
        table.contains("| PG-IK |") && table.contains("| Priority |"),
        "{table}"
    );
    for e in ["circle-constant", "circle-variable", "square-constant"] {
        for p in ["frontal", "sagittal", "horizontal"] {
            let d = out.join(e).join(p);
            for f in [
                "target.csv",
                "pg.csv",
                "priority.csv",
                "path.svg",
                "path.png",
                "iterations.png",
                "constraint-1-dobot_j4.png",
            ] {
                let path = d.join(f);
                assert!(
                    std::fs::metadata(&path)
                        .map(|m| m.len() > 0)
                        .unwrap_or(false),
                    "{}",
                    path.display()
                );
            }
        }
    }
    assert!(out.join("table.md").exists());
}

#[test]
fn reproduce_harmony_prints_table_i_json_in_under_two_seconds() {
    let t0 = Instant::now();
    let v = ok_json(&["reproduce", "harmony", "--json"]);
    let secs = t0.elapsed().as_secs_f64();
    let rows = v["rows"].as_array().unwrap();
    let kinds = jointly::SolverKind::all();
    assert_eq!(rows.len(), 3 * kinds.len());
    for r in rows {
        for key in [
            "trajectory",
            "solver",
            "iterations_median",
            "iterations_iqr",
            "e3d_mm",
            "e_theta1_deg",
            "e_theta2_deg",
            "smoothness",
        ] {
            assert!(r.get(key).is_some(), "{key}: {r}");
        }
    }
    let solvers: Vec<&str> = rows.iter().map(|r| r["solver"].as_str().unwrap()).collect();
    assert_eq!(&solvers[..5], ["jik", "pg", "cpg", "priority", "qp"]);
    assert_eq!(rows[0]["trajectory"], "circle-constant");
    assert_eq!(rows[rows.len() - 1]["trajectory"], "square-constant");
    // release build on the CI machine: ~0.5 s; a debug build may be slower
    if !cfg!(debug_assertions) {
        assert!(secs < 2.0, "reproduce took {secs} s");
    }
    let text = jointly(&["reproduce", "harmony"]);
    let s = String::from_utf8_lossy(&text.stdout).to_string();
    assert!(
        s.contains("Circular Shape - Constant Speed")
            && s.contains("| CPG-IK | ")
            && s.contains("8.1000"),
        "{s}"
    );
}
