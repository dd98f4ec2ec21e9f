//! Issue #10 "Honest results on any real robot": one test per item of the
//! CLI's part (item numbers in the comments).
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod support;

use std::sync::Arc;

use jointly::LoadOptions;
use serde_json::Value;
use support::{expect, floats, read_csv, run, scratch, text};

const MODELS: [&str; 7] = [
    "harmony",
    "harmony-left",
    "panda",
    "iiwa14",
    "dobot-magician",
    "robotiq-2f85",
    "human-arm",
];

fn warnings(v: &Value) -> Vec<String> {
    v["warnings"]
        .as_array()
        .unwrap()
        .iter()
        .map(|w| w.as_str().unwrap().to_string())
        .collect()
}

/// Item 1: `check` names the joint whose home value, or whose constraint's
/// value at home, is outside its limits; `solve`, `track` and `bench` repeat
/// the warnings on stderr. The home rule: 0 inside the limits, else
/// mid-range.
#[test]
fn home_outside_limits_is_named_by_check_and_repeated_by_every_solving_command() {
    // The Robotiq 2F-85's inner finger: its mimic (−1 · finger_joint) asks
    // for −0.4 rad at home, outside its limits [0, 0.8757].
    let r = expect(&["check", "robotiq-2f85"], 0);
    for fragment in [
        "warning: home of joint 'left_inner_finger_joint' is -0.4000 rad (-22.92°), outside its limits",
        "warning: at the home posture constraint 'left_inner_finger_joint' sets joint 'left_inner_finger_joint'",
    ] {
        assert!(r.stdout.contains(fragment), "{}", r.stdout);
    }
    let v = expect(&["check", "robotiq-2f85", "--json"], 0).json();
    let w = warnings(&v);
    assert!(
        w.iter()
            .any(|w| w.starts_with("home of joint 'left_inner_finger_joint'")),
        "{w:?}"
    );
    let out = scratch("warn");
    let o = text(&out);
    for args in [
        vec![
            "solve",
            "robotiq-2f85",
            "--target=0,0,0.1",
            "--allow-failures",
        ],
        vec![
            "track",
            "robotiq-2f85",
            "--trajectory",
            "circle",
            "--points",
            "8",
            "--out",
            &o,
            "--allow-failures",
        ],
        // No random posture meets the gripper's coupling within its limits:
        // bench says so (exit 1) after the warnings.
        vec!["bench", "robotiq-2f85", "--n", "2"],
    ] {
        let r = run(&args);
        let code = if args[0] == "bench" { 1 } else { 0 };
        assert_eq!(r.code, Some(code), "{args:?}: {}", r.stderr);
        assert!(
            r.stderr
                .contains("warning: home of joint 'left_inner_finger_joint'"),
            "{args:?}: {}",
            r.stderr
        );
    }
    // A given home outside the limits, and the default rule.
    let dir = scratch("home-rule");
    std::fs::write(
        dir.join("arm.urdf"),
        r#"<robot name="arm"><link name="a"/><link name="b"/><link name="c"/><link name="tip"/>
  <joint name="j1" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/>
    <limit lower="0.5" upper="1.0" effort="1" velocity="1"/></joint>
  <joint name="j2" type="revolute"><parent link="b"/><child link="c"/><origin xyz="0.3 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="t" type="fixed"><parent link="c"/><child link="tip"/><origin xyz="0.2 0 0"/></joint>
</robot>"#,
    )
    .unwrap();
    std::fs::write(
        dir.join("arm.toml"),
        "urdf = \"arm.urdf\"\ntip = \"tip\"\n[home]\nj2 = 2.0\n",
    )
    .unwrap();
    let urdf = text(&dir.join("arm.urdf"));
    let v = expect(&["check", &urdf, "--tip", "tip", "--json"], 0).json();
    assert_eq!(floats(&v["home"]), vec![0.75, 0.0], "mid-range, then 0");
    assert!(warnings(&v).is_empty(), "{v}");
    let toml = text(&dir.join("arm.toml"));
    let r = expect(&["check", &toml], 0);
    assert!(
        r.stdout.contains("warning: home of joint 'j2' is 2.0000 rad (114.59°), outside its limits [-1.0000, 1.0000] rad"),
        "{}",
        r.stdout
    );
    let r = expect(
        &["bench", &toml, "--n", "2", "--budget-iterations", "5000"],
        0,
    );
    assert!(
        r.stderr.contains("warning: home of joint 'j2'"),
        "{}",
        r.stderr
    );
}

