//! Size and nesting limits on every file jointly reads, and the one bounded
//! file reader that enforces the size limit.
//!
//! The limits keep hostile or broken inputs from exhausting memory or the
//! stack: a 140 KB URDF nested 20 000 elements deep used to abort the process
//! with a stack overflow. Real robot descriptions are far inside them (the
//! largest public URDF in `tests/data` is under 1 MB and nests 6 levels; a
//! generated 100 000-joint chain is 22 MB).

use std::io::Read;
use std::path::Path;

use crate::error::{LoadError, LoadErrorKind};

/// The largest URDF, model TOML or CSV file jointly reads: 64 MiB. About
/// 300 000 joints of ordinary URDF, which the loader handles in about a
/// second; anything bigger is almost surely not a robot description.
pub const MAX_FILE_BYTES: u64 = 64 * 1024 * 1024;

/// The deepest element nesting a URDF may have: 64 levels. URDF itself needs
/// 5 (`robot/link/visual/geometry/mesh`); vendor blocks such as `<gazebo>`
/// add a few. Checked while streaming, before anything is built.
pub const MAX_XML_DEPTH: usize = 64;

/// The deepest nesting of arrays and inline tables a model TOML may have:
/// 32 levels (the model file needs 3). Checked on the raw text before the
/// TOML parser runs (which has its own recursion limit, reported as a bare
/// parse error at about 80 levels): the error then names the limit.
pub const MAX_TOML_DEPTH: usize = 32;

/// Reads a UTF-8 text file of at most [`MAX_FILE_BYTES`]; `label` names it
/// in errors. Never reads more than the limit plus one byte, whatever the
/// file system reports.
pub(crate) fn read_text(path: &Path, label: &str) -> Result<String, LoadError> {
    let io =
        |e: std::io::Error| LoadError::new(label, LoadErrorKind::Io(e.to_string())).caused_by(e);
    let file = std::fs::File::open(path).map_err(io)?;
    if let Ok(meta) = file.metadata()
        && meta.len() > MAX_FILE_BYTES
    {
        return Err(too_large(label, meta.len()));
    }
    let mut bytes = Vec::new();
    file.take(MAX_FILE_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(io)?;
    if bytes.len() as u64 > MAX_FILE_BYTES {
        return Err(too_large(label, bytes.len() as u64));
    }
    String::from_utf8(bytes).map_err(|e| {
        let at = e.utf8_error().valid_up_to();
        let line = e.as_bytes()[..at].iter().filter(|&&b| b == b'\n').count() + 1;
        LoadError::at(
            label,
            Some(line),
            LoadErrorKind::Io(format!(
                "the file is not UTF-8 text (invalid byte at offset {at})"
            )),
        )
        .caused_by(e.utf8_error())
    })
}

/// The error for a text over [`MAX_FILE_BYTES`].
pub(crate) fn too_large(label: &str, bytes: u64) -> LoadError {
    LoadError::new(
        label,
        LoadErrorKind::TooLarge {
            bytes,
            limit: MAX_FILE_BYTES,
        },
    )
}

/// Checks the size of a text given directly (not read from a file).
pub(crate) fn check_text_size(text: &str, label: &str) -> Result<(), LoadError> {
    if text.len() as u64 > MAX_FILE_BYTES {
        return Err(too_large(label, text.len() as u64));
    }
    Ok(())
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use std::error::Error as _;

    use super::*;

    #[test]
    fn a_read_error_keeps_the_io_error_as_its_source() {
        // Opening a directory succeeds on Unix; reading it fails (EISDIR).
        let dir = std::env::temp_dir();
        let e = read_text(&dir, "some-dir").unwrap_err();
        assert!(
            e.to_string().starts_with("some-dir: cannot read the file"),
            "{e}"
        );
        let io = e.source().and_then(|s| s.downcast_ref::<std::io::Error>());
        assert!(io.is_some(), "{:?}", e.source());
    }
}
