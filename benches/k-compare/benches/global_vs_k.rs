//! Global full-pose IK, jointly vs the `k` crate, in the same run on the same
//! targets: 1000 random reachable poses (jointly's `random_reachable_targets`,
//! rng seed 1) of the shipped panda (tip `panda_hand_tcp`) and iiwa14 (tip
//! `iiwa_link_ee`), seed the middle of the joint ranges, tolerance 1e-5 m and
//! 1e-5 rad, budget 5 ms per target, single thread.
//!
//! * `jointly`: `GlobalSolver` (LM + priority + random restarts).
//! * `k single`: `k::JacobianIkSolver::new(1e-5, 1e-5, 0.5, 100)` once from the seed
//!   (k's own algorithm, no restarts).
//! * `k restarts`: the same solver restarted from uniform random q within
//!   the limits (the same SplitMix64) until success or 5 ms — k given the
//!   same restart policy as jointly.
//!
//! Success rates and p50/p99 are printed first, then criterion times one
//! target per iteration (cycling through the 1000).
//!
//! Run: `cargo bench --manifest-path benches/k-compare/Cargo.toml --bench global_vs_k`
#![allow(missing_docs, clippy::unwrap_used, clippy::expect_used)]

use std::hint::black_box;
use std::sync::Arc;
use std::time::{Duration, Instant};

use criterion::{Criterion, criterion_group, criterion_main};
use jointly_core::solver::{
    GlobalReport, GlobalSettings, GlobalSolver, Settings, SplitMix64, Target, mid_range,
    random_reachable_targets, sample_within_limits, stream_seed,
};
use k::prelude::*;

const ROOT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../models");
const N: usize = 1000;
const BUDGET: Duration = Duration::from_micros(5000);

fn k_target(t: &Target) -> k::Isometry3<f64> {
    let g = t.first();
    let r = g.orientation.expect("pose target");
    let q = nalgebra::UnitQuaternion::from_matrix(&r);
    k::Isometry3::from_parts(
        k::Translation3::new(g.position.x, g.position.y, g.position.z),
        k::UnitQuaternion::from_quaternion(k::nalgebra::Quaternion::new(q.w, q.i, q.j, q.k)),
    )
}

struct KIk {
    chain: k::SerialChain<f64>,
    solver: k::JacobianIkSolver<f64>,
    limits: Vec<jointly_core::Limits>,
    q: Vec<f64>,
}

impl KIk {
    /// (success, restarts) from `seed`; restarts only when `restart`.
    fn solve(
        &mut self,
        seed: &[f64],
        t: &k::Isometry3<f64>,
        rng: u64,
        restart: bool,
    ) -> (bool, usize) {
        let start = Instant::now();
        let mut rng = SplitMix64::new(rng);
        self.chain.set_joint_positions_clamped(seed);
        let mut restarts = 0;
        loop {
            if self.solver.solve(&self.chain, t).is_ok() {
                return (true, restarts);
            }
            if !restart || start.elapsed() >= BUDGET {
                return (false, restarts);
            }
            restarts += 1;
            sample_within_limits(&self.limits, &mut rng, &mut self.q);
            self.chain.set_joint_positions_clamped(&self.q);
        }
    }
}

fn stats(name: &str, times: &mut [f64], ok: usize) {
    times.sort_by(f64::total_cmp);
    let p = |f: f64| times[((f * times.len() as f64).ceil() as usize).clamp(1, times.len()) - 1];
    let mean = times.iter().sum::<f64>() / times.len() as f64;
    println!(
        "{name:<28} success {:6.2}%  p50 {:8.1} µs  p95 {:8.1} µs  p99 {:8.1} µs  mean {:8.1} µs",
        100.0 * ok as f64 / times.len() as f64,
        p(0.5),
        p(0.95),
        p(0.99),
        mean
    );
}

fn global_vs_k(c: &mut Criterion) {
    for (name, urdf, tip) in [
        ("panda", "panda/panda.urdf", "panda_hand_tcp"),
        ("iiwa14", "iiwa14/iiwa14.urdf", "iiwa_link_ee"),
    ] {
        let model = Arc::new(
            jointly_urdf::load(name, &Default::default())
                .expect("shipped")
                .model,
        );
        assert_eq!(model.chain().tip(), tip);
        // both ship with a pose task: the targets are full poses
        let targets = random_reachable_targets(&model, N, 1).expect("targets");
        let kt: Vec<k::Isometry3<f64>> = targets.iter().map(k_target).collect();
        let seed = mid_range(&model);
        let chain = k::Chain::<f64>::from_urdf_file(format!("{ROOT}/{urdf}")).expect("k loads");
        let end = chain.find_link(tip).expect("tip link in k");
        let kchain = k::SerialChain::from_end(end);
        assert_eq!(kchain.dof(), model.dof());
        let mut kik = KIk {
            chain: kchain,
            solver: k::JacobianIkSolver::new(1e-5, 1e-5, 0.5, 100),
            limits: model.chain().limits().to_vec(),
            q: vec![0.0; model.dof()],
        };
        // same FK first
        kik.chain.set_joint_positions_clamped(&seed);
        kik.chain.update_transforms();
        let kp = kik.chain.end_transform().translation.vector;
        let jp = model.chain().fk(&seed).unwrap().translation;
        assert!(
            (kp.x - jp.x).abs() + (kp.y - jp.y).abs() + (kp.z - jp.z).abs() < 1e-9,
            "{name}: same FK"
        );

        let mut solver = GlobalSolver::new(Arc::clone(&model), GlobalSettings::default(), Settings::default())
            .expect("solver");
        let mut report = GlobalReport::default();
        let (mut tj, mut oj) = (Vec::with_capacity(N), 0);
        for (i, t) in targets.iter().enumerate() {
            solver
                .solve_into(&seed, t, stream_seed(0, i as u64), &mut report)
                .unwrap();
            tj.push(report.time.as_secs_f64() * 1e6);
            oj += usize::from(report.success);
        }
        println!("--- {name}: {N} random reachable poses, tolerance 1e-5, budget 5 ms");
        stats(&format!("{name} jointly"), &mut tj, oj);
        for (label, restart) in [("k single", false), ("k restarts", true)] {
            let (mut tk, mut ok) = (Vec::with_capacity(N), 0);
            for (i, t) in kt.iter().enumerate() {
                let start = Instant::now();
                let (s, _) = kik.solve(&seed, t, stream_seed(0, i as u64), restart);
                tk.push(start.elapsed().as_secs_f64() * 1e6);
                ok += usize::from(s);
            }
            stats(&format!("{name} {label}"), &mut tk, ok);
        }

        let mut group = c.benchmark_group(format!("global pose/{name}"));
        let mut k_idx = 0;
        group.bench_function("jointly", |b| {
            b.iter(|| {
                k_idx = (k_idx + 1) % N;
                solver
                    .solve_into(
                        &seed,
                        &targets[k_idx],
                        stream_seed(0, k_idx as u64),
                        &mut report,
                    )
                    .unwrap();
                black_box(report.success);
            })
        });
        for (label, restart) in [("k single", false), ("k restarts", true)] {
            let mut k_idx = 0;
            group.bench_function(label, |b| {
                b.iter(|| {
                    k_idx = (k_idx + 1) % N;
                    black_box(kik.solve(&seed, &kt[k_idx], stream_seed(0, k_idx as u64), restart));
                })
            });
        }
        group.finish();
    }
}

criterion_group!(benches, global_vs_k);
criterion_main!(benches);
