//! `jointly fk <model> [--q a,b,…] [--json]`: the tip pose and the geometric
//! Jacobian (rows vx vy vz wx wy wz at the tip origin, base axes) at q
//! (default: the model's home), and the pose of every link task's link.
//!
//! `--q` has one value per variable of q; with `--mimic eliminate` the
//! eliminated mimic joints are not variables, but the output still lists
//! every movable joint of the chain with its value (computed from its
//! source). The Jacobian's columns are the variables.

use std::fmt::Write;

use serde::Serialize;

use crate::args::FkArgs;
use crate::report::{self, CliError, Outcome, num};

/// The `--json` output, keys in this order.
#[derive(Serialize)]
struct FkJson<'a> {
    /// Every movable joint on the chain, base to tip.
    joints: Vec<&'a str>,
    /// The value of each joint in `joints` (rad or m).
    q: &'a [f64],
    /// The variables of q (what `--q` gives; the Jacobian's columns).
    variables: Vec<&'a str>,
    position: [f64; 3],
    rotation: &'a [Vec<f64>],
    quaternion: [f64; 4],
    jacobian: &'a [Vec<f64>],
    /// The pose of each link task's link, in the model's task order.
    tasks: Vec<LinkPose>,
}

/// The pose of one link task's link.
#[derive(Serialize)]
struct LinkPose {
    task: String,
    link: String,
    position: [f64; 3],
    /// `[w, x, y, z]`, w ≥ 0.
    quaternion: [f64; 4],
}

/// What `fk` says on stderr about a q it computes as given: each value
/// outside its joint's limits and each coupling q breaks (above
/// [`report::COUPLING_HELD`]), named.
fn posture_warnings(
    model: &jointly::core::Model,
    state: &jointly::core::KinematicState,
    q: &[f64],
) -> Vec<String> {
    let chain = model.chain();
    let mut out = Vec::new();
    for (i, (v, l)) in q.iter().zip(chain.limits()).enumerate() {
        if !l.contains(*v) {
            let j = chain.variable_joint(i);
            out.push(format!(
                "warning: joint '{}' is at {}, outside its limits {} (forward kinematics computed as given)",
                j.name,
                report::value(&j.kind, *v),
                report::limits(&j.kind, l)
            ));
        }
    }
    let mut residuals = vec![0.0; model.constraints().len()];
    model
        .constraints()
        .residuals_into(chain, state, &mut residuals);
    for (name, r) in model.constraints().names().iter().zip(&residuals) {
        if r.abs() > report::COUPLING_HELD {
            out.push(format!(
                "warning: q breaks the coupling '{name}': residual {r:.3e} (rad, or m)"
            ));
        }
    }
    out
}

/// Runs `jointly fk`.
pub fn run(args: &FkArgs) -> Result<Outcome, CliError> {
    let loaded = args.model.load()?;
    let chain = loaded.model.chain();
    let q = match &args.q {
        Some(v) => report::posture("--q", &v.0, chain)?,
        None => loaded.model.home().to_vec(),
    };
    let mut state = chain.state();
    chain.update(&mut state, &q)?;
    let tip = *state.tip();
    let n = chain.dof();
    let mut jac = jointly::nalgebra::Matrix6xX::zeros(n);
    chain.tip_jacobian_into(&state, &mut jac);
    let rows: Vec<Vec<f64>> = (0..6)
        .map(|r| (0..n).map(|c| jac[(r, c)]).collect())
        .collect();
    let wxyz = tip.wxyz();
    let tasks: Vec<LinkPose> = loaded
        .model
        .link_tasks()
        .iter()
        .filter_map(|t| {
            let f = chain.try_link_frame(&state, t.link_id()?)?;
            Some(LinkPose {
                task: t.name().to_string(),
                link: t.link().unwrap_or("").to_string(),
                position: f.translation.into(),
                quaternion: f.wxyz(),
            })
        })
        .collect();
    let rot: Vec<Vec<f64>> = (0..3)
        .map(|r| (0..3).map(|c| tip.rotation[(r, c)]).collect())
        .collect();
    let pos = [tip.translation.x, tip.translation.y, tip.translation.z];
    let variables: Vec<&str> = chain.variable_names().collect();
    let joints: Vec<&str> = chain.joints().iter().map(|j| j.name.as_str()).collect();
    let values = state.joint_values();
    report::warn_all(loaded.model.warnings());
    for line in posture_warnings(&loaded.model, &state, &q) {
        report::eprint_line(&line);
    }
    if args.json {
        let v = FkJson {
            joints,
            q: values,
            variables,
            position: pos,
            rotation: &rot,
            quaternion: wxyz,
            jacobian: &rows,
            tasks,
        };
        let text = jointly::eval::output::to_json(&v, false)?;
        report::print(&format!("{text}\n"))?;
        return Ok(Outcome::Done);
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
    let width = joints.iter().map(|n| n.chars().count()).max().unwrap_or(0);
    for (j, v) in chain.joints().iter().zip(values) {
        let note = if chain.variable_index(&j.name).is_none() {
            "  (eliminated mimic, from its source)"
        } else {
            ""
        };
        let _ = writeln!(
            out,
            "  {:width$}  {}{note}",
            j.name,
            report::value(&j.kind, *v)
        );
    }
    let _ = writeln!(out, "position (m): {}", report::vec3(&pos));
    let _ = writeln!(out, "quaternion (w, x, y, z): {}", report::vec3(&wxyz));
    if tasks.len() > 1 {
        for t in &tasks {
            let _ = writeln!(
                out,
                "task {} ({}): position (m) {}  quaternion {}",
                t.task,
                t.link,
                report::vec3(&t.position),
                report::vec3(&t.quaternion)
            );
        }
    }
    let _ = writeln!(out, "rotation:");
    for r in &rot {
        let _ = writeln!(out, "  {}", report::vec3(r));
    }
    let _ = writeln!(
        out,
        "jacobian (rows vx vy vz in m, wx wy wz in rad, per rad of a revolute or per m of a prismatic variable; columns {}):",
        variables.join(", ")
    );
    for (label, r) in ["vx", "vy", "vz", "wx", "wy", "wz"].iter().zip(&rows) {
        let cells: Vec<String> = r.iter().map(|x| format!("{:>10}", num(*x))).collect();
        let _ = writeln!(out, "  {label} {}", cells.join(" "));
    }
    report::print(&out)?;
    Ok(Outcome::Done)
}
