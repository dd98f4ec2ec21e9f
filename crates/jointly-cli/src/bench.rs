//! `jointly bench <model> [--targets FILE] [--n N] [--seed-q=q…] [--task pose|position]
//! [--timeout-us U | --budget-iterations N] [--threads K] [--rng-seed N] [--json]
//! [--out DIR]`: global IK on many targets, on a thread pool of `--threads`
//! workers (built by the core's `solve_batch_on_threads`; the CLI does not
//! depend on rayon).
//!
//! Times are given in µs and in t_FKJ: the time of one FK plus tip Jacobian
//! of the same model, measured in the same run before, during and after
//! the solves (the median of rounds over 64 postures, [`FkjRounds`]), so
//! that numbers from machines of different speeds compare. `--out DIR` writes `bench.csv` (one row per
//! target) and `histogram.png`/`.svg` (time per target in t_FKJ, with the
//! percentiles and the budget).
//!
//! Targets come from FILE (CSV rows `x,y,z,qw,qx,qy,qz` for a pose task, `x,y,z`
//! for a position task; a row that does not fit is an error naming it) or are N
//! random reachable ones (q uniform within the limits, projected onto the
//! constraints, FK). Every target is solved by `GlobalSolver` from the same
//! seed (default: the middle of the joint ranges) with the RNG stream
//! `stream_seed(rng_seed, i)`, exactly as `solve_batch` does, so the answers
//! do not depend on `--threads`. `time_us` of a target is its own solve time.
//! Targets not solved are listed (the first ten: goal, status, errors of the
//! best answer) and the exit code is then 3 (0 with `--allow-failures`).

use std::fmt::Write;
use std::path::Path;
use std::sync::Arc;
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use jointly::core::solver::{
    Budget, GlobalReport, GlobalSettings, Seeds, Settings, SplitMix64, Target, mid_range,
    random_reachable_targets, sample_within_limits, solve_batch_on_threads,
};
use jointly::core::{KinematicState, Model, TaskKind};
use jointly::eval::files::OutDir;
use jointly::nalgebra::Matrix6xX;
use serde::Serialize;

use crate::args::BenchArgs;
use crate::progress::Progress;
use crate::report::{self, CliError, Outcome};
use crate::solve::clamp_seed;

#[derive(Serialize, Clone, Copy)]
struct TimeJson {
    p50: f64,
    p95: f64,
    p99: f64,
    mean: f64,
    max: f64,
}

impl TimeJson {
    /// Percentiles, mean and max of sorted values.
    fn of(sorted: &[f64]) -> Self {
        let n = sorted.len().max(1) as f64;
        Self {
            p50: percentile(sorted, 0.50),
            p95: percentile(sorted, 0.95),
            p99: percentile(sorted, 0.99),
            mean: sorted.iter().sum::<f64>() / n,
            max: sorted.last().copied().unwrap_or(0.0),
        }
    }

    /// Every value divided by `unit`.
    fn over(self, unit: f64) -> Self {
        Self {
            p50: self.p50 / unit,
            p95: self.p95 / unit,
            p99: self.p99 / unit,
            mean: self.mean / unit,
            max: self.max / unit,
        }
    }
}

#[derive(Serialize)]
struct BudgetJson {
    /// `time` or `iterations`.
    kind: &'static str,
    /// µs or iterations per target.
    value: u64,
}

#[derive(Serialize)]
struct SolutionJson<'a> {
    q: &'a [f64],
    success: bool,
    /// `converged`, or why not: `deadline` or `max_iterations` (the time
    /// or iteration budget ran out), `unreachable` (the restart cap did).
    status: &'static str,
    /// Largest position error over the link tasks at q (m).
    position_error: f64,
    /// Largest orientation error at q (rad).
    orientation_error: f64,
    /// Largest |constraint residual| at q.
    constraint_error: f64,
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
    budget: BudgetJson,
    /// Targets whose solve took more than the time budget + 10% (0 with an
    /// iteration budget).
    over_budget: usize,
    /// One FK + tip Jacobian of this model in this run (ns): the median of
    /// the rounds before, during and after the solves.
    t_fkj_ns: f64,
    /// The fastest of those rounds (ns).
    t_fkj_fastest_ns: f64,
    /// Rounds timed.
    t_fkj_rounds: usize,
    time_us: TimeJson,
    /// The times in units of `t_fkj_ns`.
    time_fkj: TimeJson,
    solutions: Vec<SolutionJson<'a>>,
}

