//! Loading a long serial chain: URDF text → validated robot → chain to the
//! deepest link (issue #12: `Robot::index` walked to the root for every link,
//! 10k joints took 14.6 s and 100k did not finish). The whole path and its
//! stages at 1k, 10k and 100k joints.
//! Run: `cargo bench --bench loading`.
#![allow(missing_docs, clippy::unwrap_used, clippy::expect_used)]

use std::hint::black_box;
use std::time::Duration;

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use jointly::urdf::{LoadOptions, load_urdf_str, read_urdf_str};
use jointly_core::MimicMode;

/// A serial chain of `n` revolute joints, 1 mm apart, with limits.
fn chain_urdf(n: usize) -> String {
    let mut s = String::with_capacity(220 * n + 64);
    s.push_str("<robot name=\"long\">\n<link name=\"l0\"/>\n");
    for i in 1..=n {
        s.push_str(&format!(
            "<link name=\"l{i}\"/>\n<joint name=\"j{i}\" type=\"revolute\"><parent link=\"l{}\"/>\
             <child link=\"l{i}\"/><origin xyz=\"0 0 0.001\" rpy=\"0 0 0\"/><axis xyz=\"0 0 1\"/>\
             <limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/></joint>\n",
            i - 1
        ));
    }
    s.push_str("</robot>\n");
    s
}

fn loading(c: &mut Criterion) {
    let mut g = c.benchmark_group("load");
    g.sample_size(10)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(5));
    for n in [1_000, 10_000, 100_000] {
        let text = chain_urdf(n);
        let tip = format!("l{n}");
        let options = LoadOptions {
            tip: Some(tip.clone()),
            ..Default::default()
        };
        // The whole path: what `jointly check chain.urdf --tip lN` loads.
        g.bench_with_input(BenchmarkId::new("urdf_text_to_model", n), &n, |b, _| {
            b.iter(|| {
                let loaded = load_urdf_str(black_box(&text), "chain.urdf", &options).unwrap();
                assert_eq!(loaded.model.dof(), n);
                black_box(loaded)
            })
        });
        // The stages.
        g.bench_with_input(BenchmarkId::new("read_and_validate", n), &n, |b, _| {
            b.iter(|| black_box(read_urdf_str(black_box(&text), "chain.urdf").unwrap()))
        });
        let robot = read_urdf_str(&text, "chain.urdf").unwrap().robot;
        g.bench_with_input(BenchmarkId::new("validate", n), &n, |b, _| {
            b.iter(|| robot.validate().unwrap())
        });
        g.bench_with_input(BenchmarkId::new("cut_chain", n), &n, |b, _| {
            b.iter(|| black_box(robot.chain(None, &tip, MimicMode::Constraint).unwrap()))
        });
    }
    g.finish();
}

criterion_group!(benches, loading);
criterion_main!(benches);
