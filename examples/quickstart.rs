//! The 30-second tour: load the shipped Harmony exoskeleton (SHR polynomial +
//! parallelogram mirror constraints), solve a target with the constraints
//! held, and track a few points in a real-time style loop.
//!
//! Run: `cargo run --release --example quickstart`

use std::sync::Arc;

use jointly::SolverKind;
use jointly::solver::{Report, Settings, Target};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let model = Arc::new(jointly::load("harmony", &Default::default())?.model);
    let home = model.chain().fk(model.home())?.translation;
    println!(
        "{}: {} joints, hand at {:.3?}",
        model.name(),
        model.dof(),
        home
    );

    // One solve: constraints first, the hand target in their null space.
    let mut q = model.home().to_vec();
    let mut solver = SolverKind::Priority.build(Arc::clone(&model), Settings::default())?;
    let target = Target::position([home.x, home.y - 0.05, home.z + 0.05]);
    let report = solver.solve(&mut q, &target)?;
    println!(
        "{:?} in {} iterations: hand error {:.1e} m",
        report.status, report.iterations, report.position_error
    );
    for (name, c) in report.constraint_errors.iter() {
        println!("  {name}: residual {c:.1e} rad");
    }

    // A control loop: build once, then no allocation per tick.
    let mut report = Report::for_model(&model);
    for k in 0..5 {
        let t = f64::from(k) * 0.01;
        let target = Target::position([home.x, home.y - 0.05 + t, home.z + 0.05]);
        solver.solve_into(&mut q, &target, &mut report)?;
        println!(
            "tick {k}: {} iterations, {:.1} µs",
            report.iterations,
            report.time.as_secs_f64() * 1e6
        );
    }
    Ok(())
}
