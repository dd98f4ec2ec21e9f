//! The per-iteration evaluation every solver needs: FK, the rows and errors
//! of every task stacked level by level, the constraint residuals and their
//! Jacobian, and the box the next step must stay in. Built once per solver;
//! evaluating allocates nothing.
//!
//! Row layout: the tasks of level 1 first (in the model's order), then
//! level 2, …; a link task gives its active rows (position rows vx vy vz
//! first, then the rotation-vector rows wx wy wz), a joint-space task one
//! row per joint. Every row and its error are scaled by √weight, so a least
//! squares fit of one level weighs its tasks as asked.
//!
//! ## Warm start
//! An evaluation at the q of the previous one (bit for bit: a tracking
//! point's seed is the previous point's answer, whose last evaluation the
//! loop made there) reuses its kinematics: FK, the task rows and the
//! constraint residuals and rows, all functions of q alone. Only the task
//! errors, which depend on the target, are computed again, so the results
//! are bit-identical to a full evaluation. The rows are reused only when
//! the new target asks for the same rows (the same goals and masks).

use std::ops::Range;

use nalgebra::{Matrix6xX, Vector3};

use super::linalg::{RowMatrix, Rows};
use super::target::{Goal, Target};
use crate::chain::{KinematicState, LinkId};
use crate::error::{SolveError, check_input};
use crate::frame::rotation_log;
use crate::model::Model;
use crate::task::TaskKind;

/// Fraction of a joint's range, at each end, where the `joint_limits` task
/// pushes back.
pub const LIMIT_MARGIN: f64 = 0.1;

/// One evaluated link task.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct LinkTaskError {
    /// ‖position error‖ over the active position rows (m).
    pub position: f64,
    /// Orientation error angle over the active rotation rows (rad).
    pub orientation: f64,
}

#[derive(Debug, Clone)]
struct TaskSlot {
    task: usize,
    level: usize,
    link: Option<LinkId>,
    /// The goal index of a link task.
    goal: usize,
    is_tip: bool,
    sqrt_w: f64,
}

/// What the last evaluation computed at its q (module docs, "Warm start").
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Evaluated {
    task_rows: bool,
    constraint_rows: bool,
}

/// Buffers filled by [`Workspace::evaluate`].
#[derive(Debug, Clone)]
pub struct Workspace {
    /// Kinematic state at the last evaluated q.
    state: KinematicState,
    /// The q of the last evaluation and what it computed (`None`: nothing
    /// to reuse).
    at_q: Vec<f64>,
    at: Option<Evaluated>,
    /// The active rows of each link goal (goal order) at the last
    /// evaluation with task rows (`None`: no goal for it).
    layout: Vec<Option<[bool; 6]>>,
    jac: Matrix6xX<f64>,
    grad: Vec<f64>,
    rows: RowMatrix,
    error: Vec<f64>,
    /// Row range of each level (index 0 = priority 1).
    levels: Vec<Range<usize>>,
    /// Whether each level holds joint-space tasks only.
    level_objective: Vec<bool>,
    /// Row range of each task, in the model's task order.
    task_rows: Vec<Range<usize>>,
    slots: Vec<TaskSlot>,
    /// The errors of each link task, in goal order.
    pub link_errors: Vec<LinkTaskError>,
    constraint_rows: RowMatrix,
    /// Constraint residuals c.
    pub residuals: Vec<f64>,
    /// Largest position error over the link tasks (m).
    pub position_error: f64,
    /// Largest orientation error over the link tasks (rad).
    pub orientation_error: f64,
    /// Lower bound of the next step, per variable (set by the solver loop
    /// from the joint limits and, with a time step, the velocity limits;
    /// −∞ where unbounded).
    pub lower: Vec<f64>,
    /// Upper bound of the next step, per variable.
    pub upper: Vec<f64>,
    n: usize,
}

