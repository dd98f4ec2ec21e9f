//! Global full-pose IK (`GlobalSolver`) on the shipped panda and iiwa14:
//! 1000 random reachable targets (q uniform within limits, FK), seed the
//! middle of the joint ranges, 5 ms budget, tolerance 1e-5. One criterion
//! iteration solves the next target (single thread). Batch throughput of
//! `solve_batch` on 1 and 2 rayon threads over the same 5000 targets: with
//! per-target times up to ~100x the median, the last heavy target of a
//! 1000-target batch keeps one thread busy alone for up to ~10% of the
//! batch, which is the bench's size, not the solver's scaling.
//! Success rates and p50/p95/p99 are printed before the timings.
//!
//! Run: `cargo bench --bench global`.
#![allow(missing_docs, clippy::unwrap_used, clippy::expect_used)]

use std::hint::black_box;
use std::sync::Arc;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use jointly::solver::{
    GlobalReport, GlobalSettings, GlobalSolver, Seeds, Settings, mid_range,
    random_reachable_targets, solve_batch, stream_seed,
};

const N: usize = 1000;
const BATCH: usize = 5000;

fn summary(name: &str, rs: &[GlobalReport]) {
    let mut t: Vec<f64> = rs.iter().map(|r| r.time.as_secs_f64() * 1e6).collect();
    t.sort_by(f64::total_cmp);
    let p = |f: f64| t[((f * t.len() as f64).ceil() as usize).clamp(1, t.len()) - 1];
    let ok = rs.iter().filter(|r| r.success).count();
    println!(
        "{name}: success {:.2}% ({ok}/{}), p50 {:.1} µs, p95 {:.1} µs, p99 {:.1} µs",
        100.0 * ok as f64 / rs.len() as f64,
        rs.len(),
        p(0.5),
        p(0.95),
        p(0.99)
    );
}

fn global(c: &mut Criterion) {
    for name in ["panda", "iiwa14"] {
        let model = Arc::new(
            jointly::load(name, &Default::default())
                .expect("shipped")
                .model,
        );
        // both ship with a pose task: the targets are full poses
        let targets = random_reachable_targets(&model, N, 1).expect("targets");
        let seed = mid_range(&model);
        let (global, settings) = (GlobalSettings::default(), Settings::default());
        let mut solver = GlobalSolver::new(Arc::clone(&model), global, settings).expect("solver");
        let rs: Vec<GlobalReport> = targets
            .iter()
            .enumerate()
            .map(|(i, t)| {
                solver
                    .solve(&seed, t, stream_seed(0, i as u64))
                    .expect("solve")
            })
            .collect();
        summary(&format!("global pose/{name}"), &rs);
        let mut report = GlobalReport::default();
        let mut k = 0;
        c.bench_function(&format!("global pose/{name}"), |b| {
            b.iter(|| {
                k = (k + 1) % N;
                solver
                    .solve_into(&seed, &targets[k], stream_seed(0, k as u64), &mut report)
                    .expect("solve");
                black_box(report.success);
            })
        });
        let batch = random_reachable_targets(&model, BATCH, 2).expect("targets");
        let mut group = c.benchmark_group(format!("batch pose/{name}"));
        group.throughput(Throughput::Elements(BATCH as u64));
        group.sample_size(10);
        for threads in [1, 2] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .expect("pool");
            group.bench_function(format!("{threads} threads"), |b| {
                b.iter(|| {
                    pool.install(|| {
                        black_box(
                            solve_batch(&model, &batch, Seeds::MidRange, global, settings, &|| {})
                                .expect("batch"),
                        )
                    })
                })
            });
        }
        group.finish();
    }
}

criterion_group!(benches, global);
criterion_main!(benches);
