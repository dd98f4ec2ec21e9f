//! `Model.solve_batch` and `Model.random_targets`: many targets at once,
//! on rayon with the GIL released.
//!
//! `kind="global"` is `jointly::solver::solve_batch` (restarts, results
//! bit-identical to the sequential loop). Any other kind runs one local
//! solve per target from its seed, one solver per chunk of [`CHUNK`]
//! consecutive targets (the same answers as one solver built for each
//! chunk and run sequentially, whatever the threads).

use std::sync::Arc;

use numpy::{PyArray1, PyArrayMethods};
use pyo3::exceptions::{PyMemoryError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyDict, PyInt, PyString};
use rayon::prelude::*;

use jointly::solver::{
    GlobalReport, GlobalSettings, GlobalSolver, Report, Seeds, Settings, Solver, Status, Target,
    mid_range, random_reachable_targets, solve_batch as global_batch, stream_seed,
};
use jointly::{Model, SolverConfig, SolverKind, TaskKind};

use crate::arrays::{self, array1, array2};
use crate::errors;
use crate::model::PyModel;
use crate::settings::{self, Family};

/// Targets per solver in a local batch: fixed, so that results never
/// depend on the number of threads, also for solvers that carry state from
/// one solve to the next (the QP's equilibration is computed on the first
/// solve of a solver).
pub const CHUNK: usize = 64;

/// Most threads a batch may ask for.
const MAX_THREADS: usize = 1024;

/// The outcome of one target, whatever the kind.
#[derive(Debug, Clone, Copy, Default)]
struct Outcome {
    status: u8,
    iterations: u32,
    restarts: u32,
    position_error: f64,
    orientation_error: f64,
    constraint_error: f64,
    time_us: f64,
}

fn status_code(s: &Status) -> u8 {
    let name = s.as_str();
    Status::NAMES
        .iter()
        .position(|n| *n == name)
        .and_then(|i| u8::try_from(i).ok())
        .unwrap_or(u8::MAX)
}

fn saturating_u32(x: usize) -> u32 {
    u32::try_from(x).unwrap_or(u32::MAX)
}

enum SeedArg {
    Home,
    MidRange,
    Same(Vec<f64>),
    PerTarget(Vec<Vec<f64>>),
}

fn seeds(model: &Model, n: usize, seed: Option<&Bound<'_, PyAny>>) -> PyResult<SeedArg> {
    let Some(seed) = seed else {
        return Ok(SeedArg::Home);
    };
    if seed.is_none() {
        return Ok(SeedArg::Home);
    }
    if let Ok(s) = seed.cast::<PyString>() {
        let s = s.to_str()?;
        return match s {
            "home" => Ok(SeedArg::Home),
            "mid_range" => Ok(SeedArg::MidRange),
            _ => Err(PyValueError::new_err(format!(
                "seed is '{s}', expected 'home', 'mid_range', an (n,) or an (N, n) array"
            ))),
        };
    }
    let dof = model.dof();
    let a = arrays::floats(seed, "seed")?;
    let v = a.as_array();
    let check = |row: &[f64], what: String| -> PyResult<()> {
        match row.iter().position(|x| !x.is_finite()) {
            Some(i) => Err(PyValueError::new_err(format!(
                "{what} has a non-finite value at index {i}"
            ))),
            None => Ok(()),
        }
    };
    match v.shape() {
        [d] if *d == dof => {
            let s: Vec<f64> = v.iter().copied().collect();
            check(&s, "seed".into())?;
            Ok(SeedArg::Same(s))
        }
        [m, d] if *m == n && *d == dof => {
            let mut out = Vec::new();
            out.try_reserve_exact(n)
                .map_err(|_| PyMemoryError::new_err(format!("cannot allocate {n} seeds")))?;
            for (i, row) in v.outer_iter().enumerate() {
                let r: Vec<f64> = row.iter().copied().collect();
                check(&r, format!("seed[{i}]"))?;
                out.push(r);
            }
            Ok(SeedArg::PerTarget(out))
        }
        s => Err(PyValueError::new_err(format!(
            "seed must have shape ({dof},) or ({n}, {dof}), got {}",
            arrays::shape_str(s)
        ))),
    }
}

