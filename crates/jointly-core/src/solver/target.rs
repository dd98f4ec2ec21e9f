//! What the task links must reach: one [`Goal`] per link task of the model,
//! together a [`Target`].

use nalgebra::{Matrix3, UnitQuaternion, Vector3};

use crate::error::SolveError;
use crate::frame::normalize_scaled;
use crate::model::Model;
use crate::task::TaskKind;

/// The goal of one link task in base coordinates: a position, optionally an
/// orientation, and a per-axis mask (rows vx vy vz wx wy wz; `false` ignores
/// that row).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Goal {
    /// Target position (m).
    pub position: Vector3<f64>,
    /// Target orientation, if any.
    pub orientation: Option<Matrix3<f64>>,
    /// Which task rows count.
    pub mask: [bool; 6],
}

impl Goal {
    /// A position goal.
    ///
    /// # Examples
    /// ```
    /// let g = jointly_core::solver::Goal::position([0.3, 0.0, 0.5]);
    /// assert!(g.orientation.is_none());
    /// ```
    pub fn position(p: [f64; 3]) -> Self {
        Self {
            position: Vector3::new(p[0], p[1], p[2]),
            orientation: None,
            mask: [true, true, true, false, false, false],
        }
    }

    /// A full pose goal: position and unit quaternion `[w, x, y, z]`
    /// (normalised here; scaled first, so huge components do not overflow).
    /// A zero or non-finite quaternion gives a non-finite goal, which every
    /// solver rejects.
    pub fn pose(p: [f64; 3], quaternion_wxyz: [f64; 4]) -> Self {
        Self {
            position: Vector3::new(p[0], p[1], p[2]),
            orientation: Some(quaternion_matrix(quaternion_wxyz)),
            mask: [true; 6],
        }
    }

    /// An orientation goal (unit quaternion `[w, x, y, z]`) for an
    /// orientation task; the position rows are masked off.
    pub fn orientation(quaternion_wxyz: [f64; 4]) -> Self {
        Self {
            position: Vector3::zeros(),
            orientation: Some(quaternion_matrix(quaternion_wxyz)),
            mask: [false, false, false, true, true, true],
        }
    }

    /// A pose goal from a frame.
    pub fn frame(f: &crate::Frame) -> Self {
        Self {
            position: f.translation,
            orientation: Some(f.rotation),
            mask: [true; 6],
        }
    }

    /// Replaces the mask (builder style).
    pub fn with_mask(mut self, mask: [bool; 6]) -> Self {
        self.mask = mask;
        self
    }

    /// Number of active rows.
    pub fn rows(&self) -> usize {
        let rot = self.orientation.is_some();
        self.mask
            .iter()
            .enumerate()
            .filter(|(i, m)| **m && (*i < 3 || rot))
            .count()
    }

    /// True when every number is finite.
    pub fn is_finite(&self) -> bool {
        self.position.iter().all(|v| v.is_finite())
            && self
                .orientation
                .is_none_or(|r| r.iter().all(|v| v.is_finite()))
    }

    fn has_position_rows(&self) -> bool {
        self.mask[..3].iter().any(|m| *m)
    }
}

fn quaternion_matrix(wxyz: [f64; 4]) -> Matrix3<f64> {
    let w = normalize_scaled(&wxyz).unwrap_or([f64::NAN; 4]);
    let q = UnitQuaternion::new_unchecked(nalgebra::Quaternion::new(w[0], w[1], w[2], w[3]));
    *q.to_rotation_matrix().matrix()
}

/// The goals of every link task of a model, in the model's task order
/// ([`Model::link_tasks`]). A model with one link task takes a one-goal
/// target: [`Target::position`], [`Target::pose`], [`Target::frame`]
/// (these never allocate). Several tasks: [`Target::from_goals`], then
/// change goals in place with [`Target::goal_mut`] in a loop.
///
/// # Examples
/// ```
/// use jointly_core::solver::{Goal, Target};
/// let one = Target::position([0.3, 0.0, 0.5]);
/// assert_eq!(one.len(), 1);
/// let mut two = Target::from_goals(vec![
///     Goal::position([0.3, -0.2, 0.5]),
///     Goal::position([0.3, 0.2, 0.5]),
/// ]).expect("two goals");
/// two.goal_mut(1).expect("second").position.z = 0.6;
/// assert_eq!(two.goal(1).map(|g| g.position.z), Some(0.6));
/// ```
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Target {
    first: Goal,
    rest: Vec<Goal>,
}

impl Target {
    /// A one-goal position target.
    pub fn position(p: [f64; 3]) -> Self {
        Self::single(Goal::position(p))
    }

    /// A one-goal pose target (position and quaternion `[w, x, y, z]`).
    pub fn pose(p: [f64; 3], quaternion_wxyz: [f64; 4]) -> Self {
        Self::single(Goal::pose(p, quaternion_wxyz))
    }

