//! Warnings: things that are legal but probably not what the user wants
//! (a home posture outside the limits, a joint without limits, a mimic whose
//! limits contradict its multiplier). Collected when a model is built and
//! shown by `jointly check`; never an error.

use std::fmt;

/// A joint value with its unit, for messages: degrees and radians for
/// angular joints, metres for prismatic ones.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Value {
    /// The value (rad or m).
    pub value: f64,
    /// True for angles.
    pub angular: bool,
}

impl fmt::Display for Value {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.angular {
            write!(f, "{:.4} rad ({:.2}°)", self.value, self.value.to_degrees())
        } else {
            write!(f, "{:.6} m", self.value)
        }
    }
}

/// A position range with its unit, for messages.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Range {
    /// Lower bound (rad or m, may be −∞).
    pub lower: f64,
    /// Upper bound (rad or m, may be +∞).
    pub upper: f64,
    /// True for angles.
    pub angular: bool,
}

impl fmt::Display for Range {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.angular {
            write!(
                f,
                "[{:.4}, {:.4}] rad ([{:.2}°, {:.2}°])",
                self.lower,
                self.upper,
                self.lower.to_degrees(),
                self.upper.to_degrees()
            )
        } else {
            write!(f, "[{:.6}, {:.6}] m", self.lower, self.upper)
        }
    }
}

/// One warning. `Display` gives one line that names the joint or item.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum Warning {
    /// A revolute or prismatic joint without position limits (no `<limit>`,
    /// one without `lower` and `upper`, or lower = upper = 0): treated as
    /// unlimited.
    NoLimits {
        /// The joint.
        joint: String,
    },
    /// A URDF mimic whose own limits contradict its source's limits mapped
    /// through the multiplier (the Robotiq 2F-85 inner fingers).
    MimicLimitsContradict {
        /// The mimic joint.
        joint: String,
        /// Its source.
        source: String,
        /// The multiplier.
        multiplier: f64,
        /// The offset.
        offset: f64,
        /// The source's limits.
        source_range: Range,
        /// The mimic joint's own limits.
        own: Range,
        /// The source's limits mapped through multiplier and offset.
        implied: Range,
    },
    /// A mimic whose source joint is not on the chain.
    MimicSourceOffChain {
        /// The mimic joint.
        joint: String,
        /// Its source.
        source: String,
        /// What was done instead.
        consequence: &'static str,
    },
    /// A home value (given in the model, or the projection of it) outside
    /// the joint's limits. The home is kept as given.
    HomeOutsideLimits {
        /// The joint.
        joint: String,
        /// Its home value.
        value: Value,
        /// Its limits.
        limits: Range,
    },
    /// At the home posture, the value a constraint gives its dependent joint
    /// is outside that joint's limits: the coupling and the limits cannot
    /// both hold there.
    ConstraintOutsideLimits {
        /// The constraint.
        constraint: String,
        /// Its dependent joint.
        joint: String,
        /// The value the constraint asks for.
        value: Value,
        /// The joint's limits.
        limits: Range,
    },
    /// A home value that was not used.
    HomeValueIgnored {
        /// The joint.
        joint: String,
        /// Why.
        reason: &'static str,
    },
    /// A seed posture outside the limits was clamped into them.
    SeedClamped {
        /// The joint.
        joint: String,
        /// The value given.
        value: Value,
        /// Its limits.
        limits: Range,
    },
    /// Part of an input file that jointly does not use and could not read;
    /// it was skipped.
    Ignored {
        /// The file.
        file: String,
        /// The line, when known.
        line: Option<usize>,
        /// What was skipped and why.
        message: String,
    },
}

impl Warning {
    /// The joint the warning is about, if any.
    pub fn joint(&self) -> Option<&str> {
        match self {
            Self::NoLimits { joint }
            | Self::MimicLimitsContradict { joint, .. }
            | Self::MimicSourceOffChain { joint, .. }
            | Self::HomeOutsideLimits { joint, .. }
            | Self::ConstraintOutsideLimits { joint, .. }
            | Self::HomeValueIgnored { joint, .. }
            | Self::SeedClamped { joint, .. } => Some(joint),
            Self::Ignored { .. } => None,
        }
    }
}

impl fmt::Display for Warning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::NoLimits { joint } => {
                write!(
                    f,
                    "joint '{joint}' has no position limits (no <limit>, or one without lower and upper, or lower = upper = 0): treated as unlimited"
                )
            }
            Self::MimicLimitsContradict {
                joint,
                source,
                multiplier,
                offset,
                source_range,
                own,
                implied,
            } => {
                let c = crate::format::compact;
                let unit = if own.angular { "rad" } else { "m" };
                write!(
                    f,
                    "mimic joint '{joint}' = {}·'{source}' + {}: the source range [{}, {}] {unit} \
                     maps to [{}, {}] {unit}, outside the joint's own limits [{}, {}] {unit}",
                    c(*multiplier),
                    c(*offset),
                    c(source_range.lower),
                    c(source_range.upper),
                    c(implied.lower),
                    c(implied.upper),
                    c(own.lower),
                    c(own.upper)
                )
            }
            Self::MimicSourceOffChain {
                joint,
                source,
                consequence,
            } => write!(
                f,
                "mimic joint '{joint}' follows '{source}', which is not on the chain: {consequence}"
            ),
            Self::HomeOutsideLimits {
                joint,
                value,
                limits,
            } => write!(
                f,
                "home of joint '{joint}' is {value}, outside its limits {limits} (a solve \
                 from the home starts from it clamped into them)"
            ),
            Self::ConstraintOutsideLimits {
                constraint,
                joint,
                value,
                limits,
            } => write!(
                f,
                "at the home posture constraint '{constraint}' sets joint '{joint}' to {value}, \
                 outside its limits {limits}"
            ),
            Self::HomeValueIgnored { joint, reason } => {
                write!(f, "home value of joint '{joint}' ignored: {reason}")
            }
            Self::SeedClamped {
                joint,
                value,
                limits,
            } => write!(
                f,
                "seed of joint '{joint}' is {value}, outside its limits {limits}: clamped"
            ),
            Self::Ignored {
                file,
                line,
                message,
            } => match line {
                Some(l) => write!(f, "{file}:{l}: {message}"),
                None => write!(f, "{file}: {message}"),
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_name_the_joint_and_give_units() {
        let w = Warning::HomeOutsideLimits {
            joint: "shoulder".into(),
            value: Value {
                value: 30.0,
                angular: true,
            },
            limits: Range {
                lower: -0.17,
                upper: 1.05,
                angular: true,
            },
        };
        let m = w.to_string();
        assert!(
            m.contains("'shoulder'") && m.contains("1718.87°") && m.contains("rad"),
            "{m}"
        );
        assert_eq!(w.joint(), Some("shoulder"));
        let w = Warning::SeedClamped {
            joint: "slide".into(),
            value: Value {
                value: 0.5,
                angular: false,
            },
            limits: Range {
                lower: 0.0,
                upper: 0.04,
                angular: false,
            },
        };
        assert!(w.to_string().contains("0.500000 m"), "{w}");
    }
}