impl Workspace {
    /// Buffers for `model`.
    pub fn new(model: &Model) -> Self {
        let n = model.dof();
        let p = model.constraints().len();
        let chain = model.chain();
        let tip = chain.link_id(chain.tip());
        let mut slots: Vec<TaskSlot> = Vec::new();
        let mut capacity = 0;
        for level in 1..=model.levels() {
            for (ti, t) in model.tasks().iter().enumerate() {
                if t.priority() != level {
                    continue;
                }
                let goal = model
                    .link_task_indices()
                    .iter()
                    .position(|&i| i == ti)
                    .unwrap_or(usize::MAX);
                slots.push(TaskSlot {
                    task: ti,
                    level: level - 1,
                    link: t.link_id(),
                    goal,
                    is_tip: t.link_id().is_some() && t.link_id() == tip,
                    sqrt_w: t.weight().sqrt(),
                });
                capacity += t.max_rows(chain);
            }
        }
        Self {
            state: chain.state(),
            at_q: vec![0.0; n],
            at: None,
            layout: vec![None; model.link_task_indices().len()],
            jac: Matrix6xX::zeros(n),
            grad: vec![0.0; n],
            rows: RowMatrix::with_capacity(capacity, n),
            error: vec![0.0; capacity],
            levels: vec![0..0; model.levels()],
            level_objective: (1..=model.levels())
                .map(|l| {
                    model
                        .tasks()
                        .iter()
                        .filter(|t| t.priority() == l)
                        .all(|t| !t.kind().is_link_task())
                })
                .collect(),
            task_rows: vec![0..0; model.tasks().len()],
            slots,
            link_errors: vec![LinkTaskError::default(); model.link_task_indices().len()],
            constraint_rows: RowMatrix::zeros(p, n),
            residuals: vec![0.0; p],
            position_error: 0.0,
            orientation_error: 0.0,
            lower: vec![f64::NEG_INFINITY; n],
            upper: vec![f64::INFINITY; n],
            n,
        }
    }

    /// The kinematic state at the last evaluated q.
    #[inline]
    pub fn state(&self) -> &KinematicState {
        &self.state
    }

    /// The kinematic state when the last evaluation was at exactly `q` (bit
    /// for bit) and nothing has moved the state since.
    pub fn state_at(&self, q: &[f64]) -> Option<&KinematicState> {
        self.evaluated_at(q).then_some(&self.state)
    }

    /// Whether the last evaluation was at exactly `q` (bit for bit) and its
    /// state is still there.
    fn evaluated_at(&self, q: &[f64]) -> bool {
        self.at.is_some()
            && q.len() == self.at_q.len()
            && q.iter()
                .zip(&self.at_q)
                .all(|(a, b)| a.to_bits() == b.to_bits())
    }

    /// FK only, into the state (for a caller that reads link frames at `q`
    /// without evaluating the tasks). The next evaluation computes
    /// everything afresh.
    ///
    /// # Errors
    /// q of the wrong length or non-finite.
    pub fn update_state(&mut self, model: &Model, q: &[f64]) -> Result<(), SolveError> {
        self.at = None;
        model.chain().update(&mut self.state, q)
    }

    /// Whether an evaluation at `q` for `target` can reuse everything the
    /// last one computed (module docs, "Warm start"), and whether it can
    /// reuse its kinematic state at least.
    fn reusable(
        &self,
        model: &Model,
        q: &[f64],
        target: &Target,
        jacobians: bool,
        constraint_jacobian: bool,
    ) -> (bool, bool) {
        let Some(at) = self.at else {
            return (false, false);
        };
        if !self.evaluated_at(q) {
            return (false, false);
        }
        if jacobians && (!at.task_rows || (constraint_jacobian && !at.constraint_rows)) {
            return (false, true);
        }
        let rows = !jacobians
            || self.slots.iter().all(|slot| {
                let kind = model.tasks()[slot.task].kind();
                if !matches!(
                    kind,
                    TaskKind::Position | TaskKind::Orientation | TaskKind::Pose
                ) {
                    return true;
                }
                let now = target.goal(slot.goal).map(|g| active_rows(kind, g));
                self.layout.get(slot.goal).is_some_and(|l| *l == now)
            });
        (rows, true)
    }

    /// Largest |c|.
    pub fn max_residual(&self) -> f64 {
        self.residuals.iter().fold(0.0, |m, v| m.max(v.abs()))
    }

