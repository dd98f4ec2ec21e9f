//! Writing result files safely inside one output directory.
//!
//! * Every file and sub-directory name is one path component checked here:
//!   names derived from model data (joint, constraint and solver names) go
//!   through [`slug`] first, so `../../etc/passwd` becomes `etc_passwd` and
//!   nothing is ever written outside the directory.
//! * A sub-directory that exists must be a real directory, not a symlink
//!   (a planted `OUT/circle-constant -> /etc` is refused).
//! * Each file is written to a fresh temporary file in its directory
//!   (created with `create_new`, which never follows a symlink) and renamed
//!   over the destination: a symlink at the destination is replaced, never
//!   followed, and a failure leaves no partial file (the temporary file is
//!   removed).

use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use thiserror::Error;

/// Longest slug returned by [`slug`] (bytes).
pub const MAX_SLUG: usize = 64;

/// An output file or directory that could not be written.
#[derive(Debug, Error)]
#[error("{path}: {message}")]
pub struct FileError {
    /// The file or directory.
    pub path: String,
    /// What went wrong.
    pub message: String,
}

fn err(path: &Path, message: impl std::fmt::Display) -> FileError {
    FileError {
        path: path.display().to_string(),
        message: message.to_string(),
    }
}

/// The time of `dir`'s file system now, as it stamps files (its clock
/// ticks coarser than [`std::time::SystemTime::now`], so a file written
/// right after `now()` can carry an earlier time): the modification time
/// of a marker file created and removed in `dir`. `None` when `dir` cannot
/// be written.
pub fn file_clock(dir: &Path) -> Option<std::time::SystemTime> {
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let marker = dir.join(format!(
        ".jointly-clock-{}-{}",
        std::process::id(),
        COUNTER.fetch_add(1, Ordering::Relaxed)
    ));
    let t = fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(&marker)
        .and_then(|f| f.metadata())
        .and_then(|m| m.modified())
        .ok();
    let _ = fs::remove_file(&marker);
    t
}

/// The regular files directly in `dir` last modified before `since`
/// (sorted names): after a run that wrote its results into `dir` from
/// `since` on (taken with [`file_clock`]), the files an earlier run left
/// there (another solver's CSV, a plot of an earlier trajectory), which no
/// longer match the results. Empty when `dir` cannot be read. Files
/// written within the same tick of the file system's clock as `since` (a
/// few ms) count as new.
///
/// # Examples
/// ```
/// use jointly_eval::files::{OutDir, file_clock, stale};
/// let dir = std::env::temp_dir().join(format!("jointly-stale-doc-{}", std::process::id()));
/// let out = OutDir::create(&dir)?;
/// out.write("old.csv", b"1")?;
/// std::thread::sleep(std::time::Duration::from_millis(50));
/// let since = file_clock(&dir).unwrap();
/// out.write("new.csv", b"2")?;
/// assert_eq!(stale(&dir, since), vec!["old.csv".to_string()]);
/// # std::fs::remove_dir_all(&dir).ok();
/// # Ok::<(), jointly_eval::files::FileError>(())
/// ```
pub fn stale(dir: &Path, since: std::time::SystemTime) -> Vec<String> {
    let Ok(entries) = fs::read_dir(dir) else {
        return Vec::new();
    };
    let mut out: Vec<String> = entries
        .filter_map(Result::ok)
        .filter(|e| {
            e.file_type().is_ok_and(|t| t.is_file())
                && e.metadata()
                    .and_then(|m| m.modified())
                    .is_ok_and(|t| t < since)
        })
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    out.sort();
    out
}