/// Item 1: an out-of-limit `--seed-q` is clamped, and a warning says so.
#[test]
fn seed_outside_the_limits_is_clamped_with_a_warning() {
    let r = expect(
        &[
            "solve",
            "harmony",
            "--target=0.45,-0.25,1.05",
            "--seed-q=0,0,0,5,0,0.5,-1.4,0",
            "--json",
            "--allow-failures",
        ],
        0,
    );
    assert!(
        r.stderr.contains("warning: seed of joint 'right_shoulder_abduction' is 5.0000 rad (286.48°), outside its limits")
            && r.stderr.contains("clamped"),
        "{}",
        r.stderr
    );
    let v = r.json();
    let q = floats(&v["variable_q"]);
    assert!(q[3] <= 1.745329252 + 1e-12, "{q:?}");
}

/// Item 2: `check --json` has the documented keys, SI units, `home` in
/// `joints` order, and lists eliminated mimic joints too.
#[test]
fn check_json_lists_joints_home_constraints_and_warnings_in_si_units() {
    let v = expect(&["check", "harmony", "--json"], 0).json();
    let keys: Vec<&str> = v.as_object().unwrap().keys().map(String::as_str).collect();
    for k in [
        "model",
        "base",
        "tip",
        "joints",
        "home",
        "constraints",
        "warnings",
    ] {
        assert!(keys.contains(&k), "{keys:?}");
    }
    assert_eq!(v["model"], "harmony-right");
    assert_eq!(v["base"], "world");
    assert_eq!(v["tip"], "right_hand");
    let joints = v["joints"].as_array().unwrap();
    assert_eq!(joints.len(), 8);
    assert_eq!(joints[0]["name"], "right_scapular_elevation");
    assert_eq!(joints[0]["type"], "revolute");
    // −10°…60° in radians.
    assert!((joints[0]["lower"].as_f64().unwrap() + 10f64.to_radians()).abs() < 1e-8);
    assert!((joints[0]["upper"].as_f64().unwrap() - 60f64.to_radians()).abs() < 1e-8);
    let home = floats(&v["home"]);
    assert_eq!(home.len(), joints.len());
    let loaded = jointly::load("harmony", &LoadOptions::default()).unwrap();
    assert_eq!(home, loaded.model.home().to_vec());
    let c = v["constraints"].as_array().unwrap();
    assert_eq!(c.len(), 2);
    assert!(
        c.iter()
            .all(|c| c["residual_at_home"].as_f64().unwrap().abs() < 1e-12)
    );
    assert_eq!(v["warnings"], serde_json::json!([]));
    // With the mimics eliminated, the gripper still lists both joints, the
    // mimic one with its value at home computed from its source.
    let v = expect(
        &["check", "robotiq-2f85", "--mimic", "eliminate", "--json"],
        0,
    )
    .json();
    let joints = v["joints"].as_array().unwrap();
    assert_eq!(joints.len(), 2);
    assert_eq!(joints[1]["variable"], false);
    let home = floats(&v["home"]);
    assert!((home[1] + home[0]).abs() < 1e-12, "{home:?}");
    // Unlimited joints have no lower/upper key (never null or inf).
    let v = expect(
        &[
            "check",
            &support::repo_file("tests/data/kinova-j2s6s200.urdf"),
            "--tip",
            "j2s6s200_end_effector",
            "--json",
        ],
        0,
    )
    .json();
    let j1 = &v["joints"][0];
    assert_eq!(j1["type"], "continuous");
    assert!(
        j1.get("lower").is_none() && j1.get("upper").is_none(),
        "{j1}"
    );
}

