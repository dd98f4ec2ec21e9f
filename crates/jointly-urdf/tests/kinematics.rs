//! URDF fixtures through the loader: golden values, joint kinds, runs of
//! fixed joints, trees with two arms.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::needless_range_loop)]

mod common;

use std::f64::consts::FRAC_PI_2;

use common::{assert_names, fixture, load_tip};
use jointly_core::{Frame, JointKind};
use nalgebra::{Rotation3, Unit, Vector3};

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol
}

#[test]
fn planar_arm_golden_position_and_jacobian() {
    let l = load_tip("planar2.urdf", None, "tip").unwrap();
    let chain = l.model.chain();
    assert_eq!(chain.dof(), 2);
    assert_eq!(chain.base(), "base");
    // (q1, q2) -> tip (x, y) and the planar Jacobian columns by hand:
    // p = (l1 c1 + l2 c12, l1 s1 + l2 s12), dp/dq1 = (-y, x), dp/dq2 = (-l2 s12, l2 c12).
    let cases = [
        ([0.0, 0.0], [1.5, 0.0], [[0.0, 1.5], [0.0, 0.5]]),
        (
            [FRAC_PI_2, -FRAC_PI_2],
            [0.5, 1.0],
            [[-1.0, 0.5], [0.0, 0.5]],
        ),
        (
            [FRAC_PI_2, FRAC_PI_2],
            [-0.5, 1.0],
            [[-1.0, -0.5], [0.0, -0.5]],
        ),
        ([0.0, FRAC_PI_2], [1.0, 0.5], [[-0.5, 1.0], [-0.5, 0.0]]),
    ];
    for (q, p, cols) in cases {
        let f = chain.fk(&q).unwrap();
        assert!(close(f.translation.x, p[0], 1e-12), "{q:?}: {f:?}");
        assert!(close(f.translation.y, p[1], 1e-12), "{q:?}: {f:?}");
        assert!(close(f.translation.z, 0.0, 1e-12));
        let j = chain.jacobian(&q).unwrap();
        for (c, col) in cols.iter().enumerate() {
            assert!(close(j[(0, c)], col[0], 1e-12), "{q:?} col {c}: {j}");
            assert!(close(j[(1, c)], col[1], 1e-12), "{q:?} col {c}: {j}");
            assert!(close(j[(2, c)], 0.0, 1e-12));
            // angular rows: z axis
            assert!(close(j[(3, c)], 0.0, 1e-12) && close(j[(4, c)], 0.0, 1e-12));
            assert!(close(j[(5, c)], 1.0, 1e-12));
        }
        // Orientation: rotation about z by q1 + q2.
        let r = Rotation3::from_axis_angle(&Vector3::z_axis(), q[0] + q[1]);
        assert!((f.rotation - r.matrix()).norm() < 1e-12);
    }
    // Limits read from the URDF.
    assert_eq!(chain.limits()[1].lower, -2.5);
    assert_eq!(chain.limits()[1].velocity, 2.0);
    assert!(l.warnings.is_empty(), "{:?}", l.warnings);
}

fn rot(axis: [f64; 3], angle: f64) -> Frame {
    let a = Unit::new_normalize(Vector3::new(axis[0], axis[1], axis[2]));
    Frame::new(
        *Rotation3::from_axis_angle(&a, angle).matrix(),
        Vector3::zeros(),
    )
}

fn o(xyz: [f64; 3], rpy: [f64; 3]) -> Frame {
    Frame::from_xyz_rpy(xyz, rpy)
}

#[test]
fn runs_of_fixed_joints_equal_hand_composed_origins() {
    let l = load_tip("fixed_runs.urdf", None, "tool").unwrap();
    let chain = l.model.chain();
    assert_eq!(chain.dof(), 2);
    assert_eq!(chain.variable_names().collect::<Vec<_>>(), ["a1", "a2"]);
    let q = [0.7, -1.1];
    let f1 = o([0.1, -0.2, 0.3], [0.1, 0.2, 0.3]);
    let f2 = o([0.0, 0.0, 0.05], [0.0, 0.0, FRAC_PI_2]);
    let a1 = o([0.0, 0.0, 0.2], [0.3, -0.1, 0.0]);
    let f3 = o([0.4, 0.0, 0.0], [0.0, 0.5, 0.0]);
    let f4 = o([0.0, 0.1, 0.0], [-0.4, 0.0, 0.2]);
    let a2 = o([0.3, 0.0, 0.0], [0.0; 3]);
    let f5 = o([0.2, 0.0, 0.0], [0.0, 0.0, -0.7]);
    let f6 = o([0.0, 0.0, 0.1], [0.9, 0.0, 0.0]);
    let l1 = f1
        .compose(&f2)
        .compose(&a1)
        .compose(&rot([0.0, 0.0, 1.0], q[0]));
    let f4_link = l1.compose(&f3).compose(&f4);
    let l2 = f4_link.compose(&a2).compose(&rot([0.0, 1.0, 0.0], q[1]));
    let tool = l2.compose(&f5).compose(&f6);
    let fk = chain.fk(&q).unwrap();
    assert!((fk.translation - tool.translation).norm() < 1e-12);
    assert!((fk.rotation - tool.rotation).norm() < 1e-12);
    // Intermediate links stay addressable by name.
    let mut s = chain.state();
    chain.update(&mut s, &q).unwrap();
    for (name, expected) in [
        ("f4_link", f4_link),
        ("mount", f1),
        ("flange", l2.compose(&f5)),
    ] {
        let id = chain.link_id(name).unwrap_or_else(|| panic!("link {name}"));
        let f = chain.link_frame(&s, id);
        assert!(
            (f.translation - expected.translation).norm() < 1e-12,
            "{name}"
        );
        assert!((f.rotation - expected.rotation).norm() < 1e-12, "{name}");
    }
    // Jacobian = central finite differences of FK.
    let j = chain.jacobian(&q).unwrap();
    let h = 1e-6;
    for c in 0..2 {
        let mut qp = q;
        let mut qm = q;
        qp[c] += h;
        qm[c] -= h;
        let dp =
            (chain.fk(&qp).unwrap().translation - chain.fk(&qm).unwrap().translation) / (2.0 * h);
        for r in 0..3 {
            assert!(close(j[(r, c)], dp[r], 1e-8), "J[{r},{c}]");
        }
    }
}

