//! The viewer in a real browser: pages written by `jointly view` are opened
//! from disk (`file://`) in headless Chromium (the distribution's
//! `/usr/bin/chromium`, driven by playwright-core through
//! `crates/jointly-view/browser-test/check.mjs`) and checked against the
//! CSVs and jointly's own forward kinematics.
//!
//! Needs `node`, Chromium and `npm install` in `crates/jointly-view/browser-test`
//! (`.ci/run` does all three); without them the test prints why it skipped
//! and passes. `JOINTLY_CHROMIUM` overrides the browser path;
//! `JOINTLY_VIEW_SCREENSHOTS=DIR` also copies the Harmony screenshots there
//! (that is how `docs/viewer/` was made).
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests may panic on broken fixtures

mod common;
mod support;

use std::path::{Path, PathBuf};
use std::process::Command;

use common::jointly;
use jointly::{LoadOptions, Loaded};
use serde_json::{Value, json};
use support::Scratch;

/// A fresh directory of this test, removed when dropped.
fn tmp(name: &str) -> Scratch {
    Scratch::dir(&format!(
        "jointly-view-browser-{}-{name}",
        std::process::id()
    ))
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn browser_test_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../jointly-view/browser-test")
}

/// Why the browser test cannot run here, if it cannot.
fn missing_prerequisite(chromium: &Path) -> Option<String> {
    if !chromium.is_file() {
        return Some(format!(
            "no Chromium at {} (`apt-get install -y chromium`, or set JOINTLY_CHROMIUM)",
            chromium.display()
        ));
    }
    if Command::new("node").arg("--version").output().is_err() {
        return Some("no `node` on PATH".into());
    }
    let pw = browser_test_dir().join("node_modules/playwright-core/package.json");
    if !pw.is_file() {
        return Some(format!(
            "playwright-core is not installed (`cd {} && PLAYWRIGHT_SKIP_BROWSER_DOWNLOAD=1 npm install`)",
            browser_test_dir().display()
        ));
    }
    None
}

#[track_caller]
fn run_ok(args: &[&str]) -> String {
    let o = jointly(args);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stdout).to_string()
}

/// `(header, rows)` of a solver CSV (the `status` column left as text).
fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines
        .map(|l| l.split(',').map(String::from).collect())
        .collect();
    (header, rows)
}

/// q of row `k` in the model's variable order.
fn q_of(model: &Loaded, header: &[String], row: &[String]) -> Vec<f64> {
    model
        .model
        .chain()
        .variable_names()
        .map(|n| {
            let c = header.iter().position(|h| h == n).unwrap();
            row[c].parse().unwrap()
        })
        .collect()
}

/// Largest difference between the page's link frames and jointly's.
fn fk_difference(model: &Loaded, q: &[f64], page_frames: &Value) -> f64 {
    let rust = jointly_view::scene::link_frames(&model.model, q).unwrap();
    let js = page_frames.as_array().unwrap();
    assert_eq!(js.len(), rust.len());
    let mut worst = 0.0_f64;
    for (r, j) in rust.iter().zip(js) {
        let j = common::floats(j);
        assert_eq!(j.len(), 12);
        for (a, b) in r.iter().zip(&j) {
            worst = worst.max((a - b).abs());
        }
    }
    worst
}

