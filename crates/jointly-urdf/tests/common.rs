//! Shared helpers for the jointly-urdf tests.
#![allow(dead_code, clippy::unwrap_used, clippy::expect_used)]

use std::path::PathBuf;

use jointly_urdf::{LoadError, LoadOptions, Loaded, load};

#[path = "../../../tests/support/scratch.rs"]
mod scratch;
#[allow(unused_imports)] // not every test binary makes scratch paths
pub use scratch::Scratch;

/// Path of a fixture file.
pub fn fixture(name: &str) -> String {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures")
        .join(name)
        .to_string_lossy()
        .into_owned()
}

/// The fixtures directory.
pub fn fixtures_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures")
}

/// Loads a fixture with a tip (and optional base).
pub fn load_tip(name: &str, base: Option<&str>, tip: &str) -> Result<Loaded, LoadError> {
    let options = LoadOptions {
        base: base.map(str::to_string),
        tip: Some(tip.to_string()),
        ..Default::default()
    };
    load(&fixture(name), &options)
}

/// Asserts that a message is one line and contains every needle.
pub fn assert_names(msg: &str, needles: &[&str]) {
    assert!(!msg.contains('\n'), "not one line: {msg}");
    for n in needles {
        assert!(msg.contains(n), "message {msg:?} does not name {n:?}");
    }
}
