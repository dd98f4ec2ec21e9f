//! Rigid transforms: a rotation matrix and a translation, composed as in URDF.

use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};

/// A rigid transform `x_parent = rotation · x_child + translation`.
///
/// Kept as a plain rotation matrix (not a quaternion) because composing and
/// applying matrices is what forward kinematics does most.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frame {
    /// Rotation matrix (orthonormal, det +1).
    pub rotation: Matrix3<f64>,
    /// Translation (metres).
    pub translation: Vector3<f64>,
}

impl Default for Frame {
    fn default() -> Self {
        Self::identity()
    }
}

impl Frame {
    /// The identity transform.
    pub fn identity() -> Self {
        Self {
            rotation: Matrix3::identity(),
            translation: Vector3::zeros(),
        }
    }

    /// A transform from a translation and a rotation matrix.
    pub fn new(rotation: Matrix3<f64>, translation: Vector3<f64>) -> Self {
        Self {
            rotation,
            translation,
        }
    }

    /// A URDF `<origin xyz rpy>`: translation `xyz`, then rotation
    /// `R = Rz(yaw) · Ry(pitch) · Rx(roll)`.
    ///
    /// # Examples
    /// ```
    /// use jointly_core::Frame;
    /// let f = Frame::from_xyz_rpy([1.0, 0.0, 0.0], [0.0, 0.0, std::f64::consts::FRAC_PI_2]);
    /// let p = f.transform_point(&nalgebra::Vector3::new(1.0, 0.0, 0.0));
    /// assert!((p - nalgebra::Vector3::new(1.0, 1.0, 0.0)).norm() < 1e-12);
    /// ```
    pub fn from_xyz_rpy(xyz: [f64; 3], rpy: [f64; 3]) -> Self {
        Self {
            rotation: rpy_matrix(rpy),
            translation: Vector3::new(xyz[0], xyz[1], xyz[2]),
        }
    }

    /// Composition `self ∘ other` (apply `other` first, then `self`).
    #[inline]
    pub fn compose(&self, other: &Frame) -> Frame {
        Frame {
            rotation: self.rotation * other.rotation,
            translation: self.translation + self.rotation * other.translation,
        }
    }

    /// The inverse transform.
    pub fn inverse(&self) -> Frame {
        let rt = self.rotation.transpose();
        Frame {
            rotation: rt,
            translation: -(rt * self.translation),
        }
    }

    /// Maps a point from the child frame to the parent frame.
    #[inline]
    pub fn transform_point(&self, p: &Vector3<f64>) -> Vector3<f64> {
        self.rotation * p + self.translation
    }

    /// The rotation as a unit quaternion.
    pub fn quaternion(&self) -> UnitQuaternion<f64> {
        UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(self.rotation))
    }

    /// The rotation as `[w, x, y, z]` with `w ≥ 0` (the sign convention of
    /// every output and of the built-in trajectories).
    ///
    /// # Examples
    /// ```
    /// let f = jointly_core::Frame::from_xyz_rpy([0.0; 3], [0.0, 0.0, 3.0]);
    /// let q = f.wxyz();
    /// assert!(q[0] >= 0.0 && (q.iter().map(|v| v * v).sum::<f64>() - 1.0).abs() < 1e-12);
    /// ```
    pub fn wxyz(&self) -> [f64; 4] {
        let q = self.quaternion();
        let s = if q.w < 0.0 { -1.0 } else { 1.0 };
        [s * q.w, s * q.i, s * q.j, s * q.k]
    }

    /// True when every entry is finite.
    pub fn is_finite(&self) -> bool {
        self.rotation.iter().all(|v| v.is_finite())
            && self.translation.iter().all(|v| v.is_finite())
    }
}

/// The Euclidean norm of `v`, computed without overflow or underflow: the
/// components are divided by the largest magnitude first, so
/// `[1e200, 1e200, 0]` gives `1.414…e200` (not `inf`) and `[1e-200, 0, 0]`
/// gives `1e-200` (not `0`). NaN when a component is NaN, `inf` when one is
/// infinite.
///
/// # Examples
/// ```
/// let n = jointly_core::frame::stable_norm(&[1e200, 1e200, 0.0]);
/// assert!((n / 1e200 - std::f64::consts::SQRT_2).abs() < 1e-15);
/// ```
pub fn stable_norm(v: &[f64]) -> f64 {
    let m = v.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
    if v.iter().any(|x| x.is_nan()) {
        return f64::NAN;
    }
    if m == 0.0 || m.is_infinite() {
        return m;
    }
    m * v.iter().map(|x| (x / m) * (x / m)).sum::<f64>().sqrt()
}

