//! Every bad URDF input of the foundation issue gets a one-line error naming
//! the file and the element at fault.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::needless_range_loop)]

mod common;

use common::{assert_names, fixture, load_tip};

fn error_of(file: &str, tip: &str) -> String {
    let path = format!("bad/{file}");
    let e = load_tip(&path, None, tip).expect_err(file).to_string();
    assert!(e.contains(file), "{e} does not name the file");
    e
}

#[test]
fn malformed_xml() {
    assert_names(&error_of("malformed.urdf", "a"), &["malformed URDF"]);
}

#[test]
fn empty_file() {
    assert_names(&error_of("empty.urdf", "a"), &["empty"]);
}

#[test]
fn missing_file() {
    let e = load_tip("bad/does_not_exist.urdf", None, "a")
        .unwrap_err()
        .to_string();
    assert_names(&e, &["does_not_exist.urdf", "not found"]);
}

#[test]
fn unknown_joint_type_names_joint_and_type() {
    assert_names(
        &error_of("unknown_type.urdf", "b"),
        &["'weird'", "unknown joint type", "'helical'"],
    );
}

#[test]
fn unknown_child_and_parent_links() {
    assert_names(
        &error_of("missing_child.urdf", "a"),
        &["'j_orphan'", "child", "'ghost_link'"],
    );
    assert_names(
        &error_of("missing_parent.urdf", "b"),
        &["'j_orphan'", "parent", "'phantom_link'"],
    );
}

#[test]
fn duplicate_joint_names() {
    assert_names(
        &error_of("duplicate_joint.urdf", "c"),
        &["duplicate joint", "'twin'"],
    );
}

#[test]
fn cycle_of_links() {
    assert_names(&error_of("link_cycle.urdf", "loop_b"), &["cycle", "'loop_"]);
}

#[test]
fn zero_axis() {
    assert_names(
        &error_of("zero_axis.urdf", "b"),
        &["'nullaxis'", "zero axis"],
    );
}

#[test]
fn nan_origin_and_inf_limit() {
    assert_names(
        &error_of("nan_origin.urdf", "b"),
        &["'nanjoint'", "non-finite", "origin"],
    );
    assert_names(
        &error_of("inf_limit.urdf", "b"),
        &["'infjoint'", "non-finite", "limit"],
    );
}

#[test]
fn lower_above_upper() {
    assert_names(
        &error_of("inverted_limits.urdf", "b"),
        &["'backwards'", "lower limit 1 > upper limit -1"],
    );
}

#[test]
fn mimic_of_unknown_joint_and_mimic_cycle() {
    assert_names(
        &error_of("mimic_unknown.urdf", "b"),
        &["'follower'", "mimics unknown joint", "'nobody'"],
    );
    assert_names(
        &error_of("mimic_cycle.urdf", "c"),
        &["mimic", "cycle", "'ping'"],
    );
}

#[test]
fn floating_joint_on_the_chain() {
    assert_names(
        &error_of("floating_on_chain.urdf", "body"),
        &["'freejoint'", "floating", "not supported"],
    );
}

#[test]
fn unknown_base_and_tip() {
    let e = load_tip("planar2.urdf", None, "nowhere")
        .unwrap_err()
        .to_string();
    assert_names(&e, &["planar2.urdf", "unknown tip link 'nowhere'"]);
    let e = load_tip("planar2.urdf", Some("nobase"), "tip")
        .unwrap_err()
        .to_string();
    assert_names(&e, &["planar2.urdf", "unknown base link 'nobase'"]);
}

#[test]
fn tip_not_below_base() {
    let e = load_tip("planar2.urdf", Some("link2"), "link1")
        .unwrap_err()
        .to_string();
    assert_names(&e, &["planar2.urdf", "'link1'", "not below", "'link2'"]);
}

#[test]
fn urdf_from_string_names_the_given_file() {
    let e = jointly_urdf::read_urdf_str("<robot name='x'><link name='a'/>", "inline.urdf")
        .unwrap_err()
        .to_string();
    assert_names(&e, &["inline.urdf", "malformed URDF"]);
    let _ = fixture("planar2.urdf");
}