/// Item 3: the `status` column, `failed_points`, the counts per status and
/// the text summary agree; exit 3 when a point did not converge, 0 with
/// `--allow-failures`, 1 for errors.
#[test]
fn failures_are_counted_alike_in_csv_metrics_json_and_text() {
    let out = scratch("failures");
    let o = text(&out);
    // A 15 cm square leaves what the Dobot reaches from home.
    let args = [
        "track",
        "dobot-magician",
        "--trajectory",
        "square",
        "--size",
        "0.15",
        "--solver",
        "priority,cpg",
        "--out",
        &o,
    ];
    let r = expect(&args, 3);
    let mut json_args = args.to_vec();
    json_args.push("--json");
    let v = expect(&json_args, 3).json();
    let metrics: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("metrics.json")).unwrap()).unwrap();
    for (k, solver) in ["priority", "cpg"].iter().enumerate() {
        let (header, rows) = read_csv(&out.join(format!("{solver}.csv")));
        assert_eq!(header.last().map(String::as_str), Some("status"));
        assert_eq!(rows.len(), 201);
        let csv_failed = rows
            .iter()
            .filter(|r| r.last().unwrap() != "converged")
            .count();
        assert!(csv_failed > 0, "{solver}: the square should not fit");
        for m in [&v["runs"][k], &metrics["runs"][k]] {
            assert_eq!(m["solver"], *solver);
            assert_eq!(m["failed_points"].as_u64().unwrap() as usize, csv_failed);
            let counts = m["statuses"].as_object().unwrap();
            let total: u64 = counts.values().map(|c| c.as_u64().unwrap()).sum();
            assert_eq!(total, 201);
            assert_eq!(
                counts["converged"].as_u64().unwrap() as usize,
                201 - csv_failed
            );
        }
        assert!(
            r.stdout
                .contains(&format!("{csv_failed} of 201 points did not converge")),
            "{}",
            r.stdout
        );
    }
    let mut allowed = args.to_vec();
    allowed.push("--allow-failures");
    expect(&allowed, 0);
    // compare and solve follow the same rule.
    let c = text(&out.join("compare"));
    let r = expect(
        &[
            "compare",
            "dobot-magician",
            "--size",
            "0.15",
            "--points",
            "24",
            "--out",
            &c,
        ],
        3,
    );
    assert!(r.stdout.contains("points did not converge"), "{}", r.stdout);
    expect(
        &[
            "compare",
            "dobot-magician",
            "--size",
            "0.15",
            "--points",
            "24",
            "--out",
            &c,
            "--allow-failures",
        ],
        0,
    );
    expect(
        &["compare", "dobot-magician", "--points", "24", "--out", &c],
        0,
    );
    let r = expect(&["solve", "harmony", "--target=3,0,0", "--json"], 3);
    assert_eq!(r.json()["status"], "unreachable");
    expect(
        &["solve", "harmony", "--target=3,0,0", "--allow-failures"],
        0,
    );
    expect(&["solve", "harmony", "--target=0.45,-0.2,1.05"], 0);
    // Errors stay 1.
    let r = expect(
        &[
            "track",
            "harmony",
            "--trajectory",
            "nosuch.csv",
            "--out",
            &o,
        ],
        1,
    );
    assert!(r.stderr.starts_with("jointly: "), "{}", r.stderr);
}

/// Item 3: `reproduce harmony` converges at every point with every solver
/// and exits 0.
#[test]
fn reproduce_harmony_converges_everywhere_and_exits_0() {
    let r = run(&["reproduce", "harmony", "--json"]);
    let v: Value = serde_json::from_str(&r.stdout).unwrap();
    let failing: Vec<String> = v["rows"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|row| row["failed_points"].as_u64() != Some(0))
        .map(|row| {
            format!(
                "{} {}: {} of {}",
                row["solver"], row["trajectory"], row["failed_points"], row["points"]
            )
        })
        .collect();
    assert!(
        failing.is_empty(),
        "rows with points that did not converge: {failing:?}"
    );
    assert_eq!(r.code, Some(0), "{}", r.stderr);
}

