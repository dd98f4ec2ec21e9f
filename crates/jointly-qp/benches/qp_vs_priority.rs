//! The QP formulations beside `priority` and the paper's PG and CPG, in one criterion binary (ratios within a run are
//! what to compare on a noisy machine):
//!
//! * `harmony_point_free/*`: one point of Harmony's frontal circle (201 points, constant
//!   speed, the trajectory's time step), solved from the previous point's solution; no
//!   bound is active there;
//! * `harmony_point_bounded/*`: the points of the sagittal circle where the QP's step meets
//!   a joint bound (the clavicle and the protraction limits), from the QP's own previous
//!   solution; `qp-clarabel` sends those steps to Clarabel (+ polish) instead of the
//!   active-set method;
//! * `harmony_step/*`: one iteration;
//! * `mimic_step/{n}/*`: one iteration on an n-joint chain moving in groups of four (3n/4
//!   coupling rows), closed form and through Clarabel;
//! * `clarabel/*`: the bounded Harmony points through Clarabel with its settings varied.
//!
//! Run: `cargo bench -p jointly-qp --bench qp_vs_priority -- --warm-up-time 2 --measurement-time 5`.
#![allow(missing_docs, clippy::unwrap_used, clippy::expect_used)]

use std::hint::black_box;
use std::sync::Arc;

use criterion::{Criterion, criterion_group, criterion_main};
use jointly_core::Model;
use jointly_core::solver::{
    DiffIk, DiffMethod, DiffSettings, PriorityIk, PrioritySettings, Report, Settings, Solver,
    Target,
};
use jointly_eval::experiment::{Experiment, ExperimentSpec, trajectory};
use jointly_eval::runner::time_step;
use jointly_eval::trajectory::Plane;
use jointly_qp::{LinearSolver, QpKind, QpOptions, QpSettings, qp_solver_of};

#[path = "../tests/common/chains.rs"]
mod chains;

fn harmony() -> Arc<Model> {
    Arc::new(
        jointly_urdf::load("harmony", &Default::default())
            .unwrap()
            .model,
    )
}

/// (start posture, target) of every point of `plane`'s circle, the start being the
/// previous point's solution by `qp`; with `bounded`, only the points where a step of
/// `qp` met a bound.
fn points(model: &Arc<Model>, plane: Plane, bounded: bool) -> (Vec<(Vec<f64>, Target)>, f64) {
    let traj = trajectory(
        model,
        Experiment::CircleConstant,
        plane,
        &ExperimentSpec::default(),
    )
    .unwrap();
    let dt = time_step(&traj).unwrap();
    let settings = Settings::default().with_dt(Some(dt));
    let mut s = qp_solver_of(
        QpKind::Qp,
        Arc::clone(model),
        QpSettings::default(),
        settings,
    )
    .unwrap();
    let mut q = model.home().to_vec();
    let mut report = Report::for_model(model);
    let mut out = Vec::new();
    for p in &traj.positions {
        let t = Target::position(*p);
        let start = q.clone();
        let before = s.rule().paths();
        s.solve_into(&mut q, &t, &mut report).unwrap();
        let after = s.rule().paths();
        let bounded_paths = |p: jointly_qp::PathCounts| p.active_set + p.polished + p.interior;
        let hit = bounded_paths(after) > bounded_paths(before);
        if !bounded || hit {
            out.push((start, t));
        }
    }
    (out, dt)
}

fn solver(name: &str, model: &Arc<Model>, settings: Settings) -> Box<dyn Solver> {
    let clarabel = QpSettings {
        options: QpOptions {
            active_set: false,
            ..QpOptions::default()
        },
        ..QpSettings::default()
    };
    match name {
        "pg" | "cpg" => {
            let method = if name == "pg" {
                DiffMethod::Pg
            } else {
                DiffMethod::Cpg
            };
            Box::new(
                DiffIk::new(Arc::clone(model), method, DiffSettings::default(), settings).unwrap(),
            )
        }
        "priority" => Box::new(
            PriorityIk::new(Arc::clone(model), PrioritySettings::default(), settings).unwrap(),
        ),
        "qp" => Box::new(
            qp_solver_of(
                QpKind::Qp,
                Arc::clone(model),
                QpSettings::default(),
                settings,
            )
            .unwrap(),
        ),
        "qp-soft" => Box::new(
            qp_solver_of(
                QpKind::QpSoft,
                Arc::clone(model),
                QpSettings::default(),
                settings,
            )
            .unwrap(),
        ),
        "hqp" => Box::new(
            qp_solver_of(
                QpKind::Hqp,
                Arc::clone(model),
                QpSettings::default(),
                settings,
            )
            .unwrap(),
        ),
        "qp-clarabel" => {
            Box::new(qp_solver_of(QpKind::Qp, Arc::clone(model), clarabel, settings).unwrap())
        }
        _ => panic!("unknown solver {name}"),
    }
}

fn bench_points(
    c: &mut Criterion,
    group: &str,
    model: &Arc<Model>,
    plane: Plane,
    bounded: bool,
    names: &[&str],
) {
    let (pts, dt) = points(model, plane, bounded);
    eprintln!("{group}: {} points", pts.len());
    let settings = Settings::default().with_dt(Some(dt));
    for name in names {
        let mut s = solver(name, model, settings);
        let mut report = Report::for_model(model);
        let mut q = model.home().to_vec();
        let mut k = 0;
        c.bench_function(&format!("{group}/{name}"), |b| {
            b.iter(|| {
                k = (k + 1) % pts.len();
                q.copy_from_slice(&pts[k].0);
                s.solve_into(&mut q, &pts[k].1, &mut report).unwrap();
                black_box(report.iterations)
            })
        });
    }
}

