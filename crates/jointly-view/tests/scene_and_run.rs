//! The scene (links, visuals, STL meshes, capsules) and run directories
//! (columns checked against the model, errors per sample), without a
//! browser. The browser test is `crates/jointly-cli/tests/view_browser.rs`.
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests may panic on broken fixtures

use std::path::{Path, PathBuf};

use jointly_urdf::{LoadOptions, Loaded, load};
use jointly_view::scene::{Shape, link_frames};
use jointly_view::{Scene, SceneOptions, ViewError, build_page};

#[path = "../../../tests/support/scratch.rs"]
mod scratch;
use scratch::Scratch;

/// A fresh directory of this test, removed when dropped.
fn tmp(name: &str) -> Scratch {
    Scratch::dir(&format!("jointly-view-{}-{name}", std::process::id()))
}

fn load_urdf(path: &Path, tip: &str) -> Loaded {
    let options = LoadOptions {
        tip: Some(tip.into()),
        ..Default::default()
    };
    load(path.to_str().unwrap(), &options).unwrap()
}

fn scene_of(spec: &str, loaded: &Loaded, options: &SceneOptions) -> (Scene, Vec<String>) {
    let mut warnings = Vec::new();
    let urdf = jointly_view::scene::urdf_text(spec).unwrap();
    let s = Scene::new(
        &loaded.model,
        &loaded.robot,
        Some(&urdf),
        options,
        &mut warnings,
    )
    .unwrap();
    (s, warnings)
}

/// A binary STL of `n` triangles (a fan), little-endian.
fn binary_stl(n: usize) -> Vec<u8> {
    let mut b = vec![0u8; 80];
    b.extend_from_slice(&(n as u32).to_le_bytes());
    for i in 0..n {
        let a = i as f32 * 0.1;
        let tri = [
            0.0,
            0.0,
            0.0,
            a.cos(),
            a.sin(),
            0.0,
            (a + 0.1).cos(),
            (a + 0.1).sin(),
            0.02,
        ];
        b.extend_from_slice(&[0u8; 12]);
        for v in tri {
            b.extend_from_slice(&f32::to_le_bytes(v));
        }
        b.extend_from_slice(&[0, 0]);
    }
    b
}

const ASCII_STL: &str = "solid tetra\n\
 facet normal 0 0 -1\n  outer loop\n   vertex 0 0 0\n   vertex 0.05 0 0\n   vertex 0 0.05 0\n  endloop\n endfacet\n\
 facet normal 0 -1 0\n  outer loop\n   vertex 0 0 0\n   vertex 0 0 0.05\n   vertex 0.05 0 0\n  endloop\n endfacet\n\
endsolid tetra\n";

/// A 3-joint arm whose links show every kind of visual.
fn primitives_urdf(dir: &Path) -> PathBuf {
    std::fs::create_dir_all(dir.join("meshes")).unwrap();
    std::fs::create_dir_all(dir.join("pkg/parts")).unwrap();
    std::fs::write(dir.join("meshes/fan.stl"), binary_stl(12)).unwrap();
    std::fs::write(dir.join("pkg/parts/tetra.STL"), ASCII_STL).unwrap();
    let urdf = r#"<?xml version="1.0"?>
<robot name="shapes">
  <material name="steel"><color rgba="0.6 0.6 0.65 1"/></material>
  <link name="base"><visual><origin xyz="0 0 0.05"/><geometry><box size="0.2 0.2 0.1"/></geometry><material name="steel"/></visual></link>
  <link name="l1"><visual><origin xyz="0 0 0.15"/><geometry><cylinder radius="0.03" length="0.3"/></geometry>
    <material name="red"><color rgba="0.8 0.1 0.1 1"/></material></visual></link>
  <link name="l2"><visual><geometry><mesh filename="meshes/fan.stl" scale="2 2 2"/></geometry></visual>
    <visual><geometry><sphere radius="0.04"/></geometry></visual></link>
  <link name="l3"><visual><geometry><mesh filename="package://pkg/parts/tetra.STL"/></geometry></visual></link>
  <link name="l4"><visual><geometry><mesh filename="package://elsewhere/x.stl"/></geometry></visual></link>
  <link name="l5"><visual><geometry><mesh filename="meshes/missing.dae"/></geometry></visual></link>
  <link name="tool"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><origin xyz="0 0 0.1"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="0 0 0.3" rpy="0.3 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="slide" type="prismatic"><parent link="l2"/><child link="l3"/><origin xyz="0.25 0 0"/><axis xyz="1 0 0"/>
    <limit lower="0" upper="0.2" effort="1" velocity="1"/></joint>
  <joint name="j3" type="continuous"><parent link="l3"/><child link="l4"/><origin xyz="0.1 0 0" rpy="0 0 0.5"/><axis xyz="0 0 1"/></joint>
  <joint name="weld" type="fixed"><parent link="l4"/><child link="l5"/><origin xyz="0.05 0 0"/></joint>
  <joint name="tool_fixed" type="fixed"><parent link="l5"/><child link="tool"/><origin xyz="0.05 0 0"/></joint>
</robot>"#;
    let p = dir.join("shapes.urdf");
    std::fs::write(&p, urdf).unwrap();
    p
}

