//! Property tests of forward kinematics and Jacobians on random chains
//! (1-12 movable joints of mixed kinds, fixed runs, random origins and axes).

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use common::{
    ArmSpec, arm_and_q, fd_frame_jacobian, max_abs, max_diff, mimic_arm_and_q, rounding_tol,
};
use jointly_core::{Chain, Frame, LinkId, MimicMode};
use nalgebra::{DMatrix, Matrix3, Vector3};
use proptest::prelude::*;
use proptest::sample::Index;

const H: f64 = 1e-6;
const FD_TOL: f64 = 1e-6;

fn fk(chain: &Chain, q: &[f64]) -> Frame {
    chain.fk(q).unwrap()
}

fn orthonormality_error(r: &Matrix3<f64>) -> (f64, f64) {
    (
        (r.transpose() * r - Matrix3::identity()).norm(),
        (r.determinant() - 1.0).abs(),
    )
}

fn frame_diff(a: &Frame, b: &Frame) -> f64 {
    (a.rotation - b.rotation)
        .abs()
        .max()
        .max((a.translation - b.translation).abs().max())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    /// The tip Jacobian (both the allocation-free and the convenient call)
    /// equals central finite differences of FK, linear and angular rows.
    #[test]
    fn tip_jacobian_matches_finite_differences((arm, q) in arm_and_q()) {
        let chain = arm.chain(MimicMode::Constraint);
        prop_assert_eq!(chain.dof(), arm.dof());
        let j = chain.jacobian(&q).unwrap();
        let mut state = chain.state();
        chain.update(&mut state, &q).unwrap();
        let mut into = nalgebra::Matrix6xX::from_element(chain.dof(), f64::NAN);
        chain.tip_jacobian_into(&state, &mut into);
        prop_assert_eq!(j.as_slice(), into.as_slice());
        let fd = fd_frame_jacobian(&q, H, |x| fk(&chain, x));
        let err = max_diff(into.as_slice(), &fd);
        prop_assert!(err <= FD_TOL, "max |J - FD| = {err:e}\nJ = {j}\nFD = {}",
            DMatrix::from_column_slice(6, chain.dof(), &fd));
    }

    /// Every frame (each link, each joint, the tip) is a rotation.
    #[test]
    fn frame_rotations_are_orthonormal((arm, q) in arm_and_q()) {
        let chain = arm.chain(MimicMode::Constraint);
        let mut state = chain.state();
        chain.update(&mut state, &q).unwrap();
        let mut rotations = vec![state.tip().rotation];
        for l in 0..chain.links().len() {
            rotations.push(chain.link_frame(&state, LinkId(l)).rotation);
        }
        for i in 0..chain.joints().len() {
            rotations.push(state.joint_frame(i).rotation);
        }
        for r in &rotations {
            let (orth, det) = orthonormality_error(r);
            prop_assert!(orth <= 1e-12, "|RᵀR - I| = {orth:e}");
            prop_assert!(det <= 1e-12, "|det R - 1| = {det:e}");
        }
    }

    /// Cutting the robot at a middle link: FK(base -> tip) = FK(base -> mid) ∘
    /// FK(mid -> tip) with the corresponding slices of q, and the link frame of
    /// mid on the full chain equals FK(base -> mid).
    /// Every link frame equals the plain URDF product (the chain stores
    /// re-oriented joint frames and merges fixed runs: this checks both
    /// against a reference that does neither).
    #[test]
    fn link_frames_equal_the_urdf_product((arm, q) in arm_and_q()) {
        prop_assume!(arm.joints.iter().all(|j| j.mimic.is_none()));
        let chain = arm.chain(MimicMode::Constraint);
        let mut state = chain.state();
        chain.update(&mut state, &q).unwrap();
        let reference = arm.reference_link_frames(&q);
        for (k, expected) in reference.iter().enumerate() {
            let id = chain.link_id(&ArmSpec::link(k)).unwrap();
            let got = chain.link_frame(&state, id);
            let err = frame_diff(&got, expected);
            let tol = rounding_tol(expected.translation.abs().max());
            prop_assert!(err <= tol, "link l{} differs by {:e}", k, err);
        }
        let err = frame_diff(state.tip(), &reference[reference.len() - 1]);
        prop_assert!(err <= rounding_tol(state.tip().translation.abs().max()), "tip differs by {:e}", err);
    }

    #[test]
    fn fk_equals_composition_of_two_halves((arm, q) in arm_and_q(), cut in any::<Index>()) {
        let robot = arm.robot();
        let tip = arm.tip();
        let full = robot.chain(None, &tip, MimicMode::Constraint).unwrap();
        let mid = ArmSpec::link(cut.index(arm.joints.len() + 1));
        let first = robot.chain(None, &mid, MimicMode::Constraint).unwrap();
        let second = robot.chain(Some(&mid), &tip, MimicMode::Constraint).unwrap();
        prop_assert_eq!(first.dof() + second.dof(), full.dof());
        prop_assert_eq!(second.base(), mid.as_str());
        let (q1, q2) = q.split_at(first.dof());
        let composed = fk(&first, q1).compose(&fk(&second, q2));
        let whole = fk(&full, &q);
        let err = frame_diff(&composed, &whole);
        let tol = rounding_tol(whole.translation.abs().max());
        prop_assert!(err <= tol, "composition differs by {err:e}");
        let mut state = full.state();
        full.update(&mut state, &q).unwrap();
        let link = full.link_frame(&state, full.link_id(&mid).unwrap());
        let err = frame_diff(&link, &fk(&first, q1));
        prop_assert!(err <= tol, "link frame differs from the half chain by {err:e}");
    }

    /// The Jacobian of a point fixed in any link of the chain equals finite
    /// differences of that point's position (linear rows) and of the link's
    /// rotation (angular rows).
    #[test]
    fn link_point_jacobian_matches_finite_differences(
        (arm, q) in arm_and_q(),
        which in any::<Index>(),
        point in prop::array::uniform3(-0.5f64..0.5),
    ) {
        let chain = arm.chain(MimicMode::Constraint);
        let link = LinkId(which.index(chain.links().len()));
        let p = Vector3::from(point);
        let mut state = chain.state();
        chain.update(&mut state, &q).unwrap();
        let mut jac = nalgebra::Matrix6xX::from_element(chain.dof(), f64::NAN);
        chain.link_jacobian_into(&state, link, &p, &mut jac);
        let mut s = chain.state();
        let fd = fd_frame_jacobian(&q, H, |x| {
            chain.update(&mut s, x).unwrap();
            let f = chain.link_frame(&s, link);
            Frame::new(f.rotation, f.transform_point(&p))
        });
        let err = max_diff(jac.as_slice(), &fd);
        prop_assert!(err <= FD_TOL, "link {} point {p:?}: max |J - FD| = {err:e}",
            chain.links()[link.0].name);
    }

    /// Eliminate mode: FK equals constraint-mode FK with every mimic joint set
    /// from the URDF relations (applied transitively), and the eliminated
    /// Jacobian equals the constraint-mode Jacobian times the coupling matrix.
    #[test]
    fn eliminated_mimics_match_constraint_mode((arm, q) in mimic_arm_and_q()) {
        let robot = arm.robot();
        let full = arm.chain(MimicMode::Constraint);
        let red = arm.chain(MimicMode::Eliminate);
        let n = full.dof();
        let free: Vec<usize> = (0..n)
            .filter(|&i| robot.joint(&format!("j{i}")).unwrap().mimic.is_none())
            .collect();
        prop_assert_eq!(red.dof(), free.len());
        prop_assert_eq!(red.joints().len(), n);
        // value_i = Σ_v M[i][v] · q_v + b_i, resolved recursively from the robot.
        fn resolve(robot: &jointly_core::Robot, free: &[usize], i: usize, m: &mut [f64]) -> f64 {
            let j = robot.joint(&format!("j{i}")).unwrap();
            match &j.mimic {
                None => {
                    let v = free.iter().position(|&f| f == i).unwrap();
                    m[v] = 1.0;
                    0.0
                }
                Some(mm) => {
                    let src: usize = mm.joint[1..].parse().unwrap();
                    let b = resolve(robot, free, src, m);
                    for x in m.iter_mut() {
                        *x *= mm.multiplier;
                    }
                    mm.multiplier * b + mm.offset
                }
            }
        }
        let mut coupling = DMatrix::<f64>::zeros(n, free.len());
        let mut q_full = vec![0.0; n];
        for i in 0..n {
            let mut row = vec![0.0; free.len()];
            let b = resolve(&robot, &free, i, &mut row);
            for (v, x) in row.iter().enumerate() {
                coupling[(i, v)] = *x;
            }
            q_full[i] = b + row.iter().zip(&q).map(|(m, x)| m * x).sum::<f64>();
        }
        let mut state = red.state();
        red.update(&mut state, &q).unwrap();
        let err = max_diff(state.joint_values(), &q_full);
        prop_assert!(err <= rounding_tol(max_abs(&q_full)), "joint values differ by {err:e}: {:?} vs {:?}",
            state.joint_values(), q_full);
        let whole = fk(&full, &q_full);
        let err = frame_diff(&fk(&red, &q), &whole);
        prop_assert!(err <= rounding_tol(whole.translation.abs().max()), "FK differs by {err:e}");
        let expected = full.jacobian(&q_full).unwrap() * &coupling;
        let got = red.jacobian(&q).unwrap();
        let err = max_diff(got.as_slice(), expected.as_slice());
        let tol = rounding_tol(max_abs(expected.as_slice()));
        prop_assert!(err <= tol, "Jacobian differs by {err:e} (tolerance {tol:e})");
        // And the eliminated Jacobian is the derivative of the eliminated FK.
        let fd = fd_frame_jacobian(&q, H, |x| fk(&red, x));
        let err = max_diff(got.as_slice(), &fd);
        prop_assert!(err <= 10.0 * FD_TOL, "eliminated J vs FD: {err:e}");
    }
}
