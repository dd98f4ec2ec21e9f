//! Joint descriptions as they appear in a robot description (URDF-like).

use crate::frame::Frame;
use nalgebra::Vector3;

/// The kind of a joint.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum JointKind {
    /// Rotation about the axis, within limits.
    Revolute,
    /// Rotation about the axis, unlimited.
    Continuous,
    /// Translation along the axis.
    Prismatic,
    /// No motion.
    Fixed,
    /// A joint type jointly cannot put on a chain (`floating`, `planar`,
    /// `spherical`); the name is kept for the error message. Such a joint is
    /// fine anywhere off the chosen chain.
    Unsupported(String),
}

impl JointKind {
    /// True for joints that contribute a variable (revolute, continuous, prismatic).
    pub fn is_movable(&self) -> bool {
        matches!(self, Self::Revolute | Self::Continuous | Self::Prismatic)
    }

    /// True for rotational joints (their values are angles).
    pub fn is_angular(&self) -> bool {
        matches!(self, Self::Revolute | Self::Continuous)
    }

    /// The URDF name of the kind.
    pub fn as_str(&self) -> &str {
        match self {
            Self::Revolute => "revolute",
            Self::Continuous => "continuous",
            Self::Prismatic => "prismatic",
            Self::Fixed => "fixed",
            Self::Unsupported(s) => s,
        }
    }
}

/// Position and velocity limits of a joint. Unlimited bounds are infinite.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    /// Lower position bound (rad or m); `-inf` when unlimited.
    pub lower: f64,
    /// Upper position bound (rad or m); `+inf` when unlimited.
    pub upper: f64,
    /// Velocity bound (rad/s or m/s); `+inf` when unlimited.
    pub velocity: f64,
}

impl Limits {
    /// No position or velocity limit.
    pub const UNLIMITED: Limits = Limits {
        lower: f64::NEG_INFINITY,
        upper: f64::INFINITY,
        velocity: f64::INFINITY,
    };

    /// Position limits with an unlimited velocity.
    pub fn position(lower: f64, upper: f64) -> Self {
        Self {
            lower,
            upper,
            velocity: f64::INFINITY,
        }
    }

    /// True when both position bounds are finite.
    pub fn is_bounded(&self) -> bool {
        self.lower.is_finite() && self.upper.is_finite()
    }

    /// Clamps a value into the position range.
    #[inline]
    pub fn clamp(&self, v: f64) -> f64 {
        v.max(self.lower).min(self.upper)
    }

    /// True when `v` lies within the position range (inclusive).
    pub fn contains(&self, v: f64) -> bool {
        v >= self.lower && v <= self.upper
    }
}

impl Default for Limits {
    fn default() -> Self {
        Self::UNLIMITED
    }
}

/// A URDF `<mimic>`: `value = multiplier · source + offset`.
#[derive(Debug, Clone, PartialEq)]
pub struct Mimic {
    /// The joint mimicked.
    pub joint: String,
    /// Multiplier (URDF default 1).
    pub multiplier: f64,
    /// Offset (URDF default 0).
    pub offset: f64,
}

/// One joint of a robot description: a parent link, a child link, the fixed
/// origin of the joint frame in the parent link, and the motion axis in the
/// joint frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Joint {
    /// Unique joint name.
    pub name: String,
    /// Kind of motion.
    pub kind: JointKind,
    /// Parent link name.
    pub parent: String,
    /// Child link name.
    pub child: String,
    /// Pose of the joint frame in the parent link frame.
    pub origin: Frame,
    /// Motion axis in the joint frame (normalised when the chain is built).
    pub axis: Vector3<f64>,
    /// Limits (ignored for fixed joints).
    pub limits: Limits,
    /// Optional mimic relation.
    pub mimic: Option<Mimic>,
}

impl Joint {
    /// A joint with identity origin, axis z, no limits and no mimic.
    ///
    /// # Examples
    /// ```
    /// use jointly_core::{Joint, JointKind};
    /// let j = Joint::new("shoulder", JointKind::Revolute, "base", "upper_arm");
    /// assert_eq!(j.axis, nalgebra::Vector3::z());
    /// ```
    pub fn new(name: &str, kind: JointKind, parent: &str, child: &str) -> Self {
        Self {
            name: name.to_string(),
            kind,
            parent: parent.to_string(),
            child: child.to_string(),
            origin: Frame::identity(),
            axis: Vector3::z(),
            limits: Limits::UNLIMITED,
            mimic: None,
        }
    }

    /// Sets the origin (builder style).
    pub fn with_origin(mut self, origin: Frame) -> Self {
        self.origin = origin;
        self
    }

    /// Sets the axis (builder style).
    pub fn with_axis(mut self, axis: [f64; 3]) -> Self {
        self.axis = Vector3::new(axis[0], axis[1], axis[2]);
        self
    }

    /// Sets the limits (builder style).
    pub fn with_limits(mut self, limits: Limits) -> Self {
        self.limits = limits;
        self
    }

    /// Sets a mimic relation (builder style).
    pub fn with_mimic(mut self, joint: &str, multiplier: f64, offset: f64) -> Self {
        self.mimic = Some(Mimic {
            joint: joint.to_string(),
            multiplier,
            offset,
        });
        self
    }
}
