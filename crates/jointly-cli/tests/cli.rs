//! Runs the `jointly` binary: `check` and `fk` on the jointly-urdf fixtures,
//! the JSON against the library, both negative-q syntaxes, and every bad
//! input (exit 1, one line on stderr naming the culprit, no panic; usage
//! errors exit 2).
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::needless_range_loop)]

mod common;

use std::path::PathBuf;
use std::process::Output;

use common::{floats, jointly, ok_json};
use jointly::urdf::{LoadOptions, load};

fn fixture(name: &str) -> String {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../jointly-urdf/tests/fixtures")
        .join(name)
        .to_string_lossy()
        .into_owned()
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Runs, expects exit 1 and one stderr line naming every needle.
fn fails(args: &[&str], needles: &[&str]) -> String {
    let o = jointly(args);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "args {args:?}: stderr {err}");
    assert!(!err.contains("panicked"), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "not one line: {err}");
    assert!(err.starts_with("jointly: "), "{err}");
    for n in needles {
        assert!(err.contains(n), "stderr {err:?} does not name {n:?}");
    }
    err
}

/// Runs, expects a usage error (exit 2, clap's `error: …`) naming every
/// needle: a bad argument, also one only the model can check.
fn fails_usage(args: &[&str], needles: &[&str]) -> String {
    let o = jointly(args);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "args {args:?}: stderr {err}");
    assert!(!err.contains("panicked"), "{err}");
    assert!(err.starts_with("error: "), "{err}");
    for n in needles {
        assert!(err.contains(n), "stderr {err:?} does not name {n:?}");
    }
    err
}

