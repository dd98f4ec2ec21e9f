//! Command-line arguments (clap derive): one dialect for every subcommand.
//!
//! * `--solver a,b` (a comma list where several make sense; `--solvers` is
//!   an alias; `all` = every built-in solver); default `priority`.
//! * `--seed-q a,b,…` is always a posture (rad or m), `--rng-seed N`
//!   always an RNG seed.
//! * The model options (`--base`, `--tip`, `--mimic`, `--task`) are the
//!   same everywhere ([`ModelArgs`]).
//! * Every number is checked when the arguments are parsed, against the
//!   documented bounds below ([`MAX_POINTS`], [`MAX_EXPERIMENT_POINTS`],
//!   [`MAX_TARGETS`], [`MAX_THREADS`], …): a bad value is a usage error
//!   (exit 2) naming the flag, never a panic or an allocation failure.

use clap::{Args, Parser, Subcommand, ValueEnum};
use jointly::core::frame::normalize_scaled;
use jointly::core::solver::{Settings, Target};
use jointly::core::{MimicMode, TaskKind};
use jointly::eval::experiment::ExperimentSpec;
use jointly::eval::trajectory::{self, Plane, Speed};
use jointly::urdf::{LoadOptions, Loaded};
use jointly::{SolverConfig, SolverKind};

use crate::report::{CliError, ForTask, parse_list};

/// Most trajectory points of `track` (the library's bound,
/// `jointly::eval::trajectory::MAX_POINTS`).
pub const MAX_POINTS: usize = trajectory::MAX_POINTS;
/// Most points per trajectory of `compare` and `reproduce`, which track 9
/// trajectories with each solver (about 250 MB at the bound with 5 solvers).
pub const MAX_EXPERIMENT_POINTS: usize = 20_000;
/// Most random targets of `bench --n` (about 0.3 GB of targets and reports
/// at the bound).
pub const MAX_TARGETS: usize = 1_000_000;
/// Most worker threads of `bench --threads`.
pub const MAX_THREADS: usize = 256;
/// Largest time budget per target of `bench --timeout-us` (60 s).
pub const MAX_TIMEOUT_US: u64 = 60_000_000;
/// Largest iteration budget per target of `bench --budget-iterations`.
pub const MAX_BUDGET_ITERATIONS: usize = 10_000_000;
/// Largest iteration cap per solve (`--max-iterations`).
pub const MAX_ITERATIONS: usize = 100_000;
/// Largest |coordinate| of a target or a centre (m): the library's
/// `jointly::eval::trajectory::MAX_COORDINATE`.
pub const MAX_COORDINATE: f64 = trajectory::MAX_COORDINATE;
/// Default circle diameter / square side (m) when neither `--size` nor the
/// model file's `[experiment] size` gives one (the paper's 15 cm).
pub const DEFAULT_SIZE: f64 = trajectory::DEFAULT_SIZE;

/// Inverse kinematics of robots with coupled joints.
#[derive(Debug, Parser)]
#[command(name = "jointly", version, about)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Load and validate a model; print joints, constraints, home and warnings.
    Check(CheckArgs),
    /// Forward kinematics: tip pose and Jacobian at q.
    Fk(FkArgs),
    /// Inverse kinematics of one target from a seed (default: home).
    Solve(SolveArgs),
    /// Track a trajectory (circle, square or CSV) with one or more solvers.
    Track(TrackArgs),
    /// Compare solvers on every built-in trajectory in the three planes.
    Compare(CompareArgs),
    /// Reproduce the paper's Table I on the shipped Harmony model.
    Reproduce(ReproduceArgs),
    /// Global IK on many targets (random reachable or from a CSV file):
    /// success rate, time percentiles, iterations, restarts.
    Bench(BenchArgs),
    /// Write a self-contained 3-D web viewer (one HTML file) of a model
    /// and, with --run, of a tracked trajectory.
    View(crate::view::ViewArgs),
}

/// How URDF `<mimic>` joints are handled.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum MimicArg {
    /// Each mimic joint stays in q, coupled by a linear constraint.
    Constraint,
    /// Mimic joints are removed from q (folded into their source); outputs
    /// still list them, computed from their sources.
    Eliminate,
}

impl From<MimicArg> for MimicMode {
    fn from(m: MimicArg) -> Self {
        match m {
            MimicArg::Constraint => MimicMode::Constraint,
            MimicArg::Eliminate => MimicMode::Eliminate,
        }
    }
}

