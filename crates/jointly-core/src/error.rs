//! Typed errors of the core, in two families:
//!
//! * [`ModelError`]: building a robot, a chain, constraints, tasks, a model or
//!   a solver (checked once, at construction);
//! * [`SolveError`]: a call at run time with bad input (a q of the wrong
//!   length, a non-finite target, a target that does not fit the model's
//!   tasks).
//!
//! Every variant names the item at fault. [`Error`](enum@Error) holds either, for code
//! that does both with one `?`.

use thiserror::Error;

/// An error building a robot, a chain, a constraint set, the tasks, a model
/// or a solver.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum ModelError {
    /// Two links share a name.
    #[error("duplicate link name '{0}'")]
    DuplicateLink(String),
    /// Two joints share a name.
    #[error("duplicate joint name '{0}'")]
    DuplicateJoint(String),
    /// A joint refers to a link that does not exist.
    #[error("joint '{joint}' refers to unknown {role} link '{link}'")]
    UnknownLink {
        /// The joint.
        joint: String,
        /// `parent` or `child`.
        role: &'static str,
        /// The missing link.
        link: String,
    },
    /// A link is the child of two joints.
    #[error("link '{link}' is the child of two joints, '{first}' and '{second}'")]
    TwoParents {
        /// The link.
        link: String,
        /// First joint.
        first: String,
        /// Second joint.
        second: String,
    },
    /// The joints form a cycle of links.
    #[error("the links form a cycle through link '{0}'")]
    LinkCycle(String),
    /// No root link (every link has a parent) or the robot is empty.
    #[error("the robot has no root link")]
    NoRoot,
    /// More than one root link and no base given.
    #[error("the robot has several root links ('{0}', '{1}'); choose a base")]
    SeveralRoots(String, String),
    /// A link name that is not in the robot.
    #[error("unknown {role} link '{link}'")]
    UnknownChainLink {
        /// `base` or `tip` or another role.
        role: &'static str,
        /// The name.
        link: String,
    },
    /// The tip is not below the base in the tree.
    #[error("tip link '{tip}' is not below base link '{base}'")]
    TipNotBelowBase {
        /// Base link.
        base: String,
        /// Tip link.
        tip: String,
    },
    /// A joint type that cannot be on a chain.
    #[error(
        "joint '{joint}' of type '{kind}' on the chain is not supported (only revolute, continuous, prismatic, fixed)"
    )]
    UnsupportedJoint {
        /// The joint.
        joint: String,
        /// Its type.
        kind: String,
    },
    /// A movable joint with a zero axis.
    #[error("joint '{0}' has a zero axis")]
    ZeroAxis(String),
    /// A non-finite number in a joint description.
    #[error("joint '{joint}' has a non-finite {field}")]
    NonFiniteJoint {
        /// The joint.
        joint: String,
        /// Which number (origin, axis, limit ...).
        field: &'static str,
    },
    /// A finite number so large that the kinematics would overflow (see
    /// [`crate::robot::MAX_MAGNITUDE`]).
    #[error(
        "joint '{joint}' has {field} {value:e}, beyond the ±{max:e} jointly accepts (its kinematics would overflow)"
    )]
    OutOfRange {
        /// The joint.
        joint: String,
        /// Which number (`origin x`, `lower limit`, `mimic multiplier` ...).
        field: &'static str,
        /// The value given.
        value: f64,
        /// The bound.
        max: f64,
    },
    /// A negative velocity limit.
    #[error("joint '{joint}' has a negative velocity limit {velocity}")]
    NegativeVelocity {
        /// The joint.
        joint: String,
        /// The limit given.
        velocity: f64,
    },
    /// Lower limit above upper limit.
    #[error("joint '{joint}' has lower limit {lower} > upper limit {upper}")]
    InvertedLimits {
        /// The joint.
        joint: String,
        /// Lower bound.
        lower: f64,
        /// Upper bound.
        upper: f64,
    },
    /// A mimic refers to a joint that does not exist.
    #[error("joint '{joint}' mimics unknown joint '{source_joint}'")]
    UnknownMimicSource {
        /// The mimic joint.
        joint: String,
        /// The missing source.
        source_joint: String,
    },
    /// Mimic relations form a cycle.
    #[error("mimic joints form a cycle through joint '{0}'")]
    MimicCycle(String),
    /// A mimic with a non-finite multiplier or offset.
    #[error("joint '{0}' has a non-finite mimic multiplier or offset")]
    NonFiniteMimic(String),
    /// A joint name that is not a movable joint of the chain.
    #[error("joint '{joint}' is not a movable joint of the chain{hint}")]
    NotOnChain {
        /// The joint.
        joint: String,
        /// Extra explanation (fixed, eliminated mimic ...), may be empty.
        hint: String,
    },
    /// A link name that is not on the chain.
    #[error("link '{0}' is not on the chain")]
    LinkNotOnChain(String),
    /// A joint made dependent by two constraints.
    #[error("joint '{joint}' is made dependent twice (constraints '{first}' and '{second}')")]
    DependentTwice {
        /// The joint.
        joint: String,
        /// First constraint.
        first: String,
        /// Second constraint.
        second: String,
    },
    /// A constraint whose dependent joint is also one of its sources.
    #[error("constraint on joint '{0}' couples the joint to itself")]
    SelfCoupling(String),
    /// Constraints depend on each other in a cycle: the dependent joints
    /// along it, the first repeated at the end.
    #[error("constraints form a cycle: {}", .0.join(" <- "))]
    ConstraintCycle(Vec<String>),
    /// A bad constraint parameter.
    #[error("constraint on joint '{joint}': {message}")]
    BadConstraint {
        /// The dependent joint.
        joint: String,
        /// What is wrong.
        message: String,
    },
    /// A vector given at construction (a home posture, a reference
    /// posture, joint selections) of the wrong length.
    #[error("{what} has {got} values, expected {expected}")]
    Dimension {
        /// What vector.
        what: &'static str,
        /// Expected length.
        expected: usize,
        /// Actual length.
        got: usize,
    },
    /// A NaN or infinite value given at construction.
    #[error("{what} has a non-finite value at index {index}")]
    NonFinite {
        /// What vector.
        what: &'static str,
        /// Index of the first bad value.
        index: usize,
    },
    /// A solver setting out of its range (NaN, negative, zero where it
    /// must be positive).
    #[error("setting '{field}' is {value}, expected {expected}")]
    InvalidSetting {
        /// The setting.
        field: &'static str,
        /// The value given.
        value: f64,
        /// The valid range.
        expected: &'static str,
    },
    /// A bad task definition.
    #[error("task '{task}': {message}")]
    BadTask {
        /// The task name.
        task: String,
        /// What is wrong.
        message: String,
    },
    /// The home posture cannot be projected onto the constraints.
    #[error("the home posture cannot be moved onto the constraints ({constraints}): {message}")]
    BadHome {
        /// The constraints involved.
        constraints: String,
        /// What went wrong.
        message: String,
    },
    /// A solver that cannot run on this model.
    #[error("solver '{solver}': {message}")]
    Unsupported {
        /// The solver.
        solver: &'static str,
        /// Why.
        message: String,
    },
}

