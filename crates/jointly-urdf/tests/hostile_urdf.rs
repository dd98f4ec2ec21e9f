//! Issue #12 "Hostile input, round 2", URDF side: every item is a named
//! regression test; the expected behaviour is the acceptance.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use std::time::{Duration, Instant};

use common::{Scratch, assert_names};
use jointly_core::MimicMode;
use jointly_urdf::{
    LoadError, LoadErrorKind, LoadOptions, MAX_FILE_BYTES, MAX_XML_DEPTH, load, load_urdf_str,
    read_urdf_file, read_urdf_str,
};

/// A two-joint URDF with `extra` inside the robot and `joint2` as the
/// second joint's body (after the parent and child).
fn urdf_with(extra: &str, joint2: &str) -> String {
    format!(
        r#"<?xml version="1.0"?>
<robot name="r">
  <link name="base"/>
  <link name="upper"/>
  <link name="tip"/>
  <joint name="shoulder" type="revolute">
    <parent link="base"/><child link="upper"/>
    <axis xyz="0 0 1"/><limit lower="-2" upper="2" effort="1" velocity="1"/>
  </joint>
  <joint name="elbow" type="revolute">
    <parent link="upper"/><child link="tip"/>
    {joint2}
  </joint>
  {extra}
</robot>
"#
    )
}

fn plain() -> String {
    urdf_with(
        "",
        r#"<origin xyz="0.5 0 0"/><axis xyz="0 0 1"/><limit lower="-2" upper="2" effort="1" velocity="1"/>"#,
    )
}

fn err(text: &str) -> LoadError {
    read_urdf_str(text, "r.urdf").expect_err("must be rejected")
}

fn deep(levels: usize) -> String {
    format!(
        "<robot name=\"r\"><link name=\"a\"/>\n{}{}</robot>",
        "<x>".repeat(levels),
        "</x>".repeat(levels)
    )
}

#[test]
fn regression_deeply_nested_urdf_is_an_error_not_a_stack_overflow() {
    // 20 000 levels (140 KB) aborted with SIGABRT; 100 000 ran 56 s first.
    for levels in [20_000, 100_000] {
        let text = deep(levels);
        let start = Instant::now();
        let e = err(&text);
        assert!(
            start.elapsed() < Duration::from_secs(1),
            "{:?}",
            start.elapsed()
        );
        assert_eq!(e.line, Some(2), "{e}");
        assert!(
            matches!(&e.kind, LoadErrorKind::TooDeep { limit, .. } if *limit == MAX_XML_DEPTH),
            "{e}"
        );
        assert_names(
            &e.to_string(),
            &["r.urdf:2:", "nested more than 64 levels", "<x>"],
        );
    }
    // At the limit it is fine: the robot plus 63 levels of vendor block.
    read_urdf_str(&deep(MAX_XML_DEPTH - 1), "r.urdf").unwrap();
    err(&deep(MAX_XML_DEPTH));
}

#[test]
fn regression_files_over_64_mib_are_refused_before_they_are_read() {
    // A sparse file one byte over the limit: refused from its size, at once.
    let path = Scratch::new(&format!("jointly-huge-{}.urdf", std::process::id()));
    let f = std::fs::File::create(&path).unwrap();
    f.set_len(MAX_FILE_BYTES + 1).unwrap();
    drop(f);
    let start = Instant::now();
    let e = read_urdf_file(&path).unwrap_err();
    let e2 = load(
        path.to_str().unwrap(),
        &LoadOptions {
            tip: Some("a".into()),
            ..Default::default()
        },
    )
    .unwrap_err();
    drop(path); // removes the file
    assert!(start.elapsed() < Duration::from_secs(1));
    for e in [e, e2] {
        assert!(matches!(e.kind, LoadErrorKind::TooLarge { .. }), "{e}");
        assert_names(
            &e.to_string(),
            &["jointly-huge-", "over the limit of 67108864 bytes"],
        );
    }
    // The same bound on text given directly.
    let text = " ".repeat(usize::try_from(MAX_FILE_BYTES).unwrap() + 1);
    assert!(matches!(err(&text).kind, LoadErrorKind::TooLarge { .. }));
}

