//! `jointly solve <model> --target=x,y,z[,qw,qx,qy,qz] [--solver …]
//! [--seed-q=q…] [--dt S] [--json]`: one IK solve; exit 3 when it does not
//! converge.

use std::collections::BTreeMap;
use std::fmt::Write;
use std::sync::Arc;

use jointly::core::warning::{Range, Value};
use jointly::core::{Model, Warning};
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
    time_us: f64,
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
    let mut solver = args.solver.build_with(Arc::clone(&model), &config)?;
    let report = solver.solve(&mut q, &args.target)?;
    let chain = model.chain();
    let mut state = chain.state();
    chain.update(&mut state, &q)?;
    let joints: Vec<&str> = chain.joints().iter().map(|j| j.name.as_str()).collect();
    let values = state.joint_values();
    let outcome = Outcome::from_failures(usize::from(!report.status.is_converged()));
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
    let _ = writeln!(
        s,
        "position error: {:.3e} m  orientation error: {:.3e} rad ({:.3e}°)",
        report.position_error,
        report.orientation_error,
        report.orientation_error.to_degrees()
    );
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
    }
    report::print(&s)?;
    Ok(outcome)
}
