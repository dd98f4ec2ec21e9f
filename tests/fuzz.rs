//! Fuzzing on stable Rust with proptest: mutated URDFs (the shipped ones
//! and the public robots of `tests/data`), model TOMLs, trajectory and
//! target CSVs (byte flips, truncation, deleted/duplicated/swapped lines,
//! numbers replaced by NaN/inf/1e300/garbage, deep nesting, xacro and MJCF
//! fragments, entities, BOMs) into the parsers; random (finite and
//! non-finite) q, targets and settings into every solver on the shipped
//! models. Zero panics; every error one line; every model loaded has a
//! finite home, FK and Jacobian; every CSV read has finite, bounded values
//! and unit quaternions; no NaN in any `Report` or returned q; every case
//! under 1 s (each solve is bounded by `max_iterations` ≤ 150 and
//! `deadline_us` ≤ 100 ms).
//!
//! Cases per property: `JOINTLY_FUZZ_CASES` (default 300). Long campaign:
//! `JOINTLY_FUZZ_CASES=250000 cargo test --release -p jointly --test fuzz -- --nocapture`
//! (5 properties × 250 000 cases: 1 000 000 into the parsers (URDF, model
//! TOML, trajectory CSV, target CSV), 250 000 into the solvers;
//! `--nocapture` prints the outcome counts every 50 000 parser cases and
//! every 10 000 solver cases).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, LazyLock};
use std::time::{Duration, Instant};

use jointly::solver::{Goal, LimitHandling, PgMode, Pinv, Report, Settings, Target};
use jointly::urdf::{LoadOptions, load_model_str, load_urdf_str, shipped, shipped_names};
use jointly::{Model, SolverConfig, SolverKind};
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
                .chain()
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

/// URDFs to mutate and the tip to cut to: the shipped ones, and the public
/// robots of `tests/data` (with vendor blocks, meshes, transmissions).
static URDFS: LazyLock<Vec<(&'static str, String)>> = LazyLock::new(|| {
    let mut v: Vec<(&'static str, String)> =
        SOURCES.iter().map(|s| (s.urdf, s.tip.clone())).collect();
    for (text, tip) in [
        (include_str!("data/ur5.urdf"), "tool0"),
        (include_str!("data/panda.urdf"), "panda_hand_tcp"),
        (
            include_str!("data/kinova-j2s6s200.urdf"),
            "j2s6s200_end_effector",
        ),
        (include_str!("data/xarm7.urdf"), "link_eef"),
        (include_str!("data/icub.urdf"), "r_gripper"),
        (include_str!("data/romeo-laas-small.urdf"), "r_gripper"),
        (include_str!("data/talos-reduced.urdf"), "left_sole_link"),
    ] {
        v.push((text, tip.to_string()));
    }
    v
});

/// Parser outcomes (accepted, rejected), printed every 50 000 cases.
static PARSED_OK: AtomicUsize = AtomicUsize::new(0);
static PARSED_ERR: AtomicUsize = AtomicUsize::new(0);

fn count_parse(ok: bool) {
    let c = if ok { &PARSED_OK } else { &PARSED_ERR };
    c.fetch_add(1, Ordering::Relaxed);
    let total = PARSED_OK.load(Ordering::Relaxed) + PARSED_ERR.load(Ordering::Relaxed);
    if total.is_multiple_of(50_000) {
        eprintln!(
            "fuzz parser cases: {total} ({} accepted, {} rejected with a one-line error)",
            PARSED_OK.load(Ordering::Relaxed),
            PARSED_ERR.load(Ordering::Relaxed)
        );
    }
}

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
    /// Wraps `n` levels of `<x>` (or `[`) around a position.
    Nest(usize, usize, bool),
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
    "1e200",
    "-1e300",
    "1e6",
    "1e-200",
    "1e200 1e200 0",
    "<xacro:property name=\"a\" value=\"1\"/>",
    "${a}",
    "<mujoco>",
    "<sdf>",
    "</robot><robot name=\"b\">",
    " version=\"1.2\"",
    " version=\"1.1\" ",
    " quat_xyzw=\"0 0 0 1\"",
    " quat_xyzw=\"0 0 0 0\"",
    "<origin xyz=\"1e308 0 0\"/>",
    "<axis xyz=\"1e200 1e200 0\"/>",
    "&amp;",
    "&bogus;",
    "&#0;",
    "<![CDATA[<joint>]]>",
    "<!DOCTYPE robot [<!ENTITY e \"x\">]>",
    "<!--",
    "-->",
    "<texture/>",
    "\r\n",
    "\t",
    "#",
    "\"",
    ",",
    ",,",
    "1e300,1e300,0,0",
    "reference = [1e300, 1e300, 0]",
    "{",
    "}",
    "[[[[[[[[",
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
        // Mostly around the limits (64 XML levels, 32 TOML levels), rarely huge.
        (
            any::<usize>(),
            prop_oneof![8 => 1usize..80, 1 => 80usize..50_000],
            any::<bool>()
        )
            .prop_map(|(i, n, xml)| Mutation::Nest(i, n, xml)),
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
        Mutation::Nest(i, n, xml) => {
            let mut k = i % (text.len() + 1);
            while !text.is_char_boundary(k) {
                k -= 1;
            }
            let (open, close) = if xml { ("<x>", "</x>") } else { ("[", "]") };
            format!(
                "{}{}{}{}",
                &text[..k],
                open.repeat(n),
                close.repeat(n),
                &text[k..]
            )
        }
    }
}

