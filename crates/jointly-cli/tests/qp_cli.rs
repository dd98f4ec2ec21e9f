//! Issue #11 through the binary: the QP formulations on the issue's own examples.
//!
//! * `solve harmony --target=0.02,-0.2,0.58 --solver qp` said `unreachable` (a Clarabel
//!   error mislabelled) while priority converged: every QP formulation converges now, in
//!   at most priority's iterations + 2.
//! * A one-shot `solve` was throttled by a velocity bound with a default time step it
//!   could not change (UR5: 83 QP iterations against priority's 19): without `--dt` no
//!   velocity bound applies and the QP takes at most priority's iterations + 2; with
//!   `--dt` the bound applies (more iterations).
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod support;

use serde_json::Value;
use support::expect;

const QP: [&str; 3] = ["qp", "qp-soft", "hqp"];

fn solve(model: &[&str], target: &str, solver: &str, extra: &[&str]) -> Value {
    let target = format!("--target={target}");
    let mut args = vec!["solve"];
    args.extend_from_slice(model);
    args.extend([target.as_str(), "--solver", solver, "--json"]);
    args.extend_from_slice(extra);
    expect(&args, 0).json()
}

fn iterations(v: &Value) -> u64 {
    v["iterations"].as_u64().unwrap()
}

#[test]
fn the_issues_harmony_target_converges_with_every_qp_formulation() {
    let model = ["harmony"];
    let target = "0.02,-0.2,0.58";
    let priority = solve(&model, target, "priority", &[]);
    assert_eq!(priority["status"], "converged");
    for solver in QP {
        let v = solve(&model, target, solver, &[]);
        assert_eq!(v["status"], "converged", "{solver}: {v}");
        assert!(
            iterations(&v) <= iterations(&priority) + 2,
            "{solver}: {} iterations, priority {}",
            iterations(&v),
            iterations(&priority)
        );
    }
}

#[test]
fn a_one_shot_qp_solve_has_no_velocity_bound_unless_dt_is_given() {
    let urdf = concat!(env!("CARGO_MANIFEST_DIR"), "/../../tests/data/ur5.urdf");
    let model = [urdf, "--tip", "ee_link"];
    let ready = "--seed-q=0,-1.2,1.5,-1.9,-1.57,0";
    // Targets: the tip at the ready posture moved by up to 1 rad per joint.
    let postures = [
        "0.8,-0.6,1.0,-1.2,-1.0,0.5",
        "-0.5,-1.5,2.0,-2.5,-1.2,-0.3",
        "0.3,-0.9,1.2,-1.5,-2.0,0.8",
        "-0.9,-1.0,0.8,-1.6,-1.4,0.0",
        "0.5,-1.4,1.9,-1.0,-1.8,-0.7",
    ];
    let mut slowed = 0;
    for q in postures {
        let fk = expect(
            &[
                "fk",
                urdf,
                "--tip",
                "ee_link",
                &format!("--q={q}"),
                "--json",
            ],
            0,
        )
        .json();
        let p: Vec<String> = fk["position"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap().to_string())
            .collect();
        let target = p.join(",");
        let priority = solve(&model, &target, "priority", &[ready]);
        assert_eq!(priority["status"], "converged", "{q}: {priority}");
        for solver in QP {
            let free = solve(&model, &target, solver, &[ready]);
            assert_eq!(free["status"], "converged", "{solver} {q}: {free}");
            assert!(
                iterations(&free) <= iterations(&priority) + 2,
                "{solver} {q}: {} iterations, priority {}",
                iterations(&free),
                iterations(&priority)
            );
            let bounded = solve(
                &model,
                &target,
                solver,
                &[ready, "--dt", "0.01", "--allow-failures"],
            );
            assert!(
                iterations(&bounded) >= iterations(&free),
                "{solver} {q}: {} iterations with --dt 0.01, {} without",
                iterations(&bounded),
                iterations(&free)
            );
            slowed += usize::from(iterations(&bounded) > iterations(&free));
        }
    }
    // With --dt 0.01 a joint moves at most ~0.03 rad per iteration: the far targets take
    // more iterations than without a bound.
    assert!(slowed >= 5, "--dt slowed only {slowed} of 15 solves");
}
