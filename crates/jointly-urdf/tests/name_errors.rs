//! Issue #10 "Name errors help", and the model-file side of issue #12:
//! unknown joint, link, tip and base names list the closest known names; a
//! model TOML is bounded in size and nesting.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use common::{assert_names, fixture, fixtures_dir, load_tip};
use jointly_urdf::{LoadErrorKind, LoadOptions, MAX_TOML_DEPTH, load_model_str};

fn coupled_with(edit: impl Fn(String) -> String) -> String {
    let text = std::fs::read_to_string(fixture("coupled.toml")).unwrap();
    let edited = edit(text.clone());
    assert_ne!(edited, text, "the edit must change the file");
    edited
}

fn model_error(text: &str) -> String {
    load_model_str(text, "m.toml", &fixtures_dir(), &LoadOptions::default())
        .unwrap_err()
        .to_string()
}

#[test]
fn unknown_tip_and_base_list_the_closest_links() {
    // --tip / --base on a bare URDF.
    let e = load_tip("planar2.urdf", None, "tpi")
        .unwrap_err()
        .to_string();
    assert_names(&e, &["unknown tip link 'tpi' (closest: 'tip')"]);
    let e = load_tip("planar2.urdf", Some("lnk1"), "tip")
        .unwrap_err()
        .to_string();
    assert_names(
        &e,
        &["unknown base link 'lnk1' (closest: 'link1', 'link2')"],
    );
    // Nothing close: the plain message.
    let e = load_tip("planar2.urdf", None, "nowhere").unwrap_err();
    assert!(e.to_string().ends_with("unknown tip link 'nowhere'"), "{e}");
    assert!(matches!(e.kind, LoadErrorKind::UnknownName { .. }), "{e}");
    // The model file's tip, with its line.
    let e = model_error(&coupled_with(|t| {
        t.replace("tip = \"hand\"", "tip = \"hnad\"")
    }));
    assert_names(
        &e,
        &["m.toml:4:", "unknown tip link 'hnad' (closest: 'hand')"],
    );
}

#[test]
fn unknown_joints_and_links_in_the_model_file_list_the_closest_names() {
    let e = model_error(&coupled_with(|t| t.replace("abd = 0.3", "adb = 0.3")));
    assert_names(&e, &["m.toml:9:", "unknown joint 'adb' (closest: 'abd')"]);
    let e = model_error(&coupled_with(|t| {
        t.replace("of = \"prot\"", "of = \"prto\"")
    }));
    assert_names(&e, &["unknown joint 'prto' (closest: 'prot')"]);
    let e = model_error(&coupled_with(|t| {
        t.replace(
            "from = \"gh\", to = \"elbow\"",
            "from = \"gh\", to = \"elbo\"",
        )
    }));
    assert_names(&e, &["unknown link 'elbo' (closest: 'elbow')"]);
    let e = model_error(&coupled_with(|t| {
        t.replace("joint = \"wrist\"", "joint = \"wrist_link\"")
    }));
    // A link name where a joint goes: the closest joints are listed.
    assert_names(&e, &["unknown joint 'wrist_link' (closest: 'wrist')"]);
}

#[test]
fn regression_deeply_nested_model_file_is_an_error_not_a_stack_overflow() {
    for levels in [MAX_TOML_DEPTH + 1, 100_000] {
        let text = coupled_with(|t| {
            format!(
                "{t}\nextra = {}{}\n",
                "[".repeat(levels),
                "]".repeat(levels)
            )
        });
        let start = std::time::Instant::now();
        let e = model_error(&text);
        assert!(start.elapsed().as_secs_f64() < 1.0);
        assert_names(&e, &["m.toml:31:", "nested more than 32 levels deep"]);
    }
    let inline = coupled_with(|t| format!("{t}\nx = {}1{}\n", "{a=".repeat(40), "}".repeat(40)));
    assert_names(&model_error(&inline), &["nested more than 32 levels deep"]);
    // Brackets inside strings and comments do not count.
    let quoted = coupled_with(|t| {
        t.replace(
            "name = \"coupled\"",
            &format!("name = \"{}\" # {}", "[".repeat(100), "{".repeat(100)),
        )
    });
    let loaded =
        load_model_str(&quoted, "m.toml", &fixtures_dir(), &LoadOptions::default()).unwrap();
    assert_eq!(loaded.model.name(), "[".repeat(100));
    // Within the limit, the TOML parser reports the unknown key as before.
    let shallow = coupled_with(|t| format!("{t}\nextra = [[[1]]]\n"));
    assert_names(&model_error(&shallow), &["unknown key 'extra'"]);
}

#[test]
fn regression_model_files_over_64_mib_are_refused() {
    let text = format!("{}\n", "#".repeat(64 * 1024 * 1024 + 1));
    let e = load_model_str(&text, "m.toml", &fixtures_dir(), &LoadOptions::default()).unwrap_err();
    assert!(matches!(e.kind, LoadErrorKind::TooLarge { .. }), "{e}");
}
