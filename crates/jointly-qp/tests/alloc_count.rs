//! Counts heap allocations per `QpStep::solve` with a counting global allocator.
//!
//! Run with `cargo test -p jointly-qp --release --test alloc_count -- --nocapture` to see
//! the numbers. Clarabel allocates internally; this only measures and reports (and guards
//! against this crate adding allocations: the count must not grow with the solve count).

// Test-only: a `GlobalAlloc` impl is unavoidably `unsafe`. It forwards to `System`
// unchanged and only bumps counters. The library itself stays `#![forbid(unsafe_code)]`.
#![allow(unsafe_code)]
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

use jointly_qp::{QpProblem, QpStep};

struct Counting;

static ALLOCS: AtomicUsize = AtomicUsize::new(0);
static BYTES: AtomicUsize = AtomicUsize::new(0);

// SAFETY: every method forwards to `System` with the caller's arguments unchanged.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::Relaxed);
        BYTES.fetch_add(layout.size(), Ordering::Relaxed);
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::Relaxed);
        BYTES.fetch_add(layout.size(), Ordering::Relaxed);
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::Relaxed);
        BYTES.fetch_add(new_size, Ordering::Relaxed);
        // SAFETY: same contract as the caller's.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// The only test in this binary, so no other thread allocates while it counts.
#[test]
fn allocations_per_solve() {
    let (n, m, p) = (8, 3, 2);
    let mut seed = 0x9e37_79b9_7f4a_7c15_u64;
    let mut next = move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    let mut j = vec![0.0; m * n];
    let mut dx = vec![0.0; m];
    let mut c_mat = vec![0.0; p * n];
    let mut c = vec![0.0; p];
    let lo = vec![-0.1; n];
    let hi = vec![0.1; n];
    let mut refill = |j: &mut [f64], dx: &mut [f64], c_mat: &mut [f64], c: &mut [f64]| {
        j.iter_mut().for_each(|x| *x = next());
        dx.iter_mut().for_each(|x| *x = 0.1 * next());
        c_mat.iter_mut().for_each(|x| *x = next());
        c.iter_mut().for_each(|x| *x = 0.01 * next());
    };

    refill(&mut j, &mut dx, &mut c_mat, &mut c);
    let before_new = ALLOCS.load(Ordering::Relaxed);
    let mut step = QpStep::new(n, m, p).unwrap();
    let after_new = ALLOCS.load(Ordering::Relaxed);

    let first = {
        let pr = QpProblem {
            jacobian: &j,
            task_error: &dx,
            weights: None,
            eq_jacobian: &c_mat,
            eq_residual: &c,
            lower: &lo,
            upper: &hi,
            damping: 1e-3,
        };
        let a = ALLOCS.load(Ordering::Relaxed);
        step.solve(&pr).unwrap();
        ALLOCS.load(Ordering::Relaxed) - a
    };

    let solves = 200;
    let mut total = 0;
    let mut per_solve = Vec::with_capacity(solves);
    for _ in 0..solves {
        refill(&mut j, &mut dx, &mut c_mat, &mut c);
        let pr = QpProblem {
            jacobian: &j,
            task_error: &dx,
            weights: None,
            eq_jacobian: &c_mat,
            eq_residual: &c,
            lower: &lo,
            upper: &hi,
            damping: 1e-3,
        };
        let a = ALLOCS.load(Ordering::Relaxed);
        step.solve(&pr).unwrap();
        let used = ALLOCS.load(Ordering::Relaxed) - a;
        per_solve.push(used);
        total += used;
    }
    per_solve.sort_unstable();
    let stats = step.stats();
    println!(
        "QpStep::new: {} allocations; first solve (builds Clarabel): {first}; \
         in-place solves: {:.1} allocations/solve on average (min {}, median {}, max {}); \
         {:.1} IPM iterations/solve",
        after_new - before_new,
        total as f64 / solves as f64,
        per_solve[0],
        per_solve[solves / 2],
        per_solve[solves - 1],
        stats.total_iterations as f64 / stats.solves as f64,
    );
    assert_eq!(stats.solver_builds, 1);
    // Measured, not a contract of Clarabel: a generous guard against regressions.
    assert!(
        per_solve[solves - 1] < 1000,
        "allocations per solve exploded"
    );
}