#[test]
fn primitives_stl_meshes_and_capsule_fallback() {
    let dir = tmp("shapes");
    let urdf = primitives_urdf(&dir);
    let loaded = load_urdf(&urdf, "tool");
    let options = SceneOptions {
        package_paths: vec![("pkg".into(), dir.join("pkg"))],
    };
    let (scene, warnings) = scene_of(urdf.to_str().unwrap(), &loaded, &options);
    let names: Vec<&str> = scene.links.iter().map(|l| l.name.as_str()).collect();
    assert_eq!(names, ["base", "l1", "l2", "l3", "l4", "l5", "tool"]);
    assert_eq!(scene.links.len(), loaded.model.chain().links().len());
    // base: a box in the named material.
    assert_eq!(scene.links[0].bodies.len(), 1);
    assert!(matches!(scene.links[0].bodies[0].shape, Shape::Box(s) if s == [0.2, 0.2, 0.1]));
    assert_eq!(scene.links[0].bodies[0].color, Some([0.6, 0.6, 0.65, 1.0]));
    assert_eq!(scene.links[0].bodies[0].origin[11], 0.05);
    // l1: a cylinder with an inline colour.
    assert!(
        matches!(scene.links[1].bodies[0].shape, Shape::Cylinder { radius, length } if radius == 0.03 && length == 0.3)
    );
    assert_eq!(scene.links[1].bodies[0].color, Some([0.8, 0.1, 0.1, 1.0]));
    // l2: the binary STL (relative path, scaled) and a sphere.
    let Shape::Mesh {
        vertices,
        scale,
        source,
    } = &scene.links[2].bodies[0].shape
    else {
        panic!("l2: {:?}", scene.links[2].bodies[0].shape)
    };
    assert_eq!(vertices.len(), 12 * 9);
    assert_eq!(*scale, [2.0; 3]);
    assert!(source.ends_with("fan.stl"), "{source}");
    assert!(matches!(scene.links[2].bodies[1].shape, Shape::Sphere { radius } if radius == 0.04));
    // l3: the ASCII STL through package://pkg (upper-case extension).
    let Shape::Mesh { vertices, .. } = &scene.links[3].bodies[0].shape else {
        panic!("l3")
    };
    assert_eq!(vertices.len(), 2 * 9);
    assert_eq!(vertices[3], 0.05);
    // l4 (unknown package) and l5 (missing, not STL): capsules to the next
    // joint's origin; the tip link is a ball.
    for (i, link) in scene.links.iter().enumerate() {
        let drawn = !link.bodies.is_empty();
        assert_eq!(drawn, i < 4, "{}", link.name);
        assert_eq!(!link.capsules.is_empty(), !drawn, "{}", link.name);
    }
    assert_eq!(scene.links[4].capsules, [[0.05, 0.0, 0.0]]);
    assert_eq!(scene.links[6].capsules, [[0.0; 3]]);
    assert_eq!(warnings.len(), 2, "{warnings:?}");
    assert!(warnings[0].contains("link 'l4'") && warnings[0].contains("package 'elsewhere'"));
    assert!(warnings[0].ends_with("drawn as a capsule"), "{warnings:?}");
    assert!(warnings[1].contains("link 'l5'") && warnings[1].contains("missing.dae"));
    // Joints: kinds and how q drives them.
    let kinds: Vec<_> = scene
        .links
        .iter()
        .map(|l| {
            l.joint
                .as_ref()
                .map(|j| (j.name.as_str(), j.motion, j.drive))
        })
        .collect();
    use jointly_view::scene::Motion::*;
    assert_eq!(
        kinds,
        [
            None,
            Some(("j1", Revolute, Some(0))),
            Some(("j2", Revolute, Some(1))),
            Some(("slide", Prismatic, Some(2))),
            Some(("j3", Revolute, Some(3))),
            Some(("weld", Fixed, None)),
            Some(("tool_fixed", Fixed, None)),
        ]
    );
    assert_eq!(scene.variables, ["j1", "j2", "slide", "j3"]);
}

