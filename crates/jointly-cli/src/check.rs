//! `jointly check <model>`: the chain, the constraints, the home posture and
//! its residuals, and every warning.

use std::fmt::Write;

use jointly::core::MimicMode;

use crate::args::CheckArgs;
use crate::report::{self, CliError, num};

/// Runs `jointly check`.
pub fn run(args: &CheckArgs) -> Result<(), CliError> {
    let loaded = args.model.load()?;
    let m = &loaded.model;
    let chain = m.chain();
    let mode = match chain.mimic_mode() {
        MimicMode::Constraint => "constraint",
        MimicMode::Eliminate => "eliminate",
    };
    let mut s = String::new();
    let _ = writeln!(s, "model: {} (from {})", m.name(), loaded.source);
    let _ = writeln!(
        s,
        "chain: {} -> {}, {} variables, task {}, mimic {}",
        chain.base(),
        chain.tip(),
        chain.dof(),
        m.task_kind().as_str(),
        mode
    );
    let _ = writeln!(s, "joints ({} movable on the path):", chain.joints().len());
    let width = chain
        .joints()
        .iter()
        .map(|j| j.name.len())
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
                "  mimic {} = {}·{} + {} ({how})",
                j.name,
                num(mm.multiplier),
                mm.joint,
                num(mm.offset)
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
    for (v, q) in m.home().iter().enumerate() {
        let j = chain.variable_joint(v);
        let _ = writeln!(s, "  {:width$}  {}", j.name, report::value(&j.kind, *q));
    }
    if !m.constraints().is_empty() {
        let mut state = chain.state();
        chain.update(&mut state, m.home())?;
        let mut r = vec![0.0; m.constraints().len()];
        m.constraints().residuals_into(chain, &state, &mut r);
        let _ = writeln!(s, "residuals at home:");
        for (c, r) in m.constraints().iter().zip(&r) {
            let _ = writeln!(s, "  {:width$}  {:.3e}", c.name(), r);
        }
    }
    if loaded.warnings.is_empty() {
        let _ = writeln!(s, "warnings: none");
    } else {
        for w in &loaded.warnings {
            let _ = writeln!(s, "warning: {w}");
        }
    }
    report::print(&s)
}
