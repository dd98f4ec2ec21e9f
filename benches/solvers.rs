//! Solver costs on the shipped Harmony model (8 joints, position task, SHR +
//! mirror constraints): one PG iteration, one trajectory point solved by CPG,
//! priority and QP from the previous point's solution, one QP step.
//! Run: `cargo bench --bench solvers`.
#![allow(missing_docs, clippy::unwrap_used, clippy::expect_used)]

use std::hint::black_box;
use std::sync::Arc;

use criterion::{Criterion, criterion_group, criterion_main};
use jointly::SolverKind;
use jointly::eval::experiment::{Experiment, ExperimentSpec, trajectory};
use jointly::eval::trajectory::Plane;
use jointly::qp::QpKind;
use jointly::solver::{Report, Settings, Target};

fn solvers(c: &mut Criterion) {
    let model = Arc::new(
        jointly::load("harmony", &Default::default())
            .expect("shipped")
            .model,
    );
    let traj = trajectory(
        &model,
        Experiment::CircleConstant,
        Plane::Frontal,
        &ExperimentSpec::default(),
    )
    .expect("trajectory");
    // postures along the circle (solved once by priority) and the next target
    let mut warm = SolverKind::Priority
        .build(Arc::clone(&model), Settings::default())
        .expect("solver");
    let mut q = model.home().to_vec();
    let mut postures = Vec::new();
    for p in &traj.positions {
        postures.push(q.clone());
        warm.solve(&mut q, &Target::position(*p)).expect("solve");
    }
    let targets: Vec<Target> = traj
        .positions
        .iter()
        .map(|p| Target::position(*p))
        .collect();
    let dt = traj.t[1] - traj.t[0];
    // the trajectory's time step, as when tracking (velocity limits apply)
    let settings = Settings::default().with_dt(Some(dt));
    for kind in [
        SolverKind::Pg,
        SolverKind::Priority,
        SolverKind::Qp(QpKind::Qp),
    ] {
        let mut s = kind.build(Arc::clone(&model), settings).expect("solver");
        let mut k = 1;
        let mut qq = postures[1].clone();
        c.bench_function(&format!("step/{kind}/harmony"), |b| {
            b.iter(|| {
                k = k % (postures.len() - 1) + 1;
                qq.copy_from_slice(&postures[k]);
                black_box(s.step(&mut qq, &targets[k]).expect("step"));
            })
        });
    }
    for kind in [
        SolverKind::Jik,
        SolverKind::Pg,
        SolverKind::Cpg,
        SolverKind::Priority,
        SolverKind::Qp(QpKind::Qp),
    ] {
        let mut s = kind.build(Arc::clone(&model), settings).expect("solver");
        let mut report = Report::for_model(&model);
        let mut k = 1;
        let mut qq = postures[1].clone();
        c.bench_function(&format!("trajectory point/{kind}/harmony"), |b| {
            b.iter(|| {
                k = k % (postures.len() - 1) + 1;
                qq.copy_from_slice(&postures[k]);
                s.solve_into(&mut qq, &targets[k], &mut report)
                    .expect("solve");
                black_box(report.iterations);
            })
        });
    }
}

criterion_group!(benches, solvers);
criterion_main!(benches);
