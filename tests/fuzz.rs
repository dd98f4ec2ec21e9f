//! Fuzzing on stable Rust with proptest: mutated shipped URDFs, model TOMLs
//! and a trajectory CSV (byte flips, truncation, deleted/duplicated/swapped
//! lines, numbers replaced by NaN/inf/garbage) into the parsers; random
//! (finite and non-finite) q, targets and settings into every solver on the
//! shipped models. Zero panics, no NaN in any `Report` or returned q, every
//! case under 1 s (each solve is bounded by `max_iterations` ≤ 150 and
//! `deadline_us` ≤ 100 ms).
//!
//! Cases per property: `JOINTLY_FUZZ_CASES` (default 300). Long campaign:
//! `JOINTLY_FUZZ_CASES=100000 cargo test --release -p jointly --test fuzz -- --nocapture`
//! (4 properties × 100 000 cases; `--nocapture` prints the solver outcome
//! counts every 10 000 cases).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, LazyLock};
use std::time::{Duration, Instant};

use jointly::solver::{Pinv, Report, Settings, Target};
use jointly::urdf::{LoadOptions, load_model_str, load_urdf_str, shipped, shipped_names};
use jointly::{Model, SolverKind};
use proptest::prelude::*;

const CASE_BUDGET: Duration = Duration::from_secs(1);

/// Outcome counters of the solver property, printed every 10 000 cases
/// (`-- --nocapture`): solves returning a report, converged, rejected.
static SOLVED: AtomicUsize = AtomicUsize::new(0);
static CONVERGED: AtomicUsize = AtomicUsize::new(0);
static REJECTED: AtomicUsize = AtomicUsize::new(0);

fn count(counter: &AtomicUsize) {
    counter.fetch_add(1, Ordering::Relaxed);
    let total = SOLVED.load(Ordering::Relaxed) + REJECTED.load(Ordering::Relaxed);
    if total > 0 && total.is_multiple_of(10_000) && !std::ptr::eq(counter, &CONVERGED) {
        eprintln!(
            "fuzz solver cases: {total} ({} with a report, {} converged, {} rejected with an error)",
            SOLVED.load(Ordering::Relaxed),
            CONVERGED.load(Ordering::Relaxed),
            REJECTED.load(Ordering::Relaxed)
        );
    }
}

