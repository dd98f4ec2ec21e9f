//! Test and bench models: a long serial chain whose joints move in groups of four (each
//! group's last three joints mimic its first, as a tendon-driven segment would), so it has
//! `n` joints, `n/4` free ones and `3n/4` coupling rows with two non-zeros each.
#![allow(dead_code, clippy::unwrap_used, clippy::expect_used)]

use std::sync::Arc;

use jointly_core::{Chain, Frame, Joint, JointKind, Limits, MimicMode, Model, Robot};

/// The mimic chain of `n` joints (a multiple of 4), links `0.8 / n` m long, axes
/// alternating z and y, limits ±1 rad and 2 rad/s.
pub fn mimic_chain(n: usize) -> Arc<Model> {
    let len = 0.8 / n as f64;
    let o = Frame::from_xyz_rpy([len, 0.0, 0.0], [0.0; 3]);
    let lim = Limits {
        lower: -1.0,
        upper: 1.0,
        velocity: 2.0,
    };
    let mut r = Robot::new("mimic-chain").with_link("l0");
    for i in 0..n {
        let axis = if (i / 4) % 2 == 0 {
            [0.0, 0.0, 1.0]
        } else {
            [0.0, 1.0, 0.0]
        };
        let mut j = Joint::new(
            &format!("j{i}"),
            JointKind::Revolute,
            &format!("l{i}"),
            &format!("l{}", i + 1),
        )
        .with_origin(o)
        .with_axis(axis)
        .with_limits(lim);
        if i % 4 != 0 {
            j = j.with_mimic(&format!("j{}", i - i % 4), 1.0, 0.0);
        }
        r = r.with_link(&format!("l{}", i + 1)).with_joint(j);
    }
    r = r
        .with_link("tip")
        .with_joint(Joint::new("t", JointKind::Fixed, &format!("l{n}"), "tip").with_origin(o));
    let chain = r.chain(None, "tip", MimicMode::Constraint).unwrap();
    // A curled home (far from the stretched singularity), on the couplings: every group
    // at its source's value.
    let home: Vec<f64> = (0..n)
        .map(|i| 0.06 * (0.7 * (i / 4) as f64 + 1.0).cos().signum())
        .collect();
    Arc::new(Model::builder(chain).home(home).build().unwrap())
}

/// A reachable target: the tip at the home posture with every free joint moved by
/// `delta` rad (the couplings held).
pub fn target_near_home(model: &Model, delta: f64) -> [f64; 3] {
    let mut q = model.home().to_vec();
    for (i, v) in q.iter_mut().enumerate() {
        *v += delta * (1.0 + (i / 4) as f64 * 0.1);
    }
    model.chain().fk(&q).unwrap().translation.into()
}

/// A 4-joint planar arm in the x-y plane (joints `j1`…`j4` about z, links
/// 0.4 m, tip `tip` 0.4 m past `j4`), limits ±1.2 rad and 2 rad/s.
pub fn planar_arm() -> Chain {
    let o = |x: f64| Frame::from_xyz_rpy([x, 0.0, 0.0], [0.0; 3]);
    let lim = Limits {
        lower: -1.2,
        upper: 1.2,
        velocity: 2.0,
    };
    let mut r = Robot::new("arm").with_link("l0");
    for i in 0..4 {
        r = r.with_link(&format!("l{}", i + 1)).with_joint(
            Joint::new(
                &format!("j{}", i + 1),
                JointKind::Revolute,
                &format!("l{i}"),
                &format!("l{}", i + 1),
            )
            .with_origin(o(if i == 0 { 0.0 } else { 0.4 }))
            .with_limits(lim),
        );
    }
    r = r
        .with_link("tip")
        .with_joint(Joint::new("t", JointKind::Fixed, "l4", "tip").with_origin(o(0.4)));
    r.chain(None, "tip", MimicMode::Constraint).unwrap()
}