/// Postures of one t_FKJ round.
const FKJ_POSTURES: usize = 64;
/// t_FKJ rounds just before and just after the solves.
const FKJ_EDGE_ROUNDS: usize = 15;
/// Solved targets between two t_FKJ rounds during the solves.
const FKJ_EVERY: usize = 128;

/// t_FKJ, the time of one FK (`chain.update`) plus one tip Jacobian, timed
/// in rounds over [`FKJ_POSTURES`] random postures within the limits:
/// [`FKJ_EDGE_ROUNDS`] before the solves, one every [`FKJ_EVERY`] solved
/// targets during them (on the worker that solved the target, from the
/// progress callback, outside every target's own timing), and
/// [`FKJ_EDGE_ROUNDS`] after.
///
/// The unit is the **median** round: the per-target times are percentiles
/// of solves timed under the run's load, so the unit is measured under the
/// same load and summarised the same way. (The fastest round, the unit
/// before, is printed beside it: on a loaded machine the median solve
/// slows with the load and the fastest round does not, which made times in
/// t_FKJ grow with the load, by 1.4× at a load of 5.)
pub struct FkjRounds<'m> {
    model: &'m Model,
    postures: Vec<f64>,
    /// State, Jacobian and the ns per call of every round so far.
    inner: Mutex<(KinematicState, Matrix6xX<f64>, Vec<f64>)>,
    solved: AtomicUsize,
}

impl<'m> FkjRounds<'m> {
    /// Postures and buffers for `model` (no round timed yet).
    pub fn new(model: &'m Model) -> Self {
        let chain = model.chain();
        let n = model.dof();
        let mut rng = SplitMix64::new(0x7f4b);
        let mut postures = vec![0.0; FKJ_POSTURES * n];
        for q in postures.chunks_exact_mut(n.max(1)) {
            sample_within_limits(chain.limits(), &mut rng, q);
        }
        Self {
            model,
            postures,
            inner: Mutex::new((chain.state(), Matrix6xX::<f64>::zeros(n), Vec::new())),
            solved: AtomicUsize::new(0),
        }
    }

    /// Times `rounds` rounds.
    ///
    /// # Errors
    /// A posture the chain rejects (cannot happen for postures of its size).
    pub fn time(&self, rounds: usize) -> Result<(), jointly::core::SolveError> {
        let chain = self.model.chain();
        let n = self.model.dof().max(1);
        let Ok(mut inner) = self.inner.lock() else {
            return Ok(());
        };
        let (state, jac, times) = &mut *inner;
        let mut sink = 0.0;
        for _ in 0..rounds {
            let start = Instant::now();
            for q in self.postures.chunks_exact(n) {
                chain.update(state, std::hint::black_box(q))?;
                chain.tip_jacobian_into(state, jac);
                sink += jac[(0, 0)];
            }
            times.push(start.elapsed().as_secs_f64() * 1e9 / FKJ_POSTURES as f64);
        }
        std::hint::black_box(sink);
        Ok(())
    }

    /// One solved target: every [`FKJ_EVERY`]-th times a round.
    pub fn solved(&self) {
        if (self.solved.fetch_add(1, Ordering::Relaxed) + 1).is_multiple_of(FKJ_EVERY) {
            // Cannot fail for postures of the chain's size; a failed
            // round is only a round fewer.
            let _ = self.time(1);
        }
    }

    /// (median, fastest, number of rounds) in ns per FK + tip Jacobian.
    pub fn summary(&self) -> (f64, f64, usize) {
        let mut t = self.inner.lock().map(|i| i.2.clone()).unwrap_or_default();
        t.sort_by(f64::total_cmp);
        let median = percentile(&t, 0.5);
        (median, t.first().copied().unwrap_or(f64::NAN), t.len())
    }
}

