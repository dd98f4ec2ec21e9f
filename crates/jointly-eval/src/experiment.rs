//! The paper's experiment (Section IV, Table I) on any model: circle at
//! constant and variable speed and square at constant speed, each in the
//! frontal, sagittal and horizontal planes through the home hand position,
//! tracked by every solver; metrics aggregated over the planes.

use std::sync::Arc;

use jointly_core::solver::Settings;
use jointly_core::{Model, TaskKind};
use serde::Serialize;

use crate::metrics::{RunData, RunMetrics};
use crate::names::named_enum;
use crate::runner::{Run, SolverName, SolverSpec, track_tasks};
use crate::trajectory::{Plane, Shape, Speed, Trajectory, TrajectorySpec, generate};

named_enum! {
    /// One of Table I's three blocks.
    #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
    #[serde(rename_all = "kebab-case")]
    pub enum Experiment: "experiment" {
        /// Circle, constant speed.
        CircleConstant = "circle-constant",
        /// Circle, variable speed.
        CircleVariable = "circle-variable",
        /// Square, constant speed.
        SquareConstant = "square-constant",
    }
}

impl Experiment {
    /// Title as in Table I.
    pub fn title(self) -> &'static str {
        match self {
            Self::CircleConstant => "Circular Shape - Constant Speed",
            Self::CircleVariable => "Circular Shape - Variable Speed",
            Self::SquareConstant => "Square Shape - Constant Speed",
        }
    }

    /// Shape and speed.
    pub fn shape_speed(self) -> (Shape, Speed) {
        match self {
            Self::CircleConstant => (Shape::Circle, Speed::Constant),
            Self::CircleVariable => (Shape::Circle, Speed::Variable),
            Self::SquareConstant => (Shape::Square, Speed::Constant),
        }
    }
}

/// Trajectory parameters shared by every run of an experiment.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExperimentSpec {
    /// Circle diameter / square side (m). Default 0.15 (paper).
    pub size: f64,
    /// Samples per trajectory. Default [`TrajectorySpec`]'s.
    pub points: usize,
    /// Duration (s). Default [`TrajectorySpec`]'s.
    pub duration: f64,
    /// RNG seed of the variable-speed sampling.
    pub seed: u64,
    /// Centre override (default: the path starts at the home hand position).
    pub center: Option<[f64; 3]>,
}

impl Default for ExperimentSpec {
    fn default() -> Self {
        let t = TrajectorySpec::default();
        Self {
            size: t.size,
            points: t.points,
            duration: t.duration,
            seed: t.seed,
            center: None,
        }
    }
}

/// The home tip position of a model (the start of every built-in path).
///
/// # Errors
/// Never for a model built by `Model::builder` (its home is finite); the
/// core's error otherwise.
pub fn home_position(model: &Model) -> std::result::Result<[f64; 3], jointly_core::SolveError> {
    Ok(model.chain().fk(model.home())?.translation.into())
}

/// The home tip orientation of a model as a unit quaternion `[w, x, y, z]`
/// with `w ≥ 0`: what the built-in paths hold for a pose task.
///
/// # Errors
/// As [`home_position`].
pub fn home_orientation(model: &Model) -> std::result::Result<[f64; 4], jointly_core::SolveError> {
    Ok(model.chain().fk(model.home())?.wxyz())
}

/// True when the model's (first) link task has an orientation part: the
/// built-in paths are then full poses holding the home orientation.
pub fn holds_orientation(model: &Model) -> bool {
    matches!(model.task_kind(), TaskKind::Pose | TaskKind::Orientation)
}

/// A link's home position (m) and orientation `[w, x, y, z]` (w ≥ 0).
pub type HomeFrame = ([f64; 3], [f64; 4]);