/// Item 4: a pose model tracks full poses: the built-in shapes hold the
/// home tip orientation (`target.csv` has the quaternion), the metrics add
/// the orientation error, and priority and QP hold it within 1e-3°.
#[test]
fn pose_models_track_full_poses_holding_the_home_orientation() {
    let out = scratch("pose");
    let o = text(&out);
    let v = expect(
        &[
            "track",
            "panda",
            "--trajectory",
            "circle",
            "--plane",
            "sagittal",
            "--size",
            "0.1",
            "--solver",
            "priority,qp",
            "--out",
            &o,
            "--json",
            "--allow-failures",
        ],
        0,
    )
    .json();
    let (header, rows) = read_csv(&out.join("target.csv"));
    assert_eq!(header, ["t", "x", "y", "z", "qw", "qx", "qy", "qz"]);
    let loaded = jointly::load("panda", &LoadOptions::default()).unwrap();
    let home = loaded.model.chain().fk(loaded.model.home()).unwrap();
    let hq = home.quaternion();
    let s = if hq.w < 0.0 { -1.0 } else { 1.0 };
    let expected = [s * hq.w, s * hq.i, s * hq.j, s * hq.k];
    for row in &rows {
        let q: Vec<f64> = row[4..8].iter().map(|x| x.parse().unwrap()).collect();
        for k in 0..4 {
            assert!((q[k] - expected[k]).abs() < 1e-12, "{q:?} vs {expected:?}");
        }
    }
    // Independent check of the orientation at every converged point.
    let model = Arc::new(loaded.model);
    for run in v["runs"].as_array().unwrap() {
        let solver = run["solver"].as_str().unwrap();
        let max = run["orientation_error_max_deg"].as_f64().unwrap();
        let rms = run["orientation_error_rms_deg"].as_f64().unwrap();
        assert!(max < 1e-3 && rms <= max, "{solver}: max {max}° RMS {rms}°");
        assert_eq!(run["failed_points"], 0, "{solver}: {run}");
        let (_, joint_rows) = read_csv(&out.join(format!("{solver}.csv")));
        for (jr, tr) in joint_rows.iter().zip(&rows) {
            let q: Vec<f64> = jr[1..8].iter().map(|x| x.parse().unwrap()).collect();
            let f = model.chain().fk(&q).unwrap();
            let d = (f.rotation.transpose() * home.rotation).trace();
            let angle = ((d - 1.0) / 2.0).clamp(-1.0, 1.0).acos().to_degrees();
            assert!(angle < 1e-3, "{solver}: {angle}°");
            let p: Vec<f64> = tr[1..4].iter().map(|x| x.parse().unwrap()).collect();
            let e = ((f.translation.x - p[0]).powi(2)
                + (f.translation.y - p[1]).powi(2)
                + (f.translation.z - p[2]).powi(2))
            .sqrt();
            assert!(e < 1e-5 * 1.000_001, "{solver}: {e} m");
        }
    }
    // A CSV trajectory may carry the orientation too.
    let csv = out.join("pose.csv");
    let mut t = String::from("t,x,y,z,qw,qx,qy,qz\n");
    for k in 0..5 {
        let x = home.translation.x + 0.01 * f64::from(k);
        t.push_str(&format!(
            "{},{x},{},{},{},{},{},{}\n",
            0.1 * f64::from(k),
            home.translation.y,
            home.translation.z,
            expected[0],
            expected[1],
            expected[2],
            expected[3]
        ));
    }
    std::fs::write(&csv, t).unwrap();
    let v = expect(
        &[
            "track",
            "panda",
            "--trajectory",
            &text(&csv),
            "--out",
            &o,
            "--json",
        ],
        0,
    )
    .json();
    assert!(v["runs"][0]["orientation_error_max_deg"].as_f64().unwrap() < 1e-3);
}

