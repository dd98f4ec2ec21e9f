//! `jointly fk <model> [--q a,b,…] [--json]`: the tip pose and the geometric
//! Jacobian (rows vx vy vz wx wy wz at the tip origin, base axes).

use std::fmt::Write;

use jointly::core::Chain;
use serde::Serialize;

use crate::args::FkArgs;
use crate::report::{self, CliError, num};

/// The `--json` output, keys in this order.
#[derive(Serialize)]
struct FkJson<'a> {
    joints: &'a [&'a str],
    position: [f64; 3],
    rotation: &'a [Vec<f64>],
    quaternion: [f64; 4],
    jacobian: &'a [Vec<f64>],
}

/// Parses `--q`: comma-separated finite numbers, one per variable of q.
pub fn parse_q(text: Option<&str>, chain: &Chain) -> Result<Vec<f64>, CliError> {
    let n = chain.dof();
    let Some(text) = text else {
        return Ok(vec![0.0; n]);
    };
    let names = || chain.variable_names().collect::<Vec<_>>().join(", ");
    let items: Vec<&str> = if text.trim().is_empty() {
        Vec::new()
    } else {
        text.split(',').map(str::trim).collect()
    };
    let mut q = Vec::with_capacity(items.len());
    for (i, item) in items.iter().enumerate() {
        let v: f64 = item
            .parse()
            .map_err(|_| CliError(format!("--q: item {} '{item}' is not a number", i + 1)))?;
        if !v.is_finite() {
            return Err(CliError(format!(
                "--q: item {} '{item}' is not a finite number",
                i + 1
            )));
        }
        q.push(v);
    }
    if q.len() != n {
        return Err(CliError(format!(
            "--q has {} values, expected {n} (joints: {})",
            q.len(),
            names()
        )));
    }
    Ok(q)
}

/// Runs `jointly fk`.
pub fn run(args: &FkArgs) -> Result<(), CliError> {
    let loaded = args.model.load()?;
    let chain = &loaded.model.chain();
    let q = parse_q(args.q.as_deref(), chain)?;
    let mut state = chain.state();
    chain.update(&mut state, &q)?;
    let tip = *state.tip();
    let n = chain.dof();
    let mut jac = jointly::nalgebra::Matrix6xX::zeros(n);
    chain.tip_jacobian_into(&state, &mut jac);
    let rows: Vec<Vec<f64>> = (0..6)
        .map(|r| (0..n).map(|c| jac[(r, c)]).collect())
        .collect();
    let quat = tip.quaternion();
    // Sign convention: w >= 0.
    let s = if quat.w < 0.0 { -1.0 } else { 1.0 };
    let wxyz = [s * quat.w, s * quat.i, s * quat.j, s * quat.k];
    let rot: Vec<Vec<f64>> = (0..3)
        .map(|r| (0..3).map(|c| tip.rotation[(r, c)]).collect())
        .collect();
    let pos = [tip.translation.x, tip.translation.y, tip.translation.z];
    let names: Vec<&str> = chain.variable_names().collect();
    for w in &loaded.warnings {
        eprintln!("warning: {w}");
    }
    if args.json {
        let v = FkJson {
            joints: &names,
            position: pos,
            rotation: &rot,
            quaternion: wxyz,
            jacobian: &rows,
        };
        let text = serde_json::to_string(&v).map_err(|e| CliError(format!("JSON: {e}")))?;
        return report::print(&format!("{text}\n"));
    }
    let mut out = String::new();
    let _ = writeln!(
        out,
        "model: {} ({} -> {})",
        loaded.model.name(),
        chain.base(),
        chain.tip()
    );
    let _ = writeln!(out, "q:");
    let width = names.iter().map(|n| n.len()).max().unwrap_or(0);
    for (v, name) in names.iter().enumerate() {
        let j = chain.variable_joint(v);
        let _ = writeln!(out, "  {name:width$}  {}", report::value(&j.kind, q[v]));
    }
    let _ = writeln!(out, "position: {}", report::vec3(&pos));
    let _ = writeln!(out, "quaternion (w, x, y, z): {}", report::vec3(&wxyz));
    let _ = writeln!(out, "rotation:");
    for r in &rot {
        let _ = writeln!(out, "  {}", report::vec3(r));
    }
    let _ = writeln!(
        out,
        "jacobian (rows vx vy vz wx wy wz; columns {}):",
        names.join(", ")
    );
    for (label, r) in ["vx", "vy", "vz", "wx", "wy", "wz"].iter().zip(&rows) {
        let cells: Vec<String> = r.iter().map(|x| format!("{:>10}", num(*x))).collect();
        let _ = writeln!(out, "  {label} {}", cells.join(" "));
    }
    report::print(&out)
}