/// The task of the model's tip.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum TaskArg {
    /// The tip's position (3 rows).
    Position,
    /// The tip's position and orientation (6 rows).
    Pose,
}

impl From<TaskArg> for TaskKind {
    fn from(t: TaskArg) -> Self {
        match t {
            TaskArg::Position => TaskKind::Position,
            TaskArg::Pose => TaskKind::Pose,
        }
    }
}

/// The model to work on and how to cut its chain (every subcommand).
#[derive(Debug, Clone, Args)]
pub struct ModelArgs {
    /// A model TOML, a URDF (then --tip is required) or a shipped model name.
    pub model: String,
    /// Base link (default: the model's base, else the URDF root).
    #[arg(long, value_name = "LINK")]
    pub base: Option<String>,
    /// Tip link (overrides the model file's tip).
    #[arg(long, value_name = "LINK")]
    pub tip: Option<String>,
    /// Mimic handling (overrides the model file's `mimic`).
    #[arg(long, value_enum)]
    pub mimic: Option<MimicArg>,
    /// Task of the tip (overrides the model file's `task`).
    #[arg(long, value_enum)]
    pub task: Option<TaskArg>,
}

impl ModelArgs {
    /// Loads the model with these options.
    ///
    /// # Errors
    /// The loader's error (file, line, item).
    pub fn load(&self) -> Result<Loaded, CliError> {
        let options = LoadOptions {
            base: self.base.clone(),
            tip: self.tip.clone(),
            mimic: self.mimic.map(Into::into),
            task: self.task.map(Into::into),
        };
        Ok(jointly::urdf::load(&self.model, &options)?)
    }
}

/// A value within `[lo, hi]` (exclusive at `lo` when `open`), in `unit`.
fn real_in(text: &str, lo: f64, hi: f64, open: bool, unit: &str) -> Result<f64, String> {
    let v: f64 = text
        .trim()
        .parse()
        .map_err(|_| format!("'{text}' is not a number"))?;
    let low_ok = if open { v > lo } else { v >= lo };
    if !(v.is_finite() && low_ok && v <= hi) {
        let (l, r) = if open { ("(", "]") } else { ("[", "]") };
        return Err(format!(
            "must be a finite number within {l}{}, {}{r} {unit}",
            crate::report::num(lo),
            crate::report::num(hi)
        ));
    }
    Ok(v)
}

/// An integer within `[lo, hi]`.
fn int_in(text: &str, lo: u64, hi: u64, what: &str) -> Result<u64, String> {
    let v: u64 = text
        .trim()
        .parse()
        .map_err(|_| format!("'{text}' is not a whole number of {what}"))?;
    if v < lo || v > hi {
        return Err(format!("must be {lo} to {hi} {what}, got {v}"));
    }
    Ok(v)
}

fn usize_in(text: &str, lo: usize, hi: usize, what: &str) -> Result<usize, String> {
    int_in(text, lo as u64, hi as u64, what).map(|v| v as usize)
}

fn parse_task_tolerance(s: &str) -> Result<f64, String> {
    real_in(s, 0.0, 1.0, true, "m")
}
fn parse_joint_tolerance(s: &str) -> Result<f64, String> {
    real_in(s, 0.0, 180.0, true, "degrees")
}
fn parse_gain(s: &str) -> Result<f64, String> {
    real_in(s, 0.0, 100.0, true, "(a gain, no unit)")
}
fn parse_iterations(s: &str) -> Result<usize, String> {
    usize_in(s, 1, MAX_ITERATIONS, "iterations")
}
fn parse_size(s: &str) -> Result<f64, String> {
    real_in(s, 0.0, trajectory::MAX_SIZE, true, "m")
}
fn parse_duration(s: &str) -> Result<f64, String> {
    real_in(s, 1e-3, 1e6, false, "s")
}
fn parse_dt(s: &str) -> Result<f64, String> {
    real_in(s, 0.0, 3600.0, true, "s")
}
fn parse_points(s: &str) -> Result<usize, String> {
    usize_in(s, trajectory::MIN_POINTS, MAX_POINTS, "points")
}
fn parse_experiment_points(s: &str) -> Result<usize, String> {
    usize_in(s, trajectory::MIN_POINTS, MAX_EXPERIMENT_POINTS, "points")
}
fn parse_targets(s: &str) -> Result<usize, String> {
    usize_in(s, 1, MAX_TARGETS, "targets")
}
fn parse_threads(s: &str) -> Result<usize, String> {
    usize_in(s, 1, MAX_THREADS, "threads")
}
fn parse_budget_iterations(s: &str) -> Result<usize, String> {
    usize_in(s, 1, MAX_BUDGET_ITERATIONS, "iterations")
}
fn parse_timeout(s: &str) -> Result<u64, String> {
    int_in(s, 1, MAX_TIMEOUT_US, "µs")
}
fn parse_out(s: &str) -> Result<String, String> {
    if s.trim().is_empty() {
        return Err("the output directory name is empty".into());
    }
    Ok(s.to_string())
}

