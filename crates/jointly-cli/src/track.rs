//! `jointly track <model> --trajectory circle|square|FILE.csv … --solver a,b --out DIR`.

use std::path::Path;
use std::sync::Arc;

use jointly::eval::output::{RunRow, write_track};
use jointly::eval::runner::track;
use jointly::eval::trajectory::{Shape, TrajectorySpec, generate};

use crate::args::TrackArgs;
use crate::progress::Progress;
use crate::report::{self, CliError};

/// Runs `jointly track`.
pub fn run(args: &TrackArgs) -> Result<(), CliError> {
    let loaded = args.model.load()?;
    let model = Arc::new(loaded.model);
    let trajectory = match args.trajectory.as_str() {
        "circle" | "square" => {
            let shape = if args.trajectory == "circle" {
                Shape::Circle
            } else {
                Shape::Square
            };
            let start = jointly::eval::experiment::home_position(&model)?;
            let mut spec = TrajectorySpec::new(shape, args.plane, start)
                .with_speed(args.speed)
                .with_seed(args.seed);
            spec.size = args.size;
            if let Some(p) = args.points {
                spec.points = p;
            }
            if let Some(d) = args.duration {
                spec.duration = d;
            }
            if let Some(c) = &args.center {
                let v = report::parse_list("--center", c)?;
                if v.len() != 3 {
                    return Err(CliError(format!(
                        "--center has {} values, expected 3 (x,y,z)",
                        v.len()
                    )));
                }
                spec.center = Some([v[0], v[1], v[2]]);
            }
            generate(&spec).map_err(|e| CliError(format!("trajectory: {e}")))?
        }
        file => jointly::eval::csv::read_trajectory(Path::new(file))
            .map_err(|e| CliError(e.to_string()))?,
    };
    let config = args.settings.settings()?;
    let solvers = &args.solver.0;
    let bar = Progress::new((trajectory.len() * solvers.len()) as u64, "track");
    let mut runs = Vec::new();
    for &k in solvers {
        runs.push(track(
            &model,
            &k.spec(&config),
            config.settings,
            &trajectory,
            &mut || bar.inc(),
        )?);
    }
    bar.finish();
    write_track(Path::new(&args.out), &model, &trajectory, &runs)
        .map_err(|e| CliError(e.to_string()))?;
    let rows: Vec<RunRow> = runs
        .iter()
        .map(|r| RunRow::new(r.solver.as_str(), &r.metrics()))
        .collect();
    if args.json {
        let text = serde_json::to_string(&serde_json::json!({ "runs": rows }))
            .map_err(|e| CliError(e.to_string()))?;
        return report::print(&format!("{text}\n"));
    }
    let mut s = format!("{} points, results in {}\n", trajectory.len(), args.out);
    for r in &rows {
        let worst = r
            .constraint_errors_deg
            .values()
            .fold(0.0_f64, |a, &b| a.max(b));
        s.push_str(&format!(
            "{:9} I# {} ({})  E3D {:.4} mm  max constraint error {:.3e}  S_M {:.4}\n",
            r.solver, r.iterations_median, r.iterations_iqr, r.e3d_mm, worst, r.smoothness
        ));
    }
    report::print(&s)
}
