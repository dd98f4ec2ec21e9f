//! What the tip must reach.

use nalgebra::{Matrix3, UnitQuaternion, Vector3};

/// A tip target in base coordinates: a position, optionally an orientation,
/// and a per-axis mask (rows vx vy vz wx wy wz; `false` ignores that row).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Target {
    /// Target position (m).
    pub position: Vector3<f64>,
    /// Target orientation, if any.
    pub orientation: Option<Matrix3<f64>>,
    /// Which task rows count.
    pub mask: [bool; 6],
}

impl Target {
    /// A position target.
    ///
    /// # Examples
    /// ```
    /// let t = jointly_core::solver::Target::position([0.3, 0.0, 0.5]);
    /// assert!(t.orientation.is_none());
    /// ```
    pub fn position(p: [f64; 3]) -> Self {
        Self {
            position: Vector3::new(p[0], p[1], p[2]),
            orientation: None,
            mask: [true, true, true, false, false, false],
        }
    }

    /// A full pose target: position and unit quaternion `[w, x, y, z]`
    /// (normalised here).
    /// A zero or non-finite quaternion gives a non-finite target, which
    /// every solver rejects.
    pub fn pose(p: [f64; 3], quaternion_wxyz: [f64; 4]) -> Self {
        // Scale first so that huge components do not overflow the norm.
        let m = quaternion_wxyz.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
        let w = quaternion_wxyz.map(|v| v / m);
        let q = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(w[0], w[1], w[2], w[3]));
        Self {
            position: Vector3::new(p[0], p[1], p[2]),
            orientation: Some(*q.to_rotation_matrix().matrix()),
            mask: [true; 6],
        }
    }

    /// A pose target from a frame.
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
}