/// Writes `bench.csv` and `histogram.{png,svg}` into `dir`.
fn write_out(
    dir: &str,
    model: &Model,
    results: &[GlobalReport],
    t_fkj_us: f64,
    time: &TimeJson,
    budget_fkj: Option<f64>,
) -> Result<(), CliError> {
    let out = OutDir::create(Path::new(dir))?;
    let mut csv = String::from(
        "target,success,status,restarts,iterations,time_us,time_fkj,position_error,orientation_error,constraint_error\n",
    );
    for (i, r) in results.iter().enumerate() {
        let us = r.time.as_secs_f64() * 1e6;
        let _ = writeln!(
            csv,
            "{i},{},{},{},{},{us:.3},{:.2},{:e},{:e},{:e}",
            r.success,
            r.status.as_str(),
            r.restarts,
            r.iterations,
            us / t_fkj_us,
            r.position_error,
            r.orientation_error,
            r.constraint_error
        );
    }
    out.write("bench.csv", csv.as_bytes())?;
    let values: Vec<(f64, bool)> = results
        .iter()
        .map(|r| (r.time.as_secs_f64() * 1e6 / t_fkj_us, r.success))
        .collect();
    let t = time.over(t_fkj_us);
    let mut marks = vec![
        (format!("p50 {:.0} t_FKJ", t.p50), t.p50),
        (format!("p99 {:.0} t_FKJ", t.p99), t.p99),
    ];
    if let Some(b) = budget_fkj {
        marks.push((format!("budget {b:.0} t_FKJ"), b));
    }
    let failed = results.iter().filter(|r| !r.success).count();
    let title = format!(
        "{}: time per target, {} targets, {failed} not converged (t_FKJ = {:.0} ns)",
        model.name(),
        results.len(),
        t_fkj_us * 1e3
    );
    jointly::eval::plot::plot_histogram(
        &out.path().join("histogram"),
        &title,
        "time per target [t_FKJ, log scale]",
        &values,
        &marks,
    )
    .map_err(|e| CliError::new(e.to_string()))?;
    Ok(())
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
    let budget = match args.budget_iterations {
        Some(n) => Budget::Iterations(n),
        None => Budget::Time(args.timeout_us),
    };
    let global = GlobalSettings {
        budget,
        rng_seed: args.rng_seed,
        ..GlobalSettings::default()
    };
    let fkj = FkjRounds::new(&model);
    fkj.time(FKJ_EDGE_ROUNDS)?;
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
        &|| {
            progress.inc();
            fkj.solved();
        },
    );
    let wall = wall.elapsed();
    progress.finish();
    let results = results?;
    fkj.time(FKJ_EDGE_ROUNDS)?;
    let (t_fkj_ns, t_fkj_fastest_ns, fkj_rounds) = fkj.summary();
    let t_fkj_us = t_fkj_ns * 1e-3;
    let n = results.len();
    let ok = results.iter().filter(|r| r.success).count();
    let success_rate = ok as f64 / n as f64;
    let mut times: Vec<f64> = results.iter().map(|r| r.time.as_secs_f64() * 1e6).collect();
    times.sort_by(f64::total_cmp);
    let time = TimeJson::of(&times);
    let over_budget = match budget {
        Budget::Time(us) => times.iter().filter(|&&t| t > 1.1 * us as f64).count(),
        Budget::Iterations(_) => 0,
    };
    let (budget_kind, budget_value) = match budget {
        Budget::Time(us) => ("time", us),
        Budget::Iterations(n) => ("iterations", n as u64),
    };
    if let Some(dir) = &args.out {
        let budget_fkj = match budget {
            Budget::Time(us) => Some(us as f64 / t_fkj_us),
            Budget::Iterations(_) => None,
        };
        write_out(dir, &model, &results, t_fkj_us, &time, budget_fkj)?;
    }
    if args.json {
        let out = BenchJson {
            n,
            failed: n - ok,
            success_rate,
            budget: BudgetJson {
                kind: budget_kind,
                value: budget_value,
            },
            over_budget,
            t_fkj_ns,
            t_fkj_fastest_ns,
            t_fkj_rounds: fkj_rounds,
            time_us: time,
            time_fkj: time.over(t_fkj_us),
            solutions: results
                .iter()
                .map(|r| SolutionJson {
                    q: &r.q,
                    success: r.success,
                    status: r.status.as_str(),
                    position_error: r.position_error,
                    orientation_error: r.orientation_error,
                    constraint_error: r.constraint_error,
                    time_us: r.time.as_secs_f64() * 1e6,
                    iterations: r.iterations,
                    restarts: r.restarts,
                })
                .collect(),
        };
        let text = jointly::eval::output::to_json(&out, false)?;
        report::print(&format!("{text}\n"))?;
        return Ok(Outcome::from_failures(n - ok));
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
    let budget_text = match budget {
        Budget::Time(us) => format!("timeout: {us} µs"),
        Budget::Iterations(k) => format!("budget: {k} iterations"),
    };
    let _ = writeln!(
        s,
        "targets: {n} ({source})  {budget_text}  threads: {threads}"
    );
    let _ = writeln!(s, "success: {:.2}% ({ok}/{n})", success_rate * 100.0);
    s.push_str(&failures(
        &targets,
        &results,
        !model.constraints().is_empty(),
    ));
    let _ = writeln!(
        s,
        "t_FKJ (one FK + tip Jacobian, median of {fkj_rounds} rounds before, during and after the solves): {t_fkj_ns:.1} ns  (fastest round {t_fkj_fastest_ns:.1} ns)"
    );
    let _ = writeln!(
        s,
        "time per target (µs): p50 {:.1}  p95 {:.1}  p99 {:.1}  mean {:.1}  max {:.1}",
        time.p50, time.p95, time.p99, time.mean, time.max
    );
    let t = time.over(t_fkj_us);
    let _ = writeln!(
        s,
        "time per target (t_FKJ): p50 {:.0}  p95 {:.0}  p99 {:.0}  mean {:.0}  max {:.0}",
        t.p50, t.p95, t.p99, t.mean, t.max
    );
    if let Budget::Time(_) = budget {
        let _ = writeln!(s, "above the budget + 10%: {over_budget}");
    }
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
    Ok(Outcome::from_failures(n - ok))
}