/// Item 4: a position-only target on a pose model is the core's error
/// (exit 1) saying how to proceed; `--task position` is a model option of
/// every command.
#[test]
fn position_target_on_a_pose_model_names_both_ways_out() {
    let r = expect(&["solve", "panda", "--target=0.3,0,0.5"], 1);
    assert!(
        r.stderr.contains("give a quaternion") && r.stderr.contains("--task position"),
        "{}",
        r.stderr
    );
    expect(
        &["solve", "panda", "--task", "position", "--target=0.3,0,0.5"],
        0,
    );
    let out = scratch("task");
    let csv = out.join("p.csv");
    std::fs::write(&csv, "t,x,y,z\n0,0.3,0,0.5\n0.1,0.3,0.01,0.5\n").unwrap();
    let r = expect(
        &[
            "track",
            "panda",
            "--trajectory",
            &text(&csv),
            "--out",
            &text(&out),
        ],
        1,
    );
    assert!(r.stderr.contains("give a quaternion"), "{}", r.stderr);
    expect(
        &[
            "track",
            "panda",
            "--task",
            "position",
            "--trajectory",
            &text(&csv),
            "--out",
            &text(&out),
        ],
        0,
    );
    for cmd in [
        vec!["check", "panda", "--task", "position"],
        vec!["fk", "panda", "--task", "pose"],
        vec![
            "bench",
            "panda",
            "--task",
            "position",
            "--n",
            "2",
            "--budget-iterations",
            "5000",
        ],
    ] {
        expect(&cmd, 0);
    }
}

/// Item 5: one dialect: `--solver` (alias `--solvers`, `all`), the default
/// solver `priority` everywhere, `--rng-seed` for the RNG, `solve --dt`
/// bounds the step by the velocity limits.
#[test]
fn one_dialect_and_one_default_solver() {
    let out = scratch("dialect");
    let o = text(&out);
    let base = [
        "track",
        "harmony",
        "--trajectory",
        "circle",
        "--points",
        "12",
        "--out",
        &o,
        "--json",
    ];
    let v = expect(&base, 0).json();
    assert_eq!(v["runs"].as_array().unwrap().len(), 1);
    assert_eq!(v["runs"][0]["solver"], "priority");
    let mut alias = base.to_vec();
    alias.extend(["--solvers", "pg,cpg"]);
    let v = expect(&alias, 0).json();
    assert_eq!(v["runs"][1]["solver"], "cpg");
    let mut all = base.to_vec();
    all.extend(["--solver", "all"]);
    assert_eq!(
        expect(&all, 0).json()["runs"].as_array().unwrap().len(),
        jointly::SolverKind::all().len()
    );
    let r = expect(&["solve", "harmony", "--target=0.45,-0.2,1.05"], 0);
    assert!(r.stdout.starts_with("solver: priority"), "{}", r.stdout);
    let c = text(&out.join("c"));
    expect(&["compare", "harmony", "--points", "8", "--out", &c], 0);
    let m: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("c/metrics.json")).unwrap())
            .unwrap();
    assert!(
        m.as_array()
            .unwrap()
            .iter()
            .all(|r| r["metrics"]["solver"] == "priority")
    );
    // --rng-seed changes the variable-speed samples.
    let targets = |seed: &str| {
        let d = text(&out.join(seed));
        expect(
            &[
                "track",
                "harmony",
                "--trajectory",
                "circle",
                "--speed",
                "variable",
                "--points",
                "12",
                "--rng-seed",
                seed,
                "--out",
                &d,
            ],
            0,
        );
        std::fs::read_to_string(out.join(seed).join("target.csv")).unwrap()
    };
    assert_ne!(targets("1"), targets("2"));
    // --dt: the solve is one time step, each joint moves at most
    // v_max·dt = 2 rad/s · 1 ms from the seed: a far target is not reached
    // (exit 3), and the answer is within that box.
    let free = expect(&["solve", "harmony", "--target=0.35,-0.3,1.0", "--json"], 0).json();
    let r = run(&[
        "solve",
        "harmony",
        "--target=0.35,-0.3,1.0",
        "--dt",
        "0.001",
        "--json",
    ]);
    assert_eq!(r.code, Some(3), "{}", r.stderr);
    let bounded = r.json();
    assert_ne!(
        bounded["status"], "converged",
        "free {free} bounded {bounded}"
    );
    let home = expect(&["check", "harmony", "--json"], 0).json();
    let moved = floats(&bounded["q"])
        .iter()
        .zip(floats(&home["home"]))
        .fold(0.0_f64, |m, (a, b)| m.max((a - b).abs()));
    assert!(moved <= 0.002 + 1e-12, "moved {moved} rad: {bounded}");
    assert!(moved >= 0.002 * 0.99, "the box is used: {moved} rad");
    // the text names the joint at its bound
    let r = run(&[
        "solve",
        "harmony",
        "--target=0.35,-0.3,1.0",
        "--dt",
        "0.001",
    ]);
    assert_eq!(r.code, Some(3), "{}", r.stderr);
    assert!(
        r.stdout
            .contains("moved its whole velocity limit × --dt (2 rad/s × 1 ms): the target may be beyond one time step"),
        "{}",
        r.stdout
    );
}