fn threads_arg(threads: Option<&Bound<'_, PyAny>>) -> PyResult<Option<usize>> {
    let Some(t) = threads else { return Ok(None) };
    if t.is_none() {
        return Ok(None);
    }
    if !t.is_instance_of::<PyInt>() || t.is_instance_of::<pyo3::types::PyBool>() {
        return Err(PyTypeError::new_err("threads must be an int or None"));
    }
    let k: i128 = t
        .extract()
        .map_err(|_| PyValueError::new_err("threads is out of range"))?;
    if !(1..=MAX_THREADS as i128).contains(&k) {
        return Err(PyValueError::new_err(format!(
            "threads is {k}, expected 1 to {MAX_THREADS} (or None for every core)"
        )));
    }
    Ok(usize::try_from(k).ok())
}

/// Runs `f` on a pool of `threads` (the global pool when None).
fn on_pool<T: Send>(threads: Option<usize>, f: impl FnOnce() -> T + Send) -> Result<T, String> {
    match threads {
        None => Ok(f()),
        Some(k) => rayon::ThreadPoolBuilder::new()
            .num_threads(k)
            .build()
            .map(|pool| pool.install(f))
            .map_err(|e| format!("cannot start {k} worker threads: {e}")),
    }
}

/// Where each target starts: one posture for all, or one each.
fn common_seed(model: &Model, seeds: &SeedArg) -> Option<Vec<f64>> {
    match seeds {
        SeedArg::Home => Some(model.home().to_vec()),
        SeedArg::MidRange => Some(mid_range(model)),
        SeedArg::Same(s) => Some(s.clone()),
        SeedArg::PerTarget(_) => None,
    }
}

fn local_outcome(report: &Report) -> Outcome {
    Outcome {
        status: status_code(&report.status),
        iterations: saturating_u32(report.iterations),
        restarts: 0,
        position_error: report.position_error,
        orientation_error: report.orientation_error,
        constraint_error: report.constraint_errors.max_abs(),
        time_us: report.time.as_secs_f64() * 1e6,
    }
}

fn global_outcome(r: &GlobalReport) -> Outcome {
    Outcome {
        status: status_code(&r.status),
        iterations: saturating_u32(r.iterations),
        restarts: saturating_u32(r.restarts),
        position_error: r.position_error,
        orientation_error: r.orientation_error,
        constraint_error: r.constraint_error,
        time_us: r.time.as_secs_f64() * 1e6,
    }
}

/// One local solve per target from its seed, one solver per chunk of
/// [`CHUNK`] targets; chunks start at the multiples of [`CHUNK`] of the
/// whole set's indices (`first_index` is the index of `targets[0]`).
#[allow(clippy::too_many_arguments)]
fn local_batch(
    model: &Arc<Model>,
    kind: SolverKind,
    config: &SolverConfig,
    targets: &[Target],
    seeds: &SeedArg,
    first_index: u64,
    q: &mut [f64],
    out: &mut [Outcome],
) -> Result<(), jointly::Error> {
    let n = model.dof().max(1);
    let start = common_seed(model, seeds);
    for (i, row) in q.chunks_mut(n).enumerate() {
        match (&start, seeds) {
            (Some(s), _) => row.copy_from_slice(s),
            (None, SeedArg::PerTarget(v)) => row.copy_from_slice(&v[i]),
            _ => {}
        }
    }
    // Validate the settings once; the workers then cannot fail to build.
    drop(kind.build_with(Arc::clone(model), config)?);
    let solve_chunk = |qs: &mut [f64], outs: &mut [Outcome], ts: &[Target]| {
        if ts.is_empty() {
            return Ok(());
        }
        let mut solver: Box<dyn Solver> = kind.build_with(Arc::clone(model), config)?;
        let mut report = Report::for_model(model);
        for ((qi, o), t) in qs.chunks_mut(n).zip(outs.iter_mut()).zip(ts) {
            solver.solve_into(qi, t, &mut report)?;
            *o = local_outcome(&report);
        }
        Ok::<(), jointly::Error>(())
    };
    let chunk = CHUNK as u64;
    let head = usize::try_from((chunk - first_index % chunk) % chunk)
        .unwrap_or(0)
        .min(targets.len());
    let (q_head, q_rest) = q.split_at_mut(head * n);
    let (out_head, out_rest) = out.split_at_mut(head);
    let (t_head, t_rest) = targets.split_at(head);
    let (a, b) = rayon::join(
        || solve_chunk(q_head, out_head, t_head),
        || {
            q_rest
                .par_chunks_mut(CHUNK * n)
                .zip(out_rest.par_chunks_mut(CHUNK))
                .zip(t_rest.par_chunks(CHUNK))
                .try_for_each(|((qs, outs), ts)| solve_chunk(qs, outs, ts))
        },
    );
    a.and(b)
}

