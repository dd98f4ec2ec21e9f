//! The one scratch-path guard of the workspace's tests, included by each test
//! crate with `#[path = ".../tests/support/scratch.rs"] mod scratch;` (test
//! crates cannot share a module otherwise). A [`Scratch`] is a path under the
//! system temp dir that is removed, with all it holds, when the value is
//! dropped: at the end of the test, also when it panics, so repeated runs
//! leave nothing behind (`.ci/run` fails on leftovers). Names should carry the
//! process id (test binaries may run at once) and differ between the tests of
//! one binary (they run in parallel threads).
#![allow(dead_code, clippy::expect_used)] // each includer uses a subset

use std::path::{Path, PathBuf};

/// A path removed when dropped (see the module docs). Derefs to the path.
#[derive(Debug)]
pub struct Scratch(PathBuf);

impl Scratch {
    /// `name` under the temp dir, with what an earlier run left there
    /// removed; not created (a command's `--out` creates it).
    pub fn new(name: &str) -> Scratch {
        let s = Scratch(std::env::temp_dir().join(name));
        s.remove();
        s
    }

    /// `name` under the temp dir as a fresh, empty directory.
    pub fn dir(name: &str) -> Scratch {
        let s = Scratch::new(name);
        std::fs::create_dir_all(&s.0).expect("create a scratch directory");
        s
    }

    /// Takes charge of `path` as it is (nothing removed now): it is removed
    /// when the value is dropped.
    pub fn adopt(path: PathBuf) -> Scratch {
        Scratch(path)
    }

    /// Removes the path (a directory with its contents, or a file; never
    /// what a symlink points to), ignoring errors: it may not exist.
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