/// Failed targets listed in the text output; the rest are counted.
const FAILURES_LISTED: usize = 10;

/// The targets that were not solved, one line each (the first
/// [`FAILURES_LISTED`]): number (from 0, as in `--json` and `bench.csv`),
/// the goal, the status, and the errors of the answer. Empty when every
/// target was solved.
fn failures(targets: &[Target], results: &[GlobalReport], coupled: bool) -> String {
    let failed: Vec<usize> = (0..results.len())
        .filter(|&i| !results[i].success)
        .collect();
    if failed.is_empty() {
        return String::new();
    }
    let mut s = format!(
        "not solved: {} of {} targets (numbered from 0 as in --json and --out's bench.csv):\n",
        failed.len(),
        results.len()
    );
    for &i in failed.iter().take(FAILURES_LISTED) {
        let r = &results[i];
        let (mut goal, mut oriented) = (String::new(), false);
        if let Some(t) = targets.get(i) {
            let g = t.first();
            let p = g.position;
            if g.mask[..3].iter().any(|&m| m) {
                let _ = write!(goal, " at ({:.4}, {:.4}, {:.4}) m", p.x, p.y, p.z);
            }
            oriented = g.orientation.is_some() && g.mask[3..].iter().any(|&m| m);
            if oriented {
                goal.push_str(if goal.is_empty() {
                    " (an orientation)"
                } else {
                    " with an orientation"
                });
            }
        }
        let _ = write!(
            s,
            "  target {i}{goal}: {} after {} iteration{} and {} restart{}; best answer: position error {:.3e} m",
            r.status.as_str(),
            r.iterations,
            if r.iterations == 1 { "" } else { "s" },
            r.restarts,
            if r.restarts == 1 { "" } else { "s" },
            r.position_error,
        );
        if oriented {
            let _ = write!(s, ", orientation error {:.3e} rad", r.orientation_error);
        }
        if coupled {
            let _ = write!(s, ", coupling residual {:.1e}", r.constraint_error);
        }
        s.push('\n');
    }
    if failed.len() > FAILURES_LISTED {
        let _ = writeln!(
            s,
            "  … and {} more (every target: --json or --out DIR)",
            failed.len() - FAILURES_LISTED
        );
    }
    s
}
