//! What `track` and `compare` say about the points that did not converge:
//! `N of M points did not converge`, per status, where the first one was,
//! and — for the built-in shapes, which start at the home tip position and
//! trace one lap — that the shape probably leaves what the robot can reach.

use std::fmt::Write;

use jointly::core::{Model, TaskKind};
use jointly::eval::metrics::RunData;

/// `all M points converged` or `N of M points did not converge
/// (status N, …), first at t = T s (sample K of M, position error E mm)`
/// (K counted from 1: the K-th data row of a trajectory CSV), and,
/// when a joint used its whole velocity limit × the time step to reach that
/// point, which one ([`velocity_bound`]).
pub fn convergence(model: &Model, data: &RunData) -> String {
    let m = data.statuses.len();
    let failed = data.failed_points();
    if failed == 0 {
        return format!("all {m} points converged");
    }
    let counts: Vec<String> = data
        .status_counts()
        .into_iter()
        .filter(|(s, _)| s != "converged")
        .map(|(s, n)| format!("{s} {n}"))
        .collect();
    let mut s = format!(
        "{failed} of {m} points did not converge ({})",
        counts.join(", ")
    );
    if let Some(k) = data.first_failure() {
        let t = data.t.get(k).copied().unwrap_or(0.0);
        let _ = write!(s, ", first at t = {t:.3} s (sample {} of {m}", k + 1);
        let several = data.tasks.len() > 1;
        for task in &data.tasks {
            if let (Some(a), Some(b)) = (task.targets.get(k), task.reached.get(k)) {
                let d = (0..3).map(|i| (a[i] - b[i]).powi(2)).sum::<f64>().sqrt();
                if several {
                    let _ = write!(s, ", {} position error {:.3} mm", task.task, 1000.0 * d);
                } else {
                    let _ = write!(s, ", position error {:.3} mm", 1000.0 * d);
                }
            }
        }
        s.push(')');
        if let Some(v) = velocity_bound(model, data, k) {
            s.push_str("; ");
            s.push_str(&v);
        }
    }
    s
}

/// Relative margin within which a joint's motion counts as its whole
/// velocity limit × the time step.
const AT_VELOCITY_LIMIT: f64 = 1e-6;

/// The joint that moved its whole velocity limit × the trajectory's mean
/// time step (the bound `track` and `compare` give the solvers) from point
/// k − 1 to point k, named with the bound: the reason a point is missed
/// when the trajectory is faster than the joints. `None` for k = 0 or when
/// no joint is at its bound.
pub fn velocity_bound(model: &Model, data: &RunData, k: usize) -> Option<String> {
    let (first, last) = (data.t.first()?, data.t.last()?);
    let dt = (last - first) / (data.t.len().checked_sub(1)? as f64);
    let (before, at) = (data.q.get(k.checked_sub(1)?)?, data.q.get(k)?);
    let (joint, bound) = at_velocity_bound(model, before, at, dt)?;
    Some(format!(
        "joint '{joint}' moved its whole velocity limit × the time step towards it ({bound}): \
         if the point is within reach, the trajectory is faster than the joints can follow (a \
         longer --duration, or more time between a CSV's samples)"
    ))
}

/// The joint that moved the most of its velocity limit × `dt` from `before`
/// to `at`, when that is all of it: its name and the bound as text
/// (`2.175 rad/s × 10 ms`). Shared by the tracking summary and `solve --dt`.
pub fn at_velocity_bound(
    model: &Model,
    before: &[f64],
    at: &[f64],
    dt: f64,
) -> Option<(String, String)> {
    let chain = model.chain();
    let mut worst: Option<(usize, f64)> = None;
    for (i, l) in chain.limits().iter().enumerate() {
        let bound = l.velocity * dt;
        let moved = (at.get(i)? - before.get(i)?).abs();
        if bound.is_finite() && bound > 0.0 && moved >= bound * (1.0 - AT_VELOCITY_LIMIT) {
            let ratio = moved / bound;
            if worst.is_none_or(|(_, r)| ratio > r) {
                worst = Some((i, ratio));
            }
        }
    }
    let (i, _) = worst?;
    let unit = if chain.variable_joint(i).kind.is_angular() {
        "rad/s"
    } else {
        "m/s"
    };
    let ms = format!("{:.3}", dt * 1e3);
    Some((
        chain.variable_names().nth(i)?.to_string(),
        format!(
            "{} {unit} × {} ms",
            crate::report::num(chain.limits()[i].velocity),
            ms.trim_end_matches('0').trim_end_matches('.')
        ),
    ))
}

/// Independent joints a built-in shape needs: two to trace a planar curve
/// with the position, five to do so while holding an orientation.
pub fn joints_needed(task: TaskKind) -> usize {
    match task {
        TaskKind::Pose => 5,
        _ => 2,
    }
}

