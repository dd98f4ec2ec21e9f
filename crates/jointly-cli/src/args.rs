//! Command-line arguments (clap derive). [`ModelArgs`] is shared by every
//! subcommand that works on a model and is flattened into each.

use clap::{Args, Parser, Subcommand, ValueEnum};
use jointly::core::solver::Settings;
use jointly::core::{MimicMode, TaskKind};
use jointly::eval::experiment::ExperimentSpec;
use jointly::eval::trajectory::{Plane, Speed};
use jointly::urdf::{LoadOptions, Loaded};
use jointly::{SolverConfig, SolverKind};

use crate::report::CliError;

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
    /// Mimic joints are removed from q (folded into their source).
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

/// The model to work on and how to cut its chain.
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
}

impl ModelArgs {
    /// Loads the model with these options.
    pub fn load(&self) -> Result<Loaded, CliError> {
        self.load_with_task(None)
    }

    /// Loads the model with these options and a task kind override.
    pub fn load_with_task(&self, task: Option<TaskKind>) -> Result<Loaded, CliError> {
        let options = LoadOptions {
            base: self.base.clone(),
            tip: self.tip.clone(),
            mimic: self.mimic.map(Into::into),
            task,
        };
        Ok(jointly::urdf::load(&self.model, &options)?)
    }
}

/// `jointly check`.
#[derive(Debug, Args)]
pub struct CheckArgs {
    /// The model.
    #[command(flatten)]
    pub model: ModelArgs,
}

/// `jointly fk`.
#[derive(Debug, Args)]
pub struct FkArgs {
    /// The model.
    #[command(flatten)]
    pub model: ModelArgs,
    /// Joint values, comma separated (rad or m), base to tip; default zeros.
    /// Negative values work as `--q=-0.1,0.2` and `--q -0.1,0.2`.
    #[arg(long, value_name = "a,b,…", allow_hyphen_values = true)]
    pub q: Option<String>,
    /// Print JSON: joints, position, rotation, quaternion (w,x,y,z), jacobian.
    #[arg(long)]
    pub json: bool,
}

fn parse_solver(s: &str) -> Result<SolverKind, String> {
    s.parse().map_err(|e: jointly::UnknownSolver| e.to_string())
}

/// Solver settings that every IK subcommand accepts.
#[derive(Debug, Clone, Args)]
pub struct SettingsArgs {
    /// Position tolerance thr_task (m).
    #[arg(long, value_name = "M", default_value_t = 1e-5)]
    pub task_tolerance: f64,
    /// Constraint tolerance thr_joint of CPG (degrees).
    #[arg(long, value_name = "DEG", default_value_t = 0.05)]
    pub joint_tolerance_deg: f64,
    /// Iteration cap per point.
    #[arg(long, value_name = "N", default_value_t = 100)]
    pub max_iterations: usize,
    /// Null-space gain k of PG/CPG.
    #[arg(long, value_name = "K", default_value_t = 1.0)]
    pub gain: f64,
    /// Use the exact gradient of H = ½Σc² in PG/CPG instead of the paper's Δq.
    #[arg(long)]
    pub exact_gradient: bool,
}

impl SettingsArgs {
    /// The solver settings.
    pub fn settings(&self) -> Result<SolverConfig, CliError> {
        for (flag, v) in [
            ("--task-tolerance", self.task_tolerance),
            ("--joint-tolerance-deg", self.joint_tolerance_deg),
            ("--gain", self.gain),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(CliError(format!(
                    "{flag} must be a positive finite number, got {v}"
                )));
            }
        }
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
        Ok(config)
    }
}

/// `jointly solve`.
#[derive(Debug, Args)]
pub struct SolveArgs {
    /// The model.
    #[command(flatten)]
    pub model: ModelArgs,
    /// Target `x,y,z` or `x,y,z,qw,qx,qy,qz` in base coordinates.
    #[arg(long, value_name = "x,y,z[,qw,qx,qy,qz]", allow_hyphen_values = true)]
    pub target: String,
    /// Solver: jik, pg, cpg, priority or qp.
    #[arg(long, default_value = "priority", value_parser = parse_solver)]
    pub solver: SolverKind,
    /// Seed posture (default: the model's home).
    #[arg(long, value_name = "a,b,…", allow_hyphen_values = true)]
    pub seed: Option<String>,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
    /// Solver settings.
    #[command(flatten)]
    pub settings: SettingsArgs,
}

fn parse_plane(s: &str) -> Result<Plane, String> {
    s.parse()
        .map_err(|e: jointly::eval::trajectory::ParseEnumError| e.to_string())
}