    /// Every task row, stacked level by level (√weight applied).
    #[inline]
    pub fn task_rows(&self) -> Rows<'_> {
        self.rows.view()
    }

    /// The error of every task row (same order and scaling).
    #[inline]
    pub fn task_error(&self) -> &[f64] {
        &self.error[..self.rows.rows()]
    }

    /// Number of levels (priority 1 = level 0).
    pub fn levels(&self) -> usize {
        self.levels.len()
    }

    /// The row range of every level (priority 1 first).
    pub fn level_ranges(&self) -> &[Range<usize>] {
        &self.levels
    }

    /// The rows and errors of level `k` (0 = priority 1).
    ///
    /// # Panics
    /// If `k >= self.levels()`.
    pub fn level(&self, k: usize) -> (Rows<'_>, &[f64]) {
        let r = self.levels[k].clone();
        (self.rows.view().range(r.clone()), &self.error[r])
    }

    /// True when every task of level `k` is a joint-space task (posture,
    /// joint limits, manipulability): an objective without a goal.
    pub fn level_is_objective(&self, k: usize) -> bool {
        self.level_objective.get(k).copied().unwrap_or(false)
    }

    /// The row range of level `k` within [`Workspace::task_rows`].
    pub fn level_range(&self, k: usize) -> Range<usize> {
        self.levels[k].clone()
    }

    /// The row range of task `t` (model task order).
    pub fn task_range(&self, t: usize) -> Range<usize> {
        self.task_rows[t].clone()
    }

    /// The constraint Jacobian C, one row per constraint.
    #[inline]
    pub fn constraint_rows(&self) -> Rows<'_> {
        self.constraint_rows.view()
    }

    /// Number of variables.
    pub fn dof(&self) -> usize {
        self.n
    }

    /// Checks q and the target against the model.
    ///
    /// # Errors
    /// A q of the wrong length or non-finite, a non-finite target, or a
    /// target that does not fit the model's link tasks.
    pub fn check(&self, model: &Model, q: &[f64], target: &Target) -> Result<(), SolveError> {
        check_input("q", q, self.n)?;
        target.check(model)
    }

    /// FK and errors only (no Jacobians): for the final report.
    ///
    /// # Errors
    /// q of the wrong length or non-finite.
    pub fn evaluate_errors(
        &mut self,
        model: &Model,
        q: &[f64],
        target: &Target,
    ) -> Result<(), SolveError> {
        self.evaluate_with(model, q, target, false, false)
    }

    /// FK, task rows and errors, constraint residuals and Jacobian at q.
    ///
    /// # Errors
    /// q of the wrong length or non-finite.
    pub fn evaluate(
        &mut self,
        model: &Model,
        q: &[f64],
        target: &Target,
    ) -> Result<(), SolveError> {
        self.evaluate_with(model, q, target, true, true)
    }

    /// As [`Workspace::evaluate`]; `jacobians = false` computes errors and
    /// residuals only; `constraint_jacobian = false` leaves the constraint
    /// rows as they were (for step rules that never read them).
    ///
    /// # Errors
    /// q of the wrong length or non-finite.
    pub fn evaluate_with(
        &mut self,
        model: &Model,
        q: &[f64],
        target: &Target,
        jacobians: bool,
        constraint_jacobian: bool,
    ) -> Result<(), SolveError> {
        let chain = model.chain();
        let (reuse, state_at_q) = self.reusable(model, q, target, jacobians, constraint_jacobian);
        // The state at q (FK) is kept when only rows are missing (an evaluation
        // without them before, at the same q, or for other goals).
        if !state_at_q {
            self.at = None;
            chain.update(&mut self.state, q)?;
        }
        // The rows computed here: none when they are reused.
        let jacobians_in = jacobians;
        let jacobians = jacobians && !reuse;
        let mut row = 0;
        let mut level = 0;
        let mut level_start = 0;
        self.position_error = 0.0;
        self.orientation_error = 0.0;
        for si in 0..self.slots.len() {
            let slot = &self.slots[si];
            if slot.level != level {
                self.levels[level] = level_start..row;
                level = slot.level;
                level_start = row;
            }
            let start = row;
            let task = &model.tasks()[slot.task];
            let w = slot.sqrt_w;
            match task.kind() {
                TaskKind::Position | TaskKind::Orientation | TaskKind::Pose => {
                    let goal = target.goal(slot.goal);
                    if jacobians && let Some(l) = self.layout.get_mut(slot.goal) {
                        *l = goal.map(|g| active_rows(task.kind(), g));
                    }
                    let Some(goal) = goal else {
                        continue;
                    };
                    let (Some(link), true) = (slot.link, slot.goal < self.link_errors.len()) else {
                        continue;
                    };
                    let frame = if slot.is_tip {
                        *self.state.tip()
                    } else {
                        chain.link_frame(&self.state, link)
                    };
                    let kind = task.kind();
                    let (err, e) = link_error(kind, goal, &frame);
                    self.link_errors[slot.goal] = e;
                    self.position_error = self.position_error.max(e.position);
                    self.orientation_error = self.orientation_error.max(e.orientation);
                    if jacobians {
                        if slot.is_tip {
                            chain.tip_jacobian_into(&self.state, &mut self.jac);
                        } else {
                            chain.link_jacobian_into(
                                &self.state,
                                link,
                                &Vector3::zeros(),
                                &mut self.jac,
                            );
                        }
                    }
                    let active = active_rows(kind, goal);
                    if jacobians && active == [true; 6] {
                        // a pose task: its six rows in one pass over the columns
                        for (o, e) in self.error[row..row + 6].iter_mut().zip(err) {
                            *o = w * e;
                        }
                        copy_pose_rows(&self.jac, w, &mut self.rows, row);
                        row += 6;
                    } else {
                        for (k, active) in active.into_iter().enumerate() {
                            if !active {
                                continue;
                            }
                            self.error[row] = w * err[k];
                            if jacobians {
                                // column-major 6 × n: entry (k, j) at 6j + k
                                let out = self.rows.row_mut(row);
                                let jac = self.jac.as_slice();
                                for (o, col) in out.iter_mut().zip(jac.chunks_exact(6)) {
                                    *o = w * col[k];
                                }
                            }
                            row += 1;
                        }
                    }
                }
                TaskKind::Posture => {
                    let reference = task.reference().unwrap_or(&[]);
                    let gain = task.gain();
                    for &j in task.joints() {
                        let target_j = reference.get(j).copied().unwrap_or(q[j]);
                        self.error[row] = w * gain * (target_j - q[j]);
                        if jacobians {
                            unit_row(self.rows.row_mut(row), j, w);
                        }
                        row += 1;
                    }
                }
                TaskKind::Manipulability => {
                    let Some(link) = slot.link else { continue };
                    chain.link_jacobian_into(&self.state, link, &Vector3::zeros(), &mut self.jac);
                    chain.manipulability_gradient(&self.state, link, &self.jac, &mut self.grad);
                    let gain = task.gain();
                    for &j in task.joints() {
                        self.error[row] = w * gain * self.grad[j];
                        if jacobians {
                            unit_row(self.rows.row_mut(row), j, w);
                        }
                        row += 1;
                    }
                }
                TaskKind::JointLimits => {
                    let limits = chain.limits();
                    let gain = task.gain();
                    for &j in task.joints() {
                        let l = &limits[j];
                        let m = LIMIT_MARGIN * (l.upper - l.lower);
                        let push = if q[j] < l.lower + m {
                            l.lower + m - q[j]
                        } else if q[j] > l.upper - m {
                            l.upper - m - q[j]
                        } else {
                            0.0
                        };
                        self.error[row] = w * gain * push;
                        if jacobians {
                            unit_row(self.rows.row_mut(row), j, w);
                        }
                        row += 1;
                    }
                }
            }
            self.task_rows[slot.task] = start..row;
        }
        if let Some(last) = self.levels.get_mut(level) {
            *last = level_start..row;
        }
        self.rows.set_rows(row);
        if !reuse {
            let constraints = model.constraints();
            if jacobians && constraint_jacobian {
                constraints.jacobian_into(
                    chain,
                    &self.state,
                    &mut self.residuals,
                    &mut self.constraint_rows,
                );
            } else {
                constraints.residuals_into(chain, &self.state, &mut self.residuals);
            }
            self.at_q.copy_from_slice(q);
            self.at = Some(Evaluated {
                task_rows: jacobians,
                constraint_rows: jacobians && constraint_jacobian,
            });
        }
        let jacobians = jacobians_in;
        self.check_finite(model, jacobians, jacobians && constraint_jacobian)
    }

    /// Checks that what the last evaluation computed is finite: constraint residuals
    /// (and gradients), task errors (and Jacobian rows). A NaN or infinity here comes from
    /// finite inputs (a user constraint returning NaN, an error that overflows) and would
    /// otherwise turn into a meaningless step; the error names its origin.
    fn check_finite(
        &self,
        model: &Model,
        task_rows: bool,
        constraint_rows: bool,
    ) -> Result<(), SolveError> {
        let finite = all_finite;
        let rows = self.rows.rows();
        let ok = finite(&self.residuals)
            && finite(&self.error[..rows])
            && (!task_rows || finite(self.rows.view().as_slice()))
            && (!constraint_rows || finite(self.constraint_rows.view().as_slice()));
        if ok {
            return Ok(());
        }
        let names = model.constraints().names();
        let joint = |j: usize| model.chain().variable_joint(j).name.clone();
        let task_of = |row: usize| {
            self.task_rows
                .iter()
                .position(|r| r.contains(&row))
                .map_or_else(String::new, |t| model.tasks()[t].name().to_string())
        };
        let bad = |origin: String| Err(SolveError::NonFiniteData { origin });
        if let Some(k) = self.residuals.iter().position(|v| !v.is_finite()) {
            return bad(format!("the residual of constraint '{}'", names[k]));
        }
        if let Some(i) = self.error[..rows].iter().position(|v| !v.is_finite()) {
            return bad(format!(
                "the error of task '{}' (check the target)",
                task_of(i)
            ));
        }
        let n = self.n.max(1);
        if task_rows
            && let Some(x) = self
                .rows
                .view()
                .as_slice()
                .iter()
                .position(|v| !v.is_finite())
        {
            return bad(format!(
                "the Jacobian of task '{}' at joint '{}'",
                task_of(x / n),
                joint(x % n)
            ));
        }
        if constraint_rows
            && let Some(x) = self
                .constraint_rows
                .view()
                .as_slice()
                .iter()
                .position(|v| !v.is_finite())
        {
            return bad(format!(
                "the gradient of constraint '{}' at joint '{}'",
                names[x / n],
                joint(x % n)
            ));
        }
        Ok(())
    }
}