#[test]
fn a_missing_mesh_with_other_visuals_is_left_out_and_the_link_keeps_them() {
    let dir = tmp("partial");
    let urdf = r#"<robot name="p"><link name="a"><visual><geometry><mesh filename="nope.stl"/></geometry></visual>
      <visual><geometry><sphere radius="0.1"/></geometry></visual></link><link name="b"/>
      <joint name="j" type="continuous"><parent link="a"/><child link="b"/><origin xyz="0 0 1"/></joint></robot>"#;
    let p = dir.join("p.urdf");
    std::fs::write(&p, urdf).unwrap();
    let loaded = load_urdf(&p, "b");
    let (scene, warnings) = scene_of(p.to_str().unwrap(), &loaded, &SceneOptions::default());
    assert_eq!(scene.links[0].bodies.len(), 1);
    assert!(scene.links[0].capsules.is_empty());
    assert_eq!(warnings.len(), 1);
    assert!(warnings[0].ends_with("left out"), "{warnings:?}");
    // A corrupt STL is a warning too, never an error.
    std::fs::write(dir.join("nope.stl"), b"solid x\nvertex 1 2\n").unwrap();
    let (_, warnings) = scene_of(p.to_str().unwrap(), &loaded, &SceneOptions::default());
    assert!(
        warnings[0].contains("a vertex needs three numbers"),
        "{warnings:?}"
    );
}

/// Public URDFs whose meshes are absent: every link is still drawn (a
/// capsule), each problem is a warning, and the page builds.
#[test]
fn public_urdfs_fall_back_to_capsules() {
    let data = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/data");
    for (file, tip) in [
        ("ur5.urdf", "tool0"),
        ("panda.urdf", "panda_hand"),
        ("kinova-j2s6s200.urdf", "j2s6s200_end_effector"),
        ("xarm7.urdf", "link7"),
        ("talos-reduced.urdf", "gripper_left_base_link"),
    ] {
        let p = data.join(file);
        let loaded = load_urdf(&p, tip);
        let (scene, warnings) = scene_of(p.to_str().unwrap(), &loaded, &SceneOptions::default());
        assert_eq!(
            scene.links.len(),
            loaded.model.chain().links().len(),
            "{file}"
        );
        for l in &scene.links {
            assert!(
                !l.bodies.is_empty() || !l.capsules.is_empty(),
                "{file}: link {} is not drawn",
                l.name
            );
            assert!(
                l.bodies
                    .iter()
                    .all(|b| !matches!(b.shape, Shape::Mesh { .. })),
                "{file}: no mesh resolves here"
            );
        }
        assert!(!warnings.is_empty(), "{file}");
        assert!(
            warnings.iter().all(|w| w.contains("link '")),
            "{file}: {warnings:?}"
        );
        let page = build_page(
            p.to_str().unwrap(),
            &loaded.model,
            &loaded.robot,
            None,
            &SceneOptions::default(),
        )
        .unwrap();
        assert_eq!(page.links, scene.links.len());
        assert_eq!(page.samples, 1);
    }
}

fn harmony() -> Loaded {
    load("harmony", &LoadOptions::default()).unwrap()
}

/// A run directory for the shipped Harmony model with the given columns.
fn write_run(dir: &Path, solver_csv: &str, target_csv: &str) {
    std::fs::create_dir_all(dir).unwrap();
    std::fs::write(dir.join("target.csv"), target_csv).unwrap();
    std::fs::write(dir.join("s.csv"), solver_csv).unwrap();
}