fn parse_speed(s: &str) -> Result<Speed, String> {
    s.parse()
        .map_err(|e: jointly::eval::trajectory::ParseEnumError| e.to_string())
}

/// A comma-separated list of solvers (`jik,pg,qp`).
#[derive(Debug, Clone)]
pub struct SolverList(pub Vec<SolverKind>);

fn parse_solvers(s: &str) -> Result<SolverList, String> {
    let v = SolverKind::parse_list(s).map_err(|e| e.to_string())?;
    if v.is_empty() {
        return Err("no solver given".into());
    }
    Ok(SolverList(v))
}

/// `jointly track`.
#[derive(Debug, Args)]
pub struct TrackArgs {
    /// The model.
    #[command(flatten)]
    pub model: ModelArgs,
    /// `circle`, `square`, or a CSV file (`t,x,y,z` or `t,x,y,z,qw,qx,qy,qz`).
    #[arg(long)]
    pub trajectory: String,
    /// Plane of the built-in shapes: frontal (y-z), sagittal (x-z), horizontal (x-y).
    #[arg(long, default_value = "frontal", value_parser = parse_plane)]
    pub plane: Plane,
    /// Speed profile: constant or variable.
    #[arg(long, default_value = "constant", value_parser = parse_speed)]
    pub speed: Speed,
    /// Circle diameter / square side (m).
    #[arg(long, default_value_t = 0.15)]
    pub size: f64,
    /// Samples (default 201).
    #[arg(long)]
    pub points: Option<usize>,
    /// Duration in seconds (default 10).
    #[arg(long)]
    pub duration: Option<f64>,
    /// Centre `x,y,z` (default: the path starts at the home tip position).
    #[arg(long, allow_hyphen_values = true)]
    pub center: Option<String>,
    /// RNG seed of the variable speed profile.
    #[arg(long, default_value_t = 42)]
    pub seed: u64,
    /// Solvers, comma separated.
    #[arg(long, default_value = "cpg", value_parser = parse_solvers)]
    pub solver: SolverList,
    /// Output directory.
    #[arg(long)]
    pub out: String,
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
    /// Samples per trajectory.
    #[arg(long, default_value_t = 201)]
    pub points: usize,
    /// Circle diameter / square side (m).
    #[arg(long, default_value_t = 0.15)]
    pub size: f64,
    /// RNG seed of the variable speed profile.
    #[arg(long, default_value_t = 42)]
    pub seed: u64,
}

impl ExperimentArgs {
    /// The experiment spec.
    pub fn spec(&self) -> ExperimentSpec {
        ExperimentSpec {
            points: self.points,
            size: self.size,
            seed: self.seed,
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
    /// Solvers, comma separated.
    #[arg(long, default_value = "jik,pg,cpg,priority,qp", value_parser = parse_solvers)]
    pub solvers: SolverList,
    /// Output directory.
    #[arg(long)]
    pub out: String,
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
    #[arg(long)]
    pub out: Option<String>,
    /// Trajectory parameters.
    #[command(flatten)]
    pub experiment: ExperimentArgs,
    /// Solver settings.
    #[command(flatten)]
    pub settings: SettingsArgs,
}

/// Task of `jointly bench`'s targets.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum BenchTask {
    /// Position and orientation.
    Pose,
    /// Position only.
    Position,
}

/// `jointly bench`.
#[derive(Debug, Args)]
pub struct BenchArgs {
    /// The model.
    #[command(flatten)]
    pub model: ModelArgs,
    /// CSV of targets, one per row: `x,y,z,qw,qx,qy,qz` or `x,y,z`
    /// (blank lines and lines starting with `#` are skipped).
    #[arg(long, value_name = "FILE")]
    pub targets: Option<String>,
    /// Number of random reachable targets (without --targets).
    #[arg(long, default_value_t = 1000)]
    pub n: usize,
    /// Seed posture (default: the middle of the joint ranges).
    #[arg(long, value_name = "a,b,…", allow_hyphen_values = true)]
    pub seed_q: Option<String>,
    /// Task of the targets (default: the model's task).
    #[arg(long, value_enum)]
    pub task: Option<BenchTask>,
    /// Time budget per target (µs).
    #[arg(long, value_name = "U", default_value_t = 5000)]
    pub timeout_us: u64,
    /// Worker threads (default: all cores).
    #[arg(long, value_name = "K")]
    pub threads: Option<usize>,
    /// RNG seed of the random targets and restarts.
    #[arg(long, default_value_t = 1)]
    pub rng_seed: u64,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}
