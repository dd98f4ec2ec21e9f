//! URDF `<mimic>`: kept on the joint, turned into `Linear` constraints in
//! constraint mode, folded into the source's column in eliminate mode.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::needless_range_loop)]

mod common;

use common::{assert_names, fixture, load_tip};
use jointly_core::MimicMode;
use jointly_urdf::{LoadOptions, load};
use nalgebra::DMatrix;

fn load_mode(mode: MimicMode) -> jointly_urdf::Loaded {
    let options = LoadOptions {
        tip: Some("tip".into()),
        mimic: Some(mode),
        ..Default::default()
    };
    load(&fixture("mimic.urdf"), &options).unwrap()
}

#[test]
fn mimic_tags_are_kept_with_defaults() {
    let l = load_tip("mimic.urdf", None, "tip").unwrap();
    let j2 = l.robot.joint("j2").unwrap().mimic.clone().unwrap();
    assert_eq!(
        (j2.joint.as_str(), j2.multiplier, j2.offset),
        ("j1", 2.0, 0.1)
    );
    let j3 = l.robot.joint("j3").unwrap().mimic.clone().unwrap();
    assert_eq!(
        (j3.joint.as_str(), j3.multiplier, j3.offset),
        ("j2", -0.5, 0.0)
    );
}

#[test]
fn constraint_mode_makes_linear_constraints_in_order() {
    let l = load_mode(MimicMode::Constraint);
    let m = &l.model;
    assert_eq!(m.dof(), 4);
    let names: Vec<&str> = m.constraints().iter().map(|c| c.name()).collect();
    assert_eq!(names, ["j2", "j3"]);
    let d: Vec<String> = m
        .constraints()
        .iter()
        .map(|c| c.describe(m.chain()))
        .collect();
    assert_eq!(d[0], "j2 = 2·j1 + 0.1");
    assert_eq!(d[1], "j3 = -0.5·j2");
    // Home (zeros) projected onto the mimic constraints.
    let expected = [0.0, 0.1, -0.05, 0.0];
    for (h, e) in m.home().iter().zip(expected) {
        assert!((h - e).abs() < 1e-12, "{:?}", m.home());
    }
}

#[test]
fn both_modes_same_fk_and_eliminated_jacobian_is_full_times_coupling() {
    let full = load_mode(MimicMode::Constraint).model;
    let red = load_mode(MimicMode::Eliminate).model;
    assert_eq!(
        red.chain().variable_names().collect::<Vec<_>>(),
        ["j1", "j4"]
    );
    assert!(red.constraints().is_empty());
    // value = mult · source + offset, resolved through the mimic of a mimic.
    let coupling = DMatrix::from_row_slice(4, 2, &[1.0, 0.0, 2.0, 0.0, -1.0, 0.0, 0.0, 1.0]);
    for (a, b) in [(0.0, 0.0), (0.3, 0.1), (-0.7, 0.15), (0.9, 0.02)] {
        let qf = [a, 2.0 * a + 0.1, -0.5 * (2.0 * a + 0.1), b];
        let qr = [a, b];
        let ff = full.chain().fk(&qf).unwrap();
        let fr = red.chain().fk(&qr).unwrap();
        assert!((ff.translation - fr.translation).norm() < 1e-12);
        assert!((ff.rotation - fr.rotation).norm() < 1e-12);
        let jf = full.chain().jacobian(&qf).unwrap();
        let jr = red.chain().jacobian(&qr).unwrap();
        let jf = DMatrix::from_column_slice(6, 4, jf.as_slice());
        let jr = DMatrix::from_column_slice(6, 2, jr.as_slice());
        assert!((jf * &coupling - jr).norm() < 1e-12);
    }
}

#[test]
fn contradictory_mimic_limits_warn_naming_joint_multiplier_and_ranges() {
    let l = load_tip("contradictory_mimic.urdf", None, "finger").unwrap();
    assert_eq!(l.warnings.len(), 1, "{:?}", l.warnings);
    assert_names(
        &l.warnings[0].to_string(),
        &[
            "'inner_finger_joint'",
            "-1",
            "'finger_joint'",
            "[0, 0.8]",
            "[-0.8, 0]",
            "[0, 0.8757]",
        ],
    );
    assert_eq!(l.model.warnings(), l.warnings.as_slice());
}

#[test]
fn constraint_on_a_mimic_joint_is_dependent_twice_naming_both() {
    let e = load(&fixture("mimic_twice.toml"), &Default::default())
        .unwrap_err()
        .to_string();
    assert_names(
        &e,
        &[
            "mimic_twice.toml:5:",
            "'j2'",
            "dependent twice",
            "<mimic> of 'j1'",
            "line 5",
        ],
    );
}

#[test]
fn constraint_on_an_eliminated_mimic_joint_says_so() {
    let options = LoadOptions {
        mimic: Some(MimicMode::Eliminate),
        ..Default::default()
    };
    let e = load(&fixture("mimic_twice.toml"), &options)
        .unwrap_err()
        .to_string();
    assert_names(&e, &["mimic_twice.toml:7:", "'j2'", "eliminated mimic"]);
}
