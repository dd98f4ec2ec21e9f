//! Priority from seeds with every joint at one of its limits (the public Panda URDF
//! vendored in `tests/data`): a local solve may fail from such a seed, but it may stop
//! without moving only where no feasible direction reduces the task error (first-order
//! stationarity in the joint-limit box). SNS scales the task's own direction, and from a
//! corner no scaling of it may fit: before the projected-gradient descent of
//! `sns::Stack::descend`, 23 of 200 such seeds came back unmoved after one iteration,
//! `unreachable`, with the target reachable (FK of an in-limit posture).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::sync::Arc;

use jointly::core::rng::SplitMix64;
use jointly::solver::{Report, Settings, Target};
use jointly::{LoadOptions, Model, SolverKind, TaskKind};

fn panda() -> Arc<Model> {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/panda.urdf");
    let options = LoadOptions {
        tip: Some("panda_link8".into()),
        task: Some(TaskKind::Position),
        ..Default::default()
    };
    Arc::new(jointly::load(path, &options).expect("panda").model)
}

/// Whether `q` is first-order stationary for ½‖target − p(q)‖² in the limit box: every
/// component of the gradient Jᵀe that points into the box is below `tol` (relative).
fn stationary(model: &Model, q: &[f64], target: [f64; 3], tol: f64) -> bool {
    let mut state = model.chain().state();
    model.chain().update(&mut state, q).unwrap();
    let p = state.tip().translation;
    let e = [target[0] - p.x, target[1] - p.y, target[2] - p.z];
    let mut jac = jointly::nalgebra::Matrix6xX::zeros(model.dof());
    model.chain().tip_jacobian_into(&state, &mut jac);
    let scale = e.iter().map(|v| v * v).sum::<f64>().sqrt();
    model.chain().limits().iter().enumerate().all(|(j, l)| {
        let g: f64 = (0..3).map(|r| jac[(r, j)] * e[r]).sum();
        let blocked = (g > 0.0 && q[j] >= l.upper) || (g < 0.0 && q[j] <= l.lower);
        blocked || g.abs() <= tol * scale
    })
}

/// 200 targets (FK of random in-limit postures), each from a seed with every joint at
/// its lower or upper limit at random.
fn corner_cases(model: &Model) -> Vec<(Vec<f64>, [f64; 3])> {
    let limits = model.chain().limits();
    let mut rng = SplitMix64::new(7);
    (0..200)
        .map(|_| {
            let posture: Vec<f64> = limits.iter().map(|l| rng.range(l.lower, l.upper)).collect();
            let p = model.chain().fk(&posture).unwrap().translation;
            let seed = limits
                .iter()
                .map(|l| {
                    if rng.next_f64() < 0.5 {
                        l.lower
                    } else {
                        l.upper
                    }
                })
                .collect();
            (seed, [p.x, p.y, p.z])
        })
        .collect()
}

#[test]
fn regression_priority_from_a_seed_at_its_limits_stopped_after_one_iteration() {
    let model = panda();
    let mut q = vec![2.8973, -1.7628, 2.8973, -0.0698, 2.8973, -0.0175, 2.8973];
    let target = [
        0.112_560_680_368_374_13,
        -0.516_264_231_711_265,
        0.650_150_540_431_399_1,
    ];
    assert!(
        !stationary(&model, &q, target, 1e-6),
        "the seed is not a local optimum: joints 1 and 2 can move into the box"
    );
    let mut solver = SolverKind::Priority
        .build(Arc::clone(&model), Settings::default())
        .unwrap();
    let report = solver.solve(&mut q, &Target::position(target)).unwrap();
    assert!(
        report.status.is_converged(),
        "{:?} after {} iterations, {:.3e} m",
        report.status,
        report.iterations,
        report.position_error
    );
}

#[test]
fn priority_never_stops_unmoved_at_a_corner_it_could_leave() {
    let model = panda();
    let cases = corner_cases(&model);
    let mut report = Report::for_model(&model);
    let mut converged = [0usize; 2];
    for (k, kind) in [SolverKind::Priority, "qp".parse().unwrap()]
        .into_iter()
        .enumerate()
    {
        let mut solver = kind.build(Arc::clone(&model), Settings::default()).unwrap();
        for (seed, target) in &cases {
            let mut q = seed.clone();
            solver
                .solve_into(&mut q, &Target::position(*target), &mut report)
                .unwrap();
            if report.status.is_converged() {
                converged[k] += 1;
                continue;
            }
            if kind == SolverKind::Priority && report.iterations <= 1 {
                assert!(
                    stationary(&model, seed, *target, 1e-6),
                    "priority stopped after {} iteration(s) at the seed {seed:?} (target \
                     {target:?}), which is not stationary",
                    report.iterations
                );
            }
        }
    }
    // Measured: priority 134, qp 140 of 200 (before the descent: priority 114, and 23
    // seeds that were not stationary came back unmoved after one iteration).
    assert!(
        converged[0] >= 125 && 10 * converged[0] >= 8 * converged[1],
        "converged from a corner: priority {}, qp {} of 200",
        converged[0],
        converged[1]
    );
}
