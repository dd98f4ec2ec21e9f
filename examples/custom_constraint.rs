//! A user-defined joint equality constraint, no change to jointly needed:
//! keep the elbow flexion of the Harmony arm at a sinusoidal function of the
//! shoulder flexion, θ_elbow = −0.8 − 0.3·sin(θ_flexion), next to the shipped
//! SHR and parallelogram constraints.
//!
//! Run: `cargo run --release --example custom_constraint`

use std::sync::Arc;

use jointly::JointEquality;
use jointly::qp::QpKind;
use jointly::solver::{Settings, Target};
use jointly::{Chain, KinematicState, Model, SolverKind};

/// θ_elbow = −0.8 − 0.3·sin(θ_flexion).
#[derive(Debug)]
struct ElbowFollowsShoulder {
    elbow: usize,
    sources: [usize; 1],
}

impl JointEquality for ElbowFollowsShoulder {
    fn name(&self) -> &str {
        "elbow_follows_shoulder"
    }
    fn kind(&self) -> &'static str {
        "custom"
    }
    fn dependent(&self) -> usize {
        self.elbow
    }
    fn sources(&self) -> &[usize] {
        &self.sources
    }
    fn residual(&self, _chain: &Chain, s: &KinematicState) -> f64 {
        let q = s.q();
        q[self.elbow] - (-0.8 - 0.3 * q[self.sources[0]].sin())
    }
    fn residual_gradient(&self, chain: &Chain, s: &KinematicState, g: &mut [f64]) -> f64 {
        g.fill(0.0);
        g[self.elbow] = 1.0;
        g[self.sources[0]] = 0.3 * s.q()[self.sources[0]].cos();
        self.residual(chain, s)
    }
    fn describe(&self, chain: &Chain) -> String {
        format!(
            "{} = -0.8 - 0.3·sin({})",
            chain.variable_joint(self.elbow).name,
            chain.variable_joint(self.sources[0]).name
        )
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let shipped = jointly::load("harmony", &Default::default())?.model;
    let chain = shipped.chain().clone();
    let elbow = chain.require_variable("right_elbow_flexion")?;
    let flexion = chain.require_variable("right_shoulder_flexion")?;
    // Our constraint next to the shipped ones (which already hold the URDF
    // mimics), validated together, with the shipped tasks and home.
    let mut builder = Model::builder(chain)
        .name("harmony+custom")
        .without_mimic_constraints()
        .constraint_set(shipped.constraints().clone())
        .constraint(ElbowFollowsShoulder {
            elbow,
            sources: [flexion],
        })
        .home(shipped.home().to_vec());
    for task in shipped.tasks() {
        builder = builder.task(task.clone());
    }
    let model = Arc::new(builder.build()?);
    for c in model.constraints().iter() {
        println!("{:10} {}", c.kind(), c.describe(model.chain()));
    }
    let mut q = model.home().to_vec();
    let home = model.chain().fk(&q)?.translation;
    let mut solver = SolverKind::Qp(QpKind::Qp).build(Arc::clone(&model), Settings::default())?;
    let report = solver.solve(
        &mut q,
        &Target::position([home.x + 0.03, home.y, home.z + 0.02]),
    )?;
    println!(
        "{:?}: hand error {:.1e} m, largest constraint residual {:.1e} rad",
        report.status,
        report.position_error,
        report.constraint_errors.max_abs()
    );
    Ok(())
}