struct PageCase {
    name: &'static str,
    file: PathBuf,
    model: Loaded,
    /// The run directory and the solver whose CSV the page shows first.
    run: Option<(PathBuf, &'static str)>,
    frames: Vec<usize>,
}

/// A small URDF with a box, a cylinder, a sphere, a binary and an ASCII STL
/// (relative path and `package://`), and an unresolved mesh.
fn shapes_model(dir: &Path) -> PathBuf {
    std::fs::create_dir_all(dir.join("meshes")).unwrap();
    let mut stl = vec![0u8; 80];
    let tris: Vec<[f32; 9]> = (0..24)
        .map(|i| {
            let a = i as f32 * std::f32::consts::TAU / 24.0;
            let b = a + std::f32::consts::TAU / 24.0;
            [
                0.0,
                0.0,
                0.08,
                0.04 * a.cos(),
                0.04 * a.sin(),
                0.0,
                0.04 * b.cos(),
                0.04 * b.sin(),
                0.0,
            ]
        })
        .collect();
    stl.extend_from_slice(&(tris.len() as u32).to_le_bytes());
    for t in &tris {
        stl.extend_from_slice(&[0u8; 12]);
        for v in t {
            stl.extend_from_slice(&v.to_le_bytes());
        }
        stl.extend_from_slice(&[0, 0]);
    }
    std::fs::write(dir.join("meshes/cone.stl"), stl).unwrap();
    std::fs::write(
        dir.join("meshes/wedge.stl"),
        "solid w\nfacet normal 0 0 1\nouter loop\nvertex 0 -0.03 0\nvertex 0.1 0 0\nvertex 0 0.03 0\nendloop\nendfacet\nendsolid w\n",
    )
    .unwrap();
    let urdf = r#"<robot name="shapes">
  <link name="base"><visual><origin xyz="0 0 0.025"/><geometry><box size="0.2 0.2 0.05"/></geometry>
    <material name="dark"><color rgba="0.3 0.3 0.35 1"/></material></visual></link>
  <link name="l1"><visual><origin xyz="0 0 0.15"/><geometry><cylinder radius="0.03" length="0.3"/></geometry>
    <material name="orange"><color rgba="0.9 0.5 0.1 1"/></material></visual></link>
  <link name="l2"><visual><geometry><sphere radius="0.05"/></geometry></visual>
    <visual><origin xyz="0.1 0 0" rpy="0 1.5708 0"/><geometry><mesh filename="meshes/cone.stl"/></geometry></visual></link>
  <link name="l3"><visual><geometry><mesh filename="package://parts/meshes/wedge.stl" scale="2 2 2"/></geometry></visual></link>
  <link name="tool"><visual><geometry><mesh filename="package://absent/tool.stl"/></geometry></visual></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><origin xyz="0 0 0.05"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="0 0 0.3"/><axis xyz="0 1 0"/>
    <limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="slide" type="prismatic"><parent link="l2"/><child link="l3"/><origin xyz="0.2 0 0"/><axis xyz="1 0 0"/>
    <limit lower="0" upper="0.1" effort="1" velocity="1"/></joint>
  <joint name="tool_fixed" type="fixed"><parent link="l3"/><child link="tool"/><origin xyz="0.15 0 0" rpy="0 0 0.4"/></joint>
</robot>"#;
    let p = dir.join("shapes.urdf");
    std::fs::write(&p, urdf).unwrap();
    p
}

/// A pose trajectory for the Panda: a 4 cm circle at the home orientation.
fn panda_pose_trajectory(dir: &Path) -> PathBuf {
    let fk: Value = serde_json::from_str(&run_ok(&[
        "fk",
        "panda",
        "--q=0,-0.785,0,-2.356,0,1.571,0.785",
        "--json",
    ]))
    .unwrap();
    let p = common::floats(&fk["position"]);
    let q = common::floats(&fk["quaternion"]);
    let mut csv = String::from("t,x,y,z,qw,qx,qy,qz\n");
    for k in 0..51 {
        let a = k as f64 / 50.0 * std::f64::consts::TAU;
        csv.push_str(&format!(
            "{},{},{},{},{},{},{},{}\n",
            k as f64 * 0.1,
            p[0],
            p[1] + 0.04 * a.sin(),
            p[2] + 0.04 * (a.cos() - 1.0),
            q[0],
            q[1],
            q[2],
            q[3]
        ));
    }
    let f = dir.join("panda-pose.csv");
    std::fs::write(&f, csv).unwrap();
    f
}

/// Copies a run with every solver CSV's last `status` column (added when
/// missing) saying `max_iterations` on every 7th sample, `converged`
/// elsewhere.
fn with_status(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        let name = e.file_name().to_string_lossy().to_string();
        let text = std::fs::read_to_string(e.path()).unwrap();
        let text = if name.ends_with(".csv") && name != "target.csv" {
            // `jointly track` writes the column already: then only every
            // 7th status changes.
            let has = text.lines().next().is_some_and(|h| h.ends_with(",status"));
            text.lines()
                .enumerate()
                .map(|(i, l)| {
                    let row = if has && i > 0 {
                        l.rsplit_once(',').map_or(l, |(a, _)| a)
                    } else {
                        l
                    };
                    match i {
                        0 if has => format!("{l}\n"),
                        0 => format!("{l},status\n"),
                        _ if i % 7 == 0 => format!("{row},max_iterations\n"),
                        _ => format!("{row},converged\n"),
                    }
                })
                .collect()
        } else {
            text
        };
        std::fs::write(to.join(name), text).unwrap();
    }
}

