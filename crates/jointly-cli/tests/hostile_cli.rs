//! Issue #12 "Hostile input, round 2": the CLI and output items, one named
//! regression test each (item numbers of the issue in the test names'
//! comments).
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod support;

use std::path::{Path, PathBuf};

use support::{expect, non_finite_word, nulls, repo_file, run, run_sh, scratch, text};

const ESCAPE_URDF: &str = "tests/bad_inputs/urdf/escaped_joint_name.urdf";

/// Every file below `dir`.
fn files_below(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut todo = vec![dir.to_path_buf()];
    while let Some(d) = todo.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            let m = std::fs::symlink_metadata(&p).unwrap();
            if m.is_dir() {
                todo.push(p);
            } else {
                out.push(p);
            }
        }
    }
    out
}

/// Item 1: a URDF joint named `../../../../../../ESCAPED` (a mimic, so also
/// a constraint with a plot of its own) writes only inside `--out`, under a
/// safe slug with an index.
#[test]
fn joint_named_like_a_path_never_writes_outside_out() {
    let root = scratch("escape");
    let out = root.join("a/b/c/d/e/f/out");
    let urdf = repo_file(ESCAPE_URDF);
    let before: Vec<String> = std::fs::read_dir(std::env::temp_dir())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains("ESCAPED"))
        .collect();
    for cmd in [
        vec![
            "compare", &urdf, "--tip", "tip", "--size", "0.05", "--solver", "all",
        ],
        vec![
            "track",
            &urdf,
            "--tip",
            "tip",
            "--trajectory",
            "circle",
            "--plane",
            "horizontal",
            "--size",
            "0.05",
        ],
    ] {
        let mut args = cmd.clone();
        let o = text(&out);
        args.extend(["--out", &o]);
        let r = run(&args);
        assert!(matches!(r.code, Some(0 | 3)), "{args:?}: {}", r.stderr);
    }
    let files = files_below(&root);
    assert!(files.len() > 20, "{files:?}");
    for f in &files {
        assert!(
            f.starts_with(&out),
            "written outside --out: {}",
            f.display()
        );
    }
    let plot = out.join("circle-constant/horizontal/constraint-1-ESCAPED.png");
    assert!(plot.is_file(), "{}", plot.display());
    let after: Vec<String> = std::fs::read_dir(std::env::temp_dir())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains("ESCAPED"))
        .collect();
    assert_eq!(
        before, after,
        "a file named ESCAPED appeared in the temp dir"
    );
    // The joint keeps its real name in the CSV header (it is data, not a path).
    let csv = std::fs::read_to_string(out.join("priority.csv")).unwrap();
    assert!(
        csv.lines()
            .next()
            .unwrap()
            .contains(",../../../../../../ESCAPED,"),
        "{}",
        csv.lines().next().unwrap()
    );
}

/// Item 3: counts that panicked (capacity overflow) or ran out of memory
/// are usage errors at parse time, naming the flag and the bound.
#[test]
fn huge_counts_are_usage_errors_not_panics() {
    let out = scratch("counts");
    let o = text(&out);
    for (args, flag) in [
        (
            vec![
                "track",
                "harmony",
                "--trajectory",
                "circle",
                "--points",
                "18446744073709551615",
                "--out",
                &o,
            ],
            "--points",
        ),
        (
            vec![
                "track",
                "harmony",
                "--trajectory",
                "circle",
                "--points",
                "1000000000",
                "--out",
                &o,
            ],
            "--points",
        ),
        (
            vec!["compare", "harmony", "--points", "100000", "--out", &o],
            "--points",
        ),
        (
            vec!["reproduce", "harmony", "--points", "18446744073709551615"],
            "--points",
        ),
        (
            vec!["bench", "harmony", "--n", "18446744073709551615"],
            "--n",
        ),
        (vec!["bench", "harmony", "--n", "10000000000"], "--n"),
    ] {
        let r = expect(&args, 2);
        assert!(r.stderr.starts_with("error: "), "{}", r.stderr);
        assert!(
            r.stderr.contains(flag) && r.stderr.contains(" to "),
            "{}",
            r.stderr
        );
        assert!(!r.stderr.contains("panicked"), "{}", r.stderr);
    }
    // The bounds themselves are accepted.
    expect(
        &["bench", "harmony", "--n", "1", "--json", "--allow-failures"],
        0,
    );
}