/// A safe file-name component from any text: ASCII letters, digits, `-`,
/// `_` and `.` are kept, every other run of characters becomes one `_`;
/// leading dots and underscores are dropped (no hidden files, no `..`), the
/// result is cut to [`MAX_SLUG`] bytes, and an empty result is `x`.
/// Different names can give the same slug: callers that derive several
/// files from names add an index (`error-2-<slug>`).
///
/// # Examples
/// ```
/// use jointly_eval::files::slug;
/// assert_eq!(slug("right_scapular_elevation"), "right_scapular_elevation");
/// assert_eq!(slug("../../../../ESCAPED"), "ESCAPED");
/// assert_eq!(slug("a b/c"), "a_b_c");
/// assert_eq!(slug(".."), "x");
/// ```
pub fn slug(name: &str) -> String {
    let mut out = String::with_capacity(name.len().min(MAX_SLUG));
    let mut gap = false;
    for c in name.chars() {
        if c.is_ascii_alphanumeric() || c == '-' || c == '_' || c == '.' {
            if gap && !out.is_empty() {
                out.push('_');
            }
            gap = false;
            out.push(c);
        } else {
            gap = true;
        }
        if out.len() >= MAX_SLUG {
            break;
        }
    }
    let trimmed = out.trim_start_matches(['.', '_']);
    let mut s: String = trimmed.chars().take(MAX_SLUG).collect();
    while s.ends_with('.') {
        s.pop();
    }
    if s.is_empty() { "x".into() } else { s }
}

/// True for a name that is one plain path component: not empty, not `.` or
/// `..`, no separator, no NUL.
fn is_component(name: &str) -> bool {
    !name.is_empty()
        && name != "."
        && name != ".."
        && !name.contains(['/', '\\', '\0'])
        && Path::new(name).components().count() == 1
}

/// An output directory; files and sub-directories are created only inside
/// it (see the [module docs](self)).
#[derive(Debug, Clone)]
pub struct OutDir {
    path: PathBuf,
}

/// Distinguishes temporary files of one process.
static TEMP: AtomicU64 = AtomicU64::new(0);

impl OutDir {
    /// Creates (with its parents) or opens the output directory `path`.
    /// `path` itself may be a symlink to a directory (the user chose it).
    ///
    /// # Errors
    /// An empty path, a path that exists and is not a directory, or a
    /// directory that cannot be created.
    pub fn create(path: &Path) -> Result<Self, FileError> {
        if path.as_os_str().is_empty() {
            return Err(err(path, "the output directory name is empty"));
        }
        match fs::metadata(path) {
            Ok(m) if m.is_dir() => {}
            Ok(_) => return Err(err(path, "exists and is not a directory")),
            Err(_) => fs::create_dir_all(path).map_err(|e| err(path, e))?,
        }
        Ok(Self {
            path: path.to_path_buf(),
        })
    }

