//! Shared helpers for the jointly-urdf tests.
#![allow(dead_code, clippy::unwrap_used, clippy::expect_used)]

use std::path::{Path, PathBuf};

use jointly_urdf::{LoadError, LoadOptions, Loaded, load};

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

/// A path under the system temp dir that is removed (with all it holds)
/// when the value is dropped: at the end of the test, also when it panics,
/// so repeated runs leave nothing behind. Derefs to the path. Names carry
/// the process id and differ between the tests of one binary (they run in
/// parallel threads).
pub struct Scratch(PathBuf);

impl Scratch {
    /// `name` under the temp dir, with what an earlier run left there
    /// removed; not created.
    pub fn new(name: &str) -> Scratch {
        let s = Scratch(std::env::temp_dir().join(name));
        s.remove();
        s
    }

    /// `name` under the temp dir as a fresh, empty directory.
    pub fn dir(name: &str) -> Scratch {
        let s = Scratch::new(name);
        std::fs::create_dir_all(&s.0).unwrap();
        s
    }

    /// Removes the path (a directory with its contents, or a file),
    /// ignoring errors: it may not exist.
    fn remove(&self) {
        match std::fs::symlink_metadata(&self.0) {
            Ok(m) if m.is_dir() => {
                let _ = std::fs::remove_dir_all(&self.0);
            }
            Ok(_) => {
                let _ = std::fs::remove_file(&self.0);
            }
            Err(_) => {}
        }
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        self.remove();
    }
}

impl std::ops::Deref for Scratch {
    type Target = Path;
    fn deref(&self) -> &Path {
        &self.0
    }
}

impl AsRef<Path> for Scratch {
    fn as_ref(&self) -> &Path {
        &self.0
    }
}
