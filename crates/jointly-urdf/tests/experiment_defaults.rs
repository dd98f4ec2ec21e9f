//! The optional `[experiment]` table of a model file: `size` (m), the
//! default circle diameter / square side of `jointly track` and `compare`.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use common::Scratch;
use jointly_urdf::{LoadOptions, load, load_model_str};

const URDF: &str = r#"<robot name="arm"><link name="a"/><link name="b"/><link name="tip"/>
  <joint name="j1" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="t" type="fixed"><parent link="b"/><child link="tip"/><origin xyz="0.3 0 0"/></joint>
</robot>"#;

#[test]
fn size_is_read_checked_and_optional() {
    let dir = Scratch::dir(&format!("jointly-experiment-{}", std::process::id()));
    std::fs::write(dir.join("arm.urdf"), URDF).unwrap();
    let with_urdf = |toml: &str| load_model_str(toml, "m.toml", &dir, &LoadOptions::default());
    let base = "urdf = \"arm.urdf\"\ntip = \"tip\"\n";
    assert_eq!(with_urdf(base).unwrap().experiment.size, None);
    let l = with_urdf(&format!("{base}[experiment]\nsize = 0.05\n")).unwrap();
    assert_eq!(l.experiment.size, Some(0.05));
    for (bad, fragment) in [
        (
            "size = 0.0",
            "m.toml:4: [experiment] size must be a length in metres within (0, 100], got 0",
        ),
        ("size = -1.0", "got -1"),
        ("size = 1e308", "got 1e308"),
        ("size = nan", "got NaN"),
        ("shape = \"circle\"", "unknown key 'shape'"),
    ] {
        let e = with_urdf(&format!("{base}[experiment]\n{bad}\n"))
            .unwrap_err()
            .to_string();
        assert!(e.contains(fragment), "{bad}: {e}");
    }
}

#[test]
fn shipped_models_choose_sizes_that_fit_them() {
    for (name, size) in [
        ("iiwa14", Some(0.10)),
        ("dobot-magician", Some(0.03)),
        ("human-arm", Some(0.06)),
        ("panda", Some(0.15)),
        ("harmony", None),
        ("robotiq-2f85", None),
    ] {
        assert_eq!(
            load(name, &LoadOptions::default()).unwrap().experiment.size,
            size,
            "{name}"
        );
    }
}