fn harmony_rows(status: bool) -> (String, String) {
    let h = harmony();
    let names: Vec<&str> = h.model.chain().variable_names().collect();
    let mut solver = format!("t,{}", names.join(","));
    if status {
        solver.push_str(",status");
    }
    solver.push('\n');
    let mut target = String::from("t,x,y,z\n");
    for k in 0..3 {
        let mut q = h.model.home().to_vec();
        q[3] += 0.1 * k as f64;
        let tip = h.model.chain().fk(&q).unwrap().translation;
        let row: Vec<String> = q.iter().map(|v| v.to_string()).collect();
        solver.push_str(&format!("{},{}", k as f64 * 0.5, row.join(",")));
        if status {
            solver.push_str(if k == 1 {
                ",max_iterations"
            } else {
                ",converged"
            });
        }
        solver.push('\n');
        // The target is 1 mm above the tip.
        target.push_str(&format!(
            "{},{},{},{}\n",
            k as f64 * 0.5,
            tip.x,
            tip.y,
            tip.z + 0.001
        ));
    }
    (solver, target)
}

#[test]
fn a_run_with_status_gives_errors_per_sample() {
    let dir = tmp("run-status");
    let (solver, target) = harmony_rows(true);
    write_run(&dir, &solver, &target);
    let h = harmony();
    let mut w = Vec::new();
    let urdf = jointly_view::scene::urdf_text("harmony").unwrap();
    let scene = Scene::new(
        &h.model,
        &h.robot,
        Some(&urdf),
        &SceneOptions::default(),
        &mut w,
    )
    .unwrap();
    let mut eval = jointly_view::scene::Evaluator::new(&h.model);
    let run = jointly_view::run::read_run(&dir, &scene, &mut eval, &mut w).unwrap();
    assert_eq!(run.samples(), 3);
    let s = &run.solvers[0];
    assert_eq!(s.name, "s");
    assert_eq!(
        s.status.as_deref().unwrap(),
        ["converged", "max_iterations", "converged"]
    );
    for e in &s.task_error_mm {
        assert!((e - 1.0).abs() < 1e-9, "{e}");
    }
    // Home is projected onto the constraints; moving joint 3 (shoulder
    // abduction) changes the SHR elevation input, so sample 2 violates it.
    assert_eq!(s.constraint_errors.len(), 2);
    assert!(s.constraint_errors.iter().all(|c| c[0].abs() < 1e-9));
    assert!(s.constraint_errors.iter().any(|c| c[2].abs() > 0.1));
    // Units: both Harmony constraints are angular (degrees).
    assert!(scene.constraints.iter().all(|c| c.unit == "deg"));
}

#[test]
fn a_run_of_another_model_names_the_first_mismatching_column() {
    let h = harmony();
    let dir = tmp("run-other");
    let (_, target) = harmony_rows(false);
    write_run(
        &dir,
        "t,panda_joint1,panda_joint2\n0,0,0\n0.5,0,0\n1,0,0\n",
        &target,
    );
    let err = build_page(
        "harmony",
        &h.model,
        &h.robot,
        Some(&dir),
        &SceneOptions::default(),
    )
    .unwrap_err();
    assert!(
        matches!(&err, ViewError::UnknownColumn { index: 2, column, .. } if column == "panda_joint1"),
        "{err}"
    );
    let msg = err.to_string();
    assert!(
        msg.contains("s.csv") && msg.contains("'panda_joint1'"),
        "{msg}"
    );
    // A joint missing (the others present, in another order).
    let names: Vec<&str> = h.model.chain().variable_names().collect();
    let mut cols: Vec<&str> = names[1..].to_vec();
    cols.reverse();
    let row = vec!["0"; cols.len()].join(",");
    write_run(
        &dir,
        &format!("t,{}\n0,{row}\n0.5,{row}\n1,{row}\n", cols.join(",")),
        &target,
    );
    let err = build_page(
        "harmony",
        &h.model,
        &h.robot,
        Some(&dir),
        &SceneOptions::default(),
    )
    .unwrap_err();
    assert!(
        matches!(&err, ViewError::MissingColumn { joint, .. } if joint == names[0]),
        "{err}"
    );
    // `status` is only accepted as the last column.
    let mut moved = names.clone();
    moved.insert(0, "status");
    let row = vec!["0"; moved.len()].join(",");
    write_run(
        &dir,
        &format!("t,{}\n0,{row}\n0.5,{row}\n1,{row}\n", moved.join(",")),
        &target,
    );
    let err = build_page(
        "harmony",
        &h.model,
        &h.robot,
        Some(&dir),
        &SceneOptions::default(),
    )
    .unwrap_err();
    assert!(
        matches!(&err, ViewError::UnknownColumn { column, .. } if column == "status"),
        "{err}"
    );
}