/// The home frame of every link task of `model` (position in m and
/// orientation `[w, x, y, z]` with w ≥ 0), in the model's task order.
///
/// # Errors
/// A home posture whose forward kinematics fails, or a task whose link is
/// not on the chain.
pub fn home_frames(model: &Model) -> std::result::Result<Vec<HomeFrame>, ExperimentError> {
    let chain = model.chain();
    let mut state = chain.state();
    chain.update(&mut state, model.home())?;
    model
        .link_tasks()
        .iter()
        .map(|t| {
            let f = t
                .link_id()
                .and_then(|l| chain.try_link_frame(&state, l))
                .ok_or_else(|| ExperimentError::Trajectories {
                    task: t.name().to_string(),
                    message: "the task's link is not on the model's chain".into(),
                })?;
            Ok((f.translation.into(), f.wxyz()))
        })
        .collect()
}

/// The trajectory of `experiment` in `plane` for `model`: the shape of
/// `spec` starting at the home tip position (or around `spec.center`), and
/// holding the home tip orientation when the model's task is a pose.
///
/// # Errors
/// An invalid `spec` ([`TrajectorySpec::validate`]: the message names the
/// field), or a home posture whose forward kinematics fails
/// ([`ExperimentError::Solve`]).
pub fn trajectory(
    model: &Model,
    experiment: Experiment,
    plane: Plane,
    spec: &ExperimentSpec,
) -> std::result::Result<Trajectory, ExperimentError> {
    let home = (home_position(model)?, home_orientation(model)?);
    shape_from(experiment, plane, spec, home, holds_orientation(model))
}

/// The trajectories of `experiment` in `plane`, one per link task of
/// `model` in task order: the same shape, each starting at its link's
/// home position (or around `spec.center`) and holding its home
/// orientation for a pose or orientation task.
///
/// # Errors
/// As [`trajectory`] and [`home_frames`].
pub fn trajectories(
    model: &Model,
    experiment: Experiment,
    plane: Plane,
    spec: &ExperimentSpec,
) -> std::result::Result<Vec<Trajectory>, ExperimentError> {
    home_frames(model)?
        .into_iter()
        .zip(model.link_tasks())
        .map(|(home, task)| {
            let pose = matches!(task.kind(), TaskKind::Pose | TaskKind::Orientation);
            shape_from(experiment, plane, spec, home, pose)
        })
        .collect()
}

/// The shape of `experiment` in `plane` from `home` (position, `[w, x, y,
/// z]`), holding the orientation when `pose`.
fn shape_from(
    experiment: Experiment,
    plane: Plane,
    spec: &ExperimentSpec,
    home: HomeFrame,
    pose: bool,
) -> std::result::Result<Trajectory, ExperimentError> {
    let (shape, speed) = experiment.shape_speed();
    let mut t = TrajectorySpec::new(shape, plane, home.0)
        .with_speed(speed)
        .with_seed(spec.seed);
    t.size = spec.size;
    t.points = spec.points;
    t.duration = spec.duration;
    t.center = spec.center;
    if pose {
        t = t.with_orientation(home.1);
    }
    Ok(generate(&t)?)
}

/// All runs of one experiment for one solver (one per plane).
#[derive(Debug, Clone)]
pub struct ExperimentRuns {
    /// Which block.
    pub experiment: Experiment,
    /// Which solver.
    pub solver: SolverName,
    /// One run per plane, in [`Plane::ALL`] order, with its trajectories
    /// (one per link task, in the model's task order).
    pub runs: Vec<(Plane, Vec<Trajectory>, Run)>,
}

impl ExperimentRuns {
    /// Metrics aggregated over the planes (Table I).
    pub fn metrics(&self) -> RunMetrics {
        let data: Vec<&RunData> = self.runs.iter().map(|(_, _, r)| &r.data).collect();
        RunMetrics::from_runs(&data)
    }
}