fn check_loaded(r: Result<jointly::Loaded, jointly::LoadError>) {
    match r {
        Ok(l) => {
            count_parse(true);
            let m = &l.model;
            assert!(m.home().iter().all(|v| v.is_finite()), "home not finite");
            // Bounded magnitudes (MAX_MAGNITUDE) keep the kinematics finite.
            let f = m.chain().fk(m.home()).expect("fk of home");
            assert!(f.is_finite(), "fk of home not finite: {f:?}");
            let j = m.chain().jacobian(m.home()).expect("jacobian of home");
            assert!(j.iter().all(|v| v.is_finite()), "jacobian not finite");
            for ja in m.chain().joints() {
                assert!((ja.axis.norm() - 1.0).abs() < 1e-12, "axis {:?}", ja.axis);
            }
        }
        Err(e) => {
            count_parse(false);
            let s = e.to_string();
            assert!(!s.contains('\n'), "multi-line error: {s}");
            assert!(!s.is_empty());
        }
    }
}

/// A CSV result: one-line error, or finite bounded values and unit
/// quaternions.
fn check_csv<T>(r: Result<T, jointly_eval::csv::CsvError>, ok: impl Fn(&T)) {
    match r {
        Ok(v) => {
            count_parse(true);
            ok(&v);
        }
        Err(e) => {
            count_parse(false);
            let s = e.to_string();
            assert!(!s.contains('\n') && !s.is_empty(), "error: {s:?}");
        }
    }
}

fn check_trajectory(t: &jointly_eval::trajectory::Trajectory) {
    use jointly_eval::csv::{MAX_COORDINATE, MIN_TIME_STEP};
    assert!(!t.t.is_empty());
    assert!(t.t.windows(2).all(|w| w[1] - w[0] >= MIN_TIME_STEP));
    for p in &t.positions {
        assert!(
            p.iter().all(|v| v.is_finite() && v.abs() <= MAX_COORDINATE),
            "{p:?}"
        );
    }
    for q in t.orientations.iter().flatten() {
        let n: f64 = q.iter().map(|v| v * v).sum();
        assert!((n - 1.0).abs() < 1e-12, "quaternion {q:?}");
    }
}

