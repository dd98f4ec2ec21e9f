//! The model file: a full model loads, and every validation error names the
//! file, the line and the culprit.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::needless_range_loop)]

mod common;

use common::{assert_names, fixture, fixtures_dir};
use jointly_core::{MimicMode, TaskKind};
use jointly_urdf::{LoadOptions, load, load_model_str};

const HEAD: &str = "name = \"t\"\nurdf = \"coupled.urdf\"\ntip = \"hand\"\n";

/// Loads HEAD + `body` and returns the error message.
fn error(body: &str) -> String {
    let text = format!("{HEAD}{body}");
    match load_model_str(&text, "m.toml", &fixtures_dir(), &LoadOptions::default()) {
        Ok(_) => panic!("accepted:\n{text}"),
        Err(e) => e.to_string(),
    }
}

fn error_raw(text: &str) -> String {
    match load_model_str(text, "m.toml", &fixtures_dir(), &LoadOptions::default()) {
        Ok(_) => panic!("accepted:\n{text}"),
        Err(e) => e.to_string(),
    }
}

const MIRROR: &str = "[[constraint]]\nkind = \"mirror\"\njoint = \"prot_v\"\nof = \"prot\"\n";

#[test]
fn coupled_model_loads_with_constraints_and_projected_home() {
    let l = load(&fixture("coupled.toml"), &LoadOptions::default()).unwrap();
    let m = &l.model;
    assert_eq!(m.name(), "coupled");
    assert_eq!(m.task_kind(), TaskKind::Position);
    assert_eq!(m.dof(), 7);
    let d: Vec<String> = m
        .constraints()
        .iter()
        .map(|c| c.describe(m.chain()))
        .collect();
    assert_eq!(d[0], "prot_v = -prot (mirror)");
    assert_eq!(
        d[1],
        "elev = 0.0036·β² + 0.085·β [deg], β = elevation(gh -> elbow, [0,0,-1])"
    );
    assert_eq!(d[2], "wrist = -1·abd - 1·flex");
    // Home: the listed values kept, dependent joints projected.
    let v = |n: &str| m.home()[m.chain().variable_index(n).unwrap()];
    assert_eq!(v("abd"), 0.3);
    assert_eq!(v("flex"), 0.2);
    assert!((v("prot_v") + 0.1).abs() < 1e-12);
    assert!((v("wrist") + 0.5).abs() < 1e-12);
    assert!(v("elev") > 0.0);
    let mut s = m.chain().state();
    m.chain().update(&mut s, m.home()).unwrap();
    assert!(m.constraints().max_abs_residual(m.chain(), &s) < 1e-10);
    assert!(l.warnings.is_empty(), "{:?}", l.warnings);
    assert!(l.source.ends_with("coupled.toml"));
}

#[test]
fn options_override_the_file() {
    let options = LoadOptions {
        tip: Some("elbow".into()),
        task: Some(TaskKind::Pose),
        mimic: Some(MimicMode::Eliminate),
        ..Default::default()
    };
    let text = format!("{HEAD}{MIRROR}");
    let l = load_model_str(&text, "m.toml", &fixtures_dir(), &options).unwrap();
    assert_eq!(l.model.chain().tip(), "elbow");
    assert_eq!(l.model.task_kind(), TaskKind::Pose);
    assert_eq!(l.model.chain().mimic_mode(), MimicMode::Eliminate);
}

#[test]
fn unknown_keys_at_every_level() {
    assert_names(&error("bogus = 1\n"), &["m.toml:4:", "unknown key 'bogus'"]);
    assert_names(
        &error(&format!("{MIRROR}extra = 1\n")),
        &["m.toml:8:", "unknown key 'extra'"],
    );
    let e = error(
        "[[constraint]]\nkind = \"polynomial\"\njoint = \"elev\"\nunits = \"deg\"\ncoefficients = [1.0]\n\
         input = { kind = \"elevation\", from = \"gh\", to = \"elbow\", reference = [0, 0, -1], oops = 2 }\n",
    );
    assert_names(&e, &["m.toml:9:", "unknown key 'oops'"]);
    let e = error(
        "[[constraint]]\nkind = \"linear\"\njoint = \"wrist\"\nsources = [{ joint = \"abd\", gain = 1.0 }]\n",
    );
    assert_names(&e, &["m.toml:7:", "unknown key 'gain'"]);
}

#[test]
fn key_not_allowed_for_kind() {
    let e =
        error("[[constraint]]\nkind = \"linear\"\njoint = \"wrist\"\nof = \"abd\"\nsources = []\n");
    assert_names(
        &e,
        &[
            "m.toml:7:",
            "key 'of' is not allowed",
            "'linear'",
            "'wrist'",
        ],
    );
}

