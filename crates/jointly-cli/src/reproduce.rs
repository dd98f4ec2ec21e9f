//! `jointly reproduce harmony [--json] [--out DIR]`: the paper's Table I for
//! every solver, beside the paper's numbers; Fig. 4 plots with `--out`.

use std::path::Path;
use std::sync::Arc;
use std::time::Instant;

use jointly::SolverKind;
use jointly::eval::experiment::{Experiment, run_all};
use jointly::eval::output::{table_markdown, table_rows, write_compare};

use crate::args::ReproduceArgs;
use crate::progress::Progress;
use crate::report::{self, CliError};

/// Runs `jointly reproduce`.
pub fn run(args: &ReproduceArgs) -> Result<(), CliError> {
    let start = Instant::now();
    let loaded = jointly::urdf::load("harmony", &jointly::urdf::LoadOptions::default())?;
    let model = Arc::new(loaded.model);
    let config = args.settings.settings()?;
    let spec = args.experiment.spec();
    let solvers: Vec<_> = SolverKind::all().iter().map(|k| k.spec(&config)).collect();
    let total = (Experiment::ALL.len() * 3 * solvers.len() * spec.points) as u64;
    let bar = Progress::new(total, "reproduce");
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
    let rows = table_rows(&model, &results);
    if args.json {
        let text = serde_json::to_string(&serde_json::json!({ "rows": rows }))
            .map_err(|e| CliError(e.to_string()))?;
        report::print(&format!("{text}\n"))?;
    } else {
        let table = format!(
            "# Table I on {} (ours | paper), aggregated over the frontal, sagittal and horizontal planes\n\
             Eθ1 = max |θ1 − SHR(β_h)|, Eθ2 = max |θ2' + θ2| in degrees; E3D in mm; S_M = Σ_joints ∫|d³θ/dt³| dt in rad/s² (the paper: a.u.).\n{}",
            model.name(),
            table_markdown(&rows)
        );
        report::print(&format!(
            "{table}\n({} trajectory points per run, {:.2} s)\n",
            spec.points,
            start.elapsed().as_secs_f64()
        ))?;
    }
    if let Some(out) = &args.out {
        let table = table_markdown(&rows);
        write_compare(Path::new(out), &model, &results, &table)
            .map_err(|e| CliError(e.to_string()))?;
        crate::view::write_viewers(&crate::view::named("harmony"), Path::new(out))?;
        if !args.json {
            report::print(&format!(
                "CSVs, plots (Fig. 4: constraint-*.svg/png) and 3-D viewers (index.html) in {out}\n"
            ))?;
        }
    }
    Ok(())
}
