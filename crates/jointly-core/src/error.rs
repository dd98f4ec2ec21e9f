//! Typed errors of the core. Every variant names the item at fault.

use thiserror::Error;

/// An error building a robot, a chain or a constraint set, or evaluating it on
/// bad input.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum Error {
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
    /// Constraints depend on each other in a cycle.
    #[error("constraints form a cycle: {0}")]
    ConstraintCycle(String),
    /// A bad constraint parameter.
    #[error("constraint on joint '{joint}': {message}")]
    BadConstraint {
        /// The dependent joint.
        joint: String,
        /// What is wrong.
        message: String,
    },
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
    /// A solver setting out of its range (NaN, negative, zero where it
    /// must be positive).
    #[error("setting '{field}' is {value}, expected {expected}")]
    InvalidSetting {
        /// The [`crate::solver::Settings`] field.
        field: &'static str,
        /// The value given.
        value: f64,
        /// The valid range.
        expected: &'static str,
    },
    /// A NaN or infinite input value.
    #[error("{what} has a non-finite value at index {index}")]
    NonFiniteInput {
        /// What vector.
        what: &'static str,
        /// Index of the first bad value.
        index: usize,
    },
}

/// Result alias of the core.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Checks that a slice has the expected length and only finite values.
pub(crate) fn check_vector(what: &'static str, v: &[f64], expected: usize) -> Result<()> {
    if v.len() != expected {
        return Err(Error::Dimension {
            what,
            expected,
            got: v.len(),
        });
    }
    if let Some(index) = v.iter().position(|x| !x.is_finite()) {
        return Err(Error::NonFiniteInput { what, index });
    }
    Ok(())
}