fn check_targets(ts: &Vec<Target>) {
    assert!(!ts.is_empty());
    for t in ts {
        assert!(t.is_finite(), "{t:?}");
        let g = t.first();
        assert!(
            g.position
                .iter()
                .all(|v| v.abs() <= jointly_eval::csv::MAX_COORDINATE)
        );
        if let Some(r) = g.orientation {
            assert!((r * r.transpose() - nalgebra::Matrix3::identity()).norm() < 1e-9);
        }
    }
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn mutated_urdfs_never_panic(src in 0usize..64, muts in prop::collection::vec(mutation(), 1..4)) {
        let (urdf, tip) = &URDFS[src % URDFS.len()];
        let mut text = urdf.to_string();
        for m in &muts {
            if text.is_empty() { break; }
            text = apply(&text, m);
        }
        let start = Instant::now();
        let opts = LoadOptions { tip: Some(tip.clone()), ..Default::default() };
        check_loaded(load_urdf_str(&text, "fuzz.urdf", &opts));
        if let Err(e) = jointly::urdf::read_urdf_str(&text, "fuzz.urdf") {
            prop_assert!(!e.to_string().contains('\n'));
        }
        prop_assert!(start.elapsed() < CASE_BUDGET, "took {:?}", start.elapsed());
    }

    #[test]
    fn mutated_csv_files_never_panic(muts in prop::collection::vec(mutation(), 1..4), header in any::<bool>()) {
        let body = "0,0.1,0.2,0.3,1,0,0,0\n# comment\n0.5,0.1,-0.2,0.3,0.7,0.7,0,0\n\n1,1e-3,2,3,0,0,0,1\n";
        let mut text = if header { format!("t,x,y,z,qw,qx,qy,qz\n{body}") } else { body.to_string() };
        for m in &muts {
            if text.is_empty() { break; }
            text = apply(&text, m);
        }
        let start = Instant::now();
        check_csv(jointly_eval::csv::parse_trajectory("fuzz.csv", &text), check_trajectory);
        if let Err(e) = jointly_eval::csv::parse_joint_table("fuzz.csv", &text) {
            prop_assert!(!e.to_string().contains('\n'));
        }
        prop_assert!(start.elapsed() < CASE_BUDGET, "took {:?}", start.elapsed());
    }

    #[test]
    fn mutated_target_csv_files_never_panic(muts in prop::collection::vec(mutation(), 1..4), header in any::<bool>(), position_only in any::<bool>()) {
        let body = "0.3,0,0.5,1,0,0,0\n0.2,-0.1,0.4\n# c\n0.1,0.1,0.1,0.5,0.5,0.5,0.5\n";
        let mut text = if header { format!("x,y,z,qw,qx,qy,qz\n{}", body.replace("0.2,-0.1,0.4\n", "")) } else { body.to_string() };
        for m in &muts {
            if text.is_empty() { break; }
            text = apply(&text, m);
        }
        let start = Instant::now();
        check_csv(jointly_eval::csv::parse_targets("fuzz.csv", &text, position_only), check_targets);
        prop_assert!(start.elapsed() < CASE_BUDGET, "took {:?}", start.elapsed());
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
    config: SolverConfig,
}

fn settings() -> impl Strategy<Value = SolverConfig> {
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
                let settings = Settings::default()
                    .with_task_tolerance(tt)
                    .with_orientation_tolerance(ot)
                    .with_max_iterations(mi)
                    .with_stall_iterations(si)
                    // 0.01 stands for "no time step" (a one-shot solve).
                    .with_dt((dt != 0.01).then_some(dt))
                    .with_max_step(ms)
                    .with_respect_limits(lim)
                    // Every case is bounded: at most 150 iterations and 0.1 s.
                    .with_deadline_us(Some(dl.unwrap_or(100_000).min(100_000)));
                let mut config = SolverConfig::with_settings(settings);
                let d = &mut config.methods.differential;
                d.pinv = pinv;
                d.gain = gain;
                d.joint_tolerance = jt;
                d.pg_mode = if ct < 1e-4 {
                    PgMode::ExactGradient
                } else {
                    PgMode::Paper
                };
                let p = &mut config.methods.priority;
                p.pinv = pinv;
                p.constraint_tolerance = ct;
                p.regularization = reg;
                p.limits = if lim {
                    LimitHandling::Sns
                } else {
                    LimitHandling::Clamp
                };
                config.qp.damping = reg;
                config.qp.constraint_tolerance = ct;
                config
            },
        )
}

fn solve_case() -> impl Strategy<Value = SolveCase> {
    (
        0usize..64,
        0usize..SolverKind::all().len(),
        prop::collection::vec(wild(), 16),
        prop_oneof![8 => Just(0i8), 1 => -2i8..3],
        prop::array::uniform7(wild()),
        any::<bool>(),
        prop_oneof![4 => Just([true; 6]), 1 => prop::array::uniform6(any::<bool>())],
        settings(),
    )
        .prop_map(
            |(model, solver, q, q_len_delta, target, pose, mask, config)| SolveCase {
                model,
                solver,
                q,
                q_len_delta,
                target,
                pose,
                mask,
                config,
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
        let kind = SolverKind::all()[c.solver];
        let n = model.dof();
        // Mostly near home, sometimes wild values, sometimes the wrong length.
        let len = (n as i64 + i64::from(c.q_len_delta)).max(0) as usize;
        let mut q: Vec<f64> = (0..len)
            .map(|i| {
                let w = c.q[i % c.q.len()];
                let h = model.home().get(i).copied().unwrap_or(0.0);
                if w.is_finite() && w.abs() <= 4.0 { h + 0.25 * w } else { w }
            })
            .collect();
        let home = model.chain().fk(model.home()).unwrap().translation;
        let t = c.target;
        let p = |k: usize| if t[k].is_finite() && t[k].abs() <= 4.0 { home[k] + 0.1 * t[k] } else { t[k] };
        let goal = if c.pose {
            Goal::pose([p(0), p(1), p(2)], [t[3], t[4], t[5], t[6]])
        } else {
            Goal::position([p(0), p(1), p(2)])
        }
        .with_mask(c.mask);
        let target = Target::single(goal);
        let q_was_valid = q.len() == n && q.iter().all(|v| v.is_finite());
        let start = Instant::now();
        let mut solver = match kind.build_with(Arc::clone(model), &c.config) {
            Ok(s) => s,
            Err(e) => {
                // Invalid settings are refused when the solver is built.
                count(&REJECTED);
                prop_assert!(!e.to_string().is_empty() && !e.to_string().contains('\n'));
                return Ok(());
            }
        };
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
                    return Err(TestCaseError::fail(format!("{kind} on {}: {e}", model.name())));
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
        let mut q2 = model.home().to_vec();
        if let Ok(info) = solver.step(&mut q2, &target) {
            prop_assert!(!info.position_error.is_nan() || !target.is_finite());
            prop_assert!(q2.iter().all(|v| !v.is_nan()), "{kind}: step made q NaN: {q2:?} {:?}", c.config);
        }
    }
}
