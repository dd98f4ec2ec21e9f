//! Runs the bad-input corpus `tests/bad_inputs/cases.toml` (repo root) through
//! the `jointly` binary: each case's exit code, exactly one stderr line
//! `jointly: …` naming the culprit (exit 1) or a clap usage error (exit 2),
//! never a panic, an abort (101, 134) or a signal, and no NaN, inf or null
//! in anything printed on stdout or written to `{out}` (each case gets its
//! own `{out}` directory).
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod support;

use std::path::PathBuf;
use std::process::Command;

use serde::Deserialize;
use support::Scratch;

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

/// Words that mean a non-finite number leaked into an output.
const NON_FINITE: &[&str] = &["NaN", "nan", "inf", "Infinity", "infinity", "null"];

/// The first non-finite word in `text`, if any.
fn non_finite_word(text: &str) -> Option<&str> {
    text.split(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
        .find(|w| NON_FINITE.contains(w))
}

/// Every text output file under `dir` (CSV, JSON, Markdown, SVG).
fn output_files(dir: &std::path::Path, found: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let p = e.path();
        if p.is_dir() {
            output_files(&p, found);
        } else if p
            .extension()
            .is_some_and(|x| ["csv", "json", "md", "txt"].iter().any(|t| x == *t))
        {
            found.push(p);
        }
    }
}

fn run(case: &Case, out: &std::path::Path) -> Result<(), String> {
    let out = &out.join(&case.name);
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
    match o.status.code() {
        None => return fail("killed by a signal (a stack overflow aborts with SIGABRT)"),
        Some(c @ (101 | 134)) => return fail(&format!("exit {c}: a panic or an abort")),
        _ => {}
    }
    if let Some(w) = non_finite_word(&stdout) {
        return fail(&format!("stdout contains `{w}`"));
    }
    let mut files = Vec::new();
    output_files(out, &mut files);
    for f in files {
        let text = std::fs::read_to_string(&f).unwrap_or_default();
        if let Some(w) = non_finite_word(&text) {
            return fail(&format!("{} contains `{w}`", f.display()));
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
    let out = Scratch::new(&format!("jointly-bad-inputs-{}", std::process::id()));
    let failures: Vec<String> = manifest
        .case
        .iter()
        .filter_map(|c| run(c, &out).err())
        .collect();
    assert!(
        failures.is_empty(),
        "{} of {} cases failed:\n{}",
        failures.len(),
        manifest.case.len(),
        failures.join("\n")
    );
}

#[test]
fn the_non_finite_check_finds_what_json_and_csv_print() {
    assert_eq!(non_finite_word(r#"{"position":[null,0.0]}"#), Some("null"));
    assert_eq!(non_finite_word("t,x\n0,NaN\n"), Some("NaN"));
    assert_eq!(non_finite_word("0,-inf,1"), Some("inf"));
    assert_eq!(non_finite_word("x = infinity"), Some("infinity"));
    assert_eq!(
        non_finite_word("limits unlimited, info: 1e308 nullable inference"),
        None
    );
}