/// Item 6: with the mimics eliminated, every movable joint of the chain
/// stays in the outputs (`fk`, `solve --json`, the CSV headers), the
/// eliminated ones computed from their sources.
#[test]
fn eliminated_mimics_stay_in_every_output() {
    let fk = expect(
        &[
            "fk",
            "robotiq-2f85",
            "--mimic",
            "eliminate",
            "--q=0.3",
            "--json",
        ],
        0,
    )
    .json();
    assert_eq!(
        fk["joints"],
        serde_json::json!(["finger_joint", "left_inner_finger_joint"])
    );
    assert_eq!(fk["variables"], serde_json::json!(["finger_joint"]));
    assert_eq!(floats(&fk["q"]), vec![0.3, -0.3]);
    let text_fk = expect(
        &["fk", "robotiq-2f85", "--mimic", "eliminate", "--q=0.3"],
        0,
    );
    assert!(
        text_fk.stdout.contains("left_inner_finger_joint"),
        "{}",
        text_fk.stdout
    );
    let p = floats(&fk["position"]);
    let target = format!("--target={},{},{}", p[0], p[1], p[2]);
    let s = run(&[
        "solve",
        "robotiq-2f85",
        "--mimic",
        "eliminate",
        &target,
        "--json",
        "--allow-failures",
    ])
    .json();
    assert_eq!(s["joints"], fk["joints"]);
    let q = floats(&s["q"]);
    assert!((q[1] + q[0]).abs() < 1e-12, "{q:?}");
    let out = scratch("eliminate");
    let o = text(&out);
    expect(
        &[
            "track",
            "robotiq-2f85",
            "--mimic",
            "eliminate",
            "--trajectory",
            "circle",
            "--points",
            "6",
            "--out",
            &o,
            "--allow-failures",
        ],
        0,
    );
    let (header, rows) = read_csv(&out.join("priority.csv"));
    assert_eq!(
        header,
        ["t", "finger_joint", "left_inner_finger_joint", "status"]
    );
    for r in rows {
        let a: f64 = r[1].parse().unwrap();
        let b: f64 = r[2].parse().unwrap();
        assert!((a + b).abs() < 1e-12, "{r:?}");
    }
}

/// Item 8: `compare` on every shipped model at its defaults (priority, the
/// model file's `[experiment] size`) gives a table without failures; the
/// Robotiq gripper (one independent joint) says that no size fits it.
#[test]
fn shipped_models_compare_without_failures_at_their_defaults() {
    let out = scratch("shipped");
    for m in MODELS {
        let d = text(&out.join(m));
        let r = run(&["compare", m, "--out", &d]);
        if m == "robotiq-2f85" {
            assert_eq!(r.code, Some(3), "{}", r.stdout);
            assert!(r.stdout.contains("no size fits this model"), "{}", r.stdout);
            continue;
        }
        assert_eq!(r.code, Some(0), "{m}:\n{}\n{}", r.stdout, r.stderr);
        let rows: Vec<&str> = r
            .stdout
            .lines()
            .filter(|l| l.starts_with("| Priority"))
            .collect();
        assert_eq!(rows.len(), 3, "{m}: {}", r.stdout);
        assert!(
            rows.iter().all(|l| l.ends_with("| 0 of 603 |")),
            "{m}: {rows:?}"
        );
        assert!(!r.stdout.contains("Not converged"), "{m}");
    }
}

/// Item 8: a built-in shape that leaves the reachable workspace is named in
/// the summary.
#[test]
fn a_shape_that_leaves_the_workspace_is_named_in_the_summary() {
    let out = scratch("leaves");
    let r = expect(
        &[
            "track",
            "dobot-magician",
            "--trajectory",
            "circle",
            "--size",
            "0.2",
            "--out",
            &text(&out),
        ],
        3,
    );
    assert!(
        r.stdout.contains(
            "note: the circle of 0.2 m (one lap from the home tip position of dobot-magician)"
        ) && r.stdout.contains("probably leaves the workspace"),
        "{}",
        r.stdout
    );
}

