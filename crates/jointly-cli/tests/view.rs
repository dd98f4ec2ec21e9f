//! `jointly view`, and the viewers `compare`/`reproduce --out` write, without
//! a browser (the browser test is `view_browser.rs`).
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests may panic on broken fixtures

mod common;
mod support;

use std::path::Path;

use common::jointly;
use support::Scratch;

/// A fresh directory of this test, removed when dropped.
fn tmp(name: &str) -> Scratch {
    Scratch::dir(&format!("jointly-cli-view-{}-{name}", std::process::id()))
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Exit code 1, one `jointly: …` line on stderr, returned.
#[track_caller]
fn fails(args: &[&str]) -> String {
    let o = jointly(args);
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    assert_eq!(o.status.code(), Some(1), "{args:?}: {err}");
    assert_eq!(err.lines().count(), 1, "{args:?}: {err}");
    assert!(err.starts_with("jointly: "), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    err
}

#[test]
fn every_shipped_model_gets_a_page() {
    let dir = tmp("shipped");
    for name in jointly::urdf::shipped_names() {
        let out = dir.join(format!("{name}.html"));
        let o = jointly(&["view", name, "--out", s(&out)]);
        assert_eq!(
            o.status.code(),
            Some(0),
            "{name}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        let html = std::fs::read_to_string(&out).unwrap();
        assert!(html.starts_with("<!DOCTYPE html>"), "{name}");
        assert!(html.contains("id=\"jointly-data\"") && html.contains("id=\"jointly-three\""));
        // Self-contained: no URL to fetch anything from.
        for bad in [
            "src=\"http",
            "href=\"http",
            "import(\"http",
            "<link rel=\"stylesheet\"",
        ] {
            assert!(!html.contains(bad), "{name}: {bad}");
        }
        let chain_links = jointly::load(name, &Default::default())
            .unwrap()
            .model
            .chain()
            .links()
            .len();
        let stdout = String::from_utf8_lossy(&o.stdout);
        assert!(
            stdout.contains(&format!("{chain_links} links, 1 sample")),
            "{stdout}"
        );
    }
}

/// Acceptance: a run DIR that does not match the model gives a clear error
/// naming the first mismatching column, exit code 1, and no page.
#[test]
fn a_run_of_another_model_is_an_error_naming_the_column_and_writes_nothing() {
    let dir = tmp("mismatch");
    let run = dir.join("dobot-run");
    let o = jointly(&[
        "track",
        "dobot-magician",
        "--trajectory",
        "circle",
        "--points",
        "11",
        "--solver",
        "jik",
        "--out",
        s(&run),
    ]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let out = dir.join("page.html");
    let err = fails(&["view", "harmony", "--run", s(&run), "--out", s(&out)]);
    assert!(
        err.contains("jik.csv: column 2 'dobot_j1' is not a joint of model 'harmony-right'"),
        "{err}"
    );
    assert!(!out.exists(), "a page was written");
    // A directory that is no run, a missing one, an unwritable output.
    let err = fails(&["view", "harmony", "--run", s(&dir), "--out", s(&out)]);
    assert!(err.contains("no target.csv"), "{err}");
    let err = fails(&[
        "view",
        "harmony",
        "--run",
        s(&dir.join("nope")),
        "--out",
        s(&out),
    ]);
    assert!(err.contains("not a directory"), "{err}");
    assert!(!out.exists());
    let err = fails(&[
        "view",
        "dobot-magician",
        "--out",
        s(&dir.join("no/such/dir/x.html")),
    ]);
    assert!(err.contains("cannot write"), "{err}");
    // The matching model works on the same run.
    let o = jointly(&["view", "dobot-magician", "--run", s(&run), "--out", s(&out)]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(String::from_utf8_lossy(&o.stdout).contains("11 samples"));
}

#[test]
fn package_paths_and_usage() {
    let dir = tmp("usage");
    let out = dir.join("x.html");
    // A malformed --package-path is a usage error (2, issue #12 item 12).
    let o = jointly(&[
        "view",
        "harmony",
        "--package-path",
        "nodir",
        "--out",
        s(&out),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("expected NAME=DIR"));
    let err = fails(&[
        "view",
        "harmony",
        "--package-path",
        "p=/no/such/dir",
        "--out",
        s(&out),
    ]);
    assert!(err.contains("not a directory"), "{err}");
    let err = fails(&["view", "no-such-model", "--out", s(&out)]);
    assert!(err.contains("no-such-model"), "{err}");
    assert!(!out.exists());
    // No --out: a usage error (2).
    assert_eq!(jointly(&["view", "harmony"]).status.code(), Some(2));
    // A bare URDF whose meshes do not resolve: warnings, a page, exit 0.
    let ur5 = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/data/ur5.urdf");
    let o = jointly(&["view", s(&ur5), "--tip", "tool0", "--out", s(&out)]);
    assert_eq!(o.status.code(), Some(0));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.lines().all(|l| l.starts_with("warning: link '")),
        "{err}"
    );
    assert!(err.contains("drawn as a capsule"), "{err}");
    assert!(out.is_file());
}

fn check_index(out: &Path, runs: usize) {
    let index = std::fs::read_to_string(out.join("index.html")).unwrap();
    let viewers: Vec<&str> = index
        .split("href=\"")
        .skip(1)
        .filter_map(|x| x.split('"').next())
        .filter(|h| h.ends_with("/view.html"))
        .collect();
    assert_eq!(viewers.len(), runs, "{index}");
    for v in &viewers {
        let page = std::fs::read_to_string(out.join(v)).unwrap();
        assert!(page.contains("id=\"jointly-three\""), "{v}");
    }
    assert!(
        viewers.contains(&"circle-constant/frontal/view.html"),
        "{viewers:?}"
    );
    assert!(
        index.contains("circle-constant/frontal/path.svg"),
        "plots are linked"
    );
}

#[test]
fn compare_and_reproduce_write_an_index_of_viewers() {
    let dir = tmp("index");
    let out = dir.join("compare");
    let o = jointly(&[
        "compare",
        "dobot-magician",
        "--solvers",
        "priority",
        "--points",
        "11",
        "--out",
        s(&out),
    ]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    check_index(&out, 9);
    let out = dir.join("reproduce");
    // 11 points leave long steps that the QP may not finish in one solve
    // (exit 3): the index is what this test is about.
    let o = jointly(&[
        "reproduce",
        "harmony",
        "--points",
        "11",
        "--out",
        s(&out),
        "--allow-failures",
    ]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(String::from_utf8_lossy(&o.stdout).contains("index.html"));
    check_index(&out, 9);
}