/// Item 5: `--threads` has a documented maximum (256).
#[test]
fn threads_above_the_maximum_are_a_usage_error() {
    let r = expect(&["bench", "harmony", "--n", "3", "--threads", "257"], 2);
    assert!(
        r.stderr.contains("--threads") && r.stderr.contains("1 to 256 threads"),
        "{}",
        r.stderr
    );
    let v = expect(
        &[
            "bench",
            "harmony",
            "--n",
            "3",
            "--threads",
            "256",
            "--json",
            "--allow-failures",
        ],
        0,
    )
    .json();
    assert_eq!(v["n"], 3);
}

/// Item 6: sizes and centres whose squares overflow are rejected when the
/// arguments are parsed, naming the item.
#[test]
fn overflowing_sizes_and_centres_are_rejected_naming_the_item() {
    let out = scratch("overflow");
    let o = text(&out);
    let r = expect(
        &[
            "track",
            "harmony",
            "--trajectory",
            "circle",
            "--size",
            "1e308",
            "--out",
            &o,
        ],
        2,
    );
    assert!(
        r.stderr.contains("'--size <M>'") && r.stderr.contains("100] m"),
        "{}",
        r.stderr
    );
    let r = expect(
        &[
            "track",
            "harmony",
            "--trajectory",
            "circle",
            "--center=1e300,0,0",
            "--out",
            &o,
        ],
        2,
    );
    assert!(
        r.stderr
            .contains("'--center <x,y,z>': item 1 (1e300 m) is beyond"),
        "{}",
        r.stderr
    );
    let r = expect(&["solve", "harmony", "--target=1e300,0,0"], 2);
    assert!(
        r.stderr.contains("'--target") && r.stderr.contains("item 1"),
        "{}",
        r.stderr
    );
}

