//! `jointly compare <model> [--solvers …] --out DIR`: every built-in
//! trajectory in the three planes; a Table I-style Markdown table, CSVs and plots.

use std::path::Path;
use std::sync::Arc;

use jointly::eval::experiment::{Experiment, run_all};
use jointly::eval::output::{compare_markdown, write_compare};

use crate::args::CompareArgs;
use crate::progress::Progress;
use crate::report::{self, CliError};

/// Runs `jointly compare`.
pub fn run(args: &CompareArgs) -> Result<(), CliError> {
    let loaded = args.model.load()?;
    let model = Arc::new(loaded.model);
    let config = args.settings.settings()?;
    let spec = args.experiment.spec();
    let solvers: Vec<_> = args.solvers.0.iter().map(|k| k.spec(&config)).collect();
    let total = (Experiment::ALL.len() * 3 * solvers.len() * spec.points) as u64;
    let bar = Progress::new(total, "compare");
    let results = run_all(
        &model,
        &Experiment::ALL,
        &solvers,
        config.settings,
        &spec,
        &mut || bar.inc(),
    )
    .map_err(|e| CliError(e.to_string()))?;
    bar.finish();
    let table = format!(
        "# {}: solver comparison\n{}",
        model.name(),
        compare_markdown(&results)
    );
    write_compare(Path::new(&args.out), &model, &results, &table)
        .map_err(|e| CliError(e.to_string()))?;
    crate::view::write_viewers(&args.model, Path::new(&args.out))?;
    report::print(&format!(
        "{table}\nresults, CSVs, plots and 3-D viewers (index.html) in {}\n",
        args.out
    ))
}
