//! Tasks: what the solvers make the robot do, level by level.
//!
//! A *link task* moves a link of the chain to a goal given at solve time
//! (position, orientation or both). A *joint-space task* pulls the joints
//! toward a reference posture (`posture`) or away from their limits
//! (`joint_limits`); it has no goal and never decides convergence: it shapes
//! each step within the freedom the tasks above it leave.
//!
//! Every task has a `priority` level, 1 being the highest after the joint
//! couplings (which always come first), and a `weight` within its level.
//! Levels must be contiguous (1, 2, …, k).

use std::fmt;
use std::str::FromStr;

use crate::chain::{Chain, LinkId};
use crate::error::{ModelError, Result};

/// The kind of a task.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum TaskKind {
    /// The link's origin reaches a position (3 rows).
    #[default]
    Position,
    /// The link's frame reaches an orientation (3 rows).
    Orientation,
    /// Position and orientation (6 rows).
    Pose,
    /// The joints move toward a reference posture (one row per joint).
    Posture,
    /// The joints move away from their limits (one row per limited joint):
    /// a smooth gradient, zero in the middle of the range.
    JointLimits,
    /// The joints move up the gradient of the manipulability of a link,
    /// log √det(J Jᵀ) of its position Jacobian (one row per joint): away
    /// from singular postures.
    Manipulability,
}

impl TaskKind {
    /// Every kind, in a fixed order.
    pub const ALL: [TaskKind; 6] = [
        Self::Position,
        Self::Orientation,
        Self::Pose,
        Self::Posture,
        Self::JointLimits,
        Self::Manipulability,
    ];

    /// `position`, `orientation`, `pose`, `posture`, `joint_limits`.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Position => "position",
            Self::Orientation => "orientation",
            Self::Pose => "pose",
            Self::Posture => "posture",
            Self::JointLimits => "joint_limits",
            Self::Manipulability => "manipulability",
        }
    }

    /// True for tasks on a link (position, orientation, pose), which take a
    /// goal and decide convergence.
    pub fn is_link_task(self) -> bool {
        matches!(self, Self::Position | Self::Orientation | Self::Pose)
    }

    /// Rows a link task of this kind has at most (3 or 6; 0 for joint-space
    /// tasks, whose rows depend on the chain).
    pub fn rows(self) -> usize {
        match self {
            Self::Position | Self::Orientation => 3,
            Self::Pose => 6,
            Self::Posture | Self::JointLimits | Self::Manipulability => 0,
        }
    }
}

impl fmt::Display for TaskKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// An unknown task kind name.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error(
    "unknown task kind '{0}' (expected position, orientation, pose, posture, joint_limits or manipulability)"
)]
pub struct UnknownTaskKind(pub String);

impl FromStr for TaskKind {
    type Err = UnknownTaskKind;
    fn from_str(s: &str) -> std::result::Result<Self, Self::Err> {
        Self::ALL
            .into_iter()
            .find(|k| k.as_str() == s)
            .ok_or_else(|| UnknownTaskKind(s.to_string()))
    }
}

/// One task. Build it with [`Task::position`], [`Task::pose`],
/// [`Task::orientation`], [`Task::posture`] or [`Task::joint_limits`] and
/// the `with_*` methods; [`crate::Model::builder`] resolves its names on the
/// chain.
///
/// # Examples
/// ```
/// use jointly_core::Task;
/// let hand = Task::pose("right_hand");
/// let rest = Task::posture().with_priority(2).with_weight(0.1);
/// assert_eq!(hand.priority(), 1);
/// assert_eq!(rest.kind().as_str(), "posture");
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Task {
    name: String,
    kind: TaskKind,
    link: Option<String>,
    link_id: Option<LinkId>,
    priority: usize,
    weight: f64,
    gain: f64,
    joint_names: Option<Vec<String>>,
    joints: Vec<usize>,
    reference: Option<Vec<f64>>,
}

impl Task {
    fn new(kind: TaskKind, link: Option<&str>) -> Self {
        Self {
            name: link.map_or_else(|| kind.as_str().to_string(), str::to_string),
            kind,
            link: link.map(str::to_string),
            link_id: None,
            priority: 1,
            weight: 1.0,
            gain: 1.0,
            joint_names: None,
            joints: Vec::new(),
            reference: None,
        }
    }

    /// The origin of `link` reaches a position.
    pub fn position(link: &str) -> Self {
        Self::new(TaskKind::Position, Some(link))
    }

    /// The frame of `link` reaches an orientation.
    pub fn orientation(link: &str) -> Self {
        Self::new(TaskKind::Orientation, Some(link))
    }

    /// The frame of `link` reaches a pose.
    pub fn pose(link: &str) -> Self {
        Self::new(TaskKind::Pose, Some(link))
    }

    /// A link task of `kind` on `link`.
    ///
    /// # Errors
    /// `kind` is not a link task kind.
    pub fn link_task(kind: TaskKind, link: &str) -> Result<Self> {
        if !kind.is_link_task() {
            return Err(ModelError::BadTask {
                task: link.to_string(),
                message: format!("'{kind}' is not a link task kind"),
            });
        }
        Ok(Self::new(kind, Some(link)))
    }

    /// Every joint (or those of [`Task::with_joints`]) moves toward the
    /// reference posture (default: the model's home), at `gain` per
    /// iteration: a step of `gain·(q_ref − q)` where the levels above leave
    /// room. Default priority 2 (below a level-1 link task).
    pub fn posture() -> Self {
        Self::new(TaskKind::Posture, None).with_priority(2)
    }

