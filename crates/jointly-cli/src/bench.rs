//! `jointly bench <model> [--targets FILE] [--n N] [--seed-q=q…] [--task pose|position]
//! [--timeout-us U] [--threads K] [--rng-seed N] [--json]`: global IK on many
//! targets, on a thread pool of `--threads` workers (built by the core's
//! `solve_batch_on_threads`; the CLI does not depend on rayon).
//!
//! Targets come from FILE (CSV rows `x,y,z,qw,qx,qy,qz` or `x,y,z`) or are N
//! random reachable ones (q uniform within the limits, projected onto the
//! constraints, FK). Every target is solved by `GlobalSolver` from the same
//! seed (default: the middle of the joint ranges) with the RNG stream
//! `stream_seed(rng_seed, i)`, exactly as `solve_batch` does, so the answers
//! do not depend on `--threads`. `time_us` of a target is its own solve time.

use std::fmt::Write;
use std::sync::Arc;
use std::time::Instant;

use jointly::core::TaskKind;
use jointly::core::solver::{
    Budget, GlobalReport, GlobalSettings, Seeds, Settings, mid_range, random_reachable_targets,
    solve_batch_on_threads,
};
use serde::Serialize;

use crate::args::BenchArgs;
use crate::progress::Progress;
use crate::report::{self, CliError, Outcome};
use crate::solve::clamp_seed;

#[derive(Serialize)]
struct TimeJson {
    p50: f64,
    p95: f64,
    p99: f64,
    mean: f64,
}

#[derive(Serialize)]
struct SolutionJson<'a> {
    q: &'a [f64],
    success: bool,
    time_us: f64,
    iterations: usize,
    restarts: usize,
}

#[derive(Serialize)]
struct BenchJson<'a> {
    n: usize,
    /// Targets not solved within the tolerance and the budget.
    failed: usize,
    success_rate: f64,
    time_us: TimeJson,
    solutions: Vec<SolutionJson<'a>>,
}

/// Nearest-rank percentile of sorted values.
fn percentile(sorted: &[f64], p: f64) -> f64 {
    if sorted.is_empty() {
        return 0.0;
    }
    let rank = (p * sorted.len() as f64).ceil() as usize;
    sorted[rank.clamp(1, sorted.len()) - 1]
}

/// Runs `jointly bench`.
pub fn run(args: &BenchArgs) -> Result<Outcome, CliError> {
    let loaded = args.model.load()?;
    let model = Arc::new(loaded.model);
    report::warn_all(model.warnings());
    let task = model.task_kind();
    let (targets, source) = match &args.targets {
        Some(file) => (
            // The one CSV reader (jointly::eval::csv): header optional,
            // comments, errors with file, line and column.
            jointly::eval::csv::read_targets(
                std::path::Path::new(file),
                task == TaskKind::Position,
            )
            .map_err(|e| CliError::new(e.to_string()))?,
            file.clone(),
        ),
        None => (
            random_reachable_targets(&model, args.n, args.rng_seed)?,
            format!("random reachable, rng seed {}", args.rng_seed),
        ),
    };
    let seed = match &args.seed_q {
        Some(v) => {
            let mut q = report::posture("--seed-q", &v.0, model.chain())?;
            report::warn_all(&clamp_seed(&model, &mut q));
            q
        }
        None => mid_range(&model),
    };
    let settings = Settings::default();
    let global = GlobalSettings {
        budget: Budget::Time(args.timeout_us),
        rng_seed: args.rng_seed,
        ..GlobalSettings::default()
    };
    let threads = args.threads.unwrap_or_else(|| {
        std::thread::available_parallelism().map_or(1, std::num::NonZeroUsize::get)
    });
    let progress = Progress::new(targets.len() as u64, "bench");
    let wall = Instant::now();
    let results: Result<Vec<GlobalReport>, jointly::core::Error> = solve_batch_on_threads(
        threads,
        &model,
        &targets,
        Seeds::Same(&seed),
        global,
        settings,
        &|| progress.inc(),
    );
    let wall = wall.elapsed();
    progress.finish();
    let results = results?;
    let n = results.len();
    let ok = results.iter().filter(|r| r.success).count();
    let success_rate = ok as f64 / n as f64;
    let mut times: Vec<f64> = results.iter().map(|r| r.time.as_secs_f64() * 1e6).collect();
    let mean = times.iter().sum::<f64>() / n as f64;
    times.sort_by(f64::total_cmp);
    let time = TimeJson {
        p50: percentile(&times, 0.50),
        p95: percentile(&times, 0.95),
        p99: percentile(&times, 0.99),
        mean,
    };
    if args.json {
        let out = BenchJson {
            n,
            failed: n - ok,
            success_rate,
            time_us: time,
            solutions: results
                .iter()
                .map(|r| SolutionJson {
                    q: &r.q,
                    success: r.success,
                    time_us: r.time.as_secs_f64() * 1e6,
                    iterations: r.iterations,
                    restarts: r.restarts,
                })
                .collect(),
        };
        let text = jointly::eval::output::to_json(&out, false)?;
        report::print(&format!("{text}\n"))?;
        return Ok(Outcome::Done);
    }
    let iters: Vec<usize> = results.iter().map(|r| r.iterations).collect();
    let restarts: Vec<usize> = results.iter().map(|r| r.restarts).collect();
    let mean_of = |v: &[usize]| v.iter().sum::<usize>() as f64 / n as f64;
    let max_of = |v: &[usize]| v.iter().copied().max().unwrap_or(0);
    let mut s = String::new();
    let _ = writeln!(
        s,
        "model: {}  joints: {}  constraints: {}  task: {}",
        model.name(),
        model.dof(),
        model.constraints().len(),
        task.as_str()
    );
    let _ = writeln!(
        s,
        "targets: {n} ({source})  timeout: {} µs  threads: {threads}",
        args.timeout_us
    );
    let _ = writeln!(s, "success: {:.2}% ({ok}/{n})", success_rate * 100.0);
    let _ = writeln!(
        s,
        "time per target (µs): p50 {:.1}  p95 {:.1}  p99 {:.1}  mean {:.1}  max {:.1}",
        time.p50,
        time.p95,
        time.p99,
        time.mean,
        times.last().copied().unwrap_or(0.0)
    );
    let _ = writeln!(
        s,
        "iterations: mean {:.1}  max {}   restarts: mean {:.2}  max {}",
        mean_of(&iters),
        max_of(&iters),
        mean_of(&restarts),
        max_of(&restarts)
    );
    let _ = writeln!(
        s,
        "wall: {:.3} s ({:.0} targets/s)",
        wall.as_secs_f64(),
        n as f64 / wall.as_secs_f64().max(1e-12)
    );
    report::print(&s)?;
    Ok(Outcome::Done)
}