/// A list of numbers given on the command line (a posture: `--q`,
/// `--seed-q`); its length is checked against the model after loading.
#[derive(Debug, Clone, PartialEq)]
pub struct Values(pub Vec<f64>);

fn parse_posture_list(s: &str) -> Result<Values, String> {
    parse_list(s).map(Values)
}

/// A point `x,y,z` within ±[`MAX_COORDINATE`] m.
fn parse_center(s: &str) -> Result<[f64; 3], String> {
    let v = parse_list(s)?;
    let [x, y, z] = v[..] else {
        return Err(format!("has {} values, expected 3 (x,y,z in m)", v.len()));
    };
    for (i, c) in v.iter().enumerate() {
        if c.abs() > MAX_COORDINATE {
            return Err(format!(
                "item {} ({c:e} m) is beyond ±{MAX_COORDINATE:e} m",
                i + 1
            ));
        }
    }
    Ok([x, y, z])
}

/// Splits `link=rest`: the part before the first `=` is a link name when it
/// is not empty and holds no `,` or `/` (so `./a=b.csv` is a file).
fn split_link(s: &str) -> (Option<String>, &str) {
    match s.split_once('=') {
        Some((name, rest))
            if !name.trim().is_empty() && !name.contains(',') && !name.contains('/') =>
        {
            (Some(name.trim().to_string()), rest)
        }
        _ => (None, s),
    }
}

/// `[link=]x,y,z[,qw,qx,qy,qz]`.
fn parse_task_target(s: &str) -> Result<ForTask<Target>, String> {
    let (link, rest) = split_link(s);
    let value = parse_target(rest).map_err(|e| match &link {
        Some(l) => format!("{l}: {e}"),
        None => e,
    })?;
    Ok(ForTask { link, value })
}

/// `[link=]circle|square|FILE.csv`.
fn parse_task_trajectory(s: &str) -> Result<ForTask<String>, String> {
    let (link, rest) = split_link(s);
    Ok(ForTask {
        link,
        value: rest.to_string(),
    })
}

/// `x,y,z` (position) or `x,y,z,qw,qx,qy,qz` (pose; any non-zero finite
/// quaternion, normalised).
fn parse_target(s: &str) -> Result<Target, String> {
    let v = parse_list(s)?;
    for (i, c) in v.iter().take(3).enumerate() {
        if c.abs() > MAX_COORDINATE {
            return Err(format!(
                "item {} ({c:e} m) is beyond ±{MAX_COORDINATE:e} m",
                i + 1
            ));
        }
    }
    match v.len() {
        3 => Ok(Target::position([v[0], v[1], v[2]])),
        7 => {
            let q = [v[3], v[4], v[5], v[6]];
            if normalize_scaled(&q).is_none() {
                return Err("the quaternion (qw,qx,qy,qz) is zero".into());
            }
            Ok(Target::pose([v[0], v[1], v[2]], q))
        }
        n => Err(format!(
            "has {n} values, expected 3 (x,y,z in m) or 7 (x,y,z in m, qw,qx,qy,qz)"
        )),
    }
}

fn parse_plane(s: &str) -> Result<Plane, String> {
    s.parse()
        .map_err(|e: jointly::eval::names::ParseEnumError| e.to_string())
}

fn parse_speed(s: &str) -> Result<Speed, String> {
    s.parse()
        .map_err(|e: jointly::eval::names::ParseEnumError| e.to_string())
}

fn parse_solver(s: &str) -> Result<SolverKind, String> {
    s.trim()
        .parse()
        .map_err(|e: jointly::UnknownSolver| e.to_string())
}