#[test]
fn regression_origin_of_1e308_is_rejected_at_load_naming_the_joint() {
    // Accepted before, and `fk --json` then printed null positions.
    let text = urdf_with("", r#"<origin xyz="1e308 0 0"/><axis xyz="0 0 1"/>"#);
    let e = err(&text);
    assert_eq!(e.line, Some(10), "{e}");
    assert_names(
        &e.to_string(),
        &[
            "r.urdf:10:",
            "joint 'elbow'",
            "origin x",
            "1e308",
            "overflow",
        ],
    );
    // A 10 m crane boom and a 1 mm finger load.
    for xyz in ["10 0 0", "0 0 0.001", "-1e6 0 0"] {
        let text = urdf_with("", &format!(r#"<origin xyz="{xyz}"/><axis xyz="0 0 1"/>"#));
        read_urdf_str(&text, "r.urdf").unwrap();
    }
    // Limits that would overflow are rejected too.
    let text = urdf_with(
        "",
        r#"<axis xyz="0 0 1"/><limit lower="-1e300" upper="1" effort="1" velocity="1"/>"#,
    );
    assert_names(
        &err(&text).to_string(),
        &["r.urdf:10:", "'elbow'", "lower limit"],
    );
}

#[test]
fn regression_huge_axis_keeps_its_direction_instead_of_becoming_z() {
    // `1e200 1e200 0` was normalised to [0,0,0] and FK rotated about z.
    let huge = urdf_with("", r#"<origin xyz="0.5 0 0"/><axis xyz="1e200 1e200 0"/>"#);
    let unit = urdf_with("", r#"<origin xyz="0.5 0 0"/><axis xyz="1 1 0"/>"#);
    let opts = LoadOptions {
        tip: Some("tip".into()),
        ..Default::default()
    };
    let a = load_urdf_str(&huge, "h.urdf", &opts).unwrap().model;
    let b = load_urdf_str(&unit, "u.urdf", &opts).unwrap().model;
    for q in [[0.0, 0.0], [0.3, 1.1], [-2.0, -0.4]] {
        let (fa, fb) = (a.chain().fk(&q).unwrap(), b.chain().fk(&q).unwrap());
        assert!((fa.translation - fb.translation).norm() < 1e-15, "{q:?}");
        assert!((fa.rotation - fb.rotation).norm() < 1e-15, "{q:?}");
    }
    // About (1,1,0)/√2 the tip frame's z axis tilts (cos 1 = 0.54); about z
    // it would stay put.
    let r = a.chain().fk(&[0.0, 1.0]).unwrap().rotation;
    assert!((r[(2, 2)] - 1f64.cos()).abs() < 1e-12, "{r}");
}

#[test]
fn regression_elements_ik_does_not_use_never_block_loading() {
    // The iCub's empty <texture/> and meshes without a file name failed with
    // "malformed URDF: custom: missing field 'filename'", naming nothing.
    let junk = r#"
  <material name="m"><texture/><color/></material>
  <gazebo reference="tip"><plugin><a><b><c>text &amp; more</c></b></a></plugin></gazebo>
  <transmission name="t"><type>x</type><joint name="elbow"><hardwareInterface/></joint>
    <actuator name="a"><mechanicalReduction>not a number</mechanicalReduction></actuator></transmission>
  <ros2_control name="c" type="system"><joint name="ghost"/></ros2_control>
  <!-- a comment --> <?pi data?>
"#;
    let body = r#"<origin xyz="0.5 0 0"/><axis xyz="0 0 1"/><limit lower="-2" upper="2" effort="1" velocity="1"/>
    <calibration rising="x"/><dynamics damping="lots"/><safety_controller k_velocity=""/>"#;
    let text = urdf_with(junk, body).replace(
        "<link name=\"upper\"/>",
        r#"<link name="upper">
    <visual><geometry><mesh/></geometry><material name=""><texture/></material></visual>
    <collision><geometry><box size="a b"/></geometry></collision>
    <inertial><mass/><inertia ixx="nan"/></inertial>
  </link>"#,
    );
    let r = read_urdf_str(&text, "r.urdf").unwrap();
    let clean = read_urdf_str(&plain(), "r.urdf").unwrap();
    assert_eq!(r.robot, clean.robot);
    assert_eq!(r.warnings, clean.warnings);
}

#[test]
fn regression_urdf_errors_carry_the_line_and_name_the_element() {
    let cases: Vec<(String, usize, Vec<&str>)> = vec![
        (
            urdf_with("", r#"<origin xyz="0 0"/>"#),
            12,
            vec!["joint 'elbow'", "<origin> xyz", "2 numbers, expected 3"],
        ),
        (
            urdf_with("", r#"<axis xyz="0 one 1"/>"#),
            12,
            vec!["joint 'elbow'", "<axis> xyz", "'one' is not a number"],
        ),
        (
            urdf_with("", r#"<limit lower="low" upper="1"/>"#),
            12,
            vec!["joint 'elbow'", "<limit> lower", "'low'"],
        ),
        (
            urdf_with("", r#"<mimic multiplier="2"/>"#),
            12,
            vec!["joint 'elbow'", "<mimic> has no joint attribute"],
        ),
        (
            urdf_with("", r#"<origin xyz="0 0 1"/><origin xyz="0 0 2"/>"#),
            12,
            vec!["joint 'elbow'", "a second <origin>"],
        ),
        (
            urdf_with("", r#"<axis xyz="0 0 0"/>"#),
            10,
            vec!["'elbow' has a zero axis"],
        ),
        (
            urdf_with("", r#"<axis xyz="nan 0 1"/>"#),
            10,
            vec!["'elbow' has a non-finite axis"],
        ),
        (
            urdf_with("", r#"<limit lower="1" upper="-1" velocity="1"/>"#),
            10,
            vec!["'elbow'", "lower limit 1 > upper limit -1"],
        ),
        (
            urdf_with(
                "<joint name=\"elbow\" type=\"fixed\"><parent link=\"tip\"/><child link=\"base\"/></joint>",
                "",
            ),
            14,
            vec!["duplicate joint name 'elbow'"],
        ),
        (
            urdf_with("<link name=\"upper\"/>", ""),
            14,
            vec!["duplicate link name 'upper'"],
        ),
        (
            urdf_with("<link/>", ""),
            14,
            vec!["<link>: the name attribute is missing"],
        ),
        (
            urdf_with("<joint name=\"j3\"><parent link=\"tip\"/></joint>", ""),
            14,
            vec!["joint 'j3': the type attribute is missing"],
        ),
        (
            urdf_with(
                "<link name=\"x\"/><joint name=\"j3\" type=\"fixed\"><parent link=\"tip\"/></joint>",
                "",
            ),
            14,
            vec!["joint 'j3'", "<child link=\"...\"/> element is missing"],
        ),
        (
            urdf_with("<joint name=\"j3\" type=\"screw\"></joint>", ""),
            14,
            vec!["'j3' has an unknown joint type 'screw'"],
        ),
        (
            urdf_with(
                "<link name=\"x\"/><joint name=\"j3\" type=\"fixed\"><parent link=\"tip\"/><child link=\"x\"/><origin xyz=\"1 2 3\" rpy=\"0 0 0\" rpy=\"1 1 1\"/></joint>",
                "",
            ),
            14,
            vec![
                "malformed URDF",
                "joint 'j3': <origin>",
                "duplicated attribute",
            ],
        ),
        (
            urdf_with(
                "<link name=\"x\"/><joint name=\"j3\" type=\"fixed\"><parent link=\"tip\"/><child link=\"x\"/><origin xyz=\"&bogus; 0 0\"/></joint>",
                "",
            ),
            14,
            vec!["malformed URDF", "<origin>", "bogus"],
        ),
        (urdf_with("</link>", ""), 14, vec!["malformed URDF", "link"]),
        (
            urdf_with("", "").replace("</robot>", "</robot>\n<robot name=\"again\"/>"),
            16,
            vec!["malformed URDF", "a second root element <robot>"],
        ),
        (
            urdf_with("", "").replace("</robot>", "</robot>\nstray text"),
            16,
            vec!["malformed URDF", "text after the root element"],
        ),
        (
            urdf_with("", "").replace("</robot>\n", ""),
            15,
            vec!["malformed URDF", "ends inside <robot>", "opened at line 2"],
        ),
    ];
    for (text, line, needles) in cases {
        let e = err(&text);
        let msg = e.to_string();
        assert_eq!(e.line, Some(line), "{msg}");
        assert_names(&msg, &[&format!("r.urdf:{line}: ")]);
        assert_names(&msg, &needles);
    }
}

#[test]
fn regression_unknown_names_in_the_urdf_list_the_closest_candidates() {
    let text = urdf_with("", "").replace("<child link=\"tip\"/>", "<child link=\"tpi\"/>");
    let e = err(&text);
    assert_eq!(e.line, Some(10));
    assert_eq!(
        e.to_string(),
        "r.urdf:10: joint 'elbow' refers to unknown child link 'tpi' (closest: 'tip')"
    );
    let text = urdf_with("", r#"<mimic joint="shouldr"/>"#);
    assert_eq!(
        err(&text).to_string(),
        "r.urdf:10: joint 'elbow' mimics unknown joint 'shouldr' (closest: 'shoulder')"
    );
    // Nothing close: no list.
    let text = urdf_with("", r#"<mimic joint="qqqqqqqqqq"/>"#);
    assert_eq!(
        err(&text).to_string(),
        "r.urdf:10: joint 'elbow' mimics unknown joint 'qqqqqqqqqq'"
    );
}

#[test]
fn xacro_files_and_xacro_elements_say_to_run_xacro_first() {
    let e = read_urdf_str(&plain(), "arm.urdf.xacro").unwrap_err();
    assert_eq!(
        e.to_string(),
        "arm.urdf.xacro: xacro is not expanded: run `xacro arm.urdf.xacro > arm.urdf` first"
    );
    let e = read_urdf_str(&plain(), "arm.xacro").unwrap_err();
    assert_names(&e.to_string(), &["run `xacro arm.xacro > arm.urdf` first"]);
    let text = urdf_with(r#"<xacro:include filename="more.xacro"/>"#, "").replace(
        "<robot name=\"r\">",
        "<robot name=\"r\" xmlns:xacro=\"http://www.ros.org/wiki/xacro\">",
    );
    let e = err(&text);
    assert_eq!(
        e.to_string(),
        "r.urdf:14: xacro is not expanded: run `xacro r.urdf > r.expanded.urdf` first"
    );
    // A xacro property left in a number says so.
    let text = urdf_with("", r#"<origin xyz="${l1} 0 0"/>"#);
    assert_names(
        &err(&text).to_string(),
        &["'${l1}' is not a number", "run xacro first"],
    );
    // The file is never read when its name says xacro.
    let e = read_urdf_file(std::path::Path::new("/nonexistent/arm.urdf.xacro")).unwrap_err();
    assert!(matches!(e.kind, LoadErrorKind::Xacro { .. }), "{e}");
}

#[test]
fn mjcf_sdf_and_other_xml_say_what_root_element_they_have() {
    let e = err("<mujoco model=\"arm\">\n<worldbody/>\n</mujoco>");
    assert_eq!(e.kind, LoadErrorKind::Mjcf);
    assert_names(
        &e.to_string(),
        &["r.urdf:1:", "MJCF", "<mujoco>", "is not read"],
    );
    let e = err("<?xml version=\"1.0\"?>\n<sdf version=\"1.6\"><model name=\"m\"/></sdf>");
    assert_eq!(
        e.to_string(),
        "r.urdf:2: the root element is <sdf>, expected <robot>: not a URDF file"
    );
    let e = err("<html><body/></html>");
    assert_names(&e.to_string(), &["root element is <html>", "not a URDF"]);
}

#[test]
fn urdf_1_1_quaternion_origins_and_1_2_infinite_limits() {
    // quat_xyzw (URDF 1.1): a quarter turn about z, same as rpy.
    let s = std::f64::consts::FRAC_1_SQRT_2;
    let q = urdf_with(
        "",
        &format!(r#"<origin xyz="0.5 0 0" quat_xyzw="0 0 {s} {s}"/>"#),
    )
    .replace("<robot name=\"r\">", "<robot name=\"r\" version=\"1.1\">");
    let r = urdf_with(
        "",
        r#"<origin xyz="0.5 0 0" rpy="0 0 1.5707963267948966"/>"#,
    );
    let (a, b) = (
        read_urdf_str(&q, "q.urdf").unwrap().robot,
        read_urdf_str(&r, "r.urdf").unwrap().robot,
    );
    assert!((a.joints[1].origin.rotation - b.joints[1].origin.rotation).norm() < 1e-15);
    // Ignored before 1.1, as urdfdom does, with a warning; both at once is
    // an error.
    let old = q.replace(" version=\"1.1\"", "");
    let r = read_urdf_str(&old, "o.urdf").unwrap();
    assert_eq!(
        r.robot.joints[1].origin.rotation,
        nalgebra::Matrix3::identity()
    );
    let w: Vec<String> = r.warnings.iter().map(|w| w.to_string()).collect();
    assert_eq!(w.len(), 2, "{w:?}"); // and "no <limit>"
    assert_names(
        &w[0],
        &["o.urdf:12", "joint 'elbow'", "quat_xyzw", "ignored"],
    );
    let both = q.replace("quat_xyzw", "rpy=\"0 0 0\" quat_xyzw");
    assert_names(
        &err(&both).to_string(),
        &["'elbow'", "both rpy and quat_xyzw"],
    );
    let zero = q.replace(&format!("0 0 {s} {s}"), "0 0 0 0");
    assert_names(&err(&zero).to_string(), &["'elbow'", "quat_xyzw is zero"]);
    // URDF 1.2: omitted bounds are unlimited, inf may be written.
    let v12 = urdf_with("", r#"<axis xyz="0 0 1"/><limit upper="inf" lower="-1"/>"#)
        .replace("<robot name=\"r\">", "<robot name=\"r\" version=\"1.2\">");
    let r = read_urdf_str(&v12, "v.urdf").unwrap();
    let l = r.robot.joints[1].limits;
    assert_eq!(
        (l.lower, l.upper, l.velocity),
        (-1.0, f64::INFINITY, f64::INFINITY)
    );
    let neg = v12.replace("lower=\"-1\"", "velocity=\"-1\"");
    assert_names(&err(&neg).to_string(), &["'elbow'", "velocity is negative"]);
    // Before 1.2, inf is an error naming the joint.
    let v10 = v12.replace(" version=\"1.2\"", "");
    assert_names(&err(&v10).to_string(), &["'elbow' has a non-finite limit"]);
}

#[test]
fn a_byte_order_mark_and_crlf_line_ends_are_read() {
    let text = format!("\u{feff}{}", plain().replace('\n', "\r\n"));
    let r = read_urdf_str(&text, "r.urdf").unwrap();
    assert_eq!(r.robot, read_urdf_str(&plain(), "r.urdf").unwrap().robot);
    let e = err(&text.replace("xyz=\"0.5 0 0\"", "xyz=\"0.5 0\""));
    assert_eq!(e.line, Some(12), "{e}");
}

#[test]
fn robots_read_here_cut_chains() {
    let r = read_urdf_str(&plain(), "r.urdf").unwrap().robot;
    let chain = r.chain(None, "tip", MimicMode::Constraint).unwrap();
    let f = chain.fk(&[std::f64::consts::FRAC_PI_2, 0.0]).unwrap();
    assert!((f.translation - nalgebra::Vector3::new(0.0, 0.5, 0.0)).norm() < 1e-12);
}

#[test]
fn regression_a_huge_unknown_name_is_reported_fast_and_shortened() {
    // Found by the fuzz campaign: 29 263 `[` inserted into a parent link
    // name took 0.2 s (release) to find the closest links, and the whole
    // name went into the message.
    let huge = format!("upper{}", "[".repeat(60_000));
    let text = urdf_with("", "").replace(
        "<parent link=\"upper\"/>",
        &format!("<parent link=\"{huge}\"/>"),
    );
    let start = Instant::now();
    let e = err(&text).to_string();
    assert!(
        start.elapsed() < Duration::from_millis(500),
        "{:?}",
        start.elapsed()
    );
    assert!(e.len() < 300, "{} characters", e.len());
    assert_names(
        &e,
        &[
            "r.urdf:10:",
            "unknown parent link 'upper[[[",
            "…'",
            "(closest: 'upper')",
        ],
    );
}
