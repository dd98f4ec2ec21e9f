//! `jointly check <model> [--json]`: the chain, the constraints, the home
//! posture and its residuals, and every warning (a home value or a
//! constraint's value at home outside a joint's limits names the joint).

use std::fmt::Write;

use jointly::core::{JointKind, MimicMode};
use serde::Serialize;

use crate::args::CheckArgs;
use crate::report::{self, CliError, Outcome, num};

/// One joint of `check --json`. Limits in rad (revolute, continuous) or m
/// (prismatic); an unlimited side has no key.
#[derive(Serialize)]
struct JointJson<'a> {
    name: &'a str,
    #[serde(rename = "type")]
    kind: &'a str,
    unit: &'static str,
    #[serde(skip_serializing_if = "Option::is_none")]
    lower: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    upper: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    velocity: Option<f64>,
    /// False for a mimic joint eliminated from q.
    variable: bool,
    #[serde(skip_serializing_if = "Option::is_none")]
    mimic: Option<MimicJson<'a>>,
}

#[derive(Serialize)]
struct MimicJson<'a> {
    joint: &'a str,
    multiplier: f64,
    offset: f64,
}

#[derive(Serialize)]
struct ConstraintJson<'a> {
    name: &'a str,
    kind: &'a str,
    joint: &'a str,
    description: String,
    /// Residual at the home posture (rad, or m for a prismatic joint).
    residual_at_home: f64,
}

/// One task of `check --json`.
#[derive(Serialize)]
struct TaskJson<'a> {
    name: &'a str,
    kind: &'a str,
    #[serde(skip_serializing_if = "Option::is_none")]
    link: Option<&'a str>,
    priority: usize,
    weight: f64,
}

#[derive(Serialize)]
struct CheckJson<'a> {
    model: &'a str,
    source: &'a str,
    base: &'a str,
    tip: &'a str,
    task: &'a str,
    mimic: &'a str,
    /// Every task, in priority order as given.
    tasks: Vec<TaskJson<'a>>,
    joints: Vec<JointJson<'a>>,
    /// Every joint's home value, in `joints` order (rad or m).
    home: &'a [f64],
    constraints: Vec<ConstraintJson<'a>>,
    warnings: Vec<String>,
}

fn finite(v: f64) -> Option<f64> {
    v.is_finite().then_some(v)
}

fn unit(kind: &JointKind) -> &'static str {
    if kind.is_angular() { "rad" } else { "m" }
}