/// The note for a built-in shape with failures, given each solver's label
/// and number of points that did not converge. With fewer independent
/// joints (variables − couplings) than [`joints_needed`], no size fits;
/// when some solver converged at every point, the shape fits and the
/// failures are the other solvers'; otherwise the shape probably leaves the
/// reachable workspace (or a joint limit stops the arm) and a smaller size
/// may fit — or, for a shape placed at `center` (`--center`), its centre
/// may lie outside the workspace. `None` when every point of every run
/// converged.
pub fn shape_note(
    model: &Model,
    shape: &str,
    size: f64,
    center: Option<[f64; 3]>,
    runs: &[(&str, usize)],
) -> Option<String> {
    if runs.iter().all(|(_, failed)| *failed == 0) {
        return None;
    }
    let independent = model.dof().saturating_sub(model.constraints().len());
    let needed = joints_needed(model.task_kind());
    if independent < needed {
        return Some(format!(
            "note: {} has {independent} independent joint(s) ({} variables, {} couplings); a \
             {shape} for a {} task needs at least {needed}: no size fits this model",
            model.name(),
            model.dof(),
            model.constraints().len(),
            model.task_kind()
        ));
    }
    let fine: Vec<&str> = runs
        .iter()
        .filter(|(_, failed)| *failed == 0)
        .map(|(l, _)| *l)
        .collect();
    if !fine.is_empty() {
        let failing: Vec<&str> = runs
            .iter()
            .filter(|(_, failed)| *failed > 0)
            .map(|(l, _)| *l)
            .collect();
        return Some(format!(
            "note: the {shape} of {size} m fits {} ({} converged at every point): the points \
             that did not converge are {}'s",
            model.name(),
            fine.join(", "),
            failing.join(", ")
        ));
    }
    Some(match center {
        None => format!(
            "note: the {shape} of {size} m (one lap from the home tip position of {}) has \
             points that no solver brought to convergence: it probably leaves the workspace \
             the robot reaches from home, or a joint limit stops it, or it is faster than the \
             joints' velocity limits (said above when so); try a smaller --size or a longer \
             --duration, or set `[experiment] size` in the model file",
            model.name()
        ),
        Some(c) => format!(
            "note: the {shape} of {size} m centred at --center={},{},{} has points that no \
             solver brought to convergence: the centre or part of the {shape} is probably \
             outside the workspace of {} (its home tip position is where the built-in shapes \
             start without --center), or a joint limit stops it, or it is faster than the \
             joints' velocity limits (said above when so)",
            c[0],
            c[1],
            c[2],
            model.name()
        ),
    })
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use jointly::eval::metrics::Samples;

    #[test]
    fn counts_failures_by_status_and_names_the_first() {
        let data = RunData {
            t: vec![0.0, 0.5, 1.0],
            tasks: vec![jointly::eval::metrics::TaskSeries {
                task: "tip".into(),
                targets: vec![[0.0; 3]; 3],
                reached: vec![[0.0; 3], [0.0, 0.002, 0.0], [0.0; 3]],
                ..Default::default()
            }],
            statuses: vec![
                "converged".into(),
                "unreachable".into(),
                "max_iterations".into(),
            ],
            ..Default::default()
        };
        let model = jointly::load("panda", &jointly::LoadOptions::default())
            .unwrap()
            .model;
        assert_eq!(
            convergence(&model, &data),
            "2 of 3 points did not converge (max_iterations 1, unreachable 1), first at t = 0.500 s (sample 2 of 3, position error 2.000 mm)"
        );
        let ok = RunData {
            statuses: vec!["converged".into(); 4],
            ..Default::default()
        };
        assert_eq!(convergence(&model, &ok), "all 4 points converged");
        assert_eq!(joints_needed(TaskKind::Pose), 5);
        assert_eq!(joints_needed(TaskKind::Position), 2);
    }

    /// `track --center=3,0,0` blamed "one lap from the home tip position"
    /// and suggested a smaller --size, neither of which applies.
    #[test]
    fn regression_the_note_of_a_centred_shape_blamed_the_home_tip_position() {
        let model = jointly::load("panda", &jointly::LoadOptions::default())
            .unwrap()
            .model;
        let runs = [("priority", 10)];
        let plain = shape_note(&model, "circle", 0.15, None, &runs).unwrap();
        assert!(
            plain.contains("one lap from the home tip position"),
            "{plain}"
        );
        let c = shape_note(&model, "circle", 0.15, Some([3.0, 0.0, 0.0]), &runs).unwrap();
        assert!(c.contains("centred at --center=3,0,0"), "{c}");
        assert!(
            !c.contains("one lap from") && !c.contains("smaller --size"),
            "{c}"
        );
        assert_eq!(
            shape_note(
                &model,
                "circle",
                0.15,
                Some([3.0, 0.0, 0.0]),
                &[("priority", 0)]
            ),
            None
        );
    }

    #[test]
    fn names_the_joint_that_used_its_whole_velocity_limit() {
        let model = jointly::load("panda", &jointly::LoadOptions::default())
            .unwrap()
            .model;
        let n = model.dof();
        let v: Vec<f64> = model.chain().limits().iter().map(|l| l.velocity).collect();
        // 3 points over 1 s: dt = 0.5 s; joint 3 moves its v_max·dt into point 1
        let mut q1 = vec![0.0; n];
        q1[3] = v[3] * 0.5;
        q1[0] = 0.5 * v[0] * 0.5;
        let data = RunData {
            t: vec![0.0, 0.5, 1.0],
            q: Samples::from_rows(&[vec![0.0; n], q1.clone(), q1]).unwrap(),
            statuses: vec!["converged".into(), "unreachable".into(), "converged".into()],
            ..Default::default()
        };
        let name = model.chain().variable_names().nth(3).unwrap().to_string();
        let text = velocity_bound(&model, &data, 1).unwrap();
        assert!(
            text.starts_with(&format!("joint '{name}' moved its whole velocity limit")),
            "{text}"
        );
        assert!(text.contains("× 500 ms"), "{text}");
        assert!(
            convergence(&model, &data).contains(&name),
            "{}",
            convergence(&model, &data)
        );
        // the joint at half its bound is not named; no point before point 0
        let mut half = data.clone();
        half.q[1][3] *= 0.5;
        assert_eq!(velocity_bound(&model, &half, 1), None);
        assert_eq!(velocity_bound(&model, &data, 0), None);
    }
}