#[test]
fn unknown_joints() {
    let e = error("[[constraint]]\nkind = \"mirror\"\njoint = \"ghost\"\nof = \"prot\"\n");
    assert_names(&e, &["m.toml:6:", "unknown joint 'ghost'"]);
    let e = error("[[constraint]]\nkind = \"mirror\"\njoint = \"prot_v\"\nof = \"phantom\"\n");
    assert_names(&e, &["m.toml:7:", "unknown joint 'phantom'"]);
    let e = error(
        "[[constraint]]\nkind = \"linear\"\njoint = \"wrist\"\nsources = [{ joint = \"nobody\", multiplier = 1.0 }]\n",
    );
    assert_names(&e, &["m.toml:7:", "unknown joint 'nobody'"]);
    assert_names(
        &error("[home]\nzombie = 0.1\n"),
        &["m.toml:5:", "unknown joint 'zombie'"],
    );
    let e = error(
        "[[constraint]]\nkind = \"polynomial\"\njoint = \"elev\"\nunits = \"rad\"\ncoefficients = [1.0]\n\
         input = { kind = \"joint\", joint = \"spook\" }\n",
    );
    assert_names(&e, &["m.toml:9:", "unknown joint 'spook'"]);
}

#[test]
fn unknown_links() {
    let poly = |from: &str| {
        format!(
            "[[constraint]]\nkind = \"polynomial\"\njoint = \"elev\"\nunits = \"deg\"\ncoefficients = [1.0]\n\
             input = {{ kind = \"elevation\", from = \"{from}\", to = \"elbow\", reference = [0, 0, -1] }}\n"
        )
    };
    assert_names(
        &error(&poly("nolink")),
        &["m.toml:9:", "unknown link 'nolink'"],
    );
    assert_names(
        &error(&poly("camera")),
        &["m.toml:9:", "link 'camera' is not on the chain"],
    );
    let e = error_raw("urdf = \"coupled.urdf\"\ntip = \"nowhere\"\n");
    assert_names(&e, &["m.toml:2:", "unknown tip link 'nowhere'"]);
    let e = error_raw("urdf = \"coupled.urdf\"\nbase = \"void\"\ntip = \"hand\"\n");
    assert_names(&e, &["m.toml:2:", "unknown base link 'void'"]);
}

#[test]
fn unknown_kind_units_input_task_mimic() {
    let e = error("[[constraint]]\nkind = \"cubic\"\njoint = \"elev\"\n");
    assert_names(&e, &["m.toml:5:", "unknown constraint kind 'cubic'"]);
    let e = error(
        "[[constraint]]\nkind = \"polynomial\"\njoint = \"elev\"\nunits = \"grad\"\ncoefficients = [1.0]\n\
         input = { kind = \"joint\", joint = \"abd\" }\n",
    );
    assert_names(&e, &["m.toml:7:", "unknown units 'grad'"]);
    let e = error(
        "[[constraint]]\nkind = \"polynomial\"\njoint = \"elev\"\nunits = \"deg\"\ncoefficients = [1.0]\n\
         input = { kind = \"torque\" }\n",
    );
    assert_names(&e, &["m.toml:9:", "unknown input kind 'torque'"]);
    assert_names(
        &error("task = \"velocity\"\n"),
        &["m.toml:4:", "unknown task 'velocity'"],
    );
    assert_names(
        &error("mimic = \"ignore\"\n"),
        &["m.toml:4:", "unknown mimic 'ignore'"],
    );
}

#[test]
fn units_missing_and_coefficients_missing() {
    let e = error(
        "[[constraint]]\nkind = \"polynomial\"\njoint = \"elev\"\ncoefficients = [1.0]\n\
         input = { kind = \"joint\", joint = \"abd\" }\n",
    );
    assert_names(&e, &["m.toml:4:", "units missing", "'elev'"]);
    let e = error(
        "[[constraint]]\nkind = \"polynomial\"\njoint = \"elev\"\nunits = \"deg\"\ninput = { kind = \"joint\", joint = \"abd\" }\n",
    );
    assert_names(&e, &["m.toml:4:", "missing coefficients", "'elev'"]);
    let e = error(
        "[[constraint]]\nkind = \"polynomial\"\njoint = \"elev\"\nunits = \"deg\"\ncoefficients = []\n\
         input = { kind = \"joint\", joint = \"abd\" }\n",
    );
    assert_names(&e, &["m.toml:8:", "missing coefficients", "'elev'"]);
}

#[test]
fn zero_reference_direction() {
    let e = error(
        "[[constraint]]\nkind = \"polynomial\"\njoint = \"elev\"\nunits = \"deg\"\ncoefficients = [1.0]\n\
         input = { kind = \"elevation\", from = \"gh\", to = \"elbow\", reference = [0, 0, 0] }\n",
    );
    assert_names(&e, &["m.toml:9:", "zero reference direction", "'elev'"]);
}