/// The 10 000-sample page's load budget (ms, the page's own clock).
const LOAD_BUDGET_MS: f64 = 2000.0;

#[test]
fn pages_work_in_headless_chromium() {
    let chromium = std::env::var_os("JOINTLY_CHROMIUM")
        .map_or_else(|| PathBuf::from("/usr/bin/chromium"), PathBuf::from);
    if let Some(why) = missing_prerequisite(&chromium) {
        println!("SKIPPED the browser test of the viewer: {why}");
        eprintln!("SKIPPED the browser test of the viewer: {why}");
        return;
    }
    let dir = tmp("pages");
    let load = |spec: &str, tip: Option<&str>| {
        let o = LoadOptions {
            tip: tip.map(String::from),
            ..Default::default()
        };
        jointly::load(spec, &o).unwrap()
    };
    let mut cases = Vec::new();

    // Harmony, five solvers, the frontal circle (the screenshots).
    let harmony_run = dir.join("harmony");
    run_ok(&[
        "track",
        "harmony",
        "--trajectory",
        "circle",
        "--solver",
        "jik,pg,cpg,priority,qp",
        "--out",
        s(&harmony_run),
    ]);
    let page = dir.join("harmony.html");
    run_ok(&[
        "view",
        "harmony",
        "--run",
        s(&harmony_run),
        "--out",
        s(&page),
    ]);
    cases.push(PageCase {
        name: "harmony",
        file: page,
        model: load("harmony", None),
        run: Some((harmony_run.clone(), "jik")),
        frames: vec![0, 37, 120, 200],
    });
    // The same run with a `status` column; the page shows `priority` first.
    let status_run = dir.join("harmony-status");
    with_status(&harmony_run, &status_run);
    let page = dir.join("harmony-status.html");
    run_ok(&[
        "view",
        "harmony",
        "--run",
        s(&status_run),
        "--out",
        s(&page),
    ]);
    cases.push(PageCase {
        name: "harmony-status",
        file: page,
        model: load("harmony", None),
        run: Some((status_run, "priority")),
        frames: vec![7, 150],
    });
    // 10 000 samples, two solvers: the load-time budget.
    let big_run = dir.join("harmony-10k");
    run_ok(&[
        "track",
        "harmony",
        "--trajectory",
        "circle",
        "--points",
        "10000",
        "--solver",
        "jik,priority",
        "--out",
        s(&big_run),
    ]);
    let page = dir.join("harmony-10k.html");
    run_ok(&["view", "harmony", "--run", s(&big_run), "--out", s(&page)]);
    cases.push(PageCase {
        name: "harmony-10k",
        file: page,
        model: load("harmony", None),
        run: Some((big_run, "jik")),
        frames: vec![0, 4321, 9999],
    });
    // A pose task with orientation targets (Panda).
    let traj = panda_pose_trajectory(&dir);
    let panda_run = dir.join("panda-pose");
    run_ok(&[
        "track",
        "panda",
        "--trajectory",
        s(&traj),
        "--solver",
        "priority",
        "--out",
        s(&panda_run),
    ]);
    let page = dir.join("panda-pose.html");
    run_ok(&["view", "panda", "--run", s(&panda_run), "--out", s(&page)]);
    cases.push(PageCase {
        name: "panda-pose",
        file: page,
        model: load("panda", None),
        run: Some((panda_run, "priority")),
        frames: vec![0, 25, 50],
    });
    // Primitives and STL meshes (model only).
    let shapes = shapes_model(&dir.join("shapes"));
    let page = dir.join("shapes.html");
    run_ok(&[
        "view",
        s(&shapes),
        "--tip",
        "tool",
        "--package-path",
        &format!("parts={}", dir.join("shapes").display()),
        "--out",
        s(&page),
    ]);
    cases.push(PageCase {
        name: "shapes",
        file: page,
        model: load(s(&shapes), Some("tool")),
        run: None,
        frames: vec![0],
    });
    // A public URDF without its meshes: capsules (model only).
    let ur5 = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/data/ur5.urdf");
    let page = dir.join("ur5.html");
    run_ok(&["view", s(&ur5), "--tip", "tool0", "--out", s(&page)]);
    cases.push(PageCase {
        name: "ur5",
        file: page,
        model: load(s(&ur5), Some("tool0")),
        run: None,
        frames: vec![0],
    });

    // URDF mimic joints eliminated from q: the page computes the mimic
    // finger from its source (home: finger_joint = 0.4, its mimic -0.4).
    let page = dir.join("robotiq-eliminate.html");
    run_ok(&[
        "view",
        "robotiq-2f85",
        "--mimic",
        "eliminate",
        "--out",
        s(&page),
    ]);
    let robotiq = jointly::load(
        "robotiq-2f85",
        &LoadOptions {
            mimic: Some(jointly::MimicMode::Eliminate),
            ..Default::default()
        },
    )
    .unwrap();
    assert!(robotiq.model.chain().joints().len() > robotiq.model.dof());
    cases.push(PageCase {
        name: "robotiq-eliminate",
        file: page,
        model: robotiq,
        run: None,
        frames: vec![0],
    });

    // A kinematic tree: TALOS's two arms from the torso, one task each.
    let talos = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/data/talos-reduced.urdf");
    let tree_toml = dir.join("talos-arms.toml");
    std::fs::write(
        &tree_toml,
        format!(
            "name = \"talos-arms\"\nurdf = {:?}\nbase = \"torso_2_link\"\n\n\
             [[task]]\nlink = \"gripper_left_base_link\"\nkind = \"position\"\n\n\
             [[task]]\nlink = \"gripper_right_base_link\"\nkind = \"position\"\npriority = 2\n",
            talos.canonicalize().unwrap()
        ),
    )
    .unwrap();
    let page = dir.join("talos-arms.html");
    run_ok(&["view", s(&tree_toml), "--out", s(&page)]);
    let tree = load(s(&tree_toml), None);
    assert!(!tree.model.chain().is_serial(), "the TALOS arms are a tree");
    cases.push(PageCase {
        name: "talos-arms",
        file: page,
        model: tree,
        run: None,
        frames: vec![0],
    });

    // Screenshots of Harmony at three times, plus one of each other page.
    // Relative to the workspace root (tests run in the crate's directory).
    let shots_dir = std::env::var_os("JOINTLY_VIEW_SCREENSHOTS")
        .map(|d| Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").join(d));
    let shot = |name: &str| dir.join(format!("{name}.png"));
    let harmony_shots = [
        (0usize, "harmony-t0"),
        (70, "harmony-t3.5"),
        (140, "harmony-t7"),
    ];
    let pages: Vec<Value> = cases
        .iter()
        .map(|c| {
            let shots: Vec<Value> = if c.name == "harmony" {
                harmony_shots
                    .iter()
                    .map(|(k, n)| json!({"k": k, "path": shot(n)}))
                    .collect()
            } else {
                vec![json!({"k": c.frames[c.frames.len() / 2], "path": shot(c.name)})]
            };
            let mut p = json!({
                "name": c.name, "file": c.file, "frames": c.frames, "shots": shots,
                "control": c.name == "harmony" || c.name == "shapes",
                "play": c.name == "harmony",
            });
            if let Some((_, solver)) = &c.run {
                p["solver"] = json!(solver);
                p["slider"] = json!(c.frames[c.frames.len() - 1] / 2);
            }
            if c.name == "harmony-10k" {
                // the load-time budget: up to three loads while over it
                p["loadBudgetMs"] = json!(LOAD_BUDGET_MS);
                p["loadAttempts"] = json!(3);
            }
            p
        })
        .collect();
    let spec_file = dir.join("spec.json");
    let results_file = dir.join("results.json");
    std::fs::write(
        &spec_file,
        json!({"chromium": chromium, "pages": pages, "output": results_file}).to_string(),
    )
    .unwrap();
    let started = std::time::Instant::now();
    let o = Command::new("node")
        .arg(browser_test_dir().join("check.mjs"))
        .arg(&spec_file)
        .output()
        .expect("run node");
    assert!(
        o.status.success(),
        "check.mjs failed: {}\n{}",
        String::from_utf8_lossy(&o.stderr),
        String::from_utf8_lossy(&o.stdout)
    );
    let browser_secs = started.elapsed().as_secs_f64();
    let results: Value =
        serde_json::from_str(&std::fs::read_to_string(&results_file).unwrap()).unwrap();
    let results = results["results"].as_array().unwrap();
    assert_eq!(results.len(), cases.len());

    let mut report = vec![format!("browser session {browser_secs:.1} s")];
    for (c, r) in cases.iter().zip(results) {
        let name = c.name;
        assert_eq!(r["failure"], Value::Null, "{name}: {}", r["failure"]);
        assert_eq!(r["ready"], true, "{name}: not ready, error {}", r["error"]);
        assert_eq!(r["consoleErrors"], json!([]), "{name}: console errors");
        // Nothing but the file itself and the blob: three.js is imported from.
        for u in r["requests"].as_array().unwrap() {
            let u = u.as_str().unwrap();
            assert!(
                u.starts_with("file://") || u.starts_with("blob:"),
                "{name}: request {u}"
            );
        }
        let chain = c.model.model.chain().links();
        assert_eq!(r["links"], json!(chain.len()), "{name}: links drawn");
        let names: Vec<&str> = chain.iter().map(|l| l.name.as_str()).collect();
        assert_eq!(r["linkNames"], json!(names), "{name}");
        let mut fk_worst = 0.0_f64;
        match &c.run {
            Some((run_dir, solver)) => {
                let (header, rows) = read_csv(&run_dir.join(format!("{solver}.csv")));
                let (_, targets) = read_csv(&run_dir.join("target.csv"));
                assert_eq!(r["samples"], json!(rows.len()), "{name}: samples");
                assert_eq!(r["solver"], json!(solver), "{name}");
                // After seek(samples - 1), joints equal the CSV's last row.
                let last = &r["jointsLast"];
                assert_eq!(last["sample"], json!(rows.len() - 1));
                let row = rows.last().unwrap();
                for (col, h) in header.iter().enumerate().skip(1) {
                    if h == "status" {
                        continue;
                    }
                    let want: f64 = row[col].parse().unwrap();
                    let got = last["joints"][h].as_f64().unwrap_or(f64::NAN);
                    assert!(
                        (got - want).abs() <= 1e-9,
                        "{name}: joint {h}: page {got}, CSV {want}"
                    );
                }
                // The page's forward kinematics against jointly's.
                for &k in &c.frames {
                    let f = &r["frames"][k.to_string()];
                    assert_eq!(f["sample"], json!(k), "{name}: seek({k})");
                    let q = q_of(&c.model, &header, &rows[k]);
                    fk_worst = fk_worst.max(fk_difference(&c.model, &q, &f["links"]));
                    let tip = c.model.model.chain().fk(&q).unwrap().translation;
                    let js_tip = common::floats(&f["tip"]);
                    assert!((js_tip[9] - tip.x).abs() < 1e-9 && (js_tip[11] - tip.z).abs() < 1e-9);
                    // The charts show jointly's errors of this sample (f32).
                    let mut eval = jointly_view::scene::Evaluator::new(&c.model.model);
                    let e = eval.evaluate(&q).unwrap();
                    let target: Vec<f64> = targets[k][1..4]
                        .iter()
                        .map(|x| x.parse().unwrap())
                        .collect();
                    let task: f64 = (0..3)
                        .map(|i| (e.tip[i] - target[i]).powi(2))
                        .sum::<f64>()
                        .sqrt()
                        * 1000.0;
                    let close = |page: &Value, want: f64, what: &str| {
                        let got = page.as_f64().unwrap();
                        assert!(
                            (got - want).abs() <= 1e-6 * want.abs() + 1e-30,
                            "{name} k={k}: {what}: page {got}, jointly {want}"
                        );
                    };
                    close(&f["errors"]["task"], task, "task error");
                    for (con, r) in c.model.model.constraints().names().iter().zip(e.residuals) {
                        close(&f["errors"][con.as_str()], *r, con);
                    }
                    let labels = f["errors"]["charts"].as_array().unwrap();
                    let orientation = usize::from(targets[k].len() == 8);
                    assert_eq!(
                        labels.len(),
                        e.residuals.len() + 1 + orientation,
                        "{name}: charts"
                    );
                    assert!(
                        labels
                            .iter()
                            .all(|l| l.as_str().is_some_and(|l| !l.is_empty())),
                        "{name}: chart labels"
                    );
                }
                // The slider moves to a sample as seek() does.
                let sl = &r["slider"];
                let k = c.frames[c.frames.len() - 1] / 2;
                assert_eq!(sl["sample"], json!(k), "{name}: slider");
                assert_eq!(sl["value"], json!(k), "{name}: slider");
                let q = q_of(&c.model, &header, &rows[k]);
                for (v, n) in c.model.model.chain().variable_names().enumerate() {
                    assert_eq!(
                        sl["joints"][n].as_f64(),
                        Some(q[v]),
                        "{name}: slider joint {n}"
                    );
                }
            }
            None => {
                assert_eq!(r["samples"], json!(1), "{name}");
                // Every moving joint, eliminated mimics included, at home.
                let q = c.model.model.home();
                for j in c.model.model.chain().joints() {
                    let want = j.multiplier * q[j.variable] + j.offset;
                    let got = r["jointsLast"]["joints"][&j.name].as_f64();
                    assert_eq!(got, Some(want), "{name}: joint {}", j.name);
                }
                let q = &c.model.model.home();
                fk_worst = fk_worst.max(fk_difference(&c.model, q, &r["frames"]["0"]["links"]));
                for (v, n) in c.model.model.chain().variable_names().enumerate() {
                    assert_eq!(
                        r["jointsLast"]["joints"][n].as_f64(),
                        Some(q[v]),
                        "{name}: {n}"
                    );
                }
            }
        }
        assert!(
            fk_worst <= 1e-9,
            "{name}: page FK differs from jointly's by {fk_worst:e}"
        );
        // Screenshots are not blank: far more structure than the background.
        let mut shot_stats = Vec::new();
        for sh in r["shots"].as_array().unwrap() {
            let v = sh["canvas"]["variance"].as_f64().unwrap();
            let far = sh["canvas"]["farFromBackground"].as_f64().unwrap();
            assert!(
                v > 50.0 && far > 0.01,
                "{name}: blank screenshot (variance {v}, {far})"
            );
            shot_stats.push(format!("variance {v:.0}, {:.1}% drawn", 100.0 * far));
        }
        // Play at 2x for ~0.6 s, then pause: the run advanced in its own
        // time, scaled, and holds still once paused.
        if let Some(p) = r.get("play").filter(|p| !p.is_null()) {
            assert_eq!(p["wasPlaying"], true, "{name}: {p}");
            assert!(
                p["playingLabel"].as_str().unwrap().contains("Pause"),
                "{name}: {p}"
            );
            assert!(
                p["pausedLabel"].as_str().unwrap().contains("Play"),
                "{name}: {p}"
            );
            assert_eq!(p["stillPlaying"], false, "{name}: {p}");
            assert_eq!(p["paused"], p["later"], "{name}: moved while paused: {p}");
            let (_, rows) = read_csv(&c.run.as_ref().unwrap().0.join("target.csv"));
            let k = p["paused"].as_u64().unwrap() as usize;
            let t: f64 = rows[k][0].parse().unwrap();
            let elapsed = p["elapsed"].as_f64().unwrap();
            assert!(
                t >= 1.2 && t <= 2.0 * elapsed + 0.1,
                "{name}: played to t = {t} s in {elapsed} s at 2x"
            );
            shot_stats.push(format!(
                "played to t = {t:.2} s in {elapsed:.2} s at 2x (attempt {})",
                p["attempt"]
            ));
        }
        // Every "Show" toggle (robot, joint axes, base & tip frames, tip
        // traces, target path, grid) changes the picture when unticked.
        if let Some(t) = r.get("toggles").filter(|t| !t.is_null()) {
            let t = t.as_array().unwrap();
            let labels: Vec<&str> = t.iter().map(|x| x["label"].as_str().unwrap()).collect();
            for want in ["robot", "joint axes", "base & tip frames", "ground grid"] {
                assert!(labels.contains(&want), "{name}: toggles {labels:?}");
            }
            if c.run.is_some() {
                assert!(
                    labels.contains(&"tip traces") && labels.contains(&"target path"),
                    "{name}: {labels:?}"
                );
            }
            let mut before =
                r["shots"].as_array().unwrap().last().unwrap()["canvas"]["checksum"].clone();
            for x in t {
                assert_ne!(
                    x["checksum"], before,
                    "{name}: unticking '{}' changed nothing",
                    x["label"]
                );
                before = x["checksum"].clone();
            }
        }
        if let Some(ctl) = r.get("control").filter(|c| !c.is_null()) {
            let v = ctl["variance"].as_f64().unwrap();
            let far = ctl["farFromBackground"].as_f64().unwrap();
            // The threshold separates a blank canvas from a drawn one.
            assert!(v <= 50.0 && far <= 0.01, "{name}: blank control {v} {far}");
            shot_stats.push(format!(
                "blank control: variance {v:.1}, {:.2}% drawn",
                100.0 * far
            ));
        }
        let load_ms = r["pageLoadMs"].as_f64().unwrap();
        let size_kib = std::fs::metadata(&c.file).unwrap().len() as f64 / 1024.0;
        report.push(format!(
            "{name}: {} links, {} samples, {size_kib:.0} KiB, ready {load_ms:.0} ms after navigation (wall {} ms), FK vs jointly {fk_worst:.1e}, {}",
            r["links"], r["samples"], r["wallLoadMs"], shot_stats.join("; ")
        ));
        if name == "harmony-10k" {
            // The page's own clock: navigation start (before the 2.6 MiB of
            // HTML are parsed) to `ready` (three.js inflated and imported,
            // data decoded, FK of every sample for the traces, scene built
            // and drawn). The wall time the test sees adds the driver's
            // round trips and is reported, not judged. The page is loaded
            // again (three loads at most) while it is over the budget, and
            // the fastest load is judged: CI failed once at 2 364 ms while
            // every test binary was competing for the VM's two cores. Quiet
            // loads on that VM took 1.0-2.0 s: the budget is close there.
            let loads = &r["loadsMs"];
            assert!(
                load_ms < LOAD_BUDGET_MS,
                "10k samples: ready after {load_ms} ms at best (loads {loads})"
            );
            report.push(format!("harmony-10k: loads {loads} ms"));
        }
    }
    if let Some(to) = shots_dir {
        std::fs::create_dir_all(&to).unwrap();
        for (_, n) in harmony_shots {
            std::fs::copy(shot(n), to.join(format!("{n}.png"))).unwrap();
        }
    }
    println!("{}", report.join("\n"));
}
