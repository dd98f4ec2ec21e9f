//! Every shipped model loads from its embedded files, whatever the current
//! directory.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use jointly_urdf::{LoadOptions, load, shipped_names};

#[test]
fn every_shipped_model_loads() {
    for name in shipped_names() {
        let l = load(name, &LoadOptions::default()).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert!(l.source.contains(name));
        assert!(l.model.dof() > 0, "{name}");
    }
}

#[test]
fn robotiq_contradiction_is_flagged_when_shipped() {
    if shipped_names().contains(&"robotiq-2f85") {
        let l = load("robotiq-2f85", &LoadOptions::default()).unwrap();
        assert!(
            l.warnings
                .iter()
                .any(|w| w.to_string().contains("inner_finger")),
            "{:?}",
            l.warnings
        );
    }
}