/// The global solver over a shard of a larger set: target `i` draws its
/// restarts from the RNG stream of index `first_index + i`, exactly as
/// `jointly::solver::solve_batch` does over the whole set.
#[allow(clippy::too_many_arguments)]
fn global_shard(
    model: &Arc<Model>,
    targets: &[Target],
    seeds: &SeedArg,
    global: GlobalSettings,
    settings: Settings,
    first_index: u64,
    q: &mut [f64],
    out: &mut [Outcome],
) -> Result<(), jointly::Error> {
    let n = model.dof().max(1);
    let first = GlobalSolver::new(Arc::clone(model), global, settings)?;
    let common = common_seed(model, seeds);
    q.par_chunks_mut(n)
        .zip(out.par_iter_mut())
        .zip(targets.par_iter())
        .enumerate()
        .try_for_each_init(
            || (first.clone(), GlobalReport::default()),
            |(solver, report), (i, ((qi, o), t))| -> Result<(), jointly::Error> {
                let seed: &[f64] = match (&common, seeds) {
                    (Some(s), _) => s,
                    (None, SeedArg::PerTarget(v)) => &v[i],
                    (None, _) => &[],
                };
                let rng = stream_seed(global.rng_seed, first_index.wrapping_add(i as u64));
                solver.solve_into(seed, t, rng, report)?;
                qi.copy_from_slice(&report.q);
                *o = global_outcome(report);
                Ok(())
            },
        )
}

fn status_names(py: Python<'_>) -> PyResult<&Bound<'_, PyAny>> {
    static NAMES: PyOnceLock<Py<PyAny>> = PyOnceLock::new();
    NAMES
        .get_or_try_init(py, || {
            py.import("numpy")?
                .call_method1("asarray", (Status::NAMES.to_vec(),))
                .map(Bound::unbind)
        })
        .map(|a| a.bind(py))
}

/// `Model.solve_batch`.
#[allow(clippy::too_many_arguments)]
pub fn solve_batch<'py>(
    m: &PyModel,
    py: Python<'py>,
    targets: &Bound<'py, PyAny>,
    kind: &str,
    threads: Option<&Bound<'py, PyAny>>,
    seed: Option<&Bound<'py, PyAny>>,
    first_index: u64,
    settings: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyAny>> {
    let model = &m.model;
    let family = Family::of(kind)?;
    let cfg = settings::parse(family, settings, "Model.solve_batch()")?;
    let threads = threads_arg(threads)?;
    let targets = arrays::batch_targets(targets, model)?;
    let n_targets = targets.len();
    let seeds = seeds(model, n_targets, seed)?;
    let dof = model.dof();
    let total = n_targets
        .checked_mul(dof)
        .ok_or_else(|| PyMemoryError::new_err("the batch is too large"))?;
    let mut q: Vec<f64> = Vec::new();
    q.try_reserve_exact(total)
        .map_err(|_| PyMemoryError::new_err(format!("cannot allocate {n_targets} answers")))?;
    q.resize(total, 0.0);
    let mut out = vec![Outcome::default(); n_targets];

    let wall = std::time::Instant::now();
    let result: Result<Result<(), jointly::Error>, String> = py.detach(|| {
        on_pool(threads, || match family.kind() {
            Some(kind) => local_batch(
                model,
                kind,
                &cfg.config,
                &targets,
                &seeds,
                first_index,
                &mut q,
                &mut out,
            ),
            None if first_index > 0 => global_shard(
                model,
                &targets,
                &seeds,
                cfg.global,
                cfg.config.settings,
                first_index,
                &mut q,
                &mut out,
            ),
            None => {
                let s: Seeds<'_> = match &seeds {
                    SeedArg::Home => Seeds::Home,
                    SeedArg::MidRange => Seeds::MidRange,
                    SeedArg::Same(s) => Seeds::Same(s),
                    SeedArg::PerTarget(v) => Seeds::PerTarget(v),
                };
                let reports: Vec<GlobalReport> =
                    global_batch(model, &targets, s, cfg.global, cfg.config.settings, &|| {})?;
                for ((r, o), row) in reports
                    .iter()
                    .zip(out.iter_mut())
                    .zip(q.chunks_mut(dof.max(1)))
                {
                    row.copy_from_slice(&r.q);
                    *o = global_outcome(r);
                }
                Ok(())
            }
        })
    });
    let wall_s = wall.elapsed().as_secs_f64();
    result
        .map_err(pyo3::exceptions::PyRuntimeError::new_err)?
        .map_err(|e| errors::core_error(&e))?;

    let codes: Vec<u8> = out.iter().map(|o| o.status).collect();
    let codes = PyArray1::from_vec(py, codes);
    let status = status_names(py)?.call_method1("take", (codes,))?;
    let info = PyDict::new(py);
    let col = |f: fn(&Outcome) -> f64| -> Vec<f64> { out.iter().map(f).collect() };
    info.set_item(
        "converged",
        PyArray1::from_vec(
            py,
            out.iter()
                .map(|o| usize::from(o.status) == 0)
                .collect::<Vec<bool>>(),
        ),
    )?;
    info.set_item(
        "iterations",
        PyArray1::from_vec(
            py,
            out.iter()
                .map(|o| i64::from(o.iterations))
                .collect::<Vec<i64>>(),
        ),
    )?;
    if family == Family::Global {
        info.set_item(
            "restarts",
            PyArray1::from_vec(
                py,
                out.iter()
                    .map(|o| i64::from(o.restarts))
                    .collect::<Vec<i64>>(),
            ),
        )?;
    }
    info.set_item("position_error", array1(py, &col(|o| o.position_error)))?;
    info.set_item(
        "orientation_error",
        array1(py, &col(|o| o.orientation_error)),
    )?;
    info.set_item("constraint_error", array1(py, &col(|o| o.constraint_error)))?;
    info.set_item("time_us", array1(py, &col(|o| o.time_us)))?;
    info.set_item("wall_s", wall_s)?;
    let q = array2(py, q, n_targets, dof)?;
    Ok((q, status, info).into_pyobject(py)?.into_any())
}

