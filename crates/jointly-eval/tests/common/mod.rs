//! Shared by jointly-eval's integration tests: a small arm with a mimic joint.
#![allow(clippy::unwrap_used, dead_code)]

use std::sync::Arc;

use jointly_core::{Frame, Joint, JointKind, Limits, MimicMode, Model, Robot, Task};

/// A planar 3-joint arm in the x-y plane with a mimic on its last joint
/// (eliminated or kept as a constraint).
pub fn arm(mode: MimicMode, task: fn(&str) -> Task) -> Arc<Model> {
    let lim = Limits {
        velocity: 3.0,
        ..Limits::position(-2.5, 2.5)
    };
    let robot = Robot::new("arm")
        .with_link("base")
        .with_link("l1")
        .with_link("l2")
        .with_link("l3")
        .with_link("tip")
        .with_joint(Joint::new("j1", JointKind::Revolute, "base", "l1").with_limits(lim))
        .with_joint(
            Joint::new("j2", JointKind::Revolute, "l1", "l2")
                .with_origin(Frame::from_xyz_rpy([0.3, 0.0, 0.0], [0.0; 3]))
                .with_limits(lim),
        )
        .with_joint(
            Joint::new("j3", JointKind::Revolute, "l2", "l3")
                .with_origin(Frame::from_xyz_rpy([0.25, 0.0, 0.0], [0.0; 3]))
                .with_limits(lim)
                .with_mimic("j2", 0.5, 0.0),
        )
        .with_joint(
            Joint::new("t", JointKind::Fixed, "l3", "tip")
                .with_origin(Frame::from_xyz_rpy([0.15, 0.0, 0.0], [0.0; 3])),
        );
    let chain = robot.chain(None, "tip", mode).unwrap();
    let home = match mode {
        MimicMode::Eliminate => vec![0.3, 0.9],
        MimicMode::Constraint => vec![0.3, 0.9, 0.45],
    };
    Arc::new(
        Model::builder(chain)
            .task(task("tip"))
            .home(home)
            .build()
            .unwrap(),
    )
}
