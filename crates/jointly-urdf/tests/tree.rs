//! Kinematic trees: the chain cut to several tips of a public URDF (TALOS:
//! torso, both arms, the head and a gripper finger) agrees with the plain
//! URDF product, link by link, for the frames and the geometric Jacobians.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::collections::HashMap;
use std::path::Path;

use jointly_core::{Chain, Frame, JointKind, MimicMode, Robot};
use nalgebra::{Matrix3, Matrix6xX, Rotation3, Unit, Vector3};

fn talos() -> Robot {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/data/talos-reduced.urdf");
    jointly_urdf::read_urdf_file(&p).expect("TALOS loads").robot
}

const TIPS: [&str; 5] = [
    "arm_left_7_link",
    "arm_right_7_link",
    "head_2_link",
    "gripper_left_fingertip_1_link",
    "wrist_right_ft_tool_link",
];

/// The frame of every link of the robot below `base` at the joint values
/// `values` (by joint name; missing joints at 0), computed by the plain
/// URDF product `T_child = T_parent · origin · motion(axis, value)`.
fn urdf_product(
    robot: &Robot,
    base: &str,
    values: &HashMap<String, f64>,
) -> HashMap<String, Frame> {
    let mut frames: HashMap<String, Frame> = HashMap::new();
    frames.insert(base.to_string(), Frame::identity());
    // repeat until every reachable child is placed (the joint list is not
    // in tree order)
    loop {
        let mut added = false;
        for j in &robot.joints {
            if frames.contains_key(&j.child) {
                continue;
            }
            let Some(parent) = frames.get(&j.parent).copied() else {
                continue;
            };
            let v = values.get(&j.name).copied().unwrap_or(0.0);
            let axis = Unit::new_normalize(j.axis);
            let motion = match j.kind {
                JointKind::Revolute | JointKind::Continuous => Frame::new(
                    *Rotation3::from_axis_angle(&axis, v).matrix(),
                    Vector3::zeros(),
                ),
                JointKind::Prismatic => Frame::new(Matrix3::identity(), axis.into_inner() * v),
                _ => Frame::identity(),
            };
            frames.insert(j.child.clone(), parent.compose(&j.origin).compose(&motion));
            added = true;
        }
        if !added {
            return frames;
        }
    }
}

/// The geometric Jacobian (rows vx vy vz wx wy wz, one column per chain
/// variable) of the origin of `link`, from the plain URDF product: for
/// every movable joint above the link, z × (p − o) (revolute) or z
/// (prismatic), with the joint frame T_parent · origin.
fn urdf_jacobian(
    robot: &Robot,
    chain: &Chain,
    base: &str,
    values: &HashMap<String, f64>,
    link: &str,
) -> Matrix6xX<f64> {
    let frames = urdf_product(robot, base, values);
    let p = frames[link].translation;
    let mut jac = Matrix6xX::zeros(chain.dof());
    let mut cur = link.to_string();
    while cur != base {
        let j = robot.joints.iter().find(|j| j.child == cur).unwrap();
        if j.kind.is_movable() {
            let jf = frames[&j.parent].compose(&j.origin);
            let z = jf.rotation * j.axis.normalize();
            let v = chain.variable_index(&j.name).unwrap();
            let col = if j.kind.is_angular() {
                let l = z.cross(&(p - jf.translation));
                [l.x, l.y, l.z, z.x, z.y, z.z]
            } else {
                [z.x, z.y, z.z, 0.0, 0.0, 0.0]
            };
            for (r, c) in col.iter().enumerate() {
                jac[(r, v)] = *c;
            }
        }
        cur = j.parent.clone();
    }
    jac
}

/// SplitMix-style deterministic numbers in [lo, hi).
fn uniform(seed: &mut u64, lo: f64, hi: f64) -> f64 {
    *seed = seed.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *seed;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^= z >> 31;
    lo + (hi - lo) * ((z >> 11) as f64 / (1u64 << 53) as f64)
}