/// A comma-separated list of solvers (`jik,pg,qp`, or `all`).
#[derive(Debug, Clone)]
pub struct SolverList(pub Vec<SolverKind>);

fn parse_solvers(s: &str) -> Result<SolverList, String> {
    if s.trim().eq_ignore_ascii_case("all") {
        return Ok(SolverList(SolverKind::all()));
    }
    let v = SolverKind::parse_list(s).map_err(|e| e.to_string())?;
    if v.is_empty() {
        return Err("no solver given".into());
    }
    let mut unique: Vec<SolverKind> = Vec::new();
    for k in v {
        if unique.contains(&k) {
            return Err(format!("solver '{k}' is listed twice"));
        }
        unique.push(k);
    }
    Ok(SolverList(unique))
}

/// `jointly check`.
#[derive(Debug, Args)]
pub struct CheckArgs {
    /// The model.
    #[command(flatten)]
    pub model: ModelArgs,
    /// Print JSON: model, base, tip, joints (name, type, lower, upper in rad
    /// or m), home, constraints, warnings.
    #[arg(long)]
    pub json: bool,
}

/// `jointly fk`.
#[derive(Debug, Args)]
pub struct FkArgs {
    /// The model.
    #[command(flatten)]
    pub model: ModelArgs,
    /// Joint values, comma separated (rad or m), one per variable, base to
    /// tip; default: the model's home. Negative values work as `--q=-0.1,0.2` and
    /// `--q -0.1,0.2`.
    #[arg(long, value_name = "a,b,…", allow_hyphen_values = true, value_parser = parse_posture_list)]
    pub q: Option<Values>,
    /// Print JSON: joints and q (every movable joint), variables, position,
    /// rotation, quaternion (w,x,y,z), jacobian.
    #[arg(long)]
    pub json: bool,
}

/// Solver settings that every IK subcommand accepts.
#[derive(Debug, Clone, Args)]
pub struct SettingsArgs {
    /// Position tolerance thr_task, in (0, 1] m.
    #[arg(long, value_name = "M", default_value = "1e-5", value_parser = parse_task_tolerance)]
    pub task_tolerance: f64,
    /// Constraint tolerance thr_joint of CPG, in (0, 180] degrees.
    #[arg(long, value_name = "DEG", default_value = "0.05", value_parser = parse_joint_tolerance)]
    pub joint_tolerance_deg: f64,
    /// Iteration cap per solve, 1 to 100000.
    #[arg(long, value_name = "N", default_value = "100", value_parser = parse_iterations)]
    pub max_iterations: usize,
    /// Null-space gain k of PG/CPG, in (0, 100].
    #[arg(long, value_name = "K", default_value = "1", value_parser = parse_gain)]
    pub gain: f64,
    /// Use the exact gradient of H = ½Σc² in PG/CPG instead of the paper's Δq.
    #[arg(long)]
    pub exact_gradient: bool,
}

impl SettingsArgs {
    /// The solver settings (every value was checked by the parser).
    pub fn config(&self) -> SolverConfig {
        let mode = if self.exact_gradient {
            jointly::core::solver::PgMode::ExactGradient
        } else {
            jointly::core::solver::PgMode::Paper
        };
        let mut config = SolverConfig::with_settings(
            Settings::default()
                .with_task_tolerance(self.task_tolerance)
                .with_max_iterations(self.max_iterations),
        );
        config.methods.differential = config
            .methods
            .differential
            .with_joint_tolerance(self.joint_tolerance_deg.to_radians())
            .with_gain(self.gain)
            .with_pg_mode(mode);
        config
    }
}