/// [`normalize_scaled`] for a [`Vector3`] (joint axes).
pub fn unit_vector(v: &Vector3<f64>) -> Option<Vector3<f64>> {
    normalize_scaled(&[v.x, v.y, v.z]).map(|[x, y, z]| Vector3::new(x, y, z))
}

/// `Rz(yaw) · Ry(pitch) · Rx(roll)` as in URDF.
pub fn rpy_matrix(rpy: [f64; 3]) -> Matrix3<f64> {
    let (sr, cr) = rpy[0].sin_cos();
    let (sp, cp) = rpy[1].sin_cos();
    let (sy, cy) = rpy[2].sin_cos();
    Matrix3::new(
        cy * cp,
        cy * sp * sr - sy * cr,
        cy * sp * cr + sy * sr,
        sy * cp,
        sy * sp * sr + cy * cr,
        sy * sp * cr - cy * sr,
        -sp,
        cp * sr,
        cp * cr,
    )
}

/// `v / |v|` computed without overflow or underflow: `v` is first divided by
/// its largest |component|, so `[1e200, 1e200, 0]` gives `(1, 1, 0)/√2`
/// instead of zeros. `None` for a zero or non-finite `v`.
///
/// # Examples
/// ```
/// let d = jointly_core::frame::normalize_scaled(&[1e200, 1e200, 0.0]).expect("direction");
/// assert!((d[0] - std::f64::consts::FRAC_1_SQRT_2).abs() < 1e-15);
/// assert!(jointly_core::frame::normalize_scaled(&[0.0; 3]).is_none());
/// ```
pub fn normalize_scaled<const N: usize>(v: &[f64; N]) -> Option<[f64; N]> {
    if !v.iter().all(|x| x.is_finite()) {
        return None;
    }
    let m = v.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
    if m == 0.0 {
        return None;
    }
    let scaled = v.map(|x| x / m);
    let norm = scaled.iter().map(|x| x * x).sum::<f64>().sqrt();
    Some(scaled.map(|x| x / norm))
}

/// The skew-symmetric matrix `[a]×` with `[a]× b = a × b`.
#[inline]
pub fn skew(a: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -a.z, a.y, a.z, 0.0, -a.x, -a.y, a.x, 0.0)
}