    /// Every limited joint (or those of [`Task::with_joints`]) moves away
    /// from its limits when it comes within 10% of the range of one: a step
    /// of `gain·(distance into that margin)`, zero in the middle 80%.
    /// Default priority 2.
    pub fn joint_limits() -> Self {
        Self::new(TaskKind::JointLimits, None).with_priority(2)
    }

    /// The joints move up the gradient of the manipulability of `link`
    /// (log √det(J Jᵀ), J its position Jacobian), at `gain` per iteration,
    /// where the levels above leave room. Default priority 2. Needs every
    /// joint as a variable (no eliminated mimics).
    pub fn manipulability(link: &str) -> Self {
        let mut t = Self::new(TaskKind::Manipulability, Some(link)).with_priority(2);
        t.name = format!("manipulability({link})");
        t
    }

    /// Renames the task (default: the link name, or the kind).
    pub fn with_name(mut self, name: &str) -> Self {
        self.name = name.to_string();
        self
    }

    /// Sets the priority level (1 = highest after the couplings).
    pub fn with_priority(mut self, priority: usize) -> Self {
        self.priority = priority;
        self
    }

    /// Sets the weight within the level (default 1).
    pub fn with_weight(mut self, weight: f64) -> Self {
        self.weight = weight;
        self
    }

    /// Sets the gain of a joint-space task (default 1).
    pub fn with_gain(mut self, gain: f64) -> Self {
        self.gain = gain;
        self
    }

    /// Restricts a joint-space task to the named joints.
    pub fn with_joints(mut self, joints: &[&str]) -> Self {
        self.joint_names = Some(joints.iter().map(|j| j.to_string()).collect());
        self
    }

    /// Sets the reference posture of a posture task (one value per variable
    /// of the chain; default: the model's home).
    pub fn with_reference(mut self, reference: Vec<f64>) -> Self {
        self.reference = Some(reference);
        self
    }

    /// The task's name (reports, errors).
    pub fn name(&self) -> &str {
        &self.name
    }
    /// The kind.
    pub fn kind(&self) -> TaskKind {
        self.kind
    }
    /// The link of a link task.
    pub fn link(&self) -> Option<&str> {
        self.link.as_deref()
    }
    /// The resolved link of a link task (set by the model builder).
    pub fn link_id(&self) -> Option<LinkId> {
        self.link_id
    }
    /// The priority level (1 = highest after the couplings).
    pub fn priority(&self) -> usize {
        self.priority
    }
    /// The weight within the level.
    pub fn weight(&self) -> f64 {
        self.weight
    }
    /// The gain of a joint-space task.
    pub fn gain(&self) -> f64 {
        self.gain
    }
    /// The variables a joint-space task acts on (resolved by the model
    /// builder; every variable when none were named).
    pub fn joints(&self) -> &[usize] {
        &self.joints
    }
    /// The reference posture of a posture task (resolved: one value per
    /// variable).
    pub fn reference(&self) -> Option<&[f64]> {
        self.reference.as_deref()
    }

    /// Rows this task contributes at most on `chain`.
    pub fn max_rows(&self, chain: &Chain) -> usize {
        match self.kind {
            TaskKind::Posture | TaskKind::JointLimits | TaskKind::Manipulability => {
                if self.joints.is_empty() && self.joint_names.is_none() {
                    chain.dof()
                } else {
                    self.joints.len()
                }
            }
            k => k.rows(),
        }
    }

    /// Resolves names on the chain; `home` is the default posture reference.
    pub(crate) fn resolve(&mut self, chain: &Chain, home: &[f64]) -> Result<()> {
        let bad = |message: String| ModelError::BadTask {
            task: self.name.clone(),
            message,
        };
        if !(self.weight.is_finite() && self.weight > 0.0) {
            return Err(bad(format!(
                "weight must be a finite number > 0, got {}",
                self.weight
            )));
        }
        if !(self.gain.is_finite() && self.gain > 0.0) {
            return Err(bad(format!(
                "gain must be a finite number > 0, got {}",
                self.gain
            )));
        }
        if self.priority == 0 {
            return Err(bad("priority levels start at 1".into()));
        }
        if let Some(link) = &self.link {
            self.link_id = Some(chain.require_link(link)?);
        }
        if self.kind == TaskKind::Manipulability && !chain.has_identity_map() {
            return Err(bad(
                "manipulability needs every joint as a variable (load with mimic = \"constraint\")"
                    .into(),
            ));
        }
        if !self.kind.is_link_task() {
            self.joints = match &self.joint_names {
                Some(names) => {
                    let mut v = Vec::with_capacity(names.len());
                    for n in names {
                        let i = chain.require_variable(n)?;
                        if v.contains(&i) {
                            return Err(bad(format!("joint '{n}' is listed twice")));
                        }
                        v.push(i);
                    }
                    v
                }
                None => (0..chain.dof()).collect(),
            };
            if self.kind == TaskKind::JointLimits {
                let limits = chain.limits();
                self.joints.retain(|&i| limits[i].is_bounded());
            }
            if self.kind == TaskKind::Posture {
                let reference = self.reference.clone().unwrap_or_else(|| home.to_vec());
                crate::error::check_given("posture reference", &reference, chain.dof())?;
                self.reference = Some(reference);
            }
        } else if self.joint_names.is_some() || self.reference.is_some() {
            return Err(bad(
                "joints and reference apply to posture and joint_limits tasks only".into(),
            ));
        }
        Ok(())
    }
}