/// `jointly solve`.
#[derive(Debug, Args)]
pub struct SolveArgs {
    /// The model.
    #[command(flatten)]
    pub model: ModelArgs,
    /// Target `x,y,z` (m) or `x,y,z,qw,qx,qy,qz` in base coordinates; a
    /// pose task needs the quaternion. A model with several link tasks takes
    /// one `--target link=…` per task (`--target right_hand=0.3,0,0.5
    /// --target left_hand=…`).
    #[arg(long, value_name = "[link=]x,y,z[,qw,qx,qy,qz]", required = true, allow_hyphen_values = true, value_parser = parse_task_target)]
    pub target: Vec<ForTask<Target>>,
    /// Solver: jik, pg, cpg, priority, qp, qp-soft or hqp.
    #[arg(long, default_value = "priority", value_parser = parse_solver)]
    pub solver: SolverKind,
    /// Seed posture, one value per variable (rad or m; default: the model's
    /// home). Values outside the limits are clamped, with a warning.
    #[arg(long, value_name = "a,b,…", allow_hyphen_values = true, value_parser = parse_posture_list)]
    pub seed_q: Option<Values>,
    /// Time step (s): the solve is one time step, each joint moves at most
    /// its velocity limit × dt from the seed.
    /// Without it no velocity bound applies.
    #[arg(long, value_name = "S", value_parser = parse_dt)]
    pub dt: Option<f64>,
    /// Exit 0 even when the solve does not converge (default: exit 3).
    #[arg(long)]
    pub allow_failures: bool,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
    /// Solver settings.
    #[command(flatten)]
    pub settings: SettingsArgs,
}

/// `jointly track`.
#[derive(Debug, Args)]
pub struct TrackArgs {
    /// The model.
    #[command(flatten)]
    pub model: ModelArgs,
    /// `circle`, `square`, or a CSV file (`t,x,y,z` or `t,x,y,z,qw,qx,qy,qz`).
    /// A model with several link tasks takes one `--trajectory link=…` per
    /// task (`--trajectory right_hand=circle --trajectory left_hand=FILE.csv`);
    /// the built-in shapes then start at that link's home position.
    #[arg(long, value_name = "[link=]circle|square|FILE.csv", required = true)]
    #[arg(value_parser = parse_task_trajectory)]
    pub trajectory: Vec<ForTask<String>>,
    /// Plane of the built-in shapes: frontal (y-z), sagittal (x-z), horizontal (x-y).
    #[arg(long, default_value = "frontal", value_parser = parse_plane)]
    pub plane: Plane,
    /// Speed profile: constant or variable.
    #[arg(long, default_value = "constant", value_parser = parse_speed)]
    pub speed: Speed,
    /// Circle diameter / square side, in (0, 100] m (default: the model
    /// file's `[experiment] size`, else 0.15).
    #[arg(long, value_name = "M", value_parser = parse_size)]
    pub size: Option<f64>,
    /// Samples, 4 to 100000 (default 201).
    #[arg(long, value_name = "N", value_parser = parse_points)]
    pub points: Option<usize>,
    /// Duration, in [0.001, 1000000] s (default 10).
    #[arg(long, value_name = "S", value_parser = parse_duration)]
    pub duration: Option<f64>,
    /// Centre `x,y,z` in m (default: the path starts at the home tip position).
    #[arg(long, value_name = "x,y,z", allow_hyphen_values = true, value_parser = parse_center)]
    pub center: Option<[f64; 3]>,
    /// RNG seed of the variable speed profile.
    #[arg(long, value_name = "N", default_value_t = 42)]
    pub rng_seed: u64,
    /// Solvers, comma separated, or `all`.
    #[arg(long, visible_alias = "solvers", default_value = "priority", value_parser = parse_solvers)]
    pub solver: SolverList,
    /// Output directory (created; files are replaced atomically).
    #[arg(long, value_name = "DIR", value_parser = parse_out)]
    pub out: String,
    /// Exit 0 even when some points do not converge (default: exit 3).
    #[arg(long)]
    pub allow_failures: bool,
    /// Print JSON metrics.
    #[arg(long)]
    pub json: bool,
    /// Solver settings.
    #[command(flatten)]
    pub settings: SettingsArgs,
}

/// Trajectory parameters of compare / reproduce.
#[derive(Debug, Clone, Args)]
pub struct ExperimentArgs {
    /// Samples per trajectory, 4 to 20000.
    #[arg(long, value_name = "N", default_value = "201", value_parser = parse_experiment_points)]
    pub points: usize,
    /// Circle diameter / square side, in (0, 100] m (default: the model
    /// file's `[experiment] size`, else 0.15).
    #[arg(long, value_name = "M", value_parser = parse_size)]
    pub size: Option<f64>,
    /// Duration of each trajectory, in [0.001, 1000000] s.
    #[arg(long, value_name = "S", default_value = "10", value_parser = parse_duration)]
    pub duration: f64,
    /// RNG seed of the variable speed profile.
    #[arg(long, value_name = "N", default_value_t = 42)]
    pub rng_seed: u64,
}

