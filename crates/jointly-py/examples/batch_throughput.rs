//! The Rust side of `examples/python/bench_overhead.py`'s batch comparison:
//! `jointly::solver::solve_batch` (global IK, every core) on N random
//! reachable poses of a shipped model, timed in a plain Rust process. The
//! Python script runs it between its own rounds with the same model,
//! targets (`random_reachable_targets(model, n, 0)`, as
//! `Model.random_targets(n, seed=0)`), seed (the middle of the joint
//! ranges) and settings, so both sides do the same work.
//!
//! An iteration budget (`--budget-iterations`, default 2000) makes the work
//! independent of the machine's load; `--budget-iterations 0` keeps the
//! default 5 ms time budget.
//!
//! ```sh
//! cargo run --release -p jointly-py --example batch_throughput -- --n 10000 --rounds 3
//! ```
//!
//! Prints one line per round: `targets/s <rate> converged <count> wall_s <s>`.

use std::error::Error;
use std::sync::Arc;
use std::time::Instant;

use jointly::solver::{
    Budget, GlobalSettings, Seeds, Settings, random_reachable_targets, solve_batch,
};

fn value<T: std::str::FromStr>(args: &[String], name: &str, default: T) -> Result<T, String> {
    match args.iter().position(|a| a == name) {
        None => Ok(default),
        Some(i) => args
            .get(i + 1)
            .and_then(|v| v.parse().ok())
            .ok_or_else(|| format!("{name} needs a value")),
    }
}

fn main() -> Result<(), Box<dyn Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let name: String = value(&args, "--model", "panda".to_string())?;
    let n: usize = value(&args, "--n", 10_000)?;
    let rounds: usize = value(&args, "--rounds", 1)?;
    let budget: u64 = value(&args, "--budget-iterations", 2000)?;
    let model = Arc::new(jointly::load(&name, &Default::default())?.model);
    let targets = random_reachable_targets(&model, n, 0)?;
    let mut global = GlobalSettings::default();
    if budget > 0 {
        global.budget = Budget::Iterations(usize::try_from(budget)?);
    }
    for _ in 0..rounds {
        let t0 = Instant::now();
        let reports = solve_batch(
            &model,
            &targets,
            Seeds::MidRange,
            global,
            Settings::default(),
            &|| {},
        )?;
        let wall = t0.elapsed().as_secs_f64();
        let converged = reports.iter().filter(|r| r.success).count();
        println!(
            "targets/s {:.1} converged {converged} wall_s {wall:.6}",
            n as f64 / wall.max(1e-12)
        );
    }
    Ok(())
}