#[test]
fn check_prints_chain_constraints_home_residuals() {
    let o = jointly(&["check", &fixture("coupled.toml")]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let s = stdout(&o);
    for needle in [
        "chain: base -> hand, 7 variables",
        "elev",
        "axis [-1, 0, 0]",
        "limits [-9.740283°, 60.160568°]",
        "prot_v = -prot (mirror)",
        "elev = 0.0036·β² + 0.085·β [deg], β = elevation(gh -> elbow, [0,0,-1])",
        "wrist = -1·abd - 1·flex",
        "home",
        "residuals at home",
    ] {
        assert!(s.contains(needle), "missing {needle:?} in\n{s}");
    }
}

#[test]
fn check_urdf_shows_mimic_and_warnings() {
    let o = jointly(&["check", &fixture("mimic.urdf"), "--tip", "tip"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let s = stdout(&o);
    assert!(s.contains("mimic j2 = 2·j1 + 0.1 rad (constraint)"), "{s}");
    assert!(s.contains("j3 = -0.5·j2"), "{s}");
    assert!(s.contains("limits [0 m, 0.2 m]"), "{s}");
    let o = jointly(&[
        "check",
        &fixture("contradictory_mimic.urdf"),
        "--tip",
        "finger",
    ]);
    let s = stdout(&o);
    assert_eq!(o.status.code(), Some(0));
    assert!(
        s.contains("warning: mimic joint 'inner_finger_joint'"),
        "{s}"
    );
    let o = jointly(&["check", &fixture("kinds.urdf"), "--tip", "tip"]);
    let s = stdout(&o);
    assert!(
        s.contains("warning: joint 'nolimit' has no position limits (no <limit>"),
        "{s}"
    );
    assert!(s.contains("continuous") && s.contains("unlimited"), "{s}");
}

#[test]
fn check_eliminate_mode() {
    let o = jointly(&[
        "check",
        &fixture("mimic.urdf"),
        "--tip",
        "tip",
        "--mimic",
        "eliminate",
    ]);
    let s = stdout(&o);
    assert!(
        s.contains("2 variables") && s.contains("(eliminated)"),
        "{s}"
    );
    assert!(s.contains("constraints: none"), "{s}");
}

#[test]
fn fk_json_shape_and_values_match_the_library() {
    let q = [0.3, -0.7];
    let v = ok_json(&[
        "fk",
        &fixture("fixed_runs.urdf"),
        "--tip",
        "tool",
        "--q=0.3,-0.7",
        "--json",
    ]);
    let mut keys: Vec<&str> = v.as_object().unwrap().keys().map(String::as_str).collect();
    keys.sort_unstable();
    assert_eq!(
        keys,
        [
            "jacobian",
            "joints",
            "position",
            "q",
            "quaternion",
            "rotation",
            "tasks",
            "variables"
        ]
    );
    // The one link task is the tip, at the same pose.
    assert_eq!(v["tasks"][0]["link"], "tool");
    assert_eq!(v["tasks"][0]["position"], v["position"]);
    assert_eq!(v["joints"], serde_json::json!(["a1", "a2"]));
    assert_eq!(v["variables"], serde_json::json!(["a1", "a2"]));
    assert_eq!(floats(&v["q"]), q);
    let l = load(
        &fixture("fixed_runs.urdf"),
        &LoadOptions {
            tip: Some("tool".into()),
            ..Default::default()
        },
    )
    .unwrap();
    let f = l.model.chain().fk(&q).unwrap();
    let j = l.model.chain().jacobian(&q).unwrap();
    let p = floats(&v["position"]);
    for k in 0..3 {
        assert!((p[k] - f.translation[k]).abs() < 1e-12);
    }
    let rot = v["rotation"].as_array().unwrap();
    assert_eq!(rot.len(), 3);
    for (r, row) in rot.iter().enumerate() {
        let row = floats(row);
        for c in 0..3 {
            assert!((row[c] - f.rotation[(r, c)]).abs() < 1e-12);
        }
    }
    let quat = floats(&v["quaternion"]);
    let uq = f.quaternion();
    let s = if uq.w < 0.0 { -1.0 } else { 1.0 };
    let expected = [s * uq.w, s * uq.i, s * uq.j, s * uq.k];
    for k in 0..4 {
        assert!((quat[k] - expected[k]).abs() < 1e-12);
    }
    let jac = v["jacobian"].as_array().unwrap();
    assert_eq!(jac.len(), 6);
    for (r, row) in jac.iter().enumerate() {
        let row = floats(row);
        assert_eq!(row.len(), 2);
        for c in 0..2 {
            assert!((row[c] - j[(r, c)]).abs() < 1e-12);
        }
    }
}

#[test]
fn fk_planar_golden_and_both_negative_q_syntaxes() {
    let a = ok_json(&[
        "fk",
        &fixture("planar2.urdf"),
        "--tip",
        "tip",
        "--q=1.5707963267948966,-1.5707963267948966",
        "--json",
    ]);
    let b = ok_json(&[
        "fk",
        &fixture("planar2.urdf"),
        "--tip",
        "tip",
        "--q",
        "1.5707963267948966,-1.5707963267948966",
        "--json",
    ]);
    assert_eq!(a, b);
    let p = floats(&a["position"]);
    assert!((p[0] - 0.5).abs() < 1e-12 && (p[1] - 1.0).abs() < 1e-12);
    let c = ok_json(&[
        "fk",
        &fixture("planar2.urdf"),
        "--tip",
        "tip",
        "--q=-0.1,0.2",
        "--json",
    ]);
    let d = ok_json(&[
        "fk",
        &fixture("planar2.urdf"),
        "--tip",
        "tip",
        "--q",
        "-0.1,0.2",
        "--json",
    ]);
    assert_eq!(c, d);
    let p = floats(&c["position"]);
    let expected_x = (-0.1f64).cos() + 0.5 * (0.1f64).cos();
    assert!((p[0] - expected_x).abs() < 1e-12);
    // Default q = zeros.
    let z = ok_json(&["fk", &fixture("planar2.urdf"), "--tip", "tip", "--json"]);
    assert_eq!(floats(&z["position"]), [1.5, 0.0, 0.0]);
}

#[test]
fn fk_eliminate_keeps_every_joint_and_names_the_variables() {
    let v = ok_json(&[
        "fk",
        &fixture("mimic.urdf"),
        "--tip",
        "tip",
        "--mimic",
        "eliminate",
        "--q=0.2,0.1",
        "--json",
    ]);
    // Every movable joint stays (issue #10 item 6); the variables of q are
    // the reduced list, the eliminated joints computed from their sources.
    assert_eq!(v["joints"], serde_json::json!(["j1", "j2", "j3", "j4"]));
    assert_eq!(v["variables"], serde_json::json!(["j1", "j4"]));
    let full = ok_json(&[
        "fk",
        &fixture("mimic.urdf"),
        "--tip",
        "tip",
        "--q=0.2,0.5,-0.25,0.1",
        "--json",
    ]);
    assert_eq!(full["joints"], serde_json::json!(["j1", "j2", "j3", "j4"]));
    let (qa, qb) = (floats(&v["q"]), floats(&full["q"]));
    for k in 0..4 {
        assert!((qa[k] - qb[k]).abs() < 1e-12, "{qa:?} vs {qb:?}");
    }
    let (a, b) = (floats(&v["position"]), floats(&full["position"]));
    for k in 0..3 {
        assert!((a[k] - b[k]).abs() < 1e-12);
    }
}

#[test]
fn fk_readable_output() {
    let o = jointly(&["fk", &fixture("coupled.toml"), "--q=0,0,0,0,0,0,0"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let s = stdout(&o);
    assert!(s.contains("position (m): [0, -0.2, -0.6]"), "{s}");
    assert!(s.contains("jacobian"), "{s}");
}

#[test]
fn bad_q_names_the_count_joints_and_item() {
    let planar = fixture("planar2.urdf");
    fails_usage(
        &["fk", &planar, "--tip", "tip", "--q=0.1"],
        &["--q has 1 values, expected 2", "j1, j2"],
    );
    fails_usage(
        &["fk", &planar, "--tip", "tip", "--q=0.1,abc"],
        &["'--q <a,b,…>'", "item 2", "'abc'", "not a number"],
    );
    fails_usage(
        &["fk", &planar, "--tip", "tip", "--q=0.1,NaN"],
        &["item 2", "'NaN'", "not a finite"],
    );
    fails_usage(
        &["fk", &planar, "--tip", "tip", "--q=inf,0"],
        &["item 1", "'inf'"],
    );
}

#[test]
fn bad_urdf_inputs_exit_1_with_one_line_naming_the_culprit() {
    let cases: &[(&str, &str, &[&str])] = &[
        ("malformed.urdf", "a", &["malformed.urdf", "malformed URDF"]),
        ("empty.urdf", "a", &["empty.urdf", "empty"]),
        ("unknown_type.urdf", "b", &["'weird'", "'helical'"]),
        ("missing_child.urdf", "a", &["'j_orphan'", "'ghost_link'"]),
        (
            "missing_parent.urdf",
            "b",
            &["'j_orphan'", "'phantom_link'"],
        ),
        ("duplicate_joint.urdf", "c", &["'twin'"]),
        ("link_cycle.urdf", "loop_b", &["cycle", "'loop_"]),
        ("zero_axis.urdf", "b", &["'nullaxis'", "zero axis"]),
        ("nan_origin.urdf", "b", &["'nanjoint'", "non-finite"]),
        ("inf_limit.urdf", "b", &["'infjoint'", "non-finite"]),
        ("inverted_limits.urdf", "b", &["'backwards'", "lower limit"]),
        ("mimic_unknown.urdf", "b", &["'follower'", "'nobody'"]),
        ("mimic_cycle.urdf", "c", &["mimic", "cycle"]),
        (
            "floating_on_chain.urdf",
            "body",
            &["'freejoint'", "floating"],
        ),
    ];
    for (file, tip, needles) in cases {
        let path = fixture(&format!("bad/{file}"));
        fails(&["check", &path, "--tip", tip], needles);
        fails(&["fk", &path, "--tip", tip, "--json"], needles);
    }
    fails(
        &["check", &fixture("bad/absent.urdf"), "--tip", "a"],
        &["absent.urdf", "not found"],
    );
    fails(
        &["check", "not_a_model"],
        &["not_a_model", "not a shipped model"],
    );
}

#[test]
fn bad_chain_choices() {
    let planar = fixture("planar2.urdf");
    fails(
        &["fk", &planar, "--tip", "nowhere"],
        &["planar2.urdf", "unknown tip link 'nowhere'"],
    );
    fails(
        &["fk", &planar, "--base", "nobase", "--tip", "tip"],
        &["unknown base link 'nobase'"],
    );
    fails(
        &["fk", &planar, "--base", "link2", "--tip", "link1"],
        &["'link1'", "not below", "'link2'"],
    );
    fails(&["check", &planar], &["planar2.urdf", "--tip", "tip"]);
}

#[test]
fn bad_model_files() {
    fails(
        &["check", &fixture("mimic_twice.toml")],
        &["mimic_twice.toml:5:", "'j2'", "dependent twice"],
    );
}

#[test]
fn usage_errors_exit_2() {
    for args in [
        &["fk"][..],
        &["frobnicate"],
        &["check", "x", "--mimic", "sometimes"],
        &["fk", "x", "--bogus"],
    ] {
        let o = jointly(args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        assert!(!stderr(&o).contains("panicked"));
    }
}
