//! FK + tip Jacobian of the shipped Panda (7 joints) and Harmony (8 joints)
//! chains, and the residual + gradient of the SHR constraint, all in place.
//! Run: `cargo bench --bench kinematics`.
#![allow(missing_docs, clippy::unwrap_used, clippy::expect_used)]

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};

fn kinematics(c: &mut Criterion) {
    for name in ["panda", "harmony"] {
        let model = jointly::load(name, &Default::default())
            .expect("shipped")
            .model;
        let chain = model.chain();
        let mut state = chain.state();
        let mut jac = jointly::nalgebra::Matrix6xX::zeros(chain.dof());
        let q = model.home().to_vec();
        c.bench_function(&format!("fk+jacobian/{name}/{}dof", chain.dof()), |b| {
            b.iter(|| {
                chain.update(&mut state, black_box(&q)).expect("fk");
                chain.tip_jacobian_into(&state, &mut jac);
                black_box(&jac);
            })
        });
    }
    let model = jointly::load("harmony", &Default::default())
        .expect("shipped")
        .model;
    let chain = model.chain();
    let mut state = chain.state();
    chain.update(&mut state, model.home()).expect("fk");
    let shr = model
        .constraints()
        .iter()
        .find(|c| c.kind() == "polynomial")
        .expect("SHR");
    let mut g = vec![0.0; chain.dof()];
    c.bench_function("shr residual+gradient/harmony", |b| {
        b.iter(|| black_box(shr.residual_gradient(chain, black_box(&state), &mut g)))
    });
}

criterion_group!(benches, kinematics);
criterion_main!(benches);
