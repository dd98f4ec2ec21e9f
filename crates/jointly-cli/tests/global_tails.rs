//! Issue #15 acceptance, with a deterministic iteration budget (no timing,
//! so a loaded machine cannot change a verdict): `jointly bench --task pose
//! --budget-iterations` on 1 000 random reachable full-pose targets per
//! robot, seeded at the middle of the joint ranges, on the vendored public
//! URDFs (Panda, UR5, xArm7: ≥ 99.9% success) and on the shipped coupled
//! models (Harmony with its mirror and nonlinear SHR polynomial, the human
//! arm with ten linear couplings: ≥ 99.5%).
//!
//! Every answer the bench calls a success is checked here without jointly's
//! chain or constraint code: the tip frame is recomputed as plain products
//! of the URDF's joint origins and axes, every joint is within the URDF's
//! limits, every URDF mimic and every coupling of the model file (parsed
//! here from its TOML: mirror, linear, polynomial of the elevation angle
//! between two links) holds to the solver's tolerance.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod support;

use std::collections::HashMap;
use std::fmt::Write;
use std::path::Path;

use jointly::core::solver::random_reachable_targets;
use jointly::core::{Robot, TaskKind};
use nalgebra::{UnitQuaternion, Vector3};
use serde_json::Value;
use support::urdf_product::urdf_fk;
use support::{repo, run, scratch, text};

/// Iteration budget per target (a 5 ms time budget is 5 000 to 10 000
/// iterations on the machines measured in the README).
const BUDGET: &str = "5000";
/// Targets per robot.
const TARGETS: usize = 1000;
/// The solver's tolerances (`Settings::default()`, `LevenbergSettings`):
/// position (m), orientation (rad), couplings.
const TASK_TOL: f64 = 1e-5;
const ORIENTATION_TOL: f64 = 1e-5;
const COUPLING_TOL: f64 = 1e-10;
/// Round-off between this file's FK and jointly's.
const SLACK: f64 = 1e-9;