fn cases() -> u32 {
    std::env::var("JOINTLY_FUZZ_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(300)
}

fn config() -> ProptestConfig {
    ProptestConfig {
        cases: cases(),
        failure_persistence: None,
        max_shrink_iters: 200,
        ..ProptestConfig::default()
    }
}

/// One shipped model: name, TOML, URDF text, its directory, tip link.
struct Source {
    toml: &'static str,
    urdf: &'static str,
    dir: PathBuf,
    tip: String,
}

static SOURCES: LazyLock<Vec<Source>> = LazyLock::new(|| {
    let models = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("models");
    shipped_names()
        .iter()
        .map(|name| {
            let m = shipped::find(name).unwrap();
            let dir = std::fs::read_dir(&models)
                .unwrap()
                .map(|e| e.unwrap().path())
                .find(|d| d.join(m.toml_file).is_file())
                .unwrap();
            let tip = jointly::load(name, &LoadOptions::default())
                .unwrap()
                .model
                .chain
                .tip()
                .to_string();
            Source {
                toml: m.toml,
                urdf: m.urdfs[0].1,
                dir,
                tip,
            }
        })
        .collect()
});

static MODELS: LazyLock<Vec<Arc<Model>>> = LazyLock::new(|| {
    shipped_names()
        .iter()
        .map(|n| Arc::new(jointly::load(n, &LoadOptions::default()).unwrap().model))
        .collect()
});

#[derive(Debug, Clone)]
enum Mutation {
    FlipByte(usize, u8),
    Truncate(usize),
    DeleteLines(usize, usize),
    DuplicateLines(usize, usize),
    SwapLines(usize, usize),
    ReplaceNumber(usize, &'static str),
    Insert(usize, &'static str),
}

const WEIRD: &[&str] = &[
    "NaN",
    "nan",
    "inf",
    "-inf",
    "1e999",
    "-0",
    "0",
    "1e-320",
    "1e308",
    "",
    "\"",
    "<",
    ">",
    "/>",
    "</joint>",
    "<joint",
    "[[constraint]]",
    "[home]",
    "=",
    "\u{0}",
    "é",
    "\u{feff}",
    "'",
    "]",
    "mimic",
    "kind = \"mirror\"",
    "<mimic joint=\"",
    "99999999999999999999",
];

fn mutation() -> impl Strategy<Value = Mutation> {
    let w = prop::sample::select(WEIRD);
    prop_oneof![
        (any::<usize>(), any::<u8>()).prop_map(|(i, b)| Mutation::FlipByte(i, b)),
        any::<usize>().prop_map(Mutation::Truncate),
        (any::<usize>(), 1usize..4).prop_map(|(i, n)| Mutation::DeleteLines(i, n)),
        (any::<usize>(), 1usize..4).prop_map(|(i, n)| Mutation::DuplicateLines(i, n)),
        (any::<usize>(), any::<usize>()).prop_map(|(a, b)| Mutation::SwapLines(a, b)),
        (any::<usize>(), w.clone()).prop_map(|(i, s)| Mutation::ReplaceNumber(i, s)),
        (any::<usize>(), w).prop_map(|(i, s)| Mutation::Insert(i, s)),
    ]
}

fn apply(text: &str, m: &Mutation) -> String {
    let mut bytes = text.as_bytes().to_vec();
    let lines: Vec<&str> = text.split_inclusive('\n').collect();
    match *m {
        Mutation::FlipByte(i, b) => {
            let i = i % bytes.len();
            bytes[i] ^= b.max(1);
            String::from_utf8_lossy(&bytes).into_owned()
        }
        Mutation::Truncate(i) => String::from_utf8_lossy(&bytes[..i % bytes.len()]).into_owned(),
        Mutation::DeleteLines(i, n) => {
            let i = i % lines.len();
            let mut v = lines.clone();
            v.drain(i..(i + n).min(lines.len()));
            v.concat()
        }
        Mutation::DuplicateLines(i, n) => {
            let i = i % lines.len();
            let mut v = lines.clone();
            let dup: Vec<&str> = lines[i..(i + n).min(lines.len())].to_vec();
            for (k, l) in dup.into_iter().enumerate() {
                v.insert(i + k, l);
            }
            v.concat()
        }
        Mutation::SwapLines(a, b) => {
            let mut v = lines.clone();
            v.swap(a % lines.len(), b % lines.len());
            v.concat()
        }
        Mutation::ReplaceNumber(i, s) => {
            // The i-th number-looking token.
            let starts: Vec<usize> =
                text.char_indices()
                    .filter(|&(k, c)| {
                        c.is_ascii_digit()
                            && text[..k].chars().last().is_none_or(|p| {
                                !(p.is_ascii_alphanumeric() || p == '.' || p == '_')
                            })
                    })
                    .map(|(k, _)| k)
                    .collect();
            if starts.is_empty() {
                return text.to_string();
            }
            let k = starts[i % starts.len()];
            let end = text[k..]
                .find(|c: char| !(c.is_ascii_digit() || c == '.' || c == 'e' || c == '-'))
                .map_or(text.len(), |e| k + e);
            format!("{}{s}{}", &text[..k], &text[end..])
        }
        Mutation::Insert(i, s) => {
            let mut k = i % (text.len() + 1);
            while !text.is_char_boundary(k) {
                k -= 1;
            }
            format!("{}{s}{}", &text[..k], &text[k..])
        }
    }
}

fn check_loaded(r: Result<jointly::Loaded, jointly::LoadError>) {
    match r {
        Ok(l) => {
            assert!(
                l.model.home.iter().all(|v| v.is_finite()),
                "home not finite"
            );
            let _ = l.model.chain.fk(&l.model.home);
        }
        Err(e) => {
            let s = e.to_string();
            assert!(!s.contains('\n'), "multi-line error: {s}");
            assert!(!s.is_empty());
        }
    }
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn mutated_urdfs_never_panic(src in 0usize..64, muts in prop::collection::vec(mutation(), 1..4)) {
        let s = &SOURCES[src % SOURCES.len()];
        let mut text = s.urdf.to_string();
        for m in &muts {
            if text.is_empty() { break; }
            text = apply(&text, m);
        }
        let start = Instant::now();
        let opts = LoadOptions { tip: Some(s.tip.clone()), ..Default::default() };
        check_loaded(load_urdf_str(&text, "fuzz.urdf", &opts));
        let _ = jointly::urdf::read_urdf_str(&text, "fuzz.urdf");
        prop_assert!(start.elapsed() < CASE_BUDGET, "took {:?}", start.elapsed());
    }

    #[test]
    fn mutated_csv_files_never_panic(muts in prop::collection::vec(mutation(), 1..4)) {
        let mut text = String::from("t,x,y,z,qw,qx,qy,qz\n0,0.1,0.2,0.3,1,0,0,0\n0.5,0.1,-0.2,0.3,0.7,0.7,0,0\n1,1e-3,2,3,0,0,0,1\n");
        for m in &muts {
            if text.is_empty() { break; }
            text = apply(&text, m);
        }
        for r in [
            jointly::eval::csv::parse_trajectory("fuzz.csv", &text).map(|t| t.t.len()),
            jointly::eval::csv::parse_joint_table("fuzz.csv", &text).map(|t| t.t.len()),
        ] {
            if let Err(e) = r {
                prop_assert!(!e.to_string().contains('\n'));
            }
        }
    }

    #[test]
    fn mutated_model_files_never_panic(src in 0usize..64, muts in prop::collection::vec(mutation(), 1..4)) {
        let s = &SOURCES[src % SOURCES.len()];
        let mut text = s.toml.to_string();
        for m in &muts {
            if text.is_empty() { break; }
            text = apply(&text, m);
        }
        let start = Instant::now();
        check_loaded(load_model_str(&text, "fuzz.toml", &s.dir, &LoadOptions::default()));
        prop_assert!(start.elapsed() < CASE_BUDGET, "took {:?}", start.elapsed());
    }
}

/// A float that is often ordinary and sometimes extreme or non-finite.
fn wild() -> impl Strategy<Value = f64> {
    prop_oneof![
        6 => -4.0f64..4.0,
        1 => prop::sample::select(vec![
            0.0, -0.0, f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 1e300, -1e300, 1e-300,
            f64::MIN_POSITIVE, f64::MAX, std::f64::consts::PI, -std::f64::consts::PI,
        ]),
        1 => any::<f64>(),
    ]
}

fn tolerance() -> impl Strategy<Value = f64> {
    mostly(vec![1e-5, 1e-3, 1e-10, 1e-2])
}

/// Mostly valid, sometimes any value at all.
fn mostly(valid: Vec<f64>) -> impl Strategy<Value = f64> {
    prop_oneof![12 => prop::sample::select(valid), 1 => wild()]
}

#[derive(Debug, Clone)]
struct SolveCase {
    model: usize,
    solver: usize,
    q: Vec<f64>,
    q_len_delta: i8,
    target: [f64; 7],
    pose: bool,
    mask: [bool; 6],
    settings: Settings,
}

fn settings() -> impl Strategy<Value = Settings> {
    (
        (tolerance(), tolerance(), tolerance(), tolerance()),
        (0usize..150, 0usize..40, prop::option::of(0u64..100_000)),
        (
            mostly(vec![1.0, 0.5, 0.0, 2.0]),
            mostly(vec![1e-9, 0.0, 1e-3]),
        ),
        (
            mostly(vec![0.01, 0.1, 1e-4]),
            mostly(vec![0.5, 0.1, 2.0, f64::INFINITY]),
        ),
        (
            any::<bool>(),
            prop_oneof![12 => Just(0u8), 1 => 1u8..4],
            wild(),
            wild(),
        ),
    )
        .prop_map(
            |((tt, ot, jt, ct), (mi, si, dl), (gain, reg), (dt, ms), (lim, pinv, p1, p2))| {
                let pinv = match pinv {
                    0 => Pinv::default(),
                    1 => Pinv::Svd { threshold: p1 },
                    2 => Pinv::Dls {
                        max_damping: p1,
                        threshold: p2,
                    },
                    _ => Pinv::Fixed { damping: p1 },
                };
                Settings::default()
                    .with_task_tolerance(tt)
                    .with_orientation_tolerance(ot)
                    .with_joint_tolerance(jt)
                    .with_constraint_tolerance(ct)
                    .with_max_iterations(mi)
                    .with_stall_iterations(si)
                    .with_gain(gain)
                    .with_regularization(reg)
                    .with_dt(dt)
                    .with_max_step(ms)
                    .with_respect_limits(lim)
                    .with_pinv(pinv)
                    // Every case is bounded: at most 150 iterations and 0.1 s.
                    .with_deadline_us(Some(dl.unwrap_or(100_000).min(100_000)))
            },
        )
}

fn solve_case() -> impl Strategy<Value = SolveCase> {
    (
        0usize..64,
        0usize..SolverKind::ALL.len(),
        prop::collection::vec(wild(), 16),
        prop_oneof![8 => Just(0i8), 1 => -2i8..3],
        prop::array::uniform7(wild()),
        any::<bool>(),
        prop_oneof![4 => Just([true; 6]), 1 => prop::array::uniform6(any::<bool>())],
        settings(),
    )
        .prop_map(
            |(model, solver, q, q_len_delta, target, pose, mask, settings)| SolveCase {
                model,
                solver,
                q,
                q_len_delta,
                target,
                pose,
                mask,
                settings,
            },
        )
}

fn no_nan(r: &Report, q: &[f64]) -> Result<(), String> {
    if r.position_error.is_nan() || r.orientation_error.is_nan() {
        return Err(format!("NaN task error in {r:?}"));
    }
    if r.constraint_errors.values().iter().any(|v| v.is_nan()) {
        return Err(format!("NaN constraint error in {r:?}"));
    }
    if q.iter().any(|v| v.is_nan()) {
        return Err(format!("NaN in q {q:?}"));
    }
    Ok(())
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn random_solver_inputs_never_panic_nan_or_hang(c in solve_case()) {
        let model = &MODELS[c.model % MODELS.len()];
        let kind = SolverKind::ALL[c.solver];
        let n = model.dof();
        // Mostly near home, sometimes wild values, sometimes the wrong length.
        let len = (n as i64 + i64::from(c.q_len_delta)).max(0) as usize;
        let mut q: Vec<f64> = (0..len)
            .map(|i| {
                let w = c.q[i % c.q.len()];
                let h = model.home.get(i).copied().unwrap_or(0.0);
                if w.is_finite() && w.abs() <= 4.0 { h + 0.25 * w } else { w }
            })
            .collect();
        let home = model.chain.fk(&model.home).unwrap().translation;
        let t = c.target;
        let p = |k: usize| if t[k].is_finite() && t[k].abs() <= 4.0 { home[k] + 0.1 * t[k] } else { t[k] };
        let target = if c.pose {
            Target::pose([p(0), p(1), p(2)], [t[3], t[4], t[5], t[6]])
        } else {
            Target::position([p(0), p(1), p(2)])
        }
        .with_mask(c.mask);
        let q_was_valid = q.len() == n && q.iter().all(|v| v.is_finite());
        let start = Instant::now();
        let mut solver = kind.build(Arc::clone(model), c.settings);
        let result = solver.solve(&mut q, &target);
        let took = start.elapsed();
        prop_assert!(took < CASE_BUDGET, "{kind}: took {took:?}");
        match result {
            Ok(report) => {
                if report.status.is_converged() {
                    count(&CONVERGED);
                }
                count(&SOLVED);
                if let Err(e) = no_nan(&report, &q) {
                    return Err(TestCaseError::fail(format!("{kind} on {}: {e}", model.name)));
                }
            }
            Err(e) => {
                count(&REJECTED);
                prop_assert!(!e.to_string().is_empty());
                // A valid q must not be corrupted by a rejected solve.
                if q_was_valid {
                    prop_assert!(q.iter().all(|v| !v.is_nan()), "{kind}: q became NaN after error {e}");
                }
            }
        }
        // One step too.
        let mut q2 = model.home.clone();
        if let Ok(info) = solver.step(&mut q2, &target) {
            prop_assert!(!info.position_error.is_nan() || !target.is_finite());
            prop_assert!(q2.iter().all(|v| !v.is_nan()), "{kind}: step made q NaN: {q2:?} {:?}", c.settings);
        }
    }
}
