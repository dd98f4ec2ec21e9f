//! Tracking a trajectory with a solver, point by point from the previous
//! point's solution, and collecting the raw series behind the metrics.
//!
//! Experiments take any solver: a [`SolverSpec`] is a name, a label and a
//! factory, so a user's own `StepRule` gets `track`, `compare`, metrics and
//! plots like the built-in ones.

use std::borrow::Cow;
use std::collections::BTreeMap;
use std::sync::Arc;

use jointly_core::solver::{Report, Settings, Solver, Target};
use jointly_core::{Error, Model, ModelError};
use nalgebra::{Matrix3, Quaternion, Rotation3, UnitQuaternion};

use crate::experiment::ExperimentError;

use crate::metrics::{RunData, RunMetrics, Samples, TaskSeries};
use crate::trajectory::Trajectory;

/// A solver's short name and its label in tables.
#[derive(Debug, Clone, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct SolverName {
    name: String,
    label: String,
}

impl SolverName {
    /// A name and a label.
    pub fn new(name: &str, label: &str) -> Self {
        Self {
            name: name.to_string(),
            label: label.to_string(),
        }
    }
    /// The short name (`cpg`, `my-rule`).
    pub fn as_str(&self) -> &str {
        &self.name
    }
    /// The label in tables (`CPG-IK`).
    pub fn label(&self) -> &str {
        &self.label
    }
}

impl std::fmt::Display for SolverName {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.name)
    }
}

/// The factory of a [`SolverSpec`].
pub type SolverFactory<'a> =
    Box<dyn Fn(Arc<Model>, Settings) -> Result<Box<dyn Solver>, ModelError> + Send + Sync + 'a>;

/// How experiments build a solver for each trajectory (with that
/// trajectory's time step in the settings).
pub struct SolverSpec<'a> {
    /// Name and label.
    pub name: SolverName,
    /// Builds the solver.
    pub build: SolverFactory<'a>,
}

impl std::fmt::Debug for SolverSpec<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SolverSpec")
            .field("name", &self.name)
            .finish_non_exhaustive()
    }
}

impl<'a> SolverSpec<'a> {
    /// A spec from a name, a label and a factory.
    pub fn new(
        name: &str,
        label: &str,
        build: impl Fn(Arc<Model>, Settings) -> Result<Box<dyn Solver>, ModelError> + Send + Sync + 'a,
    ) -> Self {
        Self {
            name: SolverName::new(name, label),
            build: Box::new(build),
        }
    }
}

/// One solver run over one trajectory: the raw series and the joint table.
#[derive(Debug, Clone)]
pub struct Run {
    /// Which solver.
    pub solver: SolverName,
    /// Raw per-point series (constraint residuals in degrees for angular
    /// dependent joints, metres for prismatic ones; orientation errors in
    /// degrees; the status of each point's solve).
    pub data: RunData,
    /// The value of every movable joint of the chain at each point, in
    /// `model.chain().joints()` order: with `mimic = "eliminate"` this
    /// includes the eliminated joints, computed from their sources.
    pub joints: Samples,
}

impl Run {
    /// Table I metrics of this run.
    pub fn metrics(&self) -> RunMetrics {
        RunMetrics::from_run(&self.data)
    }
    /// Points whose solve did not converge.
    pub fn failed_points(&self) -> usize {
        self.data.failed_points()
    }
    /// Status of each point's solve (`converged`, `max_iterations`, …).
    pub fn statuses(&self) -> &[Cow<'static, str>] {
        &self.data.statuses
    }
}

/// Display factor of a constraint residual: degrees for angular dependent
/// joints, 1 (metres) for prismatic ones.
pub fn residual_scale(model: &Model, constraint: usize) -> f64 {
    let dep = model
        .constraints()
        .iter()
        .nth(constraint)
        .map(|c| c.dependent());
    match dep {
        Some(d) if model.chain().variable_joint(d).kind.is_angular() => {
            180.0 / std::f64::consts::PI
        }
        _ => 1.0,
    }
}

/// The mean time step of a trajectory, if it has one.
pub fn time_step(trajectory: &Trajectory) -> Option<f64> {
    let t = &trajectory.t;
    if t.len() < 2 {
        return None;
    }
    let dt = (t[t.len() - 1] - t[0]) / (t.len() - 1) as f64;
    (dt.is_finite() && dt > 0.0).then_some(dt)
}

/// Builds the solver of `spec` with the trajectory's time step in
/// `settings` (velocity limits then apply) and tracks `trajectory` from
/// the model's home posture. `progress` is called once per point.
///
/// # Errors
/// An invalid trajectory ([`Trajectory::validate`]), a solver that cannot
/// be built, or a solve that fails on its input (a target that does not fit
/// the model's tasks).
pub fn track(
    model: &Arc<Model>,
    spec: &SolverSpec<'_>,
    settings: Settings,
    trajectory: &Trajectory,
    progress: &mut dyn FnMut(),
) -> Result<Run, ExperimentError> {
    track_tasks(
        model,
        spec,
        settings,
        std::slice::from_ref(trajectory),
        progress,
    )
}