#[test]
fn talos_tree_link_frames_and_jacobians_equal_the_urdf_product() {
    let robot = talos();
    let chain = robot
        .tree(Some("base_link"), &TIPS, MimicMode::Constraint)
        .expect("tree");
    assert!(!chain.is_serial());
    assert_eq!(chain.tips(), TIPS);
    // the torso joints appear once
    let names: Vec<&str> = chain.variable_names().collect();
    assert_eq!(names.iter().filter(|n| n.starts_with("torso")).count(), 2);
    let mut seed = 7;
    let mut state = chain.state();
    let mut jac = Matrix6xX::zeros(chain.dof());
    for _ in 0..50 {
        let q: Vec<f64> = chain
            .limits()
            .iter()
            .map(|l| {
                if l.is_bounded() {
                    uniform(&mut seed, l.lower, l.upper)
                } else {
                    uniform(&mut seed, -3.0, 3.0)
                }
            })
            .collect();
        chain.update(&mut state, &q).unwrap();
        let values: HashMap<String, f64> = names
            .iter()
            .zip(&q)
            .map(|(n, v)| (n.to_string(), *v))
            .collect();
        let reference = urdf_product(&robot, "base_link", &values);
        for link in chain.links() {
            let id = chain.link_id(&link.name).unwrap();
            let f = chain.link_frame(&state, id);
            let r = &reference[&link.name];
            assert!(
                (f.translation - r.translation).norm() < 1e-9
                    && (f.rotation - r.rotation).norm() < 1e-9,
                "link {}: {:?} vs {:?}",
                link.name,
                f,
                r
            );
        }
        assert!((state.tip().translation - reference[TIPS[0]].translation).norm() < 1e-9);
        for tip in TIPS {
            let id = chain.link_id(tip).unwrap();
            chain.link_jacobian_into(&state, id, &Vector3::zeros(), &mut jac);
            let expected = urdf_jacobian(&robot, &chain, "base_link", &values, tip);
            assert!(
                (&jac - &expected).norm() < 1e-9,
                "{tip}: {}",
                (&jac - &expected).norm()
            );
        }
    }
}

#[test]
fn a_one_tip_tree_is_the_serial_chain() {
    let robot = talos();
    let serial = robot
        .chain(Some("base_link"), "arm_left_7_link", MimicMode::Constraint)
        .unwrap();
    let tree = robot
        .tree(
            Some("base_link"),
            &["arm_left_7_link"],
            MimicMode::Constraint,
        )
        .unwrap();
    assert!(serial.is_serial() && tree.is_serial());
    let q: Vec<f64> = (0..serial.dof()).map(|i| 0.1 * i as f64 - 0.3).collect();
    assert_eq!(serial.fk(&q).unwrap(), tree.fk(&q).unwrap());
}

#[test]
fn tree_cut_errors_name_the_link() {
    let robot = talos();
    let err = robot
        .tree(
            Some("base_link"),
            &["arm_left_7_link", "no_such_link"],
            MimicMode::Constraint,
        )
        .unwrap_err();
    assert!(err.to_string().contains("'no_such_link'"), "{err}");
    let err = robot
        .tree(
            Some("arm_left_1_link"),
            &["arm_right_7_link"],
            MimicMode::Constraint,
        )
        .unwrap_err();
    assert!(err.to_string().contains("arm_right_7_link"), "{err}");
}

#[test]
fn manipulability_gradient_equals_finite_differences_on_talos_arms() {
    let robot = talos();
    let chain = robot
        .tree(Some("base_link"), &TIPS[..2], MimicMode::Constraint)
        .unwrap();
    let mut seed = 3;
    let mut state = chain.state();
    let mut jac = Matrix6xX::zeros(chain.dof());
    let mut g = vec![0.0; chain.dof()];
    let mut g2 = vec![0.0; chain.dof()];
    for _ in 0..20 {
        let q: Vec<f64> = chain
            .limits()
            .iter()
            .map(|l| uniform(&mut seed, l.lower, l.upper))
            .collect();
        for tip in &TIPS[..2] {
            let id = chain.link_id(tip).unwrap();
            chain.update(&mut state, &q).unwrap();
            chain.link_jacobian_into(&state, id, &Vector3::zeros(), &mut jac);
            let m = chain.manipulability_gradient(&state, id, &jac, &mut g);
            assert!(m.is_finite());
            for k in 0..chain.dof() {
                let h = 1e-6;
                let mut at = |d: f64| {
                    let mut qq = q.clone();
                    qq[k] += d;
                    chain.update(&mut state, &qq).unwrap();
                    chain.link_jacobian_into(&state, id, &Vector3::zeros(), &mut jac);
                    chain.manipulability_gradient(&state, id, &jac, &mut g2)
                };
                let fd = (at(h) - at(-h)) / (2.0 * h);
                assert!(
                    (fd - g[k]).abs() < 1e-5 * (1.0 + fd.abs()),
                    "{tip} {k}: {fd} vs {}",
                    g[k]
                );
            }
        }
    }
}
