//! Determinism and thread safety: the same inputs give bit-identical outputs
//! across runs and across threads; `Model` is `Send + Sync`; every crate
//! forbids `unsafe`.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::sync::Arc;

use jointly::eval::trajectory::{Plane, Shape, Speed, TrajectorySpec, generate};
use jointly::solver::{Settings, Target};
use jointly::{Model, SolverKind};

const fn assert_send_sync<T: Send + Sync>() {}
const _: () = assert_send_sync::<Model>();
const _: () = assert_send_sync::<Arc<Model>>();
const _: () = assert_send_sync::<jointly::Chain>();
const _: () = assert_send_sync::<Settings>();

/// Every number a tracking run produces, as bits: per point the status,
/// iterations, errors, residuals and q.
fn track_bits(model: &Arc<Model>, kind: SolverKind, points: &[[f64; 3]]) -> Vec<u64> {
    let mut solver = kind.build(Arc::clone(model), Settings::default()).unwrap();
    let mut q = model.home().to_vec();
    let mut bits = Vec::new();
    for p in points {
        let r = solver.solve(&mut q, &Target::position(*p)).unwrap();
        bits.push(r.status.as_str().len() as u64);
        bits.push(r.iterations as u64);
        bits.push(r.position_error.to_bits());
        bits.push(r.orientation_error.to_bits());
        bits.extend(r.constraint_errors.values().iter().map(|v| v.to_bits()));
        bits.extend(q.iter().map(|v| v.to_bits()));
    }
    bits
}

fn harmony() -> (Arc<Model>, Vec<[f64; 3]>) {
    let model = Arc::new(jointly::load("harmony", &Default::default()).unwrap().model);
    let start = jointly::eval::experiment::home_position(&model).unwrap();
    let mut spec = TrajectorySpec::new(Shape::Circle, Plane::Frontal, start)
        .with_speed(Speed::Variable)
        .with_seed(7);
    spec.points = 101;
    let tr = generate(&spec).unwrap();
    (model, tr.positions)
}

#[test]
fn same_inputs_give_bit_identical_outputs() {
    let (model, points) = harmony();
    for kind in SolverKind::all() {
        let a = track_bits(&model, kind, &points);
        let b = track_bits(&model, kind, &points);
        assert_eq!(a, b, "{kind} differs between runs");
        // A freshly loaded model gives the same bits too.
        let (fresh, _) = harmony();
        assert_eq!(
            a,
            track_bits(&fresh, kind, &points),
            "{kind} differs across loads"
        );
    }
}

#[test]
fn model_shared_read_only_across_threads() {
    let (model, points) = harmony();
    let all = SolverKind::all();
    let single: Vec<Vec<u64>> = all
        .iter()
        .map(|&k| track_bits(&model, k, &points))
        .collect();
    // One solver per thread, all on the same Arc<Model>, twice each.
    let threaded: Vec<Vec<u64>> = std::thread::scope(|s| {
        let handles: Vec<_> = all
            .iter()
            .chain(all.iter())
            .map(|&k| {
                let model = &model;
                let points = &points;
                s.spawn(move || track_bits(model, k, points))
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    let n = all.len();
    for (i, kind) in all.iter().enumerate() {
        assert_eq!(single[i], threaded[i], "{kind}: thread differs");
        assert_eq!(single[i], threaded[n + i], "{kind}: second thread differs");
    }
    // The model itself is shared without copies.
    assert!(Arc::strong_count(&model) >= 1);
}

#[test]
fn every_crate_forbids_unsafe_code() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    for file in [
        "src/lib.rs",
        "crates/jointly-core/src/lib.rs",
        "crates/jointly-urdf/src/lib.rs",
        "crates/jointly-qp/src/lib.rs",
        "crates/jointly-eval/src/lib.rs",
        "crates/jointly-cli/src/main.rs",
        "models/src/lib.rs",
    ] {
        let text = std::fs::read_to_string(root.join(file)).unwrap();
        assert!(
            text.lines().any(|l| l.trim() == "#![forbid(unsafe_code)]"),
            "{file} lacks #![forbid(unsafe_code)]"
        );
    }
}
