//! Random postures within the limits and random reachable targets.

use crate::constraint::Projector;
use crate::error::{Error, ModelError, SolveError};
use crate::joint::Limits;
use crate::model::Model;
use crate::rng::SplitMix64;
use crate::solver::target::{Goal, Target};
use crate::task::TaskKind;

/// The sampling interval of a joint: its limits; [−π, π] when unlimited;
/// a 2π-wide interval from the finite bound when only one is finite.
pub(crate) fn sample_interval(l: &Limits) -> (f64, f64) {
    use std::f64::consts::PI;
    match (l.lower.is_finite(), l.upper.is_finite()) {
        (true, true) => (l.lower, l.upper),
        (true, false) => (l.lower, l.lower + 2.0 * PI),
        (false, true) => (l.upper - 2.0 * PI, l.upper),
        (false, false) => (-PI, PI),
    }
}

/// Uniform q within the limits (unlimited joints in [−π, π]), written
/// into `q`.
pub fn sample_within_limits(limits: &[Limits], rng: &mut SplitMix64, q: &mut [f64]) {
    for (v, l) in q.iter_mut().zip(limits) {
        let (lo, hi) = sample_interval(l);
        *v = rng.range(lo, hi);
    }
}

/// The middle of each joint's range (0 for unlimited joints), projected onto
/// the constraints when possible. The seed of a user without a good one
/// (`jointly bench` by default).
pub fn mid_range(model: &Model) -> Vec<f64> {
    let chain = model.chain();
    let mut q: Vec<f64> = chain
        .limits()
        .iter()
        .map(|l| {
            if l.is_bounded() {
                0.5 * (l.lower + l.upper)
            } else {
                0.0
            }
        })
        .collect();
    let mut projected = q.clone();
    if model
        .constraints()
        .project(chain, &mut projected, 1e-12)
        .is_ok()
    {
        q = projected;
    }
    q
}

/// Projects `q` onto the constraints and clamps it into the limits; true
/// when both hold (|c| < 1e-12 and q within the limits).
pub(crate) fn project_within_limits(
    model: &Model,
    projector: &mut Projector,
    q: &mut [f64],
) -> bool {
    let chain = model.chain();
    if !projector.project(chain, model.constraints(), q, 1e-12, 30) {
        return false;
    }
    let mut inside = true;
    for (v, l) in q.iter_mut().zip(chain.limits()) {
        if !l.contains(*v) {
            inside = false;
            *v = l.clamp(*v);
        }
    }
    inside
}

/// `n` random reachable targets: q uniform within the limits, projected onto
/// the constraints within the limits (redrawn until both hold), then one
/// goal per link task from FK (a full pose for pose tasks). Deterministic in
/// `seed`. Allocates; not for hot paths.
///
/// # Errors
/// `n` too large to allocate; a model whose constraints cannot be met
/// within the limits after 1000 draws for one target (`BadConstraint`).
pub fn random_reachable_targets(model: &Model, n: usize, seed: u64) -> Result<Vec<Target>, Error> {
    let mut out: Vec<Target> = Vec::new();
    out.try_reserve_exact(n).map_err(|_| SolveError::Capacity {
        what: "targets",
        requested: n,
    })?;
    let chain = model.chain();
    let mut rng = SplitMix64::new(seed);
    let mut projector = Projector::new(chain, model.constraints());
    let mut q = vec![0.0; model.dof()];
    let mut state = chain.state();
    for _ in 0..n {
        let mut ok = false;
        for _ in 0..1000 {
            sample_within_limits(chain.limits(), &mut rng, &mut q);
            if project_within_limits(model, &mut projector, &mut q) {
                ok = true;
                break;
            }
        }
        if !ok {
            return Err(ModelError::BadConstraint {
                joint: model.constraints().names().join(", "),
                message: "no random posture meets the constraints within the limits".into(),
            }
            .into());
        }
        chain.update(&mut state, &q)?;
        let goals: Vec<Goal> = model
            .link_tasks()
            .iter()
            .map(|t| {
                let f = match t.link_id() {
                    Some(id) => chain.link_frame(&state, id),
                    None => *state.tip(),
                };
                match t.kind() {
                    TaskKind::Pose => Goal::frame(&f),
                    TaskKind::Orientation => {
                        let mut g = Goal::frame(&f);
                        g.mask = [false, false, false, true, true, true];
                        g
                    }
                    _ => Goal::position(f.translation.into()),
                }
            })
            .collect();
        if let Some(t) = Target::from_goals(goals) {
            out.push(t);
        }
    }
    Ok(out)
}
