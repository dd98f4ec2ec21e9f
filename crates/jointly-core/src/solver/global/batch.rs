//! Many targets: one [`GlobalSolver`] per thread, results in input order.

use std::sync::Arc;

use super::{GlobalReport, GlobalSettings, GlobalSolver, mid_range, stream_seed};
use crate::error::{Error, SolveError, check_input};
use crate::model::Model;
use crate::solver::settings::Settings;
use crate::solver::target::Target;

/// Where each target of a batch starts.
#[derive(Debug, Clone, Copy)]
pub enum Seeds<'a> {
    /// The model's home posture.
    Home,
    /// The middle of the joint ranges ([`mid_range`]).
    MidRange,
    /// The same seed for every target.
    Same(&'a [f64]),
    /// One seed per target.
    PerTarget(&'a [Vec<f64>]),
}

fn check_seeds(
    model: &Model,
    n_targets: usize,
    seeds: Seeds<'_>,
) -> Result<Option<Vec<f64>>, SolveError> {
    match seeds {
        Seeds::Home => Ok(Some(model.home().to_vec())),
        Seeds::MidRange => Ok(Some(mid_range(model))),
        Seeds::Same(s) => {
            check_input("seed", s, model.dof())?;
            Ok(Some(s.to_vec()))
        }
        Seeds::PerTarget(v) => {
            if v.len() != n_targets {
                return Err(SolveError::Dimension {
                    what: "seeds",
                    expected: n_targets,
                    got: v.len(),
                });
            }
            for s in v {
                check_input("seed", s, model.dof())?;
            }
            Ok(None)
        }
    }
}

fn solve_one(
    solver: &mut GlobalSolver,
    common: Option<&[f64]>,
    seeds: Seeds<'_>,
    index: usize,
    target: &Target,
) -> Result<GlobalReport, SolveError> {
    let seed: &[f64] = match (common, seeds) {
        (Some(s), _) => s,
        (None, Seeds::PerTarget(v)) => &v[index],
        (None, _) => &[],
    };
    let rng = stream_seed(solver.global.rng_seed, index as u64);
    solver.solve(seed, target, rng)
}

/// Solves every target in parallel on the current rayon pool (one
/// [`GlobalSolver`] per rayon job via `map_init`). Results are in input
/// order and bit-identical to [`solve_sequential`] (target `i` uses the RNG
/// stream [`stream_seed`]`(rng_seed, i)`), except where a time budget cut a
/// search. `progress` is called once per target solved, from the worker
/// threads. Allocates the result vector and each report's `q`.
///
/// # Errors
/// Invalid settings, bad seeds (length, finiteness, count) or a target that
/// does not fit the model.
#[cfg(feature = "parallel")]
pub fn solve_batch(
    model: &Arc<Model>,
    targets: &[Target],
    seeds: Seeds<'_>,
    global: GlobalSettings,
    settings: Settings,
    progress: &(dyn Fn() + Sync),
) -> Result<Vec<GlobalReport>, Error> {
    use rayon::prelude::*;
    // Validate once here; the workers then build solvers that cannot fail.
    let first = GlobalSolver::new(Arc::clone(model), global, settings)?;
    let common = check_seeds(model, targets.len(), seeds)?;
    let out: Result<Vec<GlobalReport>, SolveError> = targets
        .par_iter()
        .enumerate()
        .map_init(
            || first.clone(),
            |solver, (i, t)| {
                let r = solve_one(solver, common.as_deref(), seeds, i, t);
                progress();
                r
            },
        )
        .collect();
    Ok(out?)
}

/// [`solve_batch`] on a rayon pool of its own with `threads` worker threads
/// (at least 1), for callers that choose the parallelism (`jointly bench
/// --threads`) without touching rayon's global pool. Same results as
/// [`solve_batch`].
///
/// # Errors
/// As [`solve_batch`]; [`SolveError::Capacity`] (`worker threads`) when the
/// threads cannot be started.
#[cfg(feature = "parallel")]
pub fn solve_batch_on_threads(
    threads: usize,
    model: &Arc<Model>,
    targets: &[Target],
    seeds: Seeds<'_>,
    global: GlobalSettings,
    settings: Settings,
    progress: &(dyn Fn() + Sync),
) -> Result<Vec<GlobalReport>, Error> {
    let threads = threads.max(1);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|_| SolveError::Capacity {
            what: "worker threads",
            requested: threads,
        })?;
    pool.install(|| solve_batch(model, targets, seeds, global, settings, progress))
}

/// The batch on the calling thread, one solver (what [`solve_batch`]
/// returns, without threads).
///
/// # Errors
/// As [`solve_batch`].
pub fn solve_sequential(
    model: &Arc<Model>,
    targets: &[Target],
    seeds: Seeds<'_>,
    global: GlobalSettings,
    settings: Settings,
    progress: &dyn Fn(),
) -> Result<Vec<GlobalReport>, Error> {
    let common = check_seeds(model, targets.len(), seeds)?;
    let mut solver = GlobalSolver::new(Arc::clone(model), global, settings)?;
    let mut out = Vec::new();
    out.try_reserve_exact(targets.len())
        .map_err(|_| SolveError::Capacity {
            what: "reports",
            requested: targets.len(),
        })?;
    for (i, t) in targets.iter().enumerate() {
        out.push(solve_one(&mut solver, common.as_deref(), seeds, i, t)?);
        progress();
    }
    Ok(out)
}