#[test]
fn nan_and_inf_numbers_name_the_key() {
    assert_names(
        &error("[home]\nabd = nan\n"),
        &["m.toml:5:", "non-finite", "'abd'"],
    );
    let e = error(
        "[[constraint]]\nkind = \"linear\"\njoint = \"wrist\"\nsources = [{ joint = \"abd\", multiplier = -inf }]\n",
    );
    assert_names(&e, &["m.toml:7:", "non-finite", "'multiplier'", "'wrist'"]);
    let e =
        error("[[constraint]]\nkind = \"linear\"\njoint = \"wrist\"\nsources = []\noffset = nan\n");
    assert_names(&e, &["m.toml:8:", "non-finite", "'offset'"]);
    let e = error(
        "[[constraint]]\nkind = \"polynomial\"\njoint = \"elev\"\nunits = \"deg\"\ncoefficients = [0.0, inf]\n\
         input = { kind = \"joint\", joint = \"abd\" }\n",
    );
    assert_names(&e, &["m.toml:8:", "non-finite", "'coefficients'"]);
    let e = error(
        "[[constraint]]\nkind = \"polynomial\"\njoint = \"elev\"\nunits = \"deg\"\ncoefficients = [1.0]\n\
         input = { kind = \"elevation\", from = \"gh\", to = \"elbow\", reference = [0, nan, -1] }\n",
    );
    assert_names(&e, &["m.toml:9:", "non-finite", "'reference'"]);
}

#[test]
fn joint_made_dependent_twice_names_both_lines() {
    let second = "[[constraint]]\nkind = \"linear\"\njoint = \"prot_v\"\nsources = [{ joint = \"abd\", multiplier = 1.0 }]\n";
    let e = error(&format!("{MIRROR}{second}"));
    assert_names(
        &e,
        &[
            "m.toml:8:",
            "'prot_v'",
            "dependent twice",
            "line 4",
            "line 8",
        ],
    );
}

#[test]
fn joint_coupled_to_itself() {
    let e = error("[[constraint]]\nkind = \"mirror\"\njoint = \"prot\"\nof = \"prot\"\n");
    assert_names(&e, &["m.toml:6:", "'prot'", "itself"]);
    let e = error(
        "[[constraint]]\nkind = \"linear\"\njoint = \"abd\"\nsources = [{ joint = \"abd\", multiplier = 2.0 }]\n",
    );
    assert_names(&e, &["m.toml:6:", "'abd'", "itself"]);
    let e = error(
        "[[constraint]]\nkind = \"polynomial\"\njoint = \"elev\"\nunits = \"rad\"\ncoefficients = [1.0]\n\
         input = { kind = \"joint\", joint = \"elev\" }\n",
    );
    assert_names(&e, &["'elev'", "itself"]);
}

#[test]
fn cycle_among_constraints() {
    let a = "[[constraint]]\nkind = \"linear\"\njoint = \"abd\"\nsources = [{ joint = \"flex\", multiplier = 1.0 }]\n";
    let b = "[[constraint]]\nkind = \"linear\"\njoint = \"flex\"\nsources = [{ joint = \"abd\", multiplier = 0.5 }]\n";
    let e = error(&format!("{a}{b}"));
    assert_names(&e, &["m.toml:", "cycle", "abd", "flex"]);
}

#[test]
fn dependent_joint_fixed_or_not_on_chain() {
    let e = error("[[constraint]]\nkind = \"linear\"\njoint = \"humerus_fixed\"\nsources = []\n");
    assert_names(&e, &["m.toml:6:", "'humerus_fixed'", "is a fixed joint"]);
    let e = error("[[constraint]]\nkind = \"mirror\"\njoint = \"camera_joint\"\nof = \"prot\"\n");
    assert_names(&e, &["m.toml:6:", "'camera_joint'", "not on the chain"]);
    assert_names(
        &error("[home]\ncamera_joint = 0.2\n"),
        &["m.toml:5:", "'camera_joint'", "not on the chain"],
    );
}

#[test]
fn file_level_errors() {
    assert_names(&error_raw(""), &["m.toml", "empty"]);
    assert_names(
        &error_raw("tip = \"hand\"\n"),
        &["m.toml", "missing key 'urdf'"],
    );
    assert_names(
        &error_raw("urdf = \"coupled.urdf\"\n"),
        &["m.toml", "missing key 'tip'"],
    );
    assert_names(
        &error_raw("tip = \"hand\"\nurdf = \"absent.urdf\"\n"),
        &["m.toml:2:", "absent.urdf", "not found"],
    );
    assert_names(
        &error_raw("urdf = \"coupled.urdf\"\ntip = = 3\n"),
        &["m.toml:2:"],
    );
    assert_names(&error_raw("urdf = 5\ntip = \"hand\"\n"), &["m.toml:1:"]);
    let e = error("[[constraint]]\njoint = \"elev\"\n");
    assert_names(&e, &["m.toml:4:", "missing key 'kind'"]);
    let e = error("[[constraint]]\nkind = \"mirror\"\njoint = \"prot_v\"\n");
    assert_names(&e, &["m.toml:4:", "missing key 'of'", "'prot_v'"]);
}

#[test]
fn missing_model_or_unknown_spec() {
    let e = load("no_such_model_name", &LoadOptions::default())
        .unwrap_err()
        .to_string();
    assert_names(&e, &["no_such_model_name", "not a shipped model"]);
    let e = load("missing/dir/model.toml", &LoadOptions::default())
        .unwrap_err()
        .to_string();
    assert_names(&e, &["missing/dir/model.toml", "not found"]);
}
