//! The hot path allocates nothing after construction: `Chain::update`,
//! `Chain::tip_jacobian_into`, `Chain::link_jacobian_into` and
//! `ConstraintSet::jacobian_into` / `residuals_into` (constraints of every
//! kind, including the SHR-style elevation polynomial), counted with a
//! counting global allocator.

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;
#[path = "common/counting_alloc.rs"]
mod counting_alloc;

use common::{ArmSpec, build_all, random_constraints};
use counting_alloc::allocations;
use jointly_core::solver::RowMatrix;
use jointly_core::{ConstraintSet, LinkId, MimicMode};
use proptest::strategy::{Strategy, ValueTree};
use proptest::test_runner::TestRunner;

#[global_allocator]
static GLOBAL: counting_alloc::Counting = counting_alloc::Counting;

#[test]
fn counter_sees_allocations() {
    // Guards against a counter that never counts (the test below would pass
    // trivially).
    let before = allocations();
    let v = std::hint::black_box(vec![1u8; 64]);
    assert!(allocations() > before);
    drop(v);
}

#[test]
fn kinematics_and_constraints_allocate_nothing_after_construction() {
    let mut runner = TestRunner::deterministic();
    let strategy = common::arm_with(6, 12);
    for case in 0..50u64 {
        let arm: ArmSpec = strategy.new_tree(&mut runner).unwrap().current();
        let chain = arm.chain(MimicMode::Constraint);
        let specs = random_constraints(&chain, case, false);
        let set = ConstraintSet::new(&chain, build_all(&chain, &specs)).unwrap();
        let n = chain.dof();
        let mut state = chain.state();
        let mut jac = nalgebra::Matrix6xX::zeros(n);
        let mut res = vec![0.0; set.len()];
        let mut rows = RowMatrix::zeros(set.len(), n);
        let qs: Vec<Vec<f64>> = (0..20)
            .map(|k| (0..n).map(|i| ((k * n + i) as f64 * 0.37).sin()).collect())
            .collect();
        let tip_link = LinkId(chain.links().len() - 1);
        let point = nalgebra::Vector3::new(0.1, -0.2, 0.3);

        let before = allocations();
        let mut sink = 0.0;
        for q in &qs {
            chain.update(&mut state, q).unwrap();
            chain.tip_jacobian_into(&state, &mut jac);
            chain.link_jacobian_into(&state, tip_link, &point, &mut jac);
            set.jacobian_into(&chain, &state, &mut res, &mut rows);
            set.residuals_into(&chain, &state, &mut res);
            sink += jac[0] + rows.view().as_slice().first().copied().unwrap_or(0.0) + res[0];
        }
        let count = allocations() - before;
        std::hint::black_box(sink);
        assert_eq!(
            count, 0,
            "case {case}: {count} allocations in the hot path ({specs:?})"
        );
    }
}