/// Runs `experiments` × `solvers` × the three planes. `progress` is called
/// once per trajectory point solved.
///
/// # Errors
/// An invalid trajectory spec, a solver that cannot be built, or a solve
/// that fails on its input.
pub fn run_all(
    model: &Arc<Model>,
    experiments: &[Experiment],
    solvers: &[SolverSpec<'_>],
    settings: Settings,
    spec: &ExperimentSpec,
    progress: &mut dyn FnMut(),
) -> std::result::Result<Vec<ExperimentRuns>, ExperimentError> {
    let mut out = Vec::new();
    for &experiment in experiments {
        let trajs: Vec<(Plane, Vec<Trajectory>)> = Plane::ALL
            .iter()
            .map(|&p| trajectories(model, experiment, p, spec).map(|t| (p, t)))
            .collect::<std::result::Result<_, ExperimentError>>()?;
        for spec in solvers {
            let mut runs = Vec::new();
            for (plane, traj) in &trajs {
                let run = track_tasks(model, spec, settings, traj, progress)?;
                runs.push((*plane, traj.clone(), run));
            }
            out.push(ExperimentRuns {
                experiment,
                solver: spec.name.clone(),
                runs,
            });
        }
    }
    Ok(out)
}

/// Errors of an experiment run.
#[derive(Debug, thiserror::Error)]
pub enum ExperimentError {
    /// A bad trajectory parameter.
    #[error(transparent)]
    Trajectory(#[from] crate::trajectory::TrajectoryError),
    /// A solver or model error.
    #[error(transparent)]
    Core(#[from] jointly_core::Error),
    /// The home tip position could not be computed.
    #[error(transparent)]
    Solve(#[from] jointly_core::SolveError),
    /// A sample row of another width than the run's (internal: every row of a
    /// run has the chain's width).
    #[error("internal error: {0}")]
    Samples(#[from] crate::metrics::SampleWidth),
    /// A result that is not a finite number (refused rather than written as
    /// `null`).
    #[error("internal error: the result '{key}' is not a finite number")]
    NonFinite {
        /// The key path of the value.
        key: String,
    },
    /// Trajectories that do not fit the model's link tasks: not one per
    /// task, or not on one time line.
    #[error("trajectories for task `{task}`: {message}")]
    Trajectories {
        /// The task at fault (or every task, comma-separated, for a count
        /// mismatch).
        task: String,
        /// What is wrong and how to fix it.
        message: String,
    },
    /// Writing an output file failed.
    #[error("{path}: {message}")]
    Io {
        /// The file.
        path: String,
        /// What went wrong.
        message: String,
    },
}

/// The paper's Table I: (experiment, solver name, I# median, IQR, E3D mm,
/// Eθ1 deg, Eθ2 deg, S_M).
pub const PAPER_TABLE_I: [(Experiment, &str, [f64; 6]); 9] = [
    (
        Experiment::CircleConstant,
        "jik",
        [1.0, 0.0, 0.0032, 8.100, 17.44, 0.004],
    ),
    (
        Experiment::CircleConstant,
        "pg",
        [1.0, 0.0, 0.0034, 0.207, 0.387, 0.015],
    ),
    (
        Experiment::CircleConstant,
        "cpg",
        [4.0, 1.0, 0.0027, 0.049, 0.050, 1.060],
    ),
    (
        Experiment::CircleVariable,
        "jik",
        [1.0, 0.0, 0.0116, 8.140, 17.45, 9.946],
    ),
    (
        Experiment::CircleVariable,
        "pg",
        [1.0, 0.0, 0.0107, 0.254, 0.494, 10.58],
    ),
    (
        Experiment::CircleVariable,
        "cpg",
        [3.0, 2.0, 0.0072, 0.050, 0.049, 15.03],
    ),
    (
        Experiment::SquareConstant,
        "jik",
        [1.0, 0.0, 0.0052, 9.006, 22.13, 0.448],
    ),
    (
        Experiment::SquareConstant,
        "pg",
        [1.0, 0.0, 0.0063, 0.235, 0.453, 0.555],
    ),
    (
        Experiment::SquareConstant,
        "cpg",
        [4.0, 3.0, 0.0001, 0.035, 0.050, 1.827],
    ),
];

/// The paper's numbers for one row, if the paper has that row.
pub fn paper_row(experiment: Experiment, solver: &str) -> Option<[f64; 6]> {
    PAPER_TABLE_I
        .iter()
        .find(|(e, s, _)| *e == experiment && *s == solver)
        .map(|(_, _, v)| *v)
}
