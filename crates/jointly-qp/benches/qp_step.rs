//! Criterion bench of one QP step: n = 8 variables, m = 3 task rows, p = 2 equality rows,
//! random well-conditioned data with bounds ±0.1, the data changing on every solve.
//!
//! `in_place` keeps the Clarabel solver alive and updates P, q, A, b; `rebuild` builds a
//! new solver every time (for comparison).

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use jointly_qp::{QpOptions, QpProblem, QpStep};

const N: usize = 8;
const M: usize = 3;
const P: usize = 2;

struct Data {
    j: Vec<f64>,
    dx: Vec<f64>,
    c_mat: Vec<f64>,
    c: Vec<f64>,
}

fn datasets(count: usize) -> Vec<Data> {
    let mut seed = 0x2545_f491_4f6c_dd1d_u64;
    let mut next = move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    (0..count)
        .map(|_| Data {
            j: (0..M * N).map(|_| next()).collect(),
            dx: (0..M).map(|_| 0.1 * next()).collect(),
            c_mat: (0..P * N).map(|_| next()).collect(),
            c: (0..P).map(|_| 0.01 * next()).collect(),
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let data = datasets(64);
    let lo = [-0.1; N];
    let hi = [0.1; N];
    let problems: Vec<QpProblem<'_>> = data
        .iter()
        .map(|d| QpProblem {
            jacobian: &d.j,
            task_error: &d.dx,
            weights: None,
            eq_jacobian: &d.c_mat,
            eq_residual: &d.c,
            lower: &lo,
            upper: &hi,
            damping: 1e-3,
        })
        .collect();

    for (name, reuse) in [
        ("qp_step_n8_m3_p2/in_place", true),
        ("qp_step_n8_m3_p2/rebuild", false),
    ] {
        let options = QpOptions {
            reuse_solver: reuse,
            ..QpOptions::default()
        };
        let Ok(mut step) = QpStep::with_options(N, M, P, options) else {
            return;
        };
        let mut k = 0;
        c.bench_function(name, |b| {
            b.iter(|| {
                k = (k + 1) % problems.len();
                black_box(step.solve(black_box(&problems[k])).map(|d| d[0]).ok())
            });
        });
        let s = step.stats();
        eprintln!(
            "{name}: {} solves, {} builds, {:.1} iterations/solve",
            s.solves,
            s.solver_builds,
            s.total_iterations as f64 / s.solves.max(1) as f64
        );
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