fn unit_row(row: &mut [f64], j: usize, w: f64) {
    row.fill(0.0);
    if let Some(x) = row.get_mut(j) {
        *x = w;
    }
}

/// Which of the 6 rows (vx vy vz wx wy wz) a link task uses for `goal`.
fn active_rows(kind: TaskKind, goal: &Goal) -> [bool; 6] {
    let rot = goal.orientation.is_some();
    let mut a = goal.mask;
    match kind {
        TaskKind::Position => a[3..].fill(false),
        TaskKind::Orientation => a[..3].fill(false),
        _ => {}
    }
    if !rot {
        a[3..].fill(false);
    }
    a
}

/// Writes the six rows of the column-major 6 × n Jacobian `jac`, times
/// `w`, into rows `first..first + 6` of `rows`: one pass over the columns,
/// each column's six entries going to the six rows (a row at a time would
/// read every column six times).
fn copy_pose_rows(jac: &Matrix6xX<f64>, w: f64, rows: &mut RowMatrix, first: usize) {
    let n = rows.cols();
    let Some(block) = rows.data_mut().get_mut(first * n..(first + 6) * n) else {
        return;
    };
    let (r0, rest) = block.split_at_mut(n);
    let (r1, rest) = rest.split_at_mut(n);
    let (r2, rest) = rest.split_at_mut(n);
    let (r3, rest) = rest.split_at_mut(n);
    let (r4, r5) = rest.split_at_mut(n);
    for (j, col) in jac.as_slice().chunks_exact(6).enumerate().take(n) {
        r0[j] = w * col[0];
        r1[j] = w * col[1];
        r2[j] = w * col[2];
        r3[j] = w * col[3];
        r4[j] = w * col[4];
        r5[j] = w * col[5];
    }
}