#[test]
fn continuous_prismatic_missing_limit_and_missing_axis() {
    let l = load_tip("kinds.urdf", None, "tip").unwrap();
    let chain = l.model.chain();
    let names: Vec<&str> = chain.variable_names().collect();
    assert_eq!(names, ["spin", "slide", "nolimit", "noaxis"]);
    let j = chain.joints();
    assert_eq!(j[0].kind, JointKind::Continuous);
    assert!(!chain.limits()[0].is_bounded());
    assert_eq!(j[1].kind, JointKind::Prismatic);
    assert_eq!(j[1].axis, Vector3::z()); // normalised from 0 0 2
    assert_eq!(
        (chain.limits()[1].lower, chain.limits()[1].upper),
        (-0.1, 0.3)
    );
    assert_eq!(chain.limits()[1].velocity, f64::INFINITY); // velocity 0 = unlimited
    assert!(!chain.limits()[2].is_bounded()); // no <limit>
    assert_eq!(j[3].axis, Vector3::x()); // URDF default axis
    assert_eq!(chain.limits()[3].velocity, 1.5);
    assert_eq!(l.warnings.len(), 1, "{:?}", l.warnings);
    assert_names(
        &l.warnings[0].to_string(),
        &["'nolimit'", "no <limit>", "unlimited"],
    );
    // The floating joint off the chain is kept (unsupported only on a chain).
    assert!(matches!(
        l.robot.joint("float").unwrap().kind,
        JointKind::Unsupported(_)
    ));
    // Prismatic moves the tip along base z (spin = 0).
    let p0 = chain.fk(&[0.0, 0.0, 0.0, 0.0]).unwrap().translation;
    let p1 = chain.fk(&[0.0, 0.25, 0.0, 0.0]).unwrap().translation;
    assert!((p1 - p0 - Vector3::new(0.0, 0.0, 0.25)).norm() < 1e-12);
    let jac = chain.jacobian(&[0.3, 0.1, 0.2, -0.4]).unwrap();
    assert!(
        (jac.fixed_view::<3, 1>(3, 1)).norm() < 1e-15,
        "prismatic has no angular part"
    );
}

#[test]
fn two_arm_tree_tips_on_both_arms() {
    let left = load_tip("two_arm.urdf", None, "left_hand").unwrap();
    let right = load_tip("two_arm.urdf", Some("torso"), "right_hand").unwrap();
    assert_eq!(
        left.model.chain().variable_names().collect::<Vec<_>>(),
        ["left_shoulder", "left_elbow"]
    );
    assert_eq!(
        right.model.chain().variable_names().collect::<Vec<_>>(),
        ["right_shoulder", "right_elbow"]
    );
    let pl = left.model.chain().fk(&[0.0, 0.0]).unwrap().translation;
    let pr = right.model.chain().fk(&[0.0, 0.0]).unwrap().translation;
    assert!((pl - Vector3::new(0.0, 0.2, -0.05)).norm() < 1e-12);
    assert!((pr - Vector3::new(0.0, -0.2, -0.05)).norm() < 1e-12);
    // A chain inside one arm.
    let fore = load_tip("two_arm.urdf", Some("left_upper"), "left_hand").unwrap();
    assert_eq!(fore.model.chain().dof(), 1);
    // Across arms: the tip is not below the base.
    let e = load_tip("two_arm.urdf", Some("left_hand"), "right_hand")
        .unwrap_err()
        .to_string();
    assert_names(
        &e,
        &["two_arm.urdf", "'right_hand'", "'left_hand'", "not below"],
    );
}

#[test]
fn missing_tip_for_bare_urdf_lists_leaf_links() {
    let e = jointly_urdf::load(&fixture("two_arm.urdf"), &Default::default())
        .unwrap_err()
        .to_string();
    assert_names(&e, &["two_arm.urdf", "tip", "left_hand", "right_hand"]);
}
