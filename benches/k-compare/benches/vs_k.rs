//! jointly vs the `k` crate in the same bench run, on the same URDF chains:
//! FK + tip Jacobian (Panda 7 joints, Harmony 8 joints) and a position IK
//! solve of the Panda (k's `JacobianIkSolver` vs jointly's J-IK, no
//! constraints), from the same seed to the same reachable target.
//!
//! Run: `cargo bench --manifest-path benches/k-compare/Cargo.toml`
#![allow(missing_docs, clippy::unwrap_used, clippy::expect_used)]

use std::hint::black_box;
use std::sync::Arc;

use criterion::{Criterion, criterion_group, criterion_main};
use jointly_core::solver::{DiffIk, DiffMethod, DiffSettings, Report, Settings, Solver, Target};
use k::prelude::*;

const ROOT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../models");

fn k_chain(urdf: &str, tip: &str) -> k::SerialChain<f64> {
    let chain = k::Chain::<f64>::from_urdf_file(format!("{ROOT}/{urdf}")).expect("k loads the URDF");
    let end = chain.find_link(tip).expect("tip link in k");
    k::SerialChain::from_end(end)
}

fn fk_jacobian(c: &mut Criterion) {
    for (name, urdf, tip) in [
        ("panda", "panda/panda.urdf", "panda_link8"),
        ("harmony", "harmony/harmony-right.urdf", "right_hand"),
    ] {
        let opts = jointly_urdf::LoadOptions {
            tip: Some(tip.to_string()),
            ..Default::default()
        };
        let model = jointly_urdf::load(&format!("{ROOT}/{urdf}"), &opts).expect("jointly loads").model;
        let chain = model.chain();
        // a posture inside the limits: home nudged
        let q: Vec<f64> = model.home().iter().map(|v| v + 0.05).collect();
        let kc = k_chain(urdf, tip);
        assert_eq!(kc.dof(), chain.dof(), "{name}: same chain");
        // same answer first
        kc.set_joint_positions_unchecked(&q);
        kc.update_transforms();
        let kj = k::jacobian(&kc);
        let jj = chain.jacobian(&q).expect("jacobian");
        for r in 0..6 {
            for col in 0..chain.dof() {
                assert!((kj[(r, col)] - jj[(r, col)]).abs() < 1e-9, "{name}: Jacobians differ at ({r},{col})");
            }
        }
        let mut group = c.benchmark_group(format!("fk+jacobian/{name}"));
        let mut state = chain.state();
        let mut jac = nalgebra::Matrix6xX::zeros(chain.dof());
        group.bench_function("jointly", |b| {
            b.iter(|| {
                chain.update(&mut state, black_box(&q)).expect("fk");
                chain.tip_jacobian_into(&state, &mut jac);
                black_box(&jac);
            })
        });
        group.bench_function("k", |b| {
            b.iter(|| {
                kc.set_joint_positions_unchecked(black_box(&q));
                kc.update_transforms();
                black_box(k::jacobian(&kc));
            })
        });
        group.finish();
    }
}

fn ik(c: &mut Criterion) {
    let opts = jointly_urdf::LoadOptions {
        tip: Some("panda_link8".to_string()),
        task: Some(jointly_core::TaskKind::Position),
        ..Default::default()
    };
    let model = Arc::new(jointly_urdf::load(&format!("{ROOT}/panda/panda.urdf"), &opts).expect("load").model);
    let kc = k_chain("panda/panda.urdf", "panda_link8");
    let seed: Vec<f64> = vec![0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785];
    let goal: Vec<f64> = vec![0.2, -0.6, 0.1, -2.0, 0.1, 1.4, 0.7];
    let tip = model.chain().fk(&goal).expect("fk");
    let target = Target::position(tip.translation.into());
    let kt = k::Isometry3::from_parts(
        k::Translation3::new(tip.translation.x, tip.translation.y, tip.translation.z),
        k::UnitQuaternion::identity(),
    );
    let constraints = k::Constraints {
        rotation_x: false,
        rotation_y: false,
        rotation_z: false,
        ..Default::default()
    };
    // k: 1e-5 m tolerance (as jointly), its default multiplier
    let ksolver = k::JacobianIkSolver::new(1e-5, 1e-3, 0.5, 100);
    let settings = Settings::default().with_task_tolerance(1e-5);
    let mut js = DiffIk::new(Arc::clone(&model), DiffMethod::Jik, DiffSettings::default(), settings).expect("solver");
    let mut report = Report::for_model(&model);
    // both succeed
    kc.set_joint_positions(&seed).expect("seed");
    ksolver.solve_with_constraints(&kc, &kt, &constraints).expect("k solves");
    let mut q = seed.clone();
    js.solve_into(&mut q, &target, &mut report).expect("jointly solves");
    assert!(report.status.is_converged());
    let mut group = c.benchmark_group("ik position/panda");
    group.bench_function("jointly jik", |b| {
        b.iter(|| {
            q.copy_from_slice(&seed);
            js.solve_into(&mut q, &target, &mut report).expect("solve");
            black_box(report.iterations);
        })
    });
    group.bench_function("k JacobianIkSolver", |b| {
        b.iter(|| {
            kc.set_joint_positions_unchecked(&seed);
            black_box(ksolver.solve_with_constraints(&kc, &kt, &constraints).is_ok());
        })
    });
    group.finish();
}

criterion_group!(benches, fk_jacobian, ik);
criterion_main!(benches);