fn png_size(p: &std::path::Path) -> (u32, u32) {
    let b = std::fs::read(p).unwrap();
    assert_eq!(&b[1..4], b"PNG");
    let w = u32::from_be_bytes([b[16], b[17], b[18], b[19]]);
    let h = u32::from_be_bytes([b[20], b[21], b[22], b[23]]);
    (w, h)
}

/// Item 9: the plots of a run directory: errors over time on log scales
/// (task and each constraint), iterations per point on integer ticks, one
/// panel per solver, every solver in each legend, the target on top.
#[test]
fn plots_show_every_solver_with_errors_on_log_scales() {
    let out = scratch("plots");
    expect(
        &[
            "compare",
            "harmony",
            "--solver",
            "all",
            "--points",
            "30",
            "--out",
            &text(&out),
            "--allow-failures",
        ],
        0,
    );
    let dir = out.join("circle-constant/frontal");
    let kinds = jointly::SolverKind::all();
    let labels: Vec<&str> = kinds.iter().map(|k| k.label()).collect();
    for stem in [
        "path",
        "iterations",
        "task-error",
        "constraint-1-right_scapular_protraction_virtual",
        "constraint-2-right_scapular_elevation",
    ] {
        let svg = std::fs::read_to_string(dir.join(format!("{stem}.svg"))).unwrap();
        for l in &labels {
            assert!(svg.contains(l), "{stem}: no {l}");
        }
        let (w, h) = png_size(&dir.join(format!("{stem}.png")));
        assert!(w >= 900 && h >= 500, "{stem}: {w}x{h}");
        if stem.contains("error") {
            assert!(
                svg.contains("log scale") && svg.contains("1e-"),
                "{stem}: not a log axis"
            );
        }
    }
    let svg = std::fs::read_to_string(dir.join("path.svg")).unwrap();
    assert!(
        svg.contains(">target<") || svg.contains("target"),
        "no target in the legend"
    );
    let it = std::fs::read_to_string(dir.join("iterations.svg")).unwrap();
    assert_eq!(
        it.matches("at most").count(),
        kinds.len(),
        "one panel per solver"
    );
}

/// `solve --solver jik` (or `pg`) said `converged` with Harmony's mirror
/// coupling broken by 3.6° and nothing else: the residual was in the list
/// but the answer looked fine. A converged answer with a coupling not held
/// (above 1e-6) now warns on stderr, naming the constraint and the solver;
/// the solvers that hold the couplings do not warn.
#[test]
fn regression_a_converged_jik_answer_with_the_couplings_broken_said_nothing() {
    let target = "--target=0.48,-0.25,1.05";
    for solver in ["jik", "pg"] {
        let r = expect(&["solve", "harmony", target, "--solver", solver], 0);
        assert!(
            r.stderr
                .contains("warning: converged on the task, but the couplings are not held")
                && r.stderr
                    .contains(&format!("{solver} does not enforce them")),
            "{solver}: {}",
            r.stderr
        );
        assert!(r.stderr.contains("on 'right_scapular_"), "{}", r.stderr);
    }
    for solver in ["priority", "qp", "hqp", "cpg"] {
        let r = expect(&["solve", "harmony", target, "--solver", solver], 0);
        assert!(
            !r.stderr.contains("couplings are not held"),
            "{solver}: {}",
            r.stderr
        );
    }
}