/// [`track`] with one trajectory per link task of the model, in the
/// model's task order ([`Model::link_tasks`]), all on one time line.
///
/// With the trajectory's time step every point after the first is one
/// time step from the previous answer (each joint within v_max·dt of it);
/// the robot is taken to be at the first sample when the trajectory
/// starts, so a first point the bounded solve does not reach from home is
/// solved again from home without the time step.
///
/// # Errors
/// As [`track_tasks_with`], or a solver that cannot be built.
pub fn track_tasks(
    model: &Arc<Model>,
    spec: &SolverSpec<'_>,
    settings: Settings,
    trajectories: &[Trajectory],
    progress: &mut dyn FnMut(),
) -> Result<Run, ExperimentError> {
    check_trajectories(model, trajectories)?;
    let dt = trajectories.first().and_then(time_step);
    let mut solver = (spec.build)(Arc::clone(model), settings.with_dt(dt)).map_err(Error::from)?;
    // The robot is taken to be at the trajectory's first sample when it
    // starts: a first point the bounded solve does not reach from home is
    // solved again without the time step (built only then).
    let mut start = || (spec.build)(Arc::clone(model), settings.with_dt(None));
    let start: Option<&mut StartSolver<'_>> = if dt.is_some() { Some(&mut start) } else { None };
    track_from(
        model,
        solver.as_mut(),
        start,
        spec.name.clone(),
        trajectories,
        progress,
    )
}

/// Builds the solver of a trajectory's first point when the bounded one
/// does not reach it ([`track_tasks`]).
type StartSolver<'a> = dyn FnMut() -> Result<Box<dyn Solver>, ModelError> + 'a;

/// Checks that `trajectories` fit the model: one per link task, each valid,
/// all with the time stamps of the first.
fn check_trajectories(model: &Model, trajectories: &[Trajectory]) -> Result<(), ExperimentError> {
    let tasks = model.link_tasks();
    if trajectories.len() != tasks.len() {
        let names: Vec<&str> = tasks.iter().map(|t| t.name()).collect();
        return Err(ExperimentError::Trajectories {
            task: names.join(", "),
            message: format!(
                "the model has {} link task(s) ({}) but {} trajectory(ies) were given: give one per task",
                tasks.len(),
                names.join(", "),
                trajectories.len()
            ),
        });
    }
    for (task, tr) in tasks.iter().zip(trajectories) {
        tr.validate()?;
        let first = &trajectories[0];
        if tr.t.len() != first.t.len()
            || tr.t.iter().zip(&first.t).any(|(a, b)| (a - b).abs() > 1e-9)
        {
            return Err(ExperimentError::Trajectories {
                task: task.name().to_string(),
                message: format!(
                    "its {} samples are not on the time line of task `{}` ({} samples): every task's trajectory needs the same time stamps",
                    tr.t.len(),
                    tasks[0].name(),
                    first.t.len()
                ),
            });
        }
    }
    Ok(())
}

/// The angle in degrees between two rotations given as a unit quaternion
/// `[w, x, y, z]` and a rotation matrix (`2·atan2(|v|, |w|)` of the relative
/// quaternion: accurate near 0 and π).
pub fn orientation_error_deg(target_wxyz: [f64; 4], reached: &Matrix3<f64>) -> f64 {
    let t = UnitQuaternion::from_quaternion(Quaternion::new(
        target_wxyz[0],
        target_wxyz[1],
        target_wxyz[2],
        target_wxyz[3],
    ));
    let r = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(*reached));
    let d = t.inverse() * r;
    let v = d.imag().norm();
    (2.0 * v.atan2(d.w.abs())).to_degrees()
}

/// Tracks `trajectory` with an already built `solver` from the model's home
/// posture. Reached positions and orientation errors are computed from the
/// forward kinematics of the returned q, not taken from the solver's
/// report.
///
/// # Errors
/// An invalid trajectory ([`Trajectory::validate`]), or a solve that fails
/// on its input (a target that does not fit the model's tasks, e.g. a
/// position-only trajectory for a pose task).
pub fn track_with(
    model: &Model,
    solver: &mut dyn Solver,
    name: SolverName,
    trajectory: &Trajectory,
    progress: &mut dyn FnMut(),
) -> Result<Run, ExperimentError> {
    track_tasks_with(
        model,
        solver,
        name,
        std::slice::from_ref(trajectory),
        progress,
    )
}