/// The rotation vector (axis · angle, angle in [0, π]) of a rotation matrix:
/// the matrix logarithm. Robust near 0 (no `acos` of a value rounded past 1)
/// and near π (axis from the symmetric part).
pub fn rotation_log(r: &Matrix3<f64>) -> Vector3<f64> {
    let s = Vector3::new(
        0.5 * (r[(2, 1)] - r[(1, 2)]),
        0.5 * (r[(0, 2)] - r[(2, 0)]),
        0.5 * (r[(1, 0)] - r[(0, 1)]),
    );
    let sin_t = s.norm();
    let cos_t = (0.5 * (r.trace() - 1.0)).clamp(-1.0, 1.0);
    // (the inlined atan2, within 2 ulp of std's: every solver iteration
    // takes a log)
    let theta = crate::fastmath::atan2(sin_t, cos_t);
    if cos_t > -0.5 {
        // θ < 120°: s = sin θ · axis is well conditioned.
        if sin_t < 1e-15 {
            return s;
        }
        return s * (theta / sin_t);
    }
    // Near π: (R + Rᵀ)/2 − cos θ·I = (1 − cos θ)·a aᵀ.
    let b = (r + r.transpose()) * 0.5 - Matrix3::identity() * cos_t;
    let mut k = 0;
    for i in 1..3 {
        if b[(i, i)] > b[(k, k)] {
            k = i;
        }
    }
    let col = b.column(k).into_owned();
    let norm = col.norm();
    if norm < 1e-300 {
        return Vector3::zeros();
    }
    let mut axis = col / norm;
    if axis.dot(&s) < 0.0 {
        axis = -axis;
    }
    axis * theta
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn regression_huge_axis_keeps_its_direction_when_normalised() {
        let u = unit_vector(&Vector3::new(1e200, 1e200, 0.0)).unwrap();
        let e = Vector3::new(1.0, 1.0, 0.0) / 2.0_f64.sqrt();
        assert!((u - e).norm() < 1e-15, "{u:?}");
        // The naive way loses it: the squared norm overflows.
        assert_eq!(
            Vector3::new(1e200, 1e200, 0.0).normalize(),
            Vector3::zeros()
        );
        let u = unit_vector(&Vector3::new(-1e-200, 0.0, 1e-200)).unwrap();
        assert!((u - Vector3::new(-1.0, 0.0, 1.0) / 2.0_f64.sqrt()).norm() < 1e-15);
        let q = normalize_scaled(&[1e300, -1e300, 1e300, 1e300]).unwrap();
        assert_eq!(q, [0.5, -0.5, 0.5, 0.5]);
        let m = f64::MAX;
        let u = normalize_scaled(&[m, m, m]).unwrap();
        assert!(u.iter().all(|x| (x - 1.0 / 3.0_f64.sqrt()).abs() < 1e-15));
    }

    #[test]
    fn normalised_rejects_zero_and_non_finite() {
        assert_eq!(normalize_scaled(&[0.0, -0.0, 0.0]), None);
        assert_eq!(normalize_scaled(&[f64::NAN, 1.0, 0.0]), None);
        assert_eq!(normalize_scaled(&[1.0, f64::NEG_INFINITY]), None);
        assert_eq!(normalize_scaled(&[0.0, 3.0, 4.0]), Some([0.0, 0.6, 0.8]));
        assert_eq!(stable_norm(&[3.0, 4.0]), 5.0);
        assert_eq!(stable_norm(&[]), 0.0);
        assert!(stable_norm(&[f64::NAN, 1.0]).is_nan());
        assert_eq!(stable_norm(&[f64::INFINITY, 1.0]), f64::INFINITY);
        assert_eq!(stable_norm(&[1e-300, 0.0]), 1e-300);
    }

    #[test]
    fn rpy_matches_axis_composition() {
        let rpy = [0.3, -0.7, 1.9];
        let expected = Rotation3::from_axis_angle(&Vector3::z_axis(), rpy[2])
            * Rotation3::from_axis_angle(&Vector3::y_axis(), rpy[1])
            * Rotation3::from_axis_angle(&Vector3::x_axis(), rpy[0]);
        assert!((rpy_matrix(rpy) - expected.matrix()).norm() < 1e-14);
    }

    #[test]
    fn compose_inverse_is_identity() {
        let f = Frame::from_xyz_rpy([0.1, -2.0, 3.0], [0.4, 0.5, -0.6]);
        let i = f.compose(&f.inverse());
        assert!((i.rotation - Matrix3::identity()).norm() < 1e-14);
        assert!(i.translation.norm() < 1e-14);
    }

    #[test]
    fn log_of_small_and_half_turn() {
        let r = Rotation3::from_axis_angle(&Vector3::y_axis(), 1e-9);
        assert!((rotation_log(r.matrix()) - Vector3::new(0.0, 1e-9, 0.0)).norm() < 1e-15);
        let r = Rotation3::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI - 1e-7);
        let v = rotation_log(r.matrix());
        assert!((v.norm() - (std::f64::consts::PI - 1e-7)).abs() < 1e-9);
        assert!((v.normalize() - Vector3::x()).norm() < 1e-9);
    }

    #[test]
    fn log_matches_axis_angle_everywhere() {
        for k in 0..200 {
            let angle = std::f64::consts::PI * f64::from(k) / 199.0;
            let axis =
                nalgebra::Unit::new_normalize(Vector3::new(0.3, -0.5, 0.8 + f64::from(k) * 0.01));
            let r = Rotation3::from_axis_angle(&axis, angle);
            let v = rotation_log(r.matrix());
            assert!(v.iter().all(|x| x.is_finite()));
            assert!(
                (v - axis.into_inner() * angle).norm() < 1e-7
                    || angle > std::f64::consts::PI - 1e-5,
                "{k}"
            );
            assert!((v.norm() - angle).abs() < 1e-9, "{k}");
        }
        // rounding past the identity must not give NaN
        let mut r = Matrix3::identity();
        r[(0, 0)] = 1.0 + 1e-15;
        assert!(rotation_log(&r).iter().all(|x| x.is_finite()));
    }
}