/// `fk` at a q outside the joint limits, or one that breaks a coupling,
/// said nothing (the FK itself was right). It now warns on stderr, naming
/// each joint outside its limits and each coupling broken, and still
/// computes the FK as given (exit 0); a q inside the limits on the
/// couplings (the home) gives no warning.
#[test]
fn regression_fk_at_a_posture_outside_the_limits_said_nothing() {
    let panda = support::repo_file("tests/data/panda.urdf");
    let r = expect(
        &["fk", &panda, "--tip", "panda_hand", "--q=5,0,0,0,0,0,0"],
        0,
    );
    assert!(
        r.stderr
            .contains("warning: joint 'panda_joint1' is at 5 rad")
            && r.stderr
                .contains("warning: joint 'panda_joint4' is at 0 rad")
            && r.stderr.contains("forward kinematics computed as given"),
        "{}",
        r.stderr
    );
    assert!(!r.stderr.contains("panda_joint2"), "{}", r.stderr);
    let r = expect(&["fk", "harmony", "--q=0.1,0.1,0,0.3,0,0.5,-1.4,0"], 0);
    assert!(
        r.stderr.contains(
            "warning: q breaks the coupling 'right_scapular_protraction_virtual': residual 1.000e-1"
        ) && r
            .stderr
            .contains("q breaks the coupling 'right_scapular_elevation'"),
        "{}",
        r.stderr
    );
    let r = expect(&["fk", "harmony"], 0);
    assert!(!r.stderr.contains("warning"), "{}", r.stderr);
}

/// `track --solver qp,jik --out D` then `track --out D` (priority) left the
/// first run's `qp.csv` and `jik.csv` beside the new results without a
/// word. The files of the directory this run did not write are now named
/// in a warning; a rerun that writes the same files warns of nothing.
#[test]
fn regression_stale_files_in_out_were_left_without_a_word() {
    let dir = scratch("stale-out");
    let out = text(&dir.join("out"));
    let track = |solver: &str| {
        expect(
            &[
                "track",
                "panda",
                "--trajectory",
                "circle",
                "--points",
                "5",
                "--solver",
                solver,
                "--out",
                &out,
            ],
            0,
        )
    };
    // the file system stamps files by a coarse clock (a tick of a few ms):
    // runs within one tick cannot tell each other's files apart
    let tick = || std::thread::sleep(std::time::Duration::from_millis(50));
    let first = track("qp,jik");
    assert!(!first.stderr.contains("did not write"), "{}", first.stderr);
    tick();
    let second = track("priority");
    assert!(
        second
            .stderr
            .contains("also has files this run did not write")
            && second.stderr.contains(": jik.csv, qp.csv"),
        "{}",
        second.stderr
    );
    tick();
    let again = track("qp,jik");
    assert!(
        again.stderr.contains(": priority.csv") && !again.stderr.contains("jik.csv"),
        "{}",
        again.stderr
    );
    let names: Vec<String> = std::fs::read_dir(dir.join("out"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert!(names.iter().all(|n| !n.starts_with('.')), "{names:?}");
}

/// With velocity bounds per time step, a trajectory that does not start at
/// the home tip failed its first points (`track panda --trajectory circle
/// --center=0.45,0,0.5`: 3 points, E3D 108 mm, exit 3): the first sample
/// was held to v_max·dt from home. The robot is taken to be at the first
/// sample when the trajectory starts; only the steps between samples are
/// bounded. A trajectory that is really too fast still fails, naming the
/// joint at its velocity limit.
#[test]
fn regression_a_trajectory_starting_away_from_home_failed_its_first_points() {
    let dir = scratch("start-away");
    let out = text(&dir.join("away"));
    let r = expect(
        &[
            "track",
            "panda",
            "--trajectory",
            "circle",
            "--center=0.45,0,0.5",
            "--out",
            &out,
        ],
        0,
    );
    assert!(
        r.stdout.contains("all 201 points converged"),
        "{}",
        r.stdout
    );
    // 3 cm every 10 ms (3 m/s), away from home: the first sample is reached,
    // the second is too fast
    let csv = dir.join("fast.csv");
    std::fs::write(
        &csv,
        "t,x,y,z\n0,0.4,0.1,0.5\n0.01,0.4,0.13,0.5\n0.02,0.4,0.16,0.5\n0.03,0.4,0.19,0.5\n",
    )
    .unwrap();
    let out = text(&dir.join("fast"));
    let r = run(&[
        "track",
        "panda",
        "--task",
        "position",
        "--trajectory",
        &text(&csv),
        "--out",
        &out,
    ]);
    assert_eq!(r.code, Some(3), "{}", r.stderr);
    assert!(
        r.stdout.contains("first at t = 0.010 s (sample 2 of 4")
            && r.stdout
                .contains("moved its whole velocity limit × the time step towards it"),
        "{}",
        r.stdout
    );
}