    /// A one-goal orientation target (quaternion `[w, x, y, z]`).
    pub fn orientation(quaternion_wxyz: [f64; 4]) -> Self {
        Self::single(Goal::orientation(quaternion_wxyz))
    }

    /// A one-goal pose target from a frame.
    pub fn frame(f: &crate::Frame) -> Self {
        Self::single(Goal::frame(f))
    }

    /// A target of one goal.
    pub fn single(goal: Goal) -> Self {
        Self {
            first: goal,
            rest: Vec::new(),
        }
    }

    /// A target from one goal per link task (`None` when `goals` is empty).
    pub fn from_goals(goals: Vec<Goal>) -> Option<Self> {
        let mut it = goals.into_iter();
        let first = it.next()?;
        Some(Self {
            first,
            rest: it.collect(),
        })
    }

    /// Number of goals.
    pub fn len(&self) -> usize {
        1 + self.rest.len()
    }

    /// Always false: a target has at least one goal.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// Goal `k`.
    pub fn goal(&self, k: usize) -> Option<&Goal> {
        if k == 0 {
            Some(&self.first)
        } else {
            self.rest.get(k - 1)
        }
    }

    /// Goal `k`, mutably (change goals in a loop without allocating).
    pub fn goal_mut(&mut self, k: usize) -> Option<&mut Goal> {
        if k == 0 {
            Some(&mut self.first)
        } else {
            self.rest.get_mut(k - 1)
        }
    }

    /// The goals, in order.
    pub fn goals(&self) -> impl Iterator<Item = &Goal> {
        std::iter::once(&self.first).chain(self.rest.iter())
    }

    /// The first goal (the only one for single-task models).
    pub fn first(&self) -> &Goal {
        &self.first
    }

    /// The first goal, mutably.
    pub fn first_mut(&mut self) -> &mut Goal {
        &mut self.first
    }

    /// True when every number is finite.
    pub fn is_finite(&self) -> bool {
        self.goals().all(Goal::is_finite)
    }

    /// Checks that the target fits the model's link tasks: one goal per link
    /// task, finite numbers, an orientation for orientation and pose tasks
    /// and none for position tasks, at least one active row per goal.
    ///
    /// # Errors
    /// [`SolveError::TargetMismatch`] naming the task and saying how to fix
    /// it, or [`SolveError::NonFiniteInput`] for a non-finite goal.
    pub fn check(&self, model: &Model) -> Result<(), SolveError> {
        // No allocation on the success path: this runs on every step.
        let links = model.link_task_indices();
        if self.len() != links.len() {
            let names: Vec<&str> = links.iter().map(|&i| model.tasks()[i].name()).collect();
            return Err(SolveError::TargetMismatch {
                task: names.join(", "),
                message: format!(
                    "the model has {} link task(s) ({}) but the target has {} goal(s): give one goal per task, in this order",
                    links.len(),
                    names.join(", "),
                    self.len()
                ),
            });
        }
        for (k, (&ti, goal)) in links.iter().zip(self.goals()).enumerate() {
            let task = &model.tasks()[ti];
            if !goal.is_finite() {
                return Err(SolveError::NonFiniteInput {
                    what: "target",
                    index: k,
                });
            }
            let mismatch = |message: String| SolveError::TargetMismatch {
                task: task.name().to_string(),
                message,
            };
            match task.kind() {
                TaskKind::Position if goal.orientation.is_some() => {
                    return Err(mismatch(
                        "it is a position task but the goal has an orientation: drop the quaternion, or make it a pose task (model file `task = \"pose\"`, CLI `--task pose`)".into(),
                    ));
                }
                TaskKind::Pose | TaskKind::Orientation if goal.orientation.is_none() => {
                    return Err(mismatch(format!(
                        "it is {} task but the goal has no orientation: give a quaternion (x,y,z,qw,qx,qy,qz), or solve for position only (model file `task = \"position\"`, CLI `--task position`)",
                        if task.kind() == TaskKind::Pose {
                            "a pose"
                        } else {
                            "an orientation"
                        }
                    )));
                }
                TaskKind::Position | TaskKind::Pose if !goal.has_position_rows() => {
                    return Err(mismatch("the goal masks off every position row".into()));
                }
                _ => {}
            }
            let rows = if task.kind() == TaskKind::Orientation {
                goal.mask[3..].iter().filter(|m| **m).count()
            } else {
                goal.rows()
            };
            if rows == 0 {
                return Err(mismatch("the goal's mask leaves no row to solve".into()));
            }
        }
        Ok(())
    }
}

impl From<Goal> for Target {
    fn from(goal: Goal) -> Self {
        Self::single(goal)
    }
}