/// Runs `jointly check`.
pub fn run(args: &CheckArgs) -> Result<Outcome, CliError> {
    let loaded = args.model.load()?;
    let m = &loaded.model;
    let chain = m.chain();
    let mode = match chain.mimic_mode() {
        MimicMode::Constraint => "constraint",
        MimicMode::Eliminate => "eliminate",
    };
    let mut state = chain.state();
    chain.update(&mut state, m.home())?;
    let home = state.joint_values().to_vec();
    let mut residuals = vec![0.0; m.constraints().len()];
    m.constraints()
        .residuals_into(chain, &state, &mut residuals);
    let warnings: Vec<String> = m.warnings().iter().map(ToString::to_string).collect();
    if args.json {
        let joints = chain
            .joints()
            .iter()
            .map(|j| JointJson {
                name: &j.name,
                kind: j.kind.as_str(),
                unit: unit(&j.kind),
                lower: finite(j.limits.lower),
                upper: finite(j.limits.upper),
                velocity: finite(j.limits.velocity),
                variable: chain.variable_index(&j.name).is_some(),
                mimic: j.mimic.as_ref().map(|mm| MimicJson {
                    joint: &mm.joint,
                    multiplier: mm.multiplier,
                    offset: mm.offset,
                }),
            })
            .collect();
        let constraints = m
            .constraints()
            .iter()
            .zip(&residuals)
            .map(|(c, r)| ConstraintJson {
                name: c.name(),
                kind: c.kind(),
                joint: &chain.variable_joint(c.dependent()).name,
                description: c.describe(chain),
                residual_at_home: *r,
            })
            .collect();
        let out = CheckJson {
            model: m.name(),
            source: &loaded.source,
            base: chain.base(),
            tip: chain.tip(),
            task: m.task_kind().as_str(),
            mimic: mode,
            tasks: m
                .tasks()
                .iter()
                .map(|t| TaskJson {
                    name: t.name(),
                    kind: t.kind().as_str(),
                    link: t.link(),
                    priority: t.priority(),
                    weight: t.weight(),
                })
                .collect(),
            joints,
            home: &home,
            constraints,
            warnings,
        };
        let text = jointly::eval::output::to_json(&out, false)?;
        report::print(&format!("{text}\n"))?;
        return Ok(Outcome::Done);
    }
    let mut s = String::new();
    let _ = writeln!(s, "model: {} (from {})", m.name(), loaded.source);
    if chain.tips().len() > 1 {
        let _ = writeln!(
            s,
            "tree: {} -> {}, {} variables, {} link tasks, mimic {}",
            chain.base(),
            chain.tips().join(", "),
            chain.dof(),
            m.link_tasks().len(),
            mode
        );
    } else {
        let _ = writeln!(
            s,
            "chain: {} -> {}, {} variables, task {}, mimic {}",
            chain.base(),
            chain.tip(),
            chain.dof(),
            m.task_kind().as_str(),
            mode
        );
    }
    if m.tasks().len() > 1 {
        let _ = writeln!(s, "tasks ({}, by priority level):", m.tasks().len());
        for t in m.tasks() {
            let _ = writeln!(
                s,
                "  {} {}{}  priority {}  weight {}",
                t.name(),
                t.kind().as_str(),
                t.link().map_or_else(String::new, |l| format!(" on {l}")),
                t.priority(),
                num(t.weight())
            );
        }
    }
    let _ = writeln!(s, "joints ({} movable on the path):", chain.joints().len());
    let width = chain
        .joints()
        .iter()
        .map(|j| j.name.chars().count())
        .max()
        .unwrap_or(0);
    for j in chain.joints() {
        let eliminated = chain.variable_index(&j.name).is_none();
        let mut line = format!(
            "  {:width$}  {:10}  axis {}  limits {}",
            j.name,
            j.kind.as_str(),
            report::vec3(j.axis.as_slice()),
            report::limits(&j.kind, &j.limits),
        );
        if let Some(mm) = &j.mimic {
            let how = if eliminated {
                "eliminated"
            } else if chain.variable_index(&mm.joint).is_some() {
                "constraint"
            } else {
                "source not on the chain"
            };
            let _ = write!(
                line,
                "  mimic {} = {}·{} + {} {} ({how})",
                j.name,
                num(mm.multiplier),
                mm.joint,
                num(mm.offset),
                unit(&j.kind)
            );
        }
        let _ = writeln!(s, "{line}");
    }
    if m.constraints().is_empty() {
        let _ = writeln!(s, "constraints: none");
    } else {
        let _ = writeln!(s, "constraints ({}):", m.constraints().len());
        for c in m.constraints().iter() {
            let _ = writeln!(s, "  {}", c.describe(chain));
        }
    }
    let _ = writeln!(s, "home (projected onto the constraints):");
    for (j, v) in chain.joints().iter().zip(&home) {
        let _ = writeln!(s, "  {:width$}  {}", j.name, report::value(&j.kind, *v));
    }
    if !m.constraints().is_empty() {
        let _ = writeln!(s, "residuals at home (rad, or m for prismatic joints):");
        for (c, r) in m.constraints().iter().zip(&residuals) {
            let _ = writeln!(s, "  {:width$}  {r:.3e}", c.name());
        }
    }
    if warnings.is_empty() {
        let _ = writeln!(s, "warnings: none");
    } else {
        for w in &warnings {
            let _ = writeln!(s, "warning: {w}");
        }
    }
    report::print(&s)?;
    Ok(Outcome::Done)
}