/// Item 6: over the whole bad-input corpus, no exit 101 (panic), 134
/// (abort) or signal, and no NaN, inf or null in stdout (JSON or text), in
/// stderr outside the quoted culprit, or in any file written to `{out}`.
#[test]
fn outputs_hold_no_non_finite_number_over_the_corpus() {
    #[derive(serde::Deserialize)]
    struct Case {
        name: String,
        args: Vec<String>,
    }
    #[derive(serde::Deserialize)]
    struct Manifest {
        case: Vec<Case>,
    }
    let dir = support::repo().join("tests/bad_inputs");
    let manifest: Manifest =
        toml::from_str(&std::fs::read_to_string(dir.join("cases.toml")).unwrap()).unwrap();
    let root = scratch("corpus");
    let mut failures = Vec::new();
    for (k, c) in manifest.case.iter().enumerate() {
        let out = root.join(format!("{k}"));
        let args: Vec<String> = c
            .args
            .iter()
            .map(|a| {
                a.replace("{dir}", &text(&dir))
                    .replace("{out}", &text(&out))
            })
            .collect();
        let argv: Vec<&str> = args.iter().map(String::as_str).collect();
        let r = run(&argv);
        let mut why = Vec::new();
        if !matches!(r.code, Some(0..=3)) {
            why.push(format!("exit {:?}", r.code));
        }
        if r.stderr.contains("panicked") {
            why.push("panicked".into());
        }
        if let Ok(v) = serde_json::from_str::<serde_json::Value>(&r.stdout) {
            let mut n = Vec::new();
            nulls(&v, "", &mut n);
            if !n.is_empty() {
                why.push(format!("null in JSON at {n:?}"));
            }
        }
        if let Some(w) = non_finite_word(&r.stdout) {
            why.push(format!("'{w}' on stdout"));
        }
        if let Some(w) = non_finite_word(&r.stderr) {
            why.push(format!("'{w}' on stderr"));
        }
        if out.is_dir() {
            for f in files_below(&out) {
                let ext = f.extension().map(|e| e.to_string_lossy().into_owned());
                if matches!(ext.as_deref(), Some("csv" | "json" | "md")) {
                    let t = std::fs::read_to_string(&f).unwrap();
                    if let Some(w) = non_finite_word(&t) {
                        why.push(format!("'{w}' in {}", f.display()));
                    }
                }
            }
        }
        if !why.is_empty() {
            failures.push(format!("{}: {}", c.name, why.join("; ")));
        }
    }
    assert!(manifest.case.len() >= 140, "{} cases", manifest.case.len());
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// Item 9: an existing symlink at a destination is replaced, never followed;
/// a symlinked sub-directory is refused; a failed write leaves no partial
/// or temporary file; `--out ""` is a usage error.
#[cfg(unix)]
#[test]
fn writes_never_follow_symlinks_and_leave_no_partial_file() {
    use std::os::unix::fs::symlink;
    let root = scratch("symlink");
    let victim = root.join("victim.txt");
    std::fs::write(&victim, "precious").unwrap();
    let out = root.join("out");
    std::fs::create_dir_all(&out).unwrap();
    symlink(&victim, out.join("target.csv")).unwrap();
    symlink(&victim, out.join("priority.csv")).unwrap();
    let o = text(&out);
    expect(
        &[
            "track",
            "harmony",
            "--trajectory",
            "circle",
            "--points",
            "20",
            "--out",
            &o,
        ],
        0,
    );
    assert_eq!(std::fs::read_to_string(&victim).unwrap(), "precious");
    for f in ["target.csv", "priority.csv"] {
        let m = std::fs::symlink_metadata(out.join(f)).unwrap();
        assert!(m.is_file() && !m.file_type().is_symlink(), "{f}");
    }
    // A planted symlinked directory inside --out is refused.
    let elsewhere = root.join("elsewhere");
    std::fs::create_dir_all(&elsewhere).unwrap();
    let out2 = root.join("out2");
    std::fs::create_dir_all(&out2).unwrap();
    symlink(&elsewhere, out2.join("circle-constant")).unwrap();
    let r = expect(
        &["compare", "harmony", "--points", "8", "--out", &text(&out2)],
        1,
    );
    assert!(
        r.stderr.contains("circle-constant") && r.stderr.contains("symbolic link"),
        "{}",
        r.stderr
    );
    assert_eq!(std::fs::read_dir(&elsewhere).unwrap().count(), 0);
    // A destination that cannot be replaced: an error, no partial file.
    let out3 = root.join("out3");
    std::fs::create_dir_all(out3.join("metrics.json")).unwrap();
    let r = expect(
        &[
            "track",
            "harmony",
            "--trajectory",
            "circle",
            "--points",
            "20",
            "--out",
            &text(&out3),
        ],
        1,
    );
    assert!(r.stderr.contains("metrics.json"), "{}", r.stderr);
    for f in files_below(&out3) {
        let name = f.file_name().unwrap().to_string_lossy().into_owned();
        assert!(
            !name.starts_with(".jointly-tmp"),
            "temporary file left: {name}"
        );
    }
    let r = expect(
        &["track", "harmony", "--trajectory", "circle", "--out", ""],
        2,
    );
    assert!(
        r.stderr.contains("'--out <DIR>'") && r.stderr.contains("empty"),
        "{}",
        r.stderr
    );
}

/// Item 10: a full or closed stream is an error (exit 1), never a panic
/// (exit 101), and output is never lost silently.
#[cfg(target_os = "linux")]
#[test]
fn full_or_closed_streams_exit_1_without_panic() {
    let r = run_sh("check nosuch", "2>/dev/full");
    assert_eq!(r.code, Some(1));
    let r = run_sh("fk harmony --json", ">&-");
    assert_eq!(r.code, Some(1), "{}", r.stderr);
    assert!(
        r.stderr.contains("standard output is closed"),
        "{}",
        r.stderr
    );
    let r = run_sh("fk harmony --json", ">/dev/full");
    assert_eq!(r.code, Some(1), "{}", r.stderr);
    assert!(r.stderr.contains("cannot write the output"), "{}", r.stderr);
    let r = run_sh("check harmony --json", ">/dev/full 2>/dev/full");
    assert_eq!(r.code, Some(1));
    // A redirect to /dev/null is a choice, not an error.
    assert_eq!(run_sh("fk harmony --json", ">/dev/null").code, Some(0));
    let r = run_sh("--help", ">&-");
    assert_eq!(r.code, Some(1), "{}", r.stderr);
    // A closed pipe (`| head`) is not an error either.
    let r = run_sh(
        "fk harmony --json",
        "| head -c 1 >/dev/null; exit ${PIPESTATUS[0]}",
    );
    assert_eq!(r.code, Some(0), "{}", r.stderr);
}

/// Item 12: every command-line argument error exits 2 with a usage message
/// naming the flag: the three that exited 1 and their relatives.
#[test]
fn argument_errors_exit_2_everywhere() {
    for (args, fragment) in [
        (
            vec!["bench", "harmony", "--threads", "0"],
            "'--threads <K>'",
        ),
        (vec!["bench", "harmony", "--n", "0"], "'--n <N>'"),
        (
            vec!["bench", "harmony", "--timeout-us", "0"],
            "'--timeout-us <US>'",
        ),
        (
            vec!["bench", "harmony", "--seed-q=1,2", "--n", "2"],
            "--seed-q has 2 values, expected 8",
        ),
        (
            vec!["fk", "harmony", "--q=0.1,0.2"],
            "--q has 2 values, expected 8",
        ),
        (
            vec!["solve", "harmony", "--target=0.3,0,0.5", "--seed-q=1"],
            "--seed-q has 1 values",
        ),
        (
            vec!["solve", "harmony", "--target=0.3,0,0.5", "--dt", "0"],
            "'--dt <S>'",
        ),
        (
            vec![
                "solve",
                "harmony",
                "--target=0.3,0,0.5",
                "--max-iterations",
                "1000000000",
            ],
            "'--max-iterations <N>'",
        ),
        (
            vec![
                "track",
                "harmony",
                "--trajectory",
                "circle",
                "--out",
                "x",
                "--solver",
                "cpg,cpg",
            ],
            "listed twice",
        ),
        (
            vec!["solve", "harmony", "--target=0.3,0,0.5", "--seed=0"],
            "'--seed'",
        ),
    ] {
        let r = expect(&args, 2);
        assert!(r.stderr.starts_with("error: "), "{args:?}: {}", r.stderr);
        assert!(r.stderr.contains(fragment), "{args:?}: {}", r.stderr);
    }
}

/// Regression (the viewers were written with `std::fs::write`, which
/// follows a symlink): `compare` writes `index.html` and each run's
/// `view.html` like every other file — a symlink planted there is
/// replaced, and the file it pointed to is untouched.
#[cfg(unix)]
#[test]
fn regression_viewer_pages_followed_symlinks_out_of_out() {
    use std::os::unix::fs::symlink;
    let root = scratch("viewer-symlink");
    let victim = root.join("victim.html");
    std::fs::write(&victim, "precious").unwrap();
    let out = root.join("out");
    let run_dir = out.join("circle-constant").join("frontal");
    std::fs::create_dir_all(&run_dir).unwrap();
    symlink(&victim, out.join("index.html")).unwrap();
    symlink(&victim, run_dir.join("view.html")).unwrap();
    expect(
        &[
            "compare",
            "harmony",
            "--points",
            "8",
            "--size",
            "0.05",
            "--out",
            &text(&out),
        ],
        0,
    );
    assert_eq!(std::fs::read_to_string(&victim).unwrap(), "precious");
    for f in [out.join("index.html"), run_dir.join("view.html")] {
        let m = std::fs::symlink_metadata(&f).unwrap();
        assert!(
            m.is_file() && !m.file_type().is_symlink(),
            "{}",
            f.display()
        );
        assert!(std::fs::read_to_string(&f).unwrap().contains("<html"));
    }
}
