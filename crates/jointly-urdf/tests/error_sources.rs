//! Issue #13: load errors keep their underlying error as a real `source()`
//! chain (I/O and TOML errors), and stay one line naming the file.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use std::error::Error as _;

use common::Scratch;
use jointly_urdf::{LoadOptions, load};

/// A fresh directory of the test `tag`, removed when dropped.
fn scratch(tag: &str) -> Scratch {
    Scratch::dir(&format!(
        "jointly-error-sources-{}-{tag}",
        std::process::id()
    ))
}

#[test]
fn a_toml_syntax_error_keeps_the_parser_error_as_its_source() {
    let dir = scratch("toml");
    let f = dir.join("bad.toml");
    std::fs::write(&f, "urdf = \"a.urdf\"\ntip = [\n").unwrap();
    let e = load(f.to_str().unwrap(), &LoadOptions::default()).unwrap_err();
    let text = e.to_string();
    assert!(text.starts_with(f.to_str().unwrap()), "{text}");
    let source = e.source().expect("a source");
    // The parser's own message, not ours.
    assert!(!source.to_string().is_empty());
    assert_ne!(source.to_string(), text);
}

#[test]
fn a_non_utf8_file_keeps_the_utf8_error_as_its_source() {
    let dir = scratch("utf8");
    let f = dir.join("m.toml");
    std::fs::write(&f, b"urdf = \"\xff\"\n").unwrap();
    let e = load(f.to_str().unwrap(), &LoadOptions::default()).unwrap_err();
    assert!(e.to_string().contains("not UTF-8"), "{e}");
    assert!(
        e.source()
            .and_then(|s| s.downcast_ref::<std::str::Utf8Error>())
            .is_some()
    );
}