#[test]
fn run_directory_problems_name_the_file() {
    let h = harmony();
    let build = |dir: &Path| {
        build_page(
            "harmony",
            &h.model,
            &h.robot,
            Some(dir),
            &SceneOptions::default(),
        )
        .unwrap_err()
        .to_string()
    };
    let dir = tmp("run-bad");
    assert!(build(&dir.join("absent")).contains("not a directory"));
    assert!(build(&dir).contains("no target.csv"));
    let (solver, target) = harmony_rows(false);
    std::fs::write(dir.join("target.csv"), &target).unwrap();
    assert!(build(&dir).contains("no solver CSV"));
    // Pose targets are accepted; other target columns are not.
    let pose = target
        .lines()
        .enumerate()
        .map(|(i, l)| {
            if i == 0 {
                format!("{l},qw,qx,qy,qz")
            } else {
                format!("{l},1,0,0,0")
            }
        })
        .collect::<Vec<_>>()
        .join("\n");
    write_run(&dir, &solver, &pose);
    let page = build_page(
        "harmony",
        &h.model,
        &h.robot,
        Some(&dir),
        &SceneOptions::default(),
    )
    .unwrap();
    assert_eq!(page.samples, 3);
    write_run(&dir, &solver, &target.replacen("t,x,y,z", "t,x,y,w", 1));
    let msg = build(&dir);
    assert!(
        msg.contains("target.csv:1:") && msg.contains("'w'"),
        "{msg}"
    );
    // Row count and time stamps must match the target.
    let short: String = solver.lines().take(3).map(|l| format!("{l}\n")).collect();
    write_run(&dir, &short, &target);
    assert!(build(&dir).contains("s.csv has 2 rows, target.csv has 3"));
    write_run(&dir, &solver.replacen("\n0.5,", "\n0.75,", 1), &target);
    let msg = build(&dir);
    assert!(
        msg.contains("s.csv:3:") && msg.contains("t = 0.75"),
        "{msg}"
    );
    write_run(&dir, &solver.replacen("\n0.5,", "\n0.5,x", 1), &target);
    assert!(build(&dir).contains("s.csv:3: column 2"));
    // metrics.json orders the solvers and may list one without a CSV.
    std::fs::write(dir.join("s.csv"), &solver).unwrap();
    std::fs::write(dir.join("b.csv"), &solver).unwrap();
    std::fs::write(
        dir.join("metrics.json"),
        r#"{"runs":[{"solver":"s"},{"solver":"gone"},{"solver":"b"}]}"#,
    )
    .unwrap();
    let mut w = Vec::new();
    let urdf = jointly_view::scene::urdf_text("harmony").unwrap();
    let scene = Scene::new(
        &h.model,
        &h.robot,
        Some(&urdf),
        &SceneOptions::default(),
        &mut w,
    )
    .unwrap();
    let mut eval = jointly_view::scene::Evaluator::new(&h.model);
    let run = jointly_view::run::read_run(&dir, &scene, &mut eval, &mut w).unwrap();
    let names: Vec<&str> = run.solvers.iter().map(|s| s.name.as_str()).collect();
    assert_eq!(names, ["s", "b"]);
    assert!(w.iter().any(|m| m.contains("'gone'")), "{w:?}");
}

#[test]
fn shipped_and_toml_models_find_their_urdf() {
    let u = jointly_view::scene::urdf_text("harmony").unwrap();
    assert!(u.file.contains("harmony-right.urdf") && u.dir.is_none());
    let toml = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../models/panda/panda.toml");
    let u = jointly_view::scene::urdf_text(toml.to_str().unwrap()).unwrap();
    assert!(u.file.ends_with("panda.urdf") && u.text.contains("<robot"));
    assert!(jointly_view::scene::urdf_text("no-such-model").is_err());
}

#[test]
fn link_frames_are_jointlys_link_frames() {
    let h = harmony();
    let f = link_frames(&h.model, h.model.home()).unwrap();
    assert_eq!(f.len(), h.model.chain().links().len());
    let tip = h.model.chain().fk(h.model.home()).unwrap();
    let last = f.last().unwrap();
    assert!((last[9] - tip.translation.x).abs() < 1e-12);
    assert!((last[11] - tip.translation.z).abs() < 1e-12);
    assert!(link_frames(&h.model, &[0.0]).is_err());
}
