//! `jointly compare <model> [--solver …] --out DIR`: every built-in
//! trajectory in the three planes; a Table I-style Markdown table, CSVs and
//! plots; exit 3 when some point did not converge.

use std::path::Path;
use std::sync::Arc;

use jointly::eval::experiment::{Experiment, run_all};
use jointly::eval::output::{compare_markdown, write_compare};

use crate::args::CompareArgs;
use crate::progress::Progress;
use crate::report::{self, CliError, Outcome};
use crate::summary;

/// Runs `jointly compare`.
pub fn run(args: &CompareArgs) -> Result<Outcome, CliError> {
    let loaded = args.model.load()?;
    let model = Arc::new(loaded.model);
    report::warn_all(model.warnings());
    let config = args.settings.config();
    let spec = args.experiment.spec(loaded.experiment.size);
    let solvers: Vec<_> = args.solver.0.iter().map(|k| k.spec(&config)).collect();
    let total = (Experiment::ALL.len() * 3 * solvers.len() * spec.points) as u64;
    let bar = Progress::new(total, "compare");
    let results = run_all(
        &model,
        &Experiment::ALL,
        &solvers,
        config.settings,
        &spec,
        &mut || bar.inc(),
    )?;
    bar.finish();
    let mut table = format!(
        "# {}: solver comparison (size {} m, {} points per trajectory)\n{}",
        model.name(),
        spec.size,
        spec.points,
        compare_markdown(&results)
    );
    let mut failed = 0;
    let mut lines = Vec::new();
    for r in &results {
        for (plane, _, run) in &r.runs {
            let n = run.failed_points();
            if n > 0 {
                failed += n;
                lines.push(format!(
                    "{} {} {}: {}",
                    r.solver.label(),
                    r.experiment.as_str(),
                    plane.as_str(),
                    summary::convergence(&model, &run.data)
                ));
            }
        }
    }
    if !lines.is_empty() {
        table.push_str("\nNot converged:\n\n");
        for l in &lines {
            table.push_str(&format!("* {l}\n"));
        }
        let per_solver: Vec<(&str, usize)> = args
            .solver
            .0
            .iter()
            .map(|k| {
                let n = results
                    .iter()
                    .filter(|r| r.solver.as_str() == k.as_str())
                    .flat_map(|r| r.runs.iter().map(|(_, _, run)| run.failed_points()))
                    .sum();
                (k.label(), n)
            })
            .collect();
        if let Some(note) =
            summary::shape_note(&model, "circle or square", spec.size, None, &per_solver)
        {
            table.push_str(&format!("\n{note}\n"));
        }
    }
    let written = report::before_writing(Path::new(&args.out));
    write_compare(Path::new(&args.out), &model, &results, &table)?;
    crate::view::write_viewers(&args.model, Path::new(&args.out))?;
    report::warn_stale(Path::new(&args.out), written);
    report::print(&format!(
        "{table}\nresults, CSVs, plots and 3-D viewers (index.html) in {}\n",
        args.out
    ))?;
    Ok(Outcome::from_failures(failed))
}