/// [`track_with`] with one trajectory per link task, in the model's task
/// order ([`Model::link_tasks`]): point k's target has goal k of every
/// trajectory. Each task's reached pose comes from the forward kinematics
/// of its own link.
///
/// # Errors
/// Trajectories that are not one per link task or not on one time line
/// ([`ExperimentError::Trajectories`] naming the task), an invalid
/// trajectory, or a solve that fails on its input.
pub fn track_tasks_with(
    model: &Model,
    solver: &mut dyn Solver,
    name: SolverName,
    trajectories: &[Trajectory],
    progress: &mut dyn FnMut(),
) -> Result<Run, ExperimentError> {
    track_from(model, solver, None, name, trajectories, progress)
}

/// [`track_tasks_with`], with the first point solved again by `start`'s
/// solver (from home) when `solver` does not converge on it.
fn track_from(
    model: &Model,
    solver: &mut dyn Solver,
    mut start: Option<&mut StartSolver<'_>>,
    name: SolverName,
    trajectories: &[Trajectory],
    progress: &mut dyn FnMut(),
) -> Result<Run, ExperimentError> {
    check_trajectories(model, trajectories)?;
    let chain = model.chain();
    let tasks = model.link_tasks();
    let links: Vec<_> = tasks
        .iter()
        .map(|t| {
            t.link_id().ok_or_else(|| ExperimentError::Trajectories {
                task: t.name().to_string(),
                message: "the task has no link".into(),
            })
        })
        .collect::<Result<_, _>>()?;
    let mut q = model.home().to_vec();
    let mut report = Report::for_model(model);
    let mut state = chain.state();
    let names: Vec<String> = model.constraints().names().iter().cloned().collect();
    let scales: Vec<f64> = (0..names.len()).map(|k| residual_scale(model, k)).collect();
    let Some(first) = trajectories.first() else {
        return Ok(Run {
            solver: name,
            data: RunData::default(),
            joints: Samples::default(),
        });
    };
    let n = first.len();
    let mut residuals: BTreeMap<String, Vec<f64>> = names
        .iter()
        .map(|name| (name.clone(), Vec::with_capacity(n)))
        .collect();
    let mut data = RunData {
        iterations: Vec::with_capacity(n),
        tasks: tasks
            .iter()
            .zip(trajectories)
            .map(|(t, tr)| TaskSeries::with_capacity(t.name(), n, tr.orientations.is_some()))
            .collect(),
        constraint_residuals: BTreeMap::new(),
        t: first.t.clone(),
        q: Samples::with_capacity(n, q.len()),
        statuses: Vec::with_capacity(n),
    };
    let mut joints = Samples::with_capacity(n, chain.joints().len());
    // One target for the run, its goals set point by point (no allocation per point).
    let mut target: Option<Target> = None;
    for k in 0..n {
        let mut goals = Vec::new();
        for (g, tr) in trajectories.iter().enumerate() {
            let Some(t) = tr.target(k) else {
                break; // check_trajectories checked the lengths
            };
            match target.as_mut().and_then(|target| target.goal_mut(g)) {
                Some(goal) => *goal = *t.first(),
                None => goals.push(*t.first()),
            }
        }
        if target.is_none() {
            target = Target::from_goals(goals);
        }
        let Some(target) = &target else {
            break;
        };
        solver
            .solve_into(&mut q, target, &mut report)
            .map_err(Error::from)?;
        if k == 0
            && !report.status.is_converged()
            && let Some(build) = start.take()
        {
            q.copy_from_slice(model.home());
            build()
                .map_err(Error::from)?
                .solve_into(&mut q, target, &mut report)
                .map_err(Error::from)?;
        }
        // The solver's last evaluation was at its answer: its FK serves.
        let state = match solver.state_at(&q) {
            Some(at) => at,
            None => {
                chain.update(&mut state, &q).map_err(Error::from)?;
                &state
            }
        };
        data.iterations.push(report.iterations);
        for ((series, tr), &link) in data.tasks.iter_mut().zip(trajectories).zip(&links) {
            let frame =
                chain
                    .try_link_frame(state, link)
                    .ok_or_else(|| ExperimentError::Trajectories {
                        task: series.task.clone(),
                        message: "the task's link is not on the model's chain".into(),
                    })?;
            series.targets.push(tr.positions[k]);
            series.reached.push(frame.translation.into());
            if let Some(o) = &tr.orientations {
                series
                    .orientation_errors
                    .push(orientation_error_deg(o[k], &frame.rotation));
            }
        }
        for ((name, v), scale) in names
            .iter()
            .zip(report.constraint_errors.values())
            .zip(&scales)
        {
            if let Some(series) = residuals.get_mut(name) {
                series.push(v * scale);
            }
        }
        // (one buffer per series: nothing allocated per point; every row has
        // the chain's widths, so a push cannot fail)
        data.q.push(&q).map_err(ExperimentError::from)?;
        joints
            .push(state.joint_values())
            .map_err(ExperimentError::from)?;
        data.statuses.push(Cow::Borrowed(report.status.as_str()));
        progress();
    }
    data.constraint_residuals = residuals;
    Ok(Run {
        solver: name,
        data,
        joints,
    })
}