/// True when every value is finite: v·0 is NaN exactly for a non-finite v,
/// and a sum of zeros cannot overflow. Four independent sums (one vector
/// add per four values) instead of one chain of adds, each waiting for the
/// one before.
fn all_finite(s: &[f64]) -> bool {
    let mut acc = [0.0_f64; 4];
    let chunks = s.chunks_exact(4);
    let tail = chunks.remainder();
    for c in chunks {
        for (a, v) in acc.iter_mut().zip(c) {
            *a += v * 0.0;
        }
    }
    for (a, v) in acc.iter_mut().zip(tail) {
        *a += v * 0.0;
    }
    acc == [0.0; 4]
}

/// The 6-row error (target − current; rotation vector log(R_t·Rᵀ)) and the
/// norms over the active rows.
fn link_error(kind: TaskKind, goal: &Goal, frame: &crate::Frame) -> ([f64; 6], LinkTaskError) {
    let active = active_rows(kind, goal);
    let ep: Vector3<f64> = goal.position - frame.translation;
    let mut err = [ep.x, ep.y, ep.z, 0.0, 0.0, 0.0];
    let mut pe2 = 0.0;
    for i in 0..3 {
        if active[i] {
            pe2 += ep[i] * ep[i];
        }
    }
    let position = if pe2.is_finite() {
        pe2.sqrt()
    } else {
        // Huge targets (|e| > 1e154): the overflow-free norm.
        (0..3)
            .filter(|&i| active[i])
            .fold(0.0_f64, |n, i| n.hypot(ep[i]))
    };
    let mut orientation = 0.0;
    if let Some(rt) = &goal.orientation {
        let eo = rotation_log(&(rt * frame.rotation.transpose()));
        let mut oe2 = 0.0;
        for i in 0..3 {
            err[3 + i] = eo[i];
            if active[3 + i] {
                oe2 += eo[i] * eo[i];
            }
        }
        orientation = oe2.sqrt();
    }
    let position = if active[..3].iter().any(|a| *a) {
        position
    } else {
        0.0
    };
    (
        err,
        LinkTaskError {
            position,
            orientation,
        },
    )
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn all_finite_finds_a_nan_or_an_infinity_anywhere_including_the_tail() {
        for len in [0, 1, 3, 4, 5, 8, 42, 43] {
            let mut v: Vec<f64> = (0..len).map(|i| i as f64 * 1e300).collect();
            assert!(all_finite(&v), "len {len}");
            for at in 0..len {
                for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                    let keep = v[at];
                    v[at] = bad;
                    assert!(!all_finite(&v), "len {len}, {bad} at {at}");
                    v[at] = keep;
                }
            }
        }
    }

    #[test]
    fn copy_pose_rows_writes_the_six_rows_of_the_jacobian_times_the_weight() {
        let n = 7;
        let jac = Matrix6xX::from_fn(n, |k, j| (10 * k + j) as f64);
        let mut rows = RowMatrix::with_capacity(9, n);
        let first = 2;
        copy_pose_rows(&jac, 0.5, &mut rows, first);
        for k in 0..6 {
            let want: Vec<f64> = (0..n).map(|j| 0.5 * jac[(k, j)]).collect();
            assert_eq!(rows.row_mut(first + k), &want[..], "row {k}");
        }
        // nothing written outside the task's rows
        for r in (0..first).chain(first + 6..9) {
            assert!(rows.row_mut(r).iter().all(|v| *v == 0.0), "row {r}");
        }
        // a block beyond the capacity is not written (and does not panic)
        copy_pose_rows(&jac, 0.5, &mut rows, 4);
    }
}
