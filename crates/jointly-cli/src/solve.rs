//! `jointly solve <model> --target=[link=]x,y,z[,qw,qx,qy,qz]… [--solver …]
//! [--seed-q=q…] [--dt S] [--json]`: one IK solve (one `--target` per link
//! task); exit 3 when it does not converge.

use std::collections::BTreeMap;
use std::fmt::Write;
use std::sync::Arc;

use jointly::core::solver::{ConstraintErrors, Goal, Target};
use jointly::core::task::TaskKind;
use jointly::core::warning::{Range, Value};
use jointly::core::{KinematicState, Model, Warning};
use serde::Serialize;

use crate::args::SolveArgs;
use crate::report::{self, CliError, Outcome, num};

#[derive(Serialize)]
struct SolveJson<'a> {
    status: &'a str,
    /// Every movable joint of the chain (eliminated mimics included).
    joints: Vec<&'a str>,
    /// Their values at the solution (rad or m).
    q: &'a [f64],
    /// The variables of q (what `--seed-q` takes).
    variables: Vec<&'a str>,
    /// Their values (rad or m).
    variable_q: &'a [f64],
    iterations: usize,
    /// Largest position error over the link tasks (m).
    task_error: f64,
    /// Largest orientation error (rad).
    orientation_error: f64,
    /// Residual of each constraint (rad, or m for prismatic joints).
    constraint_errors: BTreeMap<&'a str, f64>,
    /// Each link task's errors at the solution, from the forward kinematics.
    tasks: Vec<TaskError>,
    time_us: f64,
}

/// One link task's errors at the solution, recomputed from the forward
/// kinematics of q.
#[derive(Serialize)]
struct TaskError {
    task: String,
    link: String,
    /// Distance to the goal position (m; absent for an orientation task).
    #[serde(skip_serializing_if = "Option::is_none")]
    position_error: Option<f64>,
    /// Angle to the goal orientation (rad; absent for a position goal).
    #[serde(skip_serializing_if = "Option::is_none")]
    orientation_error: Option<f64>,
}

/// The errors of every link task of `model` at `state` for `target`.
fn task_errors(model: &Model, state: &KinematicState, target: &Target) -> Vec<TaskError> {
    let chain = model.chain();
    let mut out = Vec::new();
    for (task, goal) in model.link_tasks().iter().zip(target.goals()) {
        let Some(frame) = task.link_id().and_then(|l| chain.try_link_frame(state, l)) else {
            continue;
        };
        let position_error = (task.kind() != TaskKind::Orientation)
            .then(|| (goal.position - frame.translation).norm());
        let orientation_error = goal.orientation.map(|r| {
            let d = r.transpose() * frame.rotation;
            let c = ((d.trace() - 1.0) / 2.0).clamp(-1.0, 1.0);
            c.acos()
        });
        out.push(TaskError {
            task: task.name().to_string(),
            link: task.link().unwrap_or("").to_string(),
            position_error,
            orientation_error,
        });
    }
    out
}

/// The target of `solve`: one goal per link task, in the model's order.
fn target(model: &Model, args: &SolveArgs) -> Result<Target, CliError> {
    let per_task = report::per_task(model, "--target", &args.target)?;
    let goals: Vec<Goal> = per_task.iter().map(|t| *t.first()).collect();
    Target::from_goals(goals).ok_or_else(|| CliError::usage("--target: give at least one target"))
}

/// Clamps a seed posture into the joint limits; one
/// [`Warning::SeedClamped`] per value moved.
pub fn clamp_seed(model: &Model, q: &mut [f64]) -> Vec<Warning> {
    let chain = model.chain();
    let mut out = Vec::new();
    for (i, (v, l)) in q.iter_mut().zip(chain.limits()).enumerate() {
        if !l.contains(*v) {
            let j = chain.variable_joint(i);
            out.push(Warning::SeedClamped {
                joint: j.name.clone(),
                value: Value {
                    value: *v,
                    angular: j.is_angular(),
                },
                limits: Range {
                    lower: l.lower,
                    upper: l.upper,
                    angular: j.is_angular(),
                },
            });
            *v = l.clamp(*v);
        }
    }
    out
}

/// The warning for an answer converged on its task with a coupling not
/// held (`jik`, `pg` do not enforce the couplings, `qp-soft` weighs them
/// against the task): the largest residual and its constraint. `None` for
/// `cpg`, whose convergence includes its own joint tolerance, and when
/// every residual is within [`report::COUPLING_HELD`].
fn couplings_not_held(solver: &str, residuals: &ConstraintErrors) -> Option<String> {
    if solver == "cpg" {
        return None;
    }
    let (name, v) = residuals
        .iter()
        .filter(|(_, v)| v.abs() > report::COUPLING_HELD)
        .max_by(|a, b| a.1.abs().total_cmp(&b.1.abs()))?;
    Some(format!(
        "warning: converged on the task, but the couplings are not held: residual {v:.3e} \
         (rad, or m) on '{name}'; {solver} does not enforce them (priority, qp and hqp hold \
         them to 1e-10, cpg to its joint tolerance)"
    ))
}