/// A run-time error: an input of a call (q, seed, target) that cannot be
/// used. Never a status of a solve: a solve either runs and reports a
/// [`crate::solver::Status`], or fails with this.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum SolveError {
    /// A vector of the wrong length.
    #[error("{what} has {got} values, expected {expected}")]
    Dimension {
        /// What vector.
        what: &'static str,
        /// Expected length.
        expected: usize,
        /// Actual length.
        got: usize,
    },
    /// A NaN or infinite input value.
    #[error("{what} has a non-finite value at index {index}")]
    NonFiniteInput {
        /// What vector.
        what: &'static str,
        /// Index of the first bad value.
        index: usize,
    },
    /// A target that does not fit the model's tasks (wrong number of goals,
    /// a position goal for a pose task, …).
    #[error("target does not fit task '{task}': {message}")]
    TargetMismatch {
        /// The task.
        task: String,
        /// What does not fit, and how to fix it.
        message: String,
    },
    /// A request for more items than can be allocated.
    #[error("cannot allocate {requested} {what}")]
    Capacity {
        /// What was asked for.
        what: &'static str,
        /// How many.
        requested: usize,
    },
    /// A NaN or infinity computed from finite inputs: a constraint's residual or
    /// gradient, a task's error or Jacobian (e.g. a user constraint returning NaN, or a
    /// target so far away that its error overflows). `origin` names it.
    #[error("non-finite value in {origin}")]
    NonFiniteData {
        /// What produced it, e.g. `the residual of constraint 'j4'`.
        origin: String,
    },
    /// A kinematic state used with a chain it was not built for.
    #[error("the kinematic state was built for another chain ({got} joints, expected {expected})")]
    ForeignState {
        /// Joints of this chain.
        expected: usize,
        /// Joints of the state.
        got: usize,
    },
}

/// Either error family, for code that builds and solves with one `?`.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum Error {
    /// Building failed.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// A call failed on its input.
    #[error(transparent)]
    Solve(#[from] SolveError),
}

/// Result alias of the core (model errors by default).
pub type Result<T, E = ModelError> = std::result::Result<T, E>;

/// Checks that a run-time slice has the expected length and only finite
/// values.
pub(crate) fn check_input(
    what: &'static str,
    v: &[f64],
    expected: usize,
) -> Result<(), SolveError> {
    if v.len() != expected {
        return Err(SolveError::Dimension {
            what,
            expected,
            got: v.len(),
        });
    }
    if let Some(index) = v.iter().position(|x| !x.is_finite()) {
        return Err(SolveError::NonFiniteInput { what, index });
    }
    Ok(())
}

/// Checks that a slice given at construction has the expected length and
/// only finite values.
pub(crate) fn check_given(what: &'static str, v: &[f64], expected: usize) -> Result<()> {
    if v.len() != expected {
        return Err(ModelError::Dimension {
            what,
            expected,
            got: v.len(),
        });
    }
    if let Some(index) = v.iter().position(|x| !x.is_finite()) {
        return Err(ModelError::NonFinite { what, index });
    }
    Ok(())
}
