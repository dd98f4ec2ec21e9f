//! Running the `jointly` binary from the CLI tests.
#![allow(dead_code, clippy::expect_used)] // each test binary uses a subset

use std::process::{Command, Output};

use serde_json::Value;

/// Runs `jointly args…` and returns its output.
pub fn jointly(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_jointly"))
        .args(args)
        .output()
        .expect("run jointly")
}

/// Runs `jointly args…`, expects exit 0 and returns stdout parsed as JSON.
pub fn ok_json(args: &[&str]) -> Value {
    let o = jointly(args);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(0), "{args:?}: {err}");
    serde_json::from_slice(&o.stdout).expect("valid JSON")
}

/// A JSON array of numbers.
pub fn floats(v: &Value) -> Vec<f64> {
    v.as_array()
        .expect("array")
        .iter()
        .map(|x| x.as_f64().expect("number"))
        .collect()
}