impl ExperimentArgs {
    /// The experiment spec; `model_size` is the model file's default size.
    pub fn spec(&self, model_size: Option<f64>) -> ExperimentSpec {
        ExperimentSpec {
            points: self.points,
            size: self.size.or(model_size).unwrap_or(DEFAULT_SIZE),
            seed: self.rng_seed,
            duration: self.duration,
            ..ExperimentSpec::default()
        }
    }
}

/// `jointly compare`.
#[derive(Debug, Args)]
pub struct CompareArgs {
    /// The model.
    #[command(flatten)]
    pub model: ModelArgs,
    /// Solvers, comma separated, or `all` (every built-in solver).
    #[arg(long, visible_alias = "solvers", default_value = "priority", value_parser = parse_solvers)]
    pub solver: SolverList,
    /// Output directory (created; files are replaced atomically).
    #[arg(long, value_name = "DIR", value_parser = parse_out)]
    pub out: String,
    /// Exit 0 even when some points do not converge (default: exit 3).
    #[arg(long)]
    pub allow_failures: bool,
    /// Trajectory parameters.
    #[command(flatten)]
    pub experiment: ExperimentArgs,
    /// Solver settings.
    #[command(flatten)]
    pub settings: SettingsArgs,
}

/// Which paper to reproduce.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Paper {
    /// Dalla Gasperina et al., Harmony exoskeleton, Table I and Fig. 4.
    Harmony,
}

/// `jointly reproduce`.
#[derive(Debug, Args)]
pub struct ReproduceArgs {
    /// What to reproduce.
    #[arg(value_enum)]
    pub what: Paper,
    /// Print JSON rows.
    #[arg(long)]
    pub json: bool,
    /// Also write CSVs and Fig. 4 plots into this directory.
    #[arg(long, value_name = "DIR", value_parser = parse_out)]
    pub out: Option<String>,
    /// Exit 0 even when some points do not converge (default: exit 3).
    #[arg(long)]
    pub allow_failures: bool,
    /// Trajectory parameters.
    #[command(flatten)]
    pub experiment: ExperimentArgs,
    /// Solver settings.
    #[command(flatten)]
    pub settings: SettingsArgs,
}

/// `jointly bench`.
#[derive(Debug, Args)]
pub struct BenchArgs {
    /// The model (`--task pose` for full-pose targets).
    #[command(flatten)]
    pub model: ModelArgs,
    /// CSV of targets, one per row: `x,y,z,qw,qx,qy,qz` or `x,y,z`
    /// (blank lines and lines starting with `#` are skipped).
    #[arg(long, value_name = "FILE")]
    pub targets: Option<String>,
    /// Number of random reachable targets (without --targets), 1 to 1000000.
    #[arg(long, value_name = "N", default_value = "1000", value_parser = parse_targets)]
    pub n: usize,
    /// Seed posture, one value per variable (rad or m; default: the middle
    /// of the joint ranges). Values outside the limits are clamped, with a
    /// warning.
    #[arg(long, value_name = "a,b,…", allow_hyphen_values = true, value_parser = parse_posture_list)]
    pub seed_q: Option<Values>,
    /// Time budget per target, 1 to 60000000 µs.
    #[arg(long, value_name = "US", default_value = "5000", value_parser = parse_timeout)]
    pub timeout_us: u64,
    /// Iteration budget per target, 1 to 10000000, instead of the time
    /// budget: the answers then do not depend on the machine's load.
    #[arg(long, value_name = "N", value_parser = parse_budget_iterations, conflicts_with = "timeout_us")]
    pub budget_iterations: Option<usize>,
    /// Worker threads, 1 to 256 (default: one per core).
    #[arg(long, value_name = "K", value_parser = parse_threads)]
    pub threads: Option<usize>,
    /// RNG seed of the random targets and restarts.
    #[arg(long, value_name = "N", default_value_t = 1)]
    pub rng_seed: u64,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
    /// Also write `bench.csv` (one row per target: restarts, iterations,
    /// time, status) and `histogram.png`/`.svg` (time per target in t_FKJ)
    /// into this directory.
    #[arg(long, value_name = "DIR", value_parser = parse_out)]
    pub out: Option<String>,
    /// Exit 0 even when some targets are not solved (default: exit 3).
    #[arg(long)]
    pub allow_failures: bool,
}
