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
//! Batch scaling (issue #15, 2 threads >= 1.8x one), printed before each
//! robot's `batch pose` group. The criterion group runs "1 threads" and
//! "2 threads" one after the other, 12 s each; on a shared or throttled
//! machine whose speed drifts by tens of percent within a second, that
//! drift between the two runs dominates their ratio. So the same 5000
//! targets are also timed in K = 15 interleaved pairs (after 2 warm-up
//! rounds), one run on a 1-thread rayon pool and one on a 2-thread pool,
//! the order alternating (even pairs 1 then 2, odd pairs 2 then 1), and the
//! median of the 15 per-pair ratios is printed with its min and max. Each
//! run of a pair is `REPS` = 8 batches back to back (one batch is ~0.1 s on
//! one thread, the drift's own time scale; ~35 s per robot in all). The
//! control, timed in the same pairs (after the 2-thread run of even pairs,
//! before it in odd ones): the batch split in two halves solved by two
//! `std::thread::scope` threads, each with its own clone of one
//! `GlobalSolver`, i.e. the machine's own two-thread ceiling for this work
//! without rayon (the halves are split by count, not by work; their shares
//! of the iterations are printed). These runs use an iteration budget
//! (`Budget::Iterations(5000)`), not the 5 ms time budget: with a time
//! budget a slow moment cuts searches short and changes the work done,
//! with an iteration budget every run does bit-identical work, which the
//! bench asserts (success, iterations and `q` of every report equal in all
//! three variants). The posture table is built once per model and cached
//! while the model lives (`PostureTable::shared`), so no run times its
//! build; one `GlobalSolver` with the same settings is held alive across
//! all of them and the halves clone it.
//!
//! Run: `cargo bench --bench global`; the scaling lines alone, with the
//! batch groups: `cargo bench --bench global -- "batch pose"`.
#![allow(missing_docs, clippy::unwrap_used, clippy::expect_used)]

use std::hint::black_box;
use std::sync::Arc;
use std::time::Instant;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use jointly::Model;
use jointly::solver::{
    Budget, GlobalReport, GlobalSettings, GlobalSolver, Seeds, Settings, Target, mid_range,
    random_reachable_targets, solve_batch, stream_seed,
};

const N: usize = 1000;
const BATCH: usize = 5000;
/// Interleaved pairs of the scaling measurement, and warm-up rounds.
const PAIRS: usize = 15;
const WARMUP: usize = 2;
/// Batches solved back to back in each timed run of a pair: one batch is
/// ~0.1 s on one thread, the time scale of the machine's drift.
const REPS: usize = 8;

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

/// What must be equal for two runs to have done the same work.
fn work(rs: &[GlobalReport]) -> Vec<(bool, usize, Vec<u64>)> {
    rs.iter()
        .map(|r| {
            (
                r.success,
                r.iterations,
                r.q.iter().map(|x| x.to_bits()).collect(),
            )
        })
        .collect()
}

/// Median, min and max.
fn spread(mut v: Vec<f64>) -> (f64, f64, f64) {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    let median = if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    };
    (median, v[0], v[n - 1])
}

/// The interleaved A/B of `solve_batch` on 1 and 2 rayon threads, with two
/// std threads on the halves as the control (see the module doc).
fn scaling(name: &str, model: &Arc<Model>, batch: &[Target], settings: Settings) {
    let global = GlobalSettings {
        budget: Budget::Iterations(5000),
        ..Default::default()
    };
    // Held for the whole measurement: keeps the posture table cached for
    // the solvers `solve_batch` builds, and the control's threads clone it.
    let held = GlobalSolver::new(Arc::clone(model), global, settings).expect("solver");
    let seed = mid_range(model);
    let pools = [1, 2].map(|n| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .expect("pool")
    });
    let rayon_run = |threads: usize| {
        let pool = &pools[threads - 1];
        let t = Instant::now();
        let rs = pool.install(|| {
            solve_batch(model, batch, Seeds::MidRange, global, settings, &|| {}).expect("batch")
        });
        (t.elapsed().as_secs_f64(), rs)
    };
    let half = |from: usize, ts: &[Target]| {
        let mut s = held.clone();
        ts.iter()
            .enumerate()
            .map(|(i, t)| {
                s.solve(&seed, t, stream_seed(global.rng_seed, (from + i) as u64))
                    .expect("solve")
            })
            .collect::<Vec<_>>()
    };
    let halves_run = || {
        let (h1, h2) = batch.split_at(batch.len() / 2);
        let t = Instant::now();
        let (mut a, b) = std::thread::scope(|s| {
            let other = s.spawn(|| half(h1.len(), h2));
            (half(0, h1), other.join().expect("thread"))
        });
        let dt = t.elapsed().as_secs_f64();
        a.extend(b);
        (dt, a)
    };
    let reference = work(&rayon_run(1).1);
    let check = |what: &str, rs: &[GlobalReport]| {
        assert!(
            work(rs) == reference,
            "batch scaling/{name}: {what} did other work than 1 thread"
        );
    };
    let (mut ratio, mut ceiling, mut one) = (Vec::new(), Vec::new(), Vec::new());
    for round in 0..WARMUP + PAIRS {
        // even: 1, 2, halves; odd: halves, 2, 1
        let (mut t1, mut t2, mut th) = (0.0, 0.0, 0.0);
        for step in 0..3 {
            let step = if round % 2 == 0 { step } else { 2 - step };
            for _ in 0..REPS {
                match step {
                    0 => {
                        let (dt, rs) = rayon_run(1);
                        check("1 thread", &rs);
                        t1 += dt;
                    }
                    1 => {
                        let (dt, rs) = rayon_run(2);
                        check("2 threads", &rs);
                        t2 += dt;
                    }
                    _ => {
                        let (dt, rs) = halves_run();
                        check("two halves", &rs);
                        th += dt;
                    }
                }
            }
        }
        if round >= WARMUP {
            ratio.push(t1 / t2);
            ceiling.push(t1 / th);
            one.push(t1 / REPS as f64);
        }
    }
    let iters = |rs: &[(bool, usize, Vec<u64>)]| rs.iter().map(|r| r.1).sum::<usize>() as f64;
    let first_half = iters(&reference[..batch.len() / 2]) / iters(&reference);
    let ((r, r_lo, r_hi), (c, c_lo, c_hi)) = (spread(ratio), spread(ceiling));
    println!(
        "batch scaling/{name}: 2 threads / 1 thread, median of {PAIRS} interleaved pairs \
         {r:.2}x (min {r_lo:.2}, max {r_hi:.2}); two independent threads (the machine's \
         ceiling) {c:.2}x (min {c_lo:.2}, max {c_hi:.2}; halves {:.1}/{:.1}% of the \
         iterations); 1 thread {:.0} ms median; equal work asserted",
        100.0 * first_half,
        100.0 * (1.0 - first_half),
        1e3 * spread(one).0,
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
        scaling(name, &model, &batch, settings);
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