/// A rigid transform.
/// The largest coupling residual of the model file's `[[constraint]]`
/// tables at `q` (recomputed here; kinds mirror, linear, polynomial of an
/// elevation angle), with the URDF's mimics.
fn coupling_residual(
    robot: &Robot,
    base: &str,
    constraints: &[toml::Value],
    q: &HashMap<String, f64>,
) -> f64 {
    let v = |name: &str| {
        *q.get(name)
            .unwrap_or_else(|| panic!("{name} is not a variable of the model"))
    };
    let mut worst = 0.0_f64;
    for j in &robot.joints {
        // mimics on the chain (a Panda finger mimics the other, off the chain)
        if let Some(m) = j.mimic.as_ref().filter(|_| q.contains_key(&j.name)) {
            worst = worst.max((v(&j.name) - (m.multiplier * v(&m.joint) + m.offset)).abs());
        }
    }
    for c in constraints {
        let joint = c["joint"].as_str().unwrap();
        let wanted = match c["kind"].as_str().unwrap() {
            "mirror" => -v(c["of"].as_str().unwrap()),
            "linear" => {
                let mut s = c
                    .get("offset")
                    .and_then(toml::Value::as_float)
                    .unwrap_or(0.0);
                for src in c["sources"].as_array().unwrap() {
                    s += src["multiplier"].as_float().unwrap() * v(src["joint"].as_str().unwrap());
                }
                s
            }
            "polynomial" => {
                let input = &c["input"];
                assert_eq!(input["kind"].as_str(), Some("elevation"));
                let from = urdf_fk(robot, base, input["from"].as_str().unwrap(), q).p;
                let to = urdf_fk(robot, base, input["to"].as_str().unwrap(), q).p;
                let r: Vec<f64> = input["reference"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .map(|x| x.as_float().unwrap())
                    .collect();
                let d = (to - from).normalize();
                let reference = Vector3::new(r[0], r[1], r[2]).normalize();
                let beta = d.dot(&reference).clamp(-1.0, 1.0).acos();
                let deg = c.get("units").and_then(toml::Value::as_str) == Some("deg");
                let x = if deg { beta.to_degrees() } else { beta };
                let y: f64 = c["coefficients"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .enumerate()
                    .map(|(k, a)| a.as_float().unwrap() * x.powi(k as i32))
                    .sum();
                if deg { y.to_radians() } else { y }
            }
            other => panic!("kind {other} not recomputed by this test"),
        };
        worst = worst.max((v(joint) - wanted).abs());
    }
    worst
}

/// Runs the bench on `spec` (a URDF with its tip or a model TOML) and
/// checks every success independently; returns the success rate.
fn bench_and_check(
    label: &str,
    spec: &str,
    tip: Option<&str>,
    urdf: &Path,
    toml: Option<&Path>,
) -> f64 {
    let options = jointly::LoadOptions {
        task: Some(TaskKind::Pose),
        tip: tip.map(String::from),
        ..Default::default()
    };
    let model = jointly::load(spec, &options).unwrap().model;
    let base = model.chain().base().to_string();
    let tip_link = model.chain().tip().to_string();
    let names: Vec<String> = model.chain().variable_names().map(String::from).collect();
    let robot = jointly::urdf::read_urdf_file(urdf).unwrap().robot;
    let constraints: Vec<toml::Value> = match toml {
        Some(p) => {
            let doc: toml::Value = toml::from_str(&std::fs::read_to_string(p).unwrap()).unwrap();
            doc.get("constraint")
                .and_then(toml::Value::as_array)
                .cloned()
                .unwrap_or_default()
        }
        None => Vec::new(),
    };
    // the targets, written as a CSV the bench reads
    let targets = random_reachable_targets(&model, TARGETS, 15).unwrap();
    let mut csv = String::from("x,y,z,qw,qx,qy,qz\n");
    let mut goals = Vec::new();
    for t in &targets {
        let g = t.first();
        let r = g.orientation.unwrap();
        let uq = UnitQuaternion::from_matrix(&r);
        let _ = writeln!(
            csv,
            "{:?},{:?},{:?},{:?},{:?},{:?},{:?}",
            g.position.x, g.position.y, g.position.z, uq.w, uq.i, uq.j, uq.k
        );
        goals.push((g.position, *uq.to_rotation_matrix().matrix()));
    }
    let dir = scratch(&format!("tails-{label}"));
    let file = dir.join("targets.csv");
    std::fs::write(&file, csv).unwrap();
    let mut args = vec!["bench", spec];
    if let Some(t) = tip {
        args.extend(["--tip", t]);
    }
    let file_text = text(&file);
    args.extend([
        "--task",
        "pose",
        "--targets",
        &file_text,
        "--budget-iterations",
        BUDGET,
        "--threads",
        "2",
        "--json",
        "--allow-failures",
    ]);
    let r = run(&args);
    assert_eq!(r.code, Some(0), "{label}: {}", r.stderr);
    let v: Value = serde_json::from_str(&r.stdout).unwrap();
    assert_eq!(v["budget"]["kind"], "iterations");
    assert!(v["t_fkj_ns"].as_f64().unwrap() > 0.0);
    let sols = v["solutions"].as_array().unwrap();
    assert_eq!(sols.len(), TARGETS);
    let limits: HashMap<&str, (f64, f64)> = robot
        .joints
        .iter()
        .filter(|j| j.limits.is_bounded())
        .map(|j| (j.name.as_str(), (j.limits.lower, j.limits.upper)))
        .collect();
    let mut ok = 0;
    for (k, (s, (p, rot))) in sols.iter().zip(&goals).enumerate() {
        let q: Vec<f64> = s["q"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect();
        let by_name: HashMap<String, f64> = names.iter().cloned().zip(q.iter().copied()).collect();
        for (name, x) in &by_name {
            if let Some((lo, hi)) = limits.get(name.as_str()) {
                assert!(
                    *x >= *lo && *x <= *hi,
                    "{label} target {k}: {name} = {x} outside [{lo}, {hi}]"
                );
            }
        }
        if s["success"] != Value::Bool(true) {
            continue;
        }
        let f = urdf_fk(&robot, &base, &tip_link, &by_name);
        let dp = (f.p - p).norm();
        let rel = rot * f.r.transpose();
        let angle = (0.5 * (rel.trace() - 1.0)).clamp(-1.0, 1.0).acos();
        let c = coupling_residual(&robot, &base, &constraints, &by_name);
        assert!(
            dp <= TASK_TOL + SLACK,
            "{label} target {k}: position error {dp}"
        );
        assert!(
            angle <= ORIENTATION_TOL + 1e-7,
            "{label} target {k}: orientation error {angle}"
        );
        assert!(
            c <= COUPLING_TOL + SLACK,
            "{label} target {k}: coupling residual {c}"
        );
        if ok == 0 {
            // the check can fail: each coupled joint moved by 1e-8 rad
            for c in &constraints {
                let mut moved = by_name.clone();
                *moved.get_mut(c["joint"].as_str().unwrap()).unwrap() += 1e-8;
                let r = coupling_residual(&robot, &base, &constraints, &moved);
                assert!(r > COUPLING_TOL, "{label}: {c} not checked");
            }
        }
        ok += 1;
    }
    assert_eq!(
        v["failed"].as_u64().unwrap() as usize,
        TARGETS - ok,
        "{label}: the failed count"
    );
    ok as f64 / TARGETS as f64
}

#[test]
fn public_urdfs_full_pose_from_mid_range() {
    for (file, tip) in [
        ("panda.urdf", "panda_hand_tcp"),
        ("ur5.urdf", "tool0"),
        ("xarm7.urdf", "link_eef"),
    ] {
        let urdf = repo().join("tests/data").join(file);
        let rate = bench_and_check(file, &text(&urdf), Some(tip), &urdf, None);
        assert!(rate >= 0.999, "{file}: success rate {rate}");
    }
}

#[test]
fn coupled_models_full_pose_with_couplings_held() {
    for (dir, toml, urdf) in [
        ("harmony", "harmony-right.toml", "harmony-right.urdf"),
        ("human-arm", "human-arm.toml", "human-arm.urdf"),
    ] {
        let toml = repo().join("models").join(dir).join(toml);
        let urdf = repo().join("models").join(dir).join(urdf);
        let rate = bench_and_check(dir, &text(&toml), None, &urdf, Some(&toml));
        assert!(rate >= 0.995, "{dir}: success rate {rate}");
    }
}

#[test]
fn bench_out_writes_the_csv_and_the_histogram() {
    let dir = scratch("bench-out");
    let out = text(&dir.join("out"));
    let r = run(&[
        "bench",
        "iiwa14",
        "--n",
        "50",
        "--budget-iterations",
        "2000",
        "--threads",
        "1",
        "--out",
        &out,
    ]);
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    assert!(
        r.stdout.contains("t_FKJ (one FK + tip Jacobian"),
        "{}",
        r.stdout
    );
    assert!(
        r.stdout.contains("time per target (t_FKJ): p50"),
        "{}",
        r.stdout
    );
    assert!(r.stdout.contains("budget: 2000 iterations"), "{}", r.stdout);
    let csv = std::fs::read_to_string(dir.join("out/bench.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(
        lines.next().unwrap(),
        "target,success,status,restarts,iterations,time_us,time_fkj,position_error,orientation_error,constraint_error"
    );
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 50);
    for (i, row) in rows.iter().enumerate() {
        assert_eq!(row.len(), 10);
        assert_eq!(row[0], i.to_string());
        assert!(row[4].parse::<usize>().unwrap() <= 2000);
        assert!(row[5].parse::<f64>().unwrap() > 0.0);
        assert_eq!(row[1] == "true", row[2] == "converged");
    }
    let png = std::fs::read(dir.join("out/histogram.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    assert!(dir.join("out/histogram.svg").exists());
}

/// `jointly bench iiwa14 --task position` on the targets `csv` (written to
/// `dir/name`) with an iteration budget, and `extra` arguments.
fn bench_position_targets(
    dir: &Path,
    name: &str,
    csv: &str,
    budget: &str,
    extra: &[&str],
) -> support::Run {
    let file = dir.join(name);
    std::fs::write(&file, csv).unwrap();
    let f = text(&file);
    let mut args = vec![
        "bench",
        "iiwa14",
        "--task",
        "position",
        "--targets",
        &f,
        "--budget-iterations",
        budget,
    ];
    args.extend_from_slice(extra);
    run(&args)
}

#[test]
fn budget_iterations_caps_every_target_and_conflicts_with_timeout() {
    // a target out of reach: the budget is spent, never exceeded
    let dir = scratch("bench-budget");
    let r = bench_position_targets(&dir, "far.csv", "5,0,0\n0,0,3\n", "300", &["--json"]);
    assert_eq!(r.code, Some(3), "{}", r.stderr);
    let v = r.json();
    assert_eq!(v["failed"], 2);
    for s in v["solutions"].as_array().unwrap() {
        assert_eq!(s["iterations"], 300);
        assert!(s["restarts"].as_u64().unwrap() > 0);
    }
    let r = run(&[
        "bench",
        "iiwa14",
        "--budget-iterations",
        "300",
        "--timeout-us",
        "100",
    ]);
    assert_eq!(r.code, Some(2), "{}", r.stderr);
    let r = run(&["bench", "iiwa14", "--budget-iterations", "0"]);
    assert_eq!(r.code, Some(2), "{}", r.stderr);
}

/// `jointly bench` with targets it could not solve printed a success rate
/// and exited 0; which targets failed was only in `--json` or `--out`. Now
/// the text names each one (number, goal, status, errors of the best
/// answer) and the exit is 3, 0 with `--allow-failures`.
#[test]
fn regression_bench_with_unsolved_targets_exited_0_without_naming_them() {
    let dir = scratch("bench-unsolved");
    // target 1 is 5 m away (out of reach), targets 0 and 2 are reachable
    let csv = "x,y,z\n0.4,0.1,0.6\n5,0,0\n0.3,-0.2,0.5\n";
    let bench = |extra: &[&str]| bench_position_targets(&dir, "mixed.csv", csv, "300", extra);
    let r = bench(&["--threads", "1"]);
    assert_eq!(r.code, Some(3), "{}\n{}", r.stdout, r.stderr);
    assert!(r.stdout.contains("success: 66.67% (2/3)"), "{}", r.stdout);
    assert!(
        r.stdout.contains("not solved: 1 of 3 targets"),
        "{}",
        r.stdout
    );
    let line = r
        .stdout
        .lines()
        .find(|l| l.trim_start().starts_with("target "))
        .unwrap_or_else(|| panic!("no target line in {}", r.stdout));
    assert!(
        line.contains(
            "target 1 at (5.0000, 0.0000, 0.0000) m: max_iterations after 300 iterations"
        ),
        "{line}"
    );
    // the best answer's error is reported: the iiwa14 reaches ~1.3 m
    let err: f64 = line
        .split("position error ")
        .nth(1)
        .and_then(|t| t.split(' ').next())
        .and_then(|t| t.parse().ok())
        .unwrap_or_else(|| panic!("no position error in {line}"));
    assert!((3.0..5.0).contains(&err), "{line}");
    assert_eq!(
        r.stdout
            .lines()
            .filter(|l| l.trim_start().starts_with("target "))
            .count(),
        1,
        "{}",
        r.stdout
    );
    let r = bench(&["--threads", "1", "--allow-failures"]);
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    assert!(r.stdout.contains("target 1 at"), "{}", r.stdout);
    let r = bench(&["--threads", "1", "--allow-failures", "--json"]);
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    let v = r.json();
    let sols = v["solutions"].as_array().unwrap();
    // the iteration budget ended it: `max_iterations`, not `unreachable`
    assert_eq!(sols[1]["status"], "max_iterations");
    assert!(sols[1]["position_error"].as_f64().unwrap() > 3.0);
    assert_eq!(sols[0]["status"], "converged");
    assert!(sols[0]["position_error"].as_f64().unwrap() <= 1e-5);
    // more than ten: ten listed, the rest counted
    let far: String = (0..12).map(|i| format!("{},0,3\n", 4 + i)).collect();
    let r = bench_position_targets(&dir, "far.csv", &far, "20", &[]);
    assert_eq!(r.code, Some(3), "{}", r.stderr);
    let listed = r
        .stdout
        .lines()
        .filter(|l| l.trim_start().starts_with("target "))
        .count();
    assert_eq!(listed, 10, "{}", r.stdout);
    assert!(r.stdout.contains("… and 2 more"), "{}", r.stdout);
}