fn harmony_points(c: &mut Criterion) {
    let model = harmony();
    bench_points(
        c,
        "harmony_point_free",
        &model,
        Plane::Frontal,
        false,
        &["pg", "cpg", "priority", "qp", "qp-soft", "hqp"],
    );
    bench_points(
        c,
        "harmony_point_bounded",
        &model,
        Plane::Sagittal,
        true,
        &[
            "pg",
            "cpg",
            "priority",
            "qp",
            "qp-soft",
            "hqp",
            "qp-clarabel",
        ],
    );
}

fn harmony_steps(c: &mut Criterion) {
    let model = harmony();
    let (pts, dt) = points(&model, Plane::Frontal, false);
    let settings = Settings::default().with_dt(Some(dt));
    for name in ["priority", "qp"] {
        let mut s = solver(name, &model, settings);
        let mut q = model.home().to_vec();
        let mut k = 0;
        c.bench_function(&format!("harmony_step/{name}"), |b| {
            b.iter(|| {
                k = (k + 1) % pts.len();
                q.copy_from_slice(&pts[k].0);
                black_box(s.step(&mut q, &pts[k].1).unwrap())
            })
        });
    }
}

fn mimic_steps(c: &mut Criterion) {
    for n in [24, 48, 100, 200] {
        let model = chains::mimic_chain(n);
        let target = Target::position(chains::target_near_home(&model, 0.002));
        for name in ["priority", "qp", "qp-clarabel"] {
            let mut s = solver(name, &model, Settings::default());
            let mut q = model.home().to_vec();
            c.bench_function(&format!("mimic_step/{n}/{name}"), |b| {
                b.iter(|| {
                    q.copy_from_slice(model.home());
                    black_box(s.step(&mut q, &target).unwrap())
                })
            });
        }
        // One step that crosses a bound: the target far, every joint's box ±0.05 rad.
        let far = Target::position(chains::target_near_home(&model, 0.05));
        let settings = Settings::default().with_max_step(0.01);
        for name in ["qp", "qp-clarabel"] {
            let mut s = solver(name, &model, settings);
            let mut q = model.home().to_vec();
            c.bench_function(&format!("mimic_step_bounded/{n}/{name}"), |b| {
                b.iter(|| {
                    q.copy_from_slice(model.home());
                    black_box(s.step(&mut q, &far).unwrap())
                })
            });
        }
    }
}

/// Clarabel's settings on the bounded Harmony points (Clarabel on every such step).
fn clarabel_settings(c: &mut Criterion) {
    let model = harmony();
    let (pts, dt) = points(&model, Plane::Sagittal, true);
    let settings = Settings::default().with_dt(Some(dt));
    let base = QpOptions {
        active_set: false,
        ..QpOptions::default()
    };
    let variants: Vec<(&str, QpOptions)> = vec![
        ("default", base.clone()),
        (
            "tolerance_1e-8",
            QpOptions {
                tolerance: 1e-8,
                ..base.clone()
            },
        ),
        (
            "tolerance_1e-13",
            QpOptions {
                tolerance: 1e-13,
                ..base.clone()
            },
        ),
        (
            "no_equilibration",
            QpOptions {
                equilibrate: false,
                ..base.clone()
            },
        ),
        (
            "presolve",
            QpOptions {
                presolve: true,
                ..base.clone()
            },
        ),
        (
            "no_iterative_refinement",
            QpOptions {
                iterative_refinement: false,
                ..base.clone()
            },
        ),
        (
            "static_regularization_1e-10",
            QpOptions {
                static_regularization: 1e-10,
                ..base.clone()
            },
        ),
        (
            "qdldl",
            QpOptions {
                linear_solver: LinearSolver::Qdldl,
                ..base.clone()
            },
        ),
        (
            "rebuild_every_solve",
            QpOptions {
                reuse_solver: false,
                ..base.clone()
            },
        ),
        (
            "no_polish",
            QpOptions {
                polish: false,
                ..base.clone()
            },
        ),
    ];
    for (name, options) in variants {
        let rule = QpSettings {
            options,
            ..QpSettings::default()
        };
        let mut s = qp_solver_of(QpKind::Qp, Arc::clone(&model), rule, settings).unwrap();
        let mut report = Report::for_model(&model);
        let mut q = model.home().to_vec();
        let mut k = 0;
        let mut failed = 0;
        c.bench_function(&format!("clarabel/{name}"), |b| {
            b.iter(|| {
                k = (k + 1) % pts.len();
                q.copy_from_slice(&pts[k].0);
                s.solve_into(&mut q, &pts[k].1, &mut report).unwrap();
                failed += usize::from(!report.status.is_converged());
                black_box(report.iterations)
            })
        });
        let st = s.rule().stats();
        eprintln!(
            "clarabel/{name}: {:.1} interior-point iterations per Clarabel solve, {} builds, {} points not converged",
            st.total_iterations as f64 / st.solves.max(1) as f64,
            st.solver_builds,
            failed
        );
    }
}

criterion_group!(
    benches,
    harmony_points,
    harmony_steps,
    mimic_steps,
    clarabel_settings
);
criterion_main!(benches);
