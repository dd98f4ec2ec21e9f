//! Trees and stacks of tasks: one trajectory point of the priority solver on
//! the one-arm Harmony model (one tip) against the bimanual model (a tree,
//! two hand tasks), each point solved from the previous point's answer; and
//! FK + Jacobians of the two hands of the tree against one arm's.
//! Run: `cargo bench --bench tree`. The bound: a two-tip point ≤ 2.5×
//! a one-tip point, in the same run.
#![allow(missing_docs, clippy::unwrap_used, clippy::expect_used)]

use std::hint::black_box;
use std::sync::Arc;

use criterion::{Criterion, criterion_group, criterion_main};
use jointly::Model;
use jointly::SolverKind;
use jointly::nalgebra::{Matrix6xX, Vector3};
use jointly::solver::{Goal, Report, Settings, Target};

/// Goals on a 15 cm circle in the frontal plane around each hand's home
/// position (mirror images for the left hand), 201 points.
fn circle(model: &Model) -> Vec<Target> {
    let chain = model.chain();
    let mut s = chain.state();
    chain.update(&mut s, model.home()).unwrap();
    let homes: Vec<(Vector3<f64>, f64)> = model
        .link_tasks()
        .iter()
        .map(|t| {
            let side = if t.name().starts_with("left") {
                -1.0
            } else {
                1.0
            };
            (chain.link_frame(&s, t.link_id().unwrap()).translation, side)
        })
        .collect();
    (0..201)
        .map(|k| {
            let a = std::f64::consts::TAU * f64::from(k) / 200.0;
            let goals = homes
                .iter()
                .map(|(p, side)| {
                    Goal::position([
                        p.x,
                        p.y + side * 0.075 * (a.cos() - 1.0),
                        p.z + 0.075 * a.sin(),
                    ])
                })
                .collect();
            Target::from_goals(goals).unwrap()
        })
        .collect()
}

fn point(c: &mut Criterion, name: &str, model: Arc<Model>) {
    let targets = circle(&model);
    let settings = Settings::default().with_dt(Some(0.05));
    let mut warm = SolverKind::Priority
        .build(Arc::clone(&model), settings)
        .unwrap();
    let mut q = model.home().to_vec();
    let mut postures = Vec::new();
    for t in &targets {
        postures.push(q.clone());
        let r = warm.solve(&mut q, t).unwrap();
        assert!(r.status.is_converged(), "{name}: {:?}", r.status);
    }
    let mut s = SolverKind::Priority
        .build(Arc::clone(&model), settings)
        .unwrap();
    let mut report = Report::for_model(&model);
    let mut k = 1;
    let mut qq = postures[1].clone();
    c.bench_function(&format!("point/priority/{name}"), |b| {
        b.iter(|| {
            k = k % (postures.len() - 1) + 1;
            qq.copy_from_slice(&postures[k]);
            s.solve_into(&mut qq, &targets[k], &mut report).unwrap();
            black_box(&report);
        })
    });
}

fn kinematics(c: &mut Criterion, name: &str, model: &Model) {
    let chain = model.chain();
    let mut state = chain.state();
    let mut jac = Matrix6xX::zeros(chain.dof());
    let links: Vec<_> = model
        .link_tasks()
        .iter()
        .map(|t| t.link_id().unwrap())
        .collect();
    let q = model.home().to_vec();
    c.bench_function(&format!("fk+jacobians/{name}"), |b| {
        b.iter(|| {
            chain.update(&mut state, black_box(&q)).unwrap();
            for &l in &links {
                chain.link_jacobian_into(&state, l, &Vector3::zeros(), &mut jac);
                black_box(&jac);
            }
        })
    });
}

fn tree(c: &mut Criterion) {
    let one = Arc::new(jointly::load("harmony", &Default::default()).unwrap().model);
    let two = Arc::new(
        jointly::load("harmony-bimanual", &Default::default())
            .unwrap()
            .model,
    );
    point(c, "harmony (one tip)", Arc::clone(&one));
    point(c, "harmony-bimanual (two tips)", Arc::clone(&two));
    kinematics(c, "harmony (one tip)", &one);
    kinematics(c, "harmony-bimanual (two tips)", &two);
}

criterion_group!(benches, tree);
criterion_main!(benches);
