//! Tracking a trajectory with a solver, point by point from the previous
//! point's solution, and collecting the raw series behind the metrics.

use std::collections::BTreeMap;
use std::sync::Arc;

use jointly_core::solver::{Report, Settings, Target};
use jointly_core::{Model, Result};

use crate::metrics::{RunData, RunMetrics};
use crate::solvers::SolverKind;
use crate::trajectory::Trajectory;

/// One solver run over one trajectory: the raw series and the joint table.
#[derive(Debug, Clone)]
pub struct Run {
    /// Which solver.
    pub solver: SolverKind,
    /// Raw per-point series (constraint residuals in degrees for angular
    /// dependent joints, metres for prismatic ones).
    pub data: RunData,
    /// Status of each point's solve (`converged`, `max_iterations`, …).
    pub statuses: Vec<&'static str>,
}

impl Run {
    /// Table I metrics of this run.
    pub fn metrics(&self) -> RunMetrics {
        RunMetrics::from_run(&self.data)
    }
}

/// Display factor of a constraint residual: degrees for angular dependent
/// joints, 1 (metres) for prismatic ones.
pub fn residual_scale(model: &Model, constraint: usize) -> f64 {
    let dep = model
        .constraints
        .iter()
        .nth(constraint)
        .map(|c| c.dependent());
    match dep {
        Some(d) if model.chain.variable_joint(d).kind.is_angular() => 180.0 / std::f64::consts::PI,
        _ => 1.0,
    }
}

/// Tracks `trajectory` with `solver` from the model's home posture. The
/// time step of the trajectory is used as the QP's velocity-limit `dt`.
/// `progress` is called once per point.
///
/// # Errors
/// A solver error (non-finite input, dimension mismatch).
pub fn track(
    model: &Arc<Model>,
    solver: SolverKind,
    settings: Settings,
    trajectory: &Trajectory,
    progress: &mut dyn FnMut(),
) -> Result<Run> {
    let mut settings = settings;
    if trajectory.t.len() > 1 {
        let dt = (trajectory.t[trajectory.t.len() - 1] - trajectory.t[0])
            / (trajectory.t.len() - 1) as f64;
        if dt.is_finite() && dt > 0.0 {
            settings.dt = dt;
        }
    }
    let mut s = solver.build(Arc::clone(model), settings);
    let mut q = model.home.clone();
    let mut report = Report::for_model(model);
    let mut state = model.chain.state();
    let names: Vec<String> = model.constraints.names().iter().cloned().collect();
    let scales: Vec<f64> = (0..names.len()).map(|k| residual_scale(model, k)).collect();
    let mut residuals: BTreeMap<String, Vec<f64>> =
        names.iter().map(|n| (n.clone(), Vec::new())).collect();
    let n = trajectory.len();
    let mut data = RunData {
        iterations: Vec::with_capacity(n),
        targets: Vec::with_capacity(n),
        reached: Vec::with_capacity(n),
        constraint_residuals: BTreeMap::new(),
        t: trajectory.t.clone(),
        q: Vec::with_capacity(n),
    };
    let mut statuses = Vec::with_capacity(n);
    for (k, p) in trajectory.positions.iter().enumerate() {
        let target = match &trajectory.orientations {
            Some(o) => Target::pose(*p, o[k]),
            None => Target::position(*p),
        };
        s.solve_into(&mut q, &target, &mut report)?;
        model.chain.update(&mut state, &q)?;
        data.iterations.push(report.iterations);
        data.targets.push(*p);
        data.reached.push(state.tip().translation.into());
        for ((name, v), scale) in names
            .iter()
            .zip(report.constraint_errors.values())
            .zip(&scales)
        {
            if let Some(series) = residuals.get_mut(name) {
                series.push(v * scale);
            }
        }
        data.q.push(q.clone());
        statuses.push(report.status.as_str());
        progress();
    }
    data.constraint_residuals = residuals;
    Ok(Run {
        solver,
        data,
        statuses,
    })
}
