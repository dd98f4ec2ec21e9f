//! What `track` and `compare` say about the points that did not converge:
//! `N of M points did not converge`, per status, where the first one was,
//! and — for the built-in shapes, which start at the home tip position and
//! trace one lap — that the shape probably leaves what the robot can reach.

use std::fmt::Write;

use jointly::core::{Model, TaskKind};
use jointly::eval::metrics::RunData;

/// `all M points converged` or `N of M points did not converge
/// (status N, …), first at t = T s (point K, position error E mm)`.
pub fn convergence(data: &RunData) -> String {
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
        let _ = write!(s, ", first at t = {t:.3} s (point {k}");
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
    }
    s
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
/// may fit. `None` when every point of every run converged.
pub fn shape_note(model: &Model, shape: &str, size: f64, runs: &[(&str, usize)]) -> Option<String> {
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
    Some(format!(
        "note: the {shape} of {size} m (one lap from the home tip position of {}) has points \
         that no solver brought to convergence: it probably leaves the workspace the robot \
         reaches from home, or a joint limit stops it; try a smaller --size, or set \
         `[experiment] size` in the model file",
        model.name()
    ))
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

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
        assert_eq!(
            convergence(&data),
            "2 of 3 points did not converge (max_iterations 1, unreachable 1), first at t = 0.500 s (point 1, position error 2.000 mm)"
        );
        let ok = RunData {
            statuses: vec!["converged".into(); 4],
            ..Default::default()
        };
        assert_eq!(convergence(&ok), "all 4 points converged");
        assert_eq!(joints_needed(TaskKind::Pose), 5);
        assert_eq!(joints_needed(TaskKind::Position), 2);
    }
}