/// `Model.random_targets`.
pub fn random_targets<'py>(
    m: &PyModel,
    py: Python<'py>,
    n: &Bound<'py, PyAny>,
    seed: u64,
) -> PyResult<Bound<'py, PyAny>> {
    if !n.is_instance_of::<PyInt>() || n.is_instance_of::<pyo3::types::PyBool>() {
        return Err(PyTypeError::new_err("n must be an int"));
    }
    let n: i128 = n
        .extract()
        .map_err(|_| PyValueError::new_err("n is out of range"))?;
    let n = usize::try_from(n)
        .map_err(|_| PyValueError::new_err(format!("n is {n}, expected a count >= 0")))?;
    let model = &m.model;
    let targets = py
        .detach(|| random_reachable_targets(model, n, seed))
        .map_err(|e| errors::core_error(&e))?;
    let tasks = model.link_tasks();
    let width = |k: TaskKind| match k {
        TaskKind::Pose => 7,
        TaskKind::Orientation => 4,
        _ => 3,
    };
    let widths: Vec<usize> = tasks.iter().map(|t| width(t.kind())).collect();
    let d = widths.iter().copied().max().unwrap_or(3);
    if widths.iter().any(|w| *w != d) {
        return Err(PyValueError::new_err(
            "random_targets needs every link task of one kind (position, pose or orientation)",
        ));
    }
    let mut data = Vec::new();
    for t in &targets {
        for g in t.goals() {
            let q = g.orientation.map(|r| {
                let u = jointly::nalgebra::UnitQuaternion::from_rotation_matrix(
                    &jointly::nalgebra::Rotation3::from_matrix_unchecked(r),
                );
                [u.w, u.i, u.j, u.k]
            });
            match (d, q) {
                (7, Some(q)) => {
                    data.extend_from_slice(&[g.position.x, g.position.y, g.position.z]);
                    data.extend_from_slice(&q);
                }
                (4, Some(q)) => data.extend_from_slice(&q),
                _ => data.extend_from_slice(&[g.position.x, g.position.y, g.position.z]),
            }
        }
    }
    let flat = PyArray1::from_vec(py, data);
    let shape: Vec<usize> = if tasks.len() == 1 {
        vec![n, d]
    } else {
        vec![n, tasks.len(), d]
    };
    Ok(flat.reshape(shape)?.into_any())
}
