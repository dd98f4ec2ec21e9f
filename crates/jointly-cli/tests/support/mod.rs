//! Helpers of the CLI tests of issues #10 and #12: run the binary, read its
//! JSON and its files, make scratch directories that remove themselves.
#![allow(dead_code, clippy::expect_used, clippy::unwrap_used)] // each test binary uses a subset

#[path = "../../../../tests/support/scratch.rs"]
mod scratch;
pub mod urdf_product;
pub use scratch::Scratch;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use serde_json::Value;

/// What a run of `jointly` gave.
pub struct Run {
    /// The exit code (`None`: killed by a signal).
    pub code: Option<i32>,
    /// stdout as text.
    pub stdout: String,
    /// stderr as text.
    pub stderr: String,
}

impl Run {
    /// stdout parsed as JSON.
    pub fn json(&self) -> Value {
        serde_json::from_str(&self.stdout)
            .unwrap_or_else(|e| panic!("stdout is not JSON ({e}): {}", self.stdout))
    }
}

fn finish(o: Output) -> Run {
    Run {
        code: o.status.code(),
        stdout: String::from_utf8_lossy(&o.stdout).into_owned(),
        stderr: String::from_utf8_lossy(&o.stderr).into_owned(),
    }
}

/// Runs `jointly args…`.
pub fn run(args: &[&str]) -> Run {
    finish(
        Command::new(env!("CARGO_BIN_EXE_jointly"))
            .args(args)
            .env_remove("RUST_BACKTRACE")
            .output()
            .expect("run jointly"),
    )
}

/// Runs `bash -c 'jointly <args> <redirect>'` (for closed or full streams).
pub fn run_sh(args: &str, redirect: &str) -> Run {
    let script = format!("\"$JOINTLY\" {args} {redirect}");
    finish(
        Command::new("bash")
            .arg("-c")
            .arg(script)
            .env("JOINTLY", env!("CARGO_BIN_EXE_jointly"))
            .env_remove("RUST_BACKTRACE")
            .output()
            .expect("run sh"),
    )
}

/// Runs and expects `code`, showing stderr otherwise.
pub fn expect(args: &[&str], code: i32) -> Run {
    let r = run(args);
    assert_eq!(
        r.code,
        Some(code),
        "{args:?}\nstdout: {}\nstderr: {}",
        r.stdout,
        r.stderr
    );
    r
}

/// A fresh scratch directory for `tag` under the system temp dir, removed
/// when the returned value is dropped.
pub fn scratch(tag: &str) -> Scratch {
    Scratch::dir(&format!("jointly-cli-{tag}-{}", std::process::id()))
}

/// The repository root.
pub fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// A file of the repository as a string path.
pub fn repo_file(rel: &str) -> String {
    repo().join(rel).to_string_lossy().into_owned()
}

/// A path as `&str`-able text.
pub fn text(p: &Path) -> String {
    p.to_string_lossy().into_owned()
}

/// A JSON array of numbers.
pub fn floats(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap_or_else(|| panic!("not an array: {v}"))
        .iter()
        .map(|x| x.as_f64().expect("number"))
        .collect()
}

/// A CSV file written by jointly: header fields and rows of fields (no
/// quoted commas in these tests).
pub fn read_csv(p: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let t = std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    let mut lines = t.lines();
    let header = lines
        .next()
        .unwrap()
        .split(',')
        .map(str::to_string)
        .collect();
    let rows = lines
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect();
    (header, rows)
}

/// Every `null` in a JSON value, by key path (jointly writes none).
pub fn nulls(v: &Value, at: &str, out: &mut Vec<String>) {
    match v {
        Value::Null => out.push(at.to_string()),
        Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                nulls(x, &format!("{at}[{i}]"), out);
            }
        }
        Value::Object(o) => {
            for (k, x) in o {
                nulls(x, &format!("{at}.{k}"), out);
            }
        }
        _ => {}
    }
}

/// The first word of `text` that is a non-finite number (`NaN`, `inf`,
/// `infinity`, `null`), ignoring text inside quotes on a line (`'…'`,
/// `` `…` ``, `"…"`): error messages quote the user's own bad input.
pub fn non_finite_word(text: &str) -> Option<String> {
    let mut unquoted = String::with_capacity(text.len());
    let mut quote: Option<char> = None;
    for c in text.chars() {
        if c == '\n' {
            quote = None;
            unquoted.push(c);
            continue;
        }
        match quote {
            Some(q) if c == q => quote = None,
            Some(_) => {}
            None if c == '\'' || c == '`' || c == '"' => quote = Some(c),
            None => unquoted.push(c),
        }
    }
    unquoted
        .split(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
        .find(|w| {
            let l = w.to_ascii_lowercase();
            l == "nan" || l == "inf" || l == "infinity" || l == "null"
        })
        .map(str::to_string)
}
