//! Every public URDF of `tests/data` (see its README: descriptions nobody in
//! this project wrote, which Pinocchio loads) loads as a bare URDF and cuts
//! a chain to a sensible tip. Two of them (Romeo, and the iCub with its
//! empty `<texture/>`) failed before with "malformed URDF: custom: missing
//! field 'filename'".
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::PathBuf;

use jointly_urdf::{LoadOptions, load};

fn data(file: &str) -> String {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../tests/data")
        .join(file)
        .to_string_lossy()
        .into_owned()
}

/// (file, tip link, movable joints from the root to the tip).
const ROBOTS: &[(&str, &str, usize)] = &[
    ("kinova-j2s6s200.urdf", "j2s6s200_end_effector", 6),
    ("panda.urdf", "panda_hand_tcp", 7),
    ("ur5.urdf", "tool0", 6),
    ("xarm7.urdf", "link_eef", 7),
    ("talos-reduced.urdf", "gripper_right_fingertip_3_link", 9),
    ("talos-reduced.urdf", "left_sole_link", 6),
    ("romeo-laas-small.urdf", "r_gripper", 9),
    ("icub.urdf", "r_gripper", 10),
    ("icub.urdf", "l_sole", 6),
];

/// A posture inside the limits (unlimited joints within ±π), different for
/// every joint.
fn posture(limits: &[jointly_core::Limits]) -> Vec<f64> {
    limits
        .iter()
        .enumerate()
        .map(|(i, l)| {
            let (lo, hi) = if l.is_bounded() {
                (l.lower, l.upper)
            } else {
                (-std::f64::consts::PI, std::f64::consts::PI)
            };
            let t = (0.37 + 0.618_034 * i as f64).fract();
            lo + t * (hi - lo)
        })
        .collect()
}

#[test]
fn regression_every_public_urdf_loads_and_cuts_a_chain_to_its_tip() {
    let mut files: Vec<String> = std::fs::read_dir(data(""))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".urdf"))
        .collect();
    files.sort();
    // Every URDF in tests/data is covered by a row.
    for f in &files {
        assert!(ROBOTS.iter().any(|r| r.0 == f), "{f} has no row in ROBOTS");
    }
    for &(file, tip, dof) in ROBOTS {
        let options = LoadOptions {
            tip: Some(tip.into()),
            ..Default::default()
        };
        let loaded = load(&data(file), &options).unwrap_or_else(|e| panic!("{file}: {e}"));
        let chain = loaded.model.chain();
        assert_eq!(chain.tip(), tip, "{file}");
        assert_eq!(chain.dof(), dof, "{file} -> {tip}");
        let q = posture(chain.limits());
        let f = chain.fk(&q).unwrap();
        assert!(f.is_finite(), "{file}");
        // A real reach: the tip is some centimetres to a metre and a half
        // from the base.
        let reach = f.translation.norm();
        assert!((0.02..1.5).contains(&reach), "{file} -> {tip}: {reach} m");
        let j = chain.jacobian(&q).unwrap();
        let sv = j.clone().svd(false, false).singular_values;
        let rank = sv.iter().filter(|&&s| s > 1e-6).count();
        assert_eq!(rank, dof.min(6), "{file} -> {tip}: singular values {sv}");
    }
}

#[test]
fn public_urdfs_match_their_published_zero_postures() {
    let fk0 = |file: &str, tip: &str| {
        let options = LoadOptions {
            tip: Some(tip.into()),
            ..Default::default()
        };
        let model = load(&data(file), &options).unwrap().model;
        let chain = model.chain();
        chain.fk(&vec![0.0; chain.dof()]).unwrap().translation
    };
    // UR5 (DH: a2 = 0.425, a3 = 0.39225, d1 = 0.089159, d4 = 0.10915,
    // d5 = 0.09465, d6 = 0.0823): stretched along x at q = 0.
    let p = fk0("ur5.urdf", "tool0");
    let ur5 = nalgebra::Vector3::new(0.425 + 0.39225, 0.10915 + 0.0823, 0.089159 - 0.09465);
    assert!((p - ur5).norm() < 1e-9, "{p}");
    // Panda (d1 + d3 + d5 = 1.033, a6 = 0.088, flange 0.107 and hand TCP
    // 0.1034 pointing down at q = 0).
    let p = fk0("panda.urdf", "panda_hand_tcp");
    let panda = nalgebra::Vector3::new(0.088, 0.0, 0.333 + 0.316 + 0.384 - 0.107 - 0.1034);
    assert!((p - panda).norm() < 1e-9, "{p}");
}
