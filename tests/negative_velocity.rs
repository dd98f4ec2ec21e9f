//! A negative velocity limit is bad data: rejected when the robot is loaded, naming the
//! joint (issue #11: it would otherwise become an empty velocity box for the QP).
#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]

use jointly::{Joint, JointKind, Limits, ModelError, Robot};

#[test]
fn a_urdf_with_a_negative_velocity_limit_is_rejected_naming_the_joint() {
    let urdf = r#"<robot name="r">
  <link name="a"/><link name="b"/><link name="c"/>
  <joint name="shoulder" type="revolute"><parent link="a"/><child link="b"/>
    <axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="2"/></joint>
  <joint name="elbow" type="revolute"><parent link="b"/><child link="c"/>
    <origin xyz="0.3 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="-0.5"/></joint>
</robot>"#;
    let err = jointly::urdf::read_urdf_str(urdf, "arm.urdf").unwrap_err();
    let text = err.to_string();
    assert!(text.contains("arm.urdf"), "{text}");
    assert!(
        text.contains("'elbow'") && text.contains("negative velocity limit"),
        "{text}"
    );
    // A zero velocity still means "no limit" in a URDF.
    let ok = urdf.replace("velocity=\"-0.5\"", "velocity=\"0\"");
    let robot = jointly::urdf::read_urdf_str(&ok, "arm.urdf").unwrap().robot;
    assert!(robot.joint("elbow").unwrap().limits.velocity.is_infinite());
}

#[test]
fn a_robot_built_in_code_with_a_negative_velocity_limit_is_rejected() {
    let robot = Robot::new("r").with_link("a").with_link("b").with_joint(
        Joint::new("j", JointKind::Revolute, "a", "b").with_limits(Limits {
            lower: -1.0,
            upper: 1.0,
            velocity: -2.0,
        }),
    );
    assert_eq!(
        robot.validate().unwrap_err(),
        ModelError::NegativeVelocity {
            joint: "j".into(),
            velocity: -2.0
        }
    );
}
