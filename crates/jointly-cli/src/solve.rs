//! `jointly solve <model> --target=x,y,z[,qw,qx,qy,qz] [--solver …] [--seed=q…] [--json]`.

use std::collections::BTreeMap;
use std::fmt::Write;
use std::sync::Arc;

use jointly::core::solver::Target;
use serde::Serialize;

use crate::args::SolveArgs;
use crate::fk::parse_q;
use crate::report::{self, CliError, num, parse_list};

#[derive(Serialize)]
struct SolveJson<'a> {
    status: &'a str,
    q: &'a [f64],
    joints: Vec<&'a str>,
    iterations: usize,
    task_error: f64,
    orientation_error: f64,
    constraint_errors: BTreeMap<&'a str, f64>,
    time_us: f64,
}

/// Parses `--target`: 3 numbers (position) or 7 (position + quaternion w,x,y,z).
pub fn parse_target(text: &str) -> Result<Target, CliError> {
    let v = parse_list("--target", text)?;
    match v.len() {
        3 => Ok(Target::position([v[0], v[1], v[2]])),
        7 => {
            let norm = (v[3] * v[3] + v[4] * v[4] + v[5] * v[5] + v[6] * v[6]).sqrt();
            if norm < 1e-12 {
                return Err(CliError(
                    "--target: the quaternion (qw,qx,qy,qz) is zero".into(),
                ));
            }
            Ok(Target::pose([v[0], v[1], v[2]], [v[3], v[4], v[5], v[6]]))
        }
        n => Err(CliError(format!(
            "--target has {n} values, expected 3 (x,y,z) or 7 (x,y,z,qw,qx,qy,qz)"
        ))),
    }
}

/// Runs `jointly solve`.
pub fn run(args: &SolveArgs) -> Result<(), CliError> {
    let loaded = args.model.load()?;
    let model = Arc::new(loaded.model);
    let target = parse_target(&args.target)?;
    let mut q = match &args.seed {
        Some(s) => {
            parse_q(Some(s), model.chain()).map_err(|e| CliError(e.0.replace("--q", "--seed")))?
        }
        None => model.home().to_vec(),
    };
    let config = args.settings.settings()?;
    let mut solver = args.solver.build_with(Arc::clone(&model), &config)?;
    let report = solver.solve(&mut q, &target)?;
    let joints: Vec<&str> = model.chain().variable_names().collect();
    if args.json {
        let out = SolveJson {
            status: report.status.as_str(),
            q: &q,
            joints,
            iterations: report.iterations,
            task_error: report.position_error,
            orientation_error: report.orientation_error,
            constraint_errors: report.constraint_errors.iter().collect(),
            time_us: report.time.as_secs_f64() * 1e6,
        };
        let text = serde_json::to_string(&out).map_err(|e| CliError(e.to_string()))?;
        return report::print(&format!("{text}\n"));
    }
    let mut s = String::new();
    let _ = writeln!(
        s,
        "solver: {}  status: {}  iterations: {}  time: {:.1} µs",
        args.solver,
        report.status.as_str(),
        report.iterations,
        report.time.as_secs_f64() * 1e6
    );
    let _ = writeln!(
        s,
        "position error: {:.3e} m  orientation error: {:.3e} rad",
        report.position_error, report.orientation_error
    );
    for (name, v) in joints.iter().zip(&q) {
        let _ = writeln!(s, "  {name:<40} {}", num(*v));
    }
    for (name, v) in report.constraint_errors.iter() {
        let _ = writeln!(s, "  constraint {name}: residual {v:.3e}");
    }
    if let jointly::core::solver::Status::Infeasible(inf) = &report.status {
        let _ = writeln!(
            s,
            "  infeasible rows: equalities {:?}, lower bounds {:?}, upper bounds {:?}",
            inf.equalities, inf.lower_bounds, inf.upper_bounds
        );
    }
    report::print(&s)
}
