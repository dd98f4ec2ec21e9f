//! Issue #10 acceptance on descriptions nobody in this project wrote: the
//! vendored public URDFs of `tests/data/` (Kinova j2s6s200, Franka Panda,
//! UR5) track a 10 cm circle with every solver. Every row of every joint
//! table is within the joint limits; where a row says `converged`, the tip
//! position recomputed here — plain products of the URDF's joint origins
//! and axes, not jointly's chain code — is within 0.05 mm of the target;
//! `failed_points` is the real number of rows that did not converge.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod support;

use std::collections::HashMap;
use std::path::Path;

use serde_json::Value;
use support::urdf_product::urdf_fk;
use support::{read_csv, repo, run, scratch, text};

/// A rigid transform.
fn check_robot(file: &str, tip: &str) -> Vec<String> {
    let urdf = repo().join("tests/data").join(file);
    let robot = jointly::urdf::read_urdf_file(&urdf).unwrap().robot;
    let loaded = jointly::load(
        &text(&urdf),
        &jointly::LoadOptions {
            tip: Some(tip.into()),
            ..Default::default()
        },
    )
    .unwrap();
    let base = loaded.model.chain().base().to_string();
    let out = scratch(&format!("public-{file}"));
    let o = text(&out);
    let r = run(&[
        "track",
        &text(&urdf),
        "--tip",
        tip,
        "--trajectory",
        "circle",
        "--size",
        "0.1",
        "--solver",
        "all",
        "--out",
        &o,
        "--json",
    ]);
    assert!(matches!(r.code, Some(0 | 3)), "{file}: {}", r.stderr);
    let v: Value = serde_json::from_str(&r.stdout).unwrap();
    let any_failed = v["runs"]
        .as_array()
        .unwrap()
        .iter()
        .any(|r| r["failed_points"] != 0);
    assert_eq!(r.code, Some(if any_failed { 3 } else { 0 }), "{file}");
    let (_, targets) = read_csv(&out.join("target.csv"));
    let limits: HashMap<&str, (f64, f64)> = robot
        .joints
        .iter()
        .map(|j| (j.name.as_str(), (j.limits.lower, j.limits.upper)))
        .collect();
    let mut lines = Vec::new();
    for run in v["runs"].as_array().unwrap() {
        let solver = run["solver"].as_str().unwrap();
        let (header, rows) = read_csv(&out.join(format!("{solver}.csv")));
        assert_eq!(header.last().map(String::as_str), Some("status"));
        let names = &header[1..header.len() - 1];
        let mut failed = 0;
        let mut worst_converged = 0.0_f64;
        for (row, target) in rows.iter().zip(&targets) {
            let mut q = HashMap::new();
            for (name, value) in names.iter().zip(&row[1..]) {
                let x: f64 = value.parse().unwrap();
                let (lo, hi) = limits[name.as_str()];
                assert!(
                    x >= lo - 1e-9 && x <= hi + 1e-9,
                    "{file} {solver} t = {}: {name} = {x} outside [{lo}, {hi}]",
                    row[0]
                );
                q.insert(name.clone(), x);
            }
            let p = urdf_fk(&robot, &base, tip, &q).p;
            let t: Vec<f64> = target[1..4].iter().map(|x| x.parse().unwrap()).collect();
            let e = ((p.x - t[0]).powi(2) + (p.y - t[1]).powi(2) + (p.z - t[2]).powi(2)).sqrt();
            if row.last().unwrap() == "converged" {
                assert!(
                    e <= 5e-5,
                    "{file} {solver} t = {}: converged but {e} m off",
                    row[0]
                );
                worst_converged = worst_converged.max(e);
            } else {
                failed += 1;
            }
        }
        assert_eq!(
            run["failed_points"].as_u64().unwrap() as usize,
            failed,
            "{file} {solver}"
        );
        lines.push(format!(
            "{file} {solver}: {failed} of {} points did not converge, converged ones within {:.2e} mm",
            rows.len(),
            worst_converged * 1000.0
        ));
    }
    lines
}

#[test]
fn public_urdfs_track_a_10_cm_circle_honestly() {
    let mut report = Vec::new();
    for (file, tip) in [
        ("kinova-j2s6s200.urdf", "j2s6s200_end_effector"),
        ("panda.urdf", "panda_hand_tcp"),
        ("ur5.urdf", "tool0"),
    ] {
        assert!(Path::new(&repo().join("tests/data").join(file)).is_file());
        report.extend(check_robot(file, tip));
    }
    // Printed with --nocapture: the numbers quoted in the README.
    println!("{}", report.join("\n"));
}