    /// The directory's path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The sub-directory `name` (one path component), created if missing.
    ///
    /// # Errors
    /// A name that is not one plain component, an existing entry that is a
    /// symlink or not a directory, or a directory that cannot be created.
    pub fn subdir(&self, name: &str) -> Result<OutDir, FileError> {
        let path = self.path.join(name);
        if !is_component(name) {
            return Err(err(&path, "not a plain directory name"));
        }
        match fs::symlink_metadata(&path) {
            Ok(m) if m.file_type().is_symlink() => {
                return Err(err(
                    &path,
                    "is a symbolic link: refusing to write through it",
                ));
            }
            Ok(m) if m.is_dir() => {}
            Ok(_) => return Err(err(&path, "exists and is not a directory")),
            Err(_) => match fs::create_dir(&path) {
                Ok(()) => {}
                // Created meanwhile by someone else: check it again.
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                    let m = fs::symlink_metadata(&path).map_err(|e| err(&path, e))?;
                    if !m.is_dir() || m.file_type().is_symlink() {
                        return Err(err(&path, "exists and is not a directory"));
                    }
                }
                Err(e) => return Err(err(&path, e)),
            },
        }
        Ok(OutDir { path })
    }

    /// Writes `bytes` to the file `name` (one path component) atomically.
    ///
    /// # Errors
    /// A bad name, or the temporary file cannot be written or renamed (a
    /// directory in the way, a full disk); no partial file is left.
    pub fn write(&self, name: &str, bytes: &[u8]) -> Result<(), FileError> {
        self.write_with(name, |tmp| {
            let mut f = fs::OpenOptions::new()
                .write(true)
                .open(tmp)
                .map_err(|e| e.to_string())?;
            f.write_all(bytes)
                .and_then(|()| f.flush())
                .map_err(|e| e.to_string())
        })
    }

    /// Lets `fill` write the file `name` (one path component) through a
    /// temporary path in the same directory, with the same extension (for
    /// writers that pick the format by it), then renames it over `name`.
    /// The temporary file exists (empty) when `fill` is called.
    ///
    /// # Errors
    /// As [`OutDir::write`], or `fill`'s error; no partial file is left.
    pub fn write_with(
        &self,
        name: &str,
        fill: impl FnOnce(&Path) -> Result<(), String>,
    ) -> Result<(), FileError> {
        let dest = self.path.join(name);
        if !is_component(name) {
            return Err(err(&dest, "not a plain file name"));
        }
        if fs::symlink_metadata(&dest).is_ok_and(|m| m.is_dir()) {
            return Err(err(&dest, "is a directory"));
        }
        let ext = Path::new(name)
            .extension()
            .map(|e| format!(".{}", e.to_string_lossy()))
            .unwrap_or_default();
        let tmp = loop {
            let k = TEMP.fetch_add(1, Ordering::Relaxed);
            let tmp = self
                .path
                .join(format!(".jointly-tmp-{}-{k}{ext}", std::process::id()));
            match fs::OpenOptions::new()
                .write(true)
                .create_new(true)
                .open(&tmp)
            {
                Ok(_) => break tmp,
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => continue,
                Err(e) => return Err(err(&dest, e)),
            }
        };
        let result = fill(&tmp).and_then(|()| fs::rename(&tmp, &dest).map_err(|e| e.to_string()));
        result.map_err(|m| {
            let _ = fs::remove_file(&tmp);
            err(&dest, m)
        })
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
pub(crate) mod tests {
    use super::*;
    use crate::test_scratch::Scratch;

    fn scratch(tag: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("jointly-files-{tag}-{}", std::process::id()));
        let _ = fs::remove_dir_all(&d);
        d
    }

    #[test]
    fn slugs_are_single_safe_components() {
        for name in [
            "../../../../../../ESCAPED",
            "/etc/passwd",
            "..",
            ".",
            "",
            "a\0b",
            "C:\\x",
            "日本語",
            "-leading-dash",
            &"x".repeat(300),
        ] {
            let s = slug(name);
            assert!(is_component(&s), "{name:?} -> {s:?}");
            assert!(!s.starts_with('.'), "{s}");
            assert!(s.len() <= MAX_SLUG, "{s}");
        }
        assert_eq!(slug("/etc/passwd"), "etc_passwd");
        assert_eq!(slug("日本語"), "x");
    }

    #[test]
    fn writes_replace_a_symlink_instead_of_following_it() {
        let d = scratch("symlink");
        let _cleanup = Scratch::adopt(d.clone());
        let out = OutDir::create(&d).unwrap();
        let victim = d.join("victim.txt");
        fs::write(&victim, "keep").unwrap();
        #[cfg(unix)]
        {
            std::os::unix::fs::symlink(&victim, d.join("a.csv")).unwrap();
            out.write("a.csv", b"new").unwrap();
            assert_eq!(fs::read_to_string(&victim).unwrap(), "keep");
            let m = fs::symlink_metadata(d.join("a.csv")).unwrap();
            assert!(m.is_file() && !m.file_type().is_symlink());
            std::os::unix::fs::symlink(std::env::temp_dir(), d.join("sub")).unwrap();
            let e = out.subdir("sub").unwrap_err();
            assert!(e.to_string().contains("symbolic link"), "{e}");
        }
        assert!(out.write("../x", b"").is_err());
        assert!(out.subdir("..").is_err());
    }

    #[test]
    fn a_failed_write_leaves_no_file() {
        let d = scratch("fail");
        let _cleanup = Scratch::adopt(d.clone());
        let out = OutDir::create(&d).unwrap();
        fs::create_dir(d.join("taken.csv")).unwrap();
        assert!(out.write("taken.csv", b"x").is_err());
        let e = out
            .write_with("b.png", |_| Err("drawing failed".into()))
            .unwrap_err();
        assert!(e.to_string().contains("drawing failed"), "{e}");
        let names: Vec<String> = fs::read_dir(&d)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        assert_eq!(names, vec!["taken.csv".to_string()], "{names:?}");
        assert!(OutDir::create(Path::new("")).is_err());
    }
}