/// Runs `jointly solve`.
pub fn run(args: &SolveArgs) -> Result<Outcome, CliError> {
    let loaded = args.model.load()?;
    let model = Arc::new(loaded.model);
    report::warn_all(model.warnings());
    let mut q = match &args.seed_q {
        Some(v) => {
            let mut q = report::posture("--seed-q", &v.0, model.chain())?;
            report::warn_all(&clamp_seed(&model, &mut q));
            q
        }
        None => model.home().to_vec(),
    };
    let mut config = args.settings.config();
    config.settings = config.settings.with_dt(args.dt);
    let target = target(&model, args)?;
    let mut solver = args.solver.build_with(Arc::clone(&model), &config)?;
    let seed = q.clone();
    let report = solver.solve(&mut q, &target)?;
    let chain = model.chain();
    let mut state = chain.state();
    chain.update(&mut state, &q)?;
    let joints: Vec<&str> = chain.joints().iter().map(|j| j.name.as_str()).collect();
    let values = state.joint_values();
    let tasks = task_errors(&model, &state, &target);
    let outcome = Outcome::from_failures(usize::from(!report.status.is_converged()));
    if report.status.is_converged()
        && let Some(w) = couplings_not_held(args.solver.as_str(), &report.constraint_errors)
    {
        report::eprint_line(&w);
    }
    if args.json {
        let out = SolveJson {
            status: report.status.as_str(),
            joints,
            q: values,
            variables: chain.variable_names().collect(),
            variable_q: &q,
            iterations: report.iterations,
            task_error: report.position_error,
            orientation_error: report.orientation_error,
            constraint_errors: report.constraint_errors.iter().collect(),
            tasks,
            time_us: report.time.as_secs_f64() * 1e6,
        };
        let text = jointly::eval::output::to_json(&out, false)?;
        report::print(&format!("{text}\n"))?;
        return Ok(outcome);
    }
    let mut s = String::new();
    let _ = writeln!(
        s,
        "solver: {}  status: {}  iterations: {}  time: {:.1} µs",
        args.solver,
        report.status,
        report.iterations,
        report.time.as_secs_f64() * 1e6
    );
    // an orientation error only where a goal asks for an orientation
    let oriented = tasks.iter().any(|t| t.orientation_error.is_some());
    let _ = write!(s, "position error: {:.3e} m", report.position_error);
    if oriented {
        let _ = write!(
            s,
            "  orientation error: {:.3e} rad ({:.3e}°)",
            report.orientation_error,
            report.orientation_error.to_degrees()
        );
    }
    s.push('\n');
    if tasks.len() > 1 {
        for t in &tasks {
            let _ = write!(s, "  task {} ({}):", t.task, t.link);
            if let Some(p) = t.position_error {
                let _ = write!(s, " position error {p:.3e} m");
            }
            if let Some(o) = t.orientation_error {
                let _ = write!(
                    s,
                    " orientation error {o:.3e} rad ({:.3e}°)",
                    o.to_degrees()
                );
            }
            s.push('\n');
        }
    }
    let width = joints.iter().map(|n| n.chars().count()).max().unwrap_or(0);
    for (j, v) in chain.joints().iter().zip(values) {
        let unit = if j.kind.is_angular() { "rad" } else { "m" };
        let _ = writeln!(s, "  {:width$}  {} {unit}", j.name, num(*v));
    }
    for (name, v) in report.constraint_errors.iter() {
        let _ = writeln!(
            s,
            "  constraint {name}: residual {v:.3e} (rad, or m for a prismatic joint)"
        );
    }
    if !report.status.is_converged() {
        let _ = writeln!(
            s,
            "did not converge ({}): q is the best iterate",
            report.status
        );
        // with --dt the answer is one time step from the (clamped) seed
        let mut start = seed;
        let _ = clamp_seed(&model, &mut start); // already warned of, before the solve
        if let Some(dt) = args.dt
            && let Some((joint, bound)) = crate::summary::at_velocity_bound(&model, &start, &q, dt)
        {
            let _ = writeln!(
                s,
                "joint '{joint}' moved its whole velocity limit × --dt ({bound}): the target may be beyond one time step"
            );
        }
    }
    report::print(&s)?;
    Ok(outcome)
}
