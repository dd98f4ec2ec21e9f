//! `jointly reproduce harmony [--json] [--out DIR]`: the paper's Table I for
//! every solver, beside the paper's numbers; Fig. 4 plots with `--out`.
//! Harmony converges at every point with every solver; a row that does not
//! is reported under its block and the exit code is 3.

use std::path::Path;
use std::sync::Arc;
use std::time::Instant;

use jointly::SolverKind;
use jointly::eval::experiment::{Experiment, run_all};
use jointly::eval::output::{table_markdown, table_rows, to_json, write_compare};

use crate::args::ReproduceArgs;
use crate::progress::Progress;
use crate::report::{self, CliError, Outcome};

/// Runs `jointly reproduce`.
pub fn run(args: &ReproduceArgs) -> Result<Outcome, CliError> {
    let start = Instant::now();
    let loaded = jointly::urdf::load("harmony", &jointly::urdf::LoadOptions::default())?;
    let model = Arc::new(loaded.model);
    report::warn_all(model.warnings());
    let config = args.settings.config();
    // Table I is the paper's 15 cm, whatever the model file says.
    let spec = args.experiment.spec(None);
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
    )?;
    bar.finish();
    let rows = table_rows(&model, &results);
    let failed: usize = rows.iter().map(|r| r.failed_points).sum();
    if args.json {
        #[derive(serde::Serialize)]
        struct Rows<'a> {
            rows: &'a [jointly::eval::output::TableRow],
        }
        let text = to_json(&Rows { rows: &rows }, false)?;
        report::print(&format!("{text}\n"))?;
    } else {
        let table = format!(
            "# Table I on {} (ours | paper), aggregated over the frontal, sagittal and horizontal planes\n\
             Eθ1 = max |θ1 − SHR(β_h)|, Eθ2 = max |θ2' + θ2| in degrees; E3D in mm; S_M = Σ_joints ∫|d³θ/dt³| dt in rad/s² (the paper: a.u.).\n{}",
            model.name(),
            table_markdown(&rows)
        );
        let converged = if failed == 0 {
            "every point of every run converged".to_string()
        } else {
            format!("{failed} points did not converge (see under the tables)")
        };
        report::print(&format!(
            "{table}\n({} trajectory points per run, {:.2} s; {converged})\n",
            spec.points,
            start.elapsed().as_secs_f64()
        ))?;
    }
    if let Some(out) = &args.out {
        let table = table_markdown(&rows);
        let written = report::before_writing(Path::new(out));
        write_compare(Path::new(out), &model, &results, &table)?;
        crate::view::write_viewers(&crate::view::named("harmony"), Path::new(out))?;
        report::warn_stale(Path::new(out), written);
        if !args.json {
            report::print(&format!(
                "CSVs, plots (Fig. 4: constraint-<k>-<name>.svg/png) and 3-D viewers (index.html) in {out}\n"
            ))?;
        }
    }
    Ok(Outcome::from_failures(failed))
}
