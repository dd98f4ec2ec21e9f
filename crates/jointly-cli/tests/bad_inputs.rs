//! Runs the bad-input corpus `tests/bad_inputs/cases.toml` (repo root) through
//! the `jointly` binary: each case's exit code, exactly one stderr line
//! `jointly: …` naming the culprit (exit 1) or a clap usage error (exit 2),
//! and never a panic.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::PathBuf;
use std::process::Command;

use serde::Deserialize;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Manifest {
    case: Vec<Case>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Case {
    name: String,
    args: Vec<String>,
    exit: i32,
    stderr: String,
}

fn corpus_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../tests/bad_inputs")
}

fn run(case: &Case, out: &std::path::Path) -> Result<(), String> {
    let dir = corpus_dir();
    let dir = dir.to_string_lossy();
    let args: Vec<String> = case
        .args
        .iter()
        .map(|a| {
            a.replace("{dir}", &dir)
                .replace("{out}", &out.to_string_lossy())
        })
        .collect();
    let o = Command::new(env!("CARGO_BIN_EXE_jointly"))
        .args(&args)
        .env_remove("RUST_BACKTRACE")
        .output()
        .map_err(|e| format!("cannot run jointly: {e}"))?;
    let stderr = String::from_utf8_lossy(&o.stderr);
    let stdout = String::from_utf8_lossy(&o.stdout);
    let fail = |why: &str| {
        Err(format!(
            "{}: {why}\n  args {args:?}\n  stderr {stderr:?}",
            case.name
        ))
    };
    for text in [&stderr, &stdout] {
        if text.contains("panicked") || text.contains("RUST_BACKTRACE") {
            return fail("panicked");
        }
    }
    if o.status.code() != Some(case.exit) {
        return fail(&format!(
            "exit {:?}, expected {}",
            o.status.code(),
            case.exit
        ));
    }
    match case.exit {
        1 => {
            let lines: Vec<&str> = stderr.trim_end().lines().collect();
            if lines.len() != 1 || !lines[0].starts_with("jointly: ") {
                return fail("stderr is not exactly one line `jointly: ...`");
            }
        }
        2 if !stderr.starts_with("error: ") => return fail("not a clap usage error"),
        _ => {}
    }
    if !stderr.contains(&case.stderr) {
        return fail(&format!("stderr does not contain {:?}", case.stderr));
    }
    Ok(())
}

#[test]
fn every_bad_input_fails_cleanly_and_names_the_culprit() {
    let text = std::fs::read_to_string(corpus_dir().join("cases.toml")).expect("cases.toml");
    let manifest: Manifest = toml::from_str(&text).expect("valid cases.toml");
    assert!(manifest.case.len() >= 40, "{} cases", manifest.case.len());
    let mut names = std::collections::HashSet::new();
    for c in &manifest.case {
        assert!(names.insert(&c.name), "duplicate case name {}", c.name);
        assert!(
            c.exit == 0 || !c.stderr.is_empty(),
            "{}: empty fragment",
            c.name
        );
    }
    let out = std::env::temp_dir().join(format!("jointly-bad-inputs-{}", std::process::id()));
    let failures: Vec<String> = manifest
        .case
        .iter()
        .filter_map(|c| run(c, &out).err())
        .collect();
    std::fs::remove_dir_all(&out).ok();
    assert!(
        failures.is_empty(),
        "{} of {} cases failed:\n{}",
        failures.len(),
        manifest.case.len(),
        failures.join("\n")
    );
}
