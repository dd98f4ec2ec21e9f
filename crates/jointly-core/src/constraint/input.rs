//! Inputs of a constraint: a joint value, or a geometric quantity read from
//! the kinematic state.

use nalgebra::Vector3;

use crate::chain::{Chain, KinematicState, LinkId};
use crate::error::{ModelError as Error, Result};

/// The elevation of a link axis: the angle β ∈ [0, π] between the vector from
/// the origin of link `from` to the origin of link `to` (base axes) and a
/// fixed reference direction. The humeral elevation β_h of the scapulohumeral
/// rhythm is the elevation of GH → elbow from the downward vertical `[0,0,-1]`.
///
/// β is computed as `atan2(|v × r|, v · r)` (an inlined `atan2` within 2 ulp
/// of std, the crate's `fastmath` module), finite everywhere. Its gradient
/// has magnitude `1/|v|` and is undefined exactly at β = 0 and β = π (a cone
/// tip, like |x| at 0): there the gradient returned is zero (a valid
/// subgradient), and it is finite everywhere else.
#[derive(Debug, Clone)]
pub struct Elevation {
    from: LinkId,
    to: LinkId,
    from_name: String,
    to_name: String,
    reference: Vector3<f64>,
    /// Every joint that moves `from` or `to` is revolute and the chain maps
    /// variable i to joint i: the gradient takes the short path.
    simple: bool,
}

impl Elevation {
    /// Builds the input from two link names on `chain` and a reference
    /// direction (normalised here).
    ///
    /// # Errors
    /// Unknown links, a zero or non-finite reference, or `from == to`.
    pub fn new(chain: &Chain, from: &str, to: &str, reference: [f64; 3]) -> Result<Self> {
        let bad = |message: String| Error::BadConstraint {
            joint: format!("elevation({from} -> {to})"),
            message,
        };
        if !reference.iter().all(|v| v.is_finite()) {
            return Err(bad("reference direction is not finite".into()));
        }
        // Scaled before normalising: [1e300, 1e300, 0] is the direction
        // (1, 1, 0)/√2, not an overflow to zero.
        let Some(unit) = crate::frame::normalize_scaled(&reference) else {
            return Err(bad("reference direction is zero".into()));
        };
        let r = Vector3::new(unit[0], unit[1], unit[2]);
        if from == to {
            return Err(bad("'from' and 'to' are the same link".into()));
        }
        let (from_id, to_id) = (chain.require_link(from)?, chain.require_link(to)?);
        let upto = chain.joints_above(from_id).max(chain.joints_above(to_id));
        let simple = chain.is_serial()
            && chain.has_identity_map()
            && chain.joints()[..upto].iter().all(|j| j.is_angular());
        Ok(Self {
            from: from_id,
            to: to_id,
            from_name: from.to_string(),
            to_name: to.to_string(),
            reference: r,
            simple,
        })
    }

    /// β in radians.
    #[inline]
    pub fn value(&self, chain: &Chain, state: &KinematicState) -> f64 {
        let v = chain.link_origin(state, self.to) - chain.link_origin(state, self.from);
        crate::fastmath::atan2(v.cross(&self.reference).norm(), v.dot(&self.reference))
    }

    /// β (rad), with dβ/dq written into `g` (length dof).
    pub fn value_gradient(&self, chain: &Chain, state: &KinematicState, g: &mut [f64]) -> f64 {
        let p_to = chain.link_origin(state, self.to);
        let p_from = chain.link_origin(state, self.from);
        let v = p_to - p_from;
        let r = &self.reference;
        let vr = v.dot(r);
        let cr = v.cross(r).norm(); // |v| sin β
        let beta = crate::fastmath::atan2(cr, vr);
        let len2 = v.norm_squared();
        // At β = 0 or π (sin β < 1e-12) the gradient is set to zero.
        if len2 < 1e-300 || cr * cr < 1e-24 * len2 {
            g.fill(0.0);
            return beta;
        }
        // dβ/dv = −r⊥ / (|v| sin β) with r⊥ = r − (r·v̂) v̂.
        let g_v = (v * (vr / len2) - r) / cr;
        // dβ/dθ_j = g·(dp_to/dθ_j − dp_from/dθ_j); for a revolute joint
        // g·(z × w) = z·(w × g), so precompute the crosses with g.
        let n_to = chain.joints_above(self.to);
        let n_from = chain.joints_above(self.from);
        let to_x_g = p_to.cross(&g_v);
        let from_x_g = p_from.cross(&g_v);
        // joints above both links move v rigidly: dv = z × v
        let both_x_g = to_x_g - from_x_g;
        let upto = n_to.max(n_from);
        if self.simple && g.len() >= upto {
            // Revolute joints, variable i = joint i: write each entry once.
            // Joints above both ends, then those above one end only.
            let common = n_to.min(n_from);
            let (x_g, sign) = if n_to >= n_from {
                (to_x_g, 1.0)
            } else {
                (from_x_g, -1.0)
            };
            let (moving, still) = g.split_at_mut(upto);
            zero_small(still);
            let (g_both, g_one) = moving.split_at_mut(common);
            let (axes_both, axes_one) = state.axes()[..upto].split_at(common);
            for (gi, z) in g_both.iter_mut().zip(axes_both) {
                *gi = z.dot(&both_x_g);
            }
            let frames_one = &state.joint_frames()[common..upto];
            for ((gi, z), f) in g_one.iter_mut().zip(axes_one).zip(frames_one) {
                *gi = sign * z.dot(&(x_g - f.translation.cross(&g_v)));
            }
            return beta;
        }
        // General path (prismatic joints, eliminated mimics, trees): walk
        // the joints above `to` and above `from` together, nearest first
        // (a parent's index is below its children's).
        g.fill(0.0);
        let joints = chain.joints();
        let frames = state.joint_frames();
        let axes = state.axes();
        let mut a = chain.link_after(self.to);
        let mut b = chain.link_after(self.from);
        loop {
            let i = match (a, b) {
                (None, None) => break,
                (Some(x), None) | (None, Some(x)) => x,
                (Some(x), Some(y)) => x.max(y),
            };
            let (on_to, on_from) = (a == Some(i), b == Some(i));
            let j = &joints[i];
            let z = &axes[i];
            let d = if on_to && on_from {
                if j.is_angular() {
                    z.dot(&both_x_g)
                } else {
                    0.0
                }
            } else if j.is_angular() {
                let pj_x_g = frames[i].translation.cross(&g_v);
                if on_to {
                    z.dot(&(to_x_g - pj_x_g))
                } else {
                    -z.dot(&(from_x_g - pj_x_g))
                }
            } else if on_to {
                z.dot(&g_v)
            } else {
                -z.dot(&g_v)
            };
            if let Some(gv) = g.get_mut(j.variable) {
                *gv += j.multiplier * d;
            }
            if on_to {
                a = j.parent;
            }
            if on_from {
                b = j.parent;
            }
        }
        beta
    }

    /// Readable form: `elevation(from -> to, [x,y,z])`.
    pub fn describe(&self) -> String {
        let r = self.reference;
        format!(
            "elevation({} -> {}, [{},{},{}])",
            self.from_name,
            self.to_name,
            super::fmt_num(r.x),
            super::fmt_num(r.y),
            super::fmt_num(r.z)
        )
    }
}

/// `x.fill(0.0)` without a `memset` call for the one or two entries a
/// gradient usually has below its last moving joint.
#[inline]
fn zero_small(x: &mut [f64]) {
    match x {
        [] => {}
        [a] => *a = 0.0,
        [a, b] => (*a, *b) = (0.0, 0.0),
        _ => x.fill(0.0),
    }
}

/// The input u of a [`crate::constraint::Polynomial`].
#[derive(Debug, Clone)]
pub enum Input {
    /// The value of a joint (variable index, name).
    Joint {
        /// Variable index into q.
        variable: usize,
        /// Joint name.
        name: String,
    },
    /// An elevation angle.
    Elevation(Elevation),
}

impl Input {
    /// A joint input by name.
    ///
    /// # Errors
    /// The joint is not a variable of the chain.
    pub fn joint(chain: &Chain, name: &str) -> Result<Self> {
        Ok(Self::Joint {
            variable: chain.require_variable(name)?,
            name: name.to_string(),
        })
    }

    /// u at the state.
    #[inline]
    pub fn value(&self, chain: &Chain, state: &KinematicState) -> f64 {
        match self {
            Self::Joint { variable, .. } => state.q()[*variable],
            Self::Elevation(e) => e.value(chain, state),
        }
    }

    /// u, with du/dq written into `g`.
    #[inline]
    pub fn value_gradient(&self, chain: &Chain, state: &KinematicState, g: &mut [f64]) -> f64 {
        match self {
            Self::Joint { variable, .. } => {
                g.fill(0.0);
                g[*variable] = 1.0;
                state.q()[*variable]
            }
            Self::Elevation(e) => e.value_gradient(chain, state, g),
        }
    }

    /// The explicit joint source, if any.
    pub fn source(&self) -> Option<&usize> {
        match self {
            Self::Joint { variable, .. } => Some(variable),
            Self::Elevation(_) => None,
        }
    }

    /// Readable form (symbol used in descriptions, definition).
    pub fn describe(&self) -> (String, Option<String>) {
        match self {
            Self::Joint { name, .. } => (name.clone(), None),
            Self::Elevation(e) => ("β".into(), Some(e.describe())),
        }
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]

    use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI};

    use super::*;
    use crate::chain::MimicMode;
    use crate::frame::Frame;
    use crate::joint::{Joint, JointKind};
    use crate::robot::Robot;

    /// base -> shoulder (revolute about +x at the origin) -> gh; gh -> fixed
    /// (0, 0, −0.3) -> elbow. The humerus gh -> elbow hangs down at q = 0.
    fn arm() -> Chain {
        Robot::new("arm")
            .with_link("base")
            .with_link("gh")
            .with_link("elbow")
            .with_joint(
                Joint::new("shoulder", JointKind::Revolute, "base", "gh")
                    .with_axis([1.0, 0.0, 0.0]),
            )
            .with_joint(
                Joint::new("humerus", JointKind::Fixed, "gh", "elbow")
                    .with_origin(Frame::from_xyz_rpy([0.0, 0.0, -0.3], [0.0; 3])),
            )
            .chain(None, "elbow", MimicMode::Constraint)
            .unwrap()
    }

    #[test]
    fn regression_huge_elevation_reference_is_scaled_not_zeroed() {
        // [1e300, 1e300, 0] used to overflow the norm and become [0, 0, 0].
        let chain = arm();
        let huge = Elevation::new(&chain, "gh", "elbow", [0.0, 1e300, -1e300]).unwrap();
        let unit = Elevation::new(&chain, "gh", "elbow", [0.0, 1.0, -1.0]).unwrap();
        let tiny = Elevation::new(&chain, "gh", "elbow", [0.0, 1e-200, -1e-200]).unwrap();
        let mut s = chain.state();
        for q in [0.0, 0.3, -1.2, 2.5] {
            chain.update(&mut s, &[q]).unwrap();
            let b = unit.value(&chain, &s);
            assert_eq!(huge.value(&chain, &s), b, "q = {q}");
            assert!((tiny.value(&chain, &s) - b).abs() < 1e-15, "q = {q}");
        }
        chain.update(&mut s, &[0.0]).unwrap();
        assert!((huge.value(&chain, &s) - FRAC_PI_4).abs() < 1e-12);
        // Zero and non-finite are still errors.
        for r in [[0.0; 3], [f64::INFINITY, 0.0, 0.0], [f64::NAN, 1.0, 0.0]] {
            assert!(Elevation::new(&chain, "gh", "elbow", r).is_err(), "{r:?}");
        }
    }

    #[test]
    fn elevation_at_hand_built_postures() {
        let chain = arm();
        // A non-unit reference is normalised.
        let e = Elevation::new(&chain, "gh", "elbow", [0.0, 0.0, -2.0]).unwrap();
        let mut s = chain.state();
        let mut g = [f64::NAN];
        for (q, beta) in [
            (0.0, 0.0),
            (FRAC_PI_4, FRAC_PI_4),
            (FRAC_PI_2, FRAC_PI_2),
            (PI, PI),
            (-FRAC_PI_4, FRAC_PI_4),
        ] {
            chain.update(&mut s, &[q]).unwrap();
            let v = e.value(&chain, &s);
            assert!(
                (v - beta).abs() <= 1e-12,
                "q = {q}: β = {v}, expected {beta}"
            );
            assert_eq!(e.value_gradient(&chain, &s, &mut g), v);
            assert!(g[0].is_finite(), "q = {q}: gradient {g:?}");
        }
        // Away from the cone tips, rotating the arm about x raises it at rate ±1.
        for (q, slope) in [
            (FRAC_PI_4, 1.0),
            (FRAC_PI_2, 1.0),
            (-FRAC_PI_4, -1.0),
            (3.0, 1.0),
        ] {
            chain.update(&mut s, &[q]).unwrap();
            e.value_gradient(&chain, &s, &mut g);
            assert!((g[0] - slope).abs() <= 1e-12, "q = {q}: dβ/dq = {}", g[0]);
        }
    }

    #[test]
    fn elevation_gradient_is_finite_everywhere_and_zero_at_the_tips() {
        let chain = arm();
        let e = Elevation::new(&chain, "gh", "elbow", [0.0, 0.0, -1.0]).unwrap();
        let mut s = chain.state();
        let mut g = [f64::NAN];
        // Exactly at 0° and (within rounding) 180°: zero by design.
        for q in [0.0, PI] {
            chain.update(&mut s, &[q]).unwrap();
            e.value_gradient(&chain, &s, &mut g);
            assert_eq!(g[0], 0.0, "q = {q}");
        }
        for k in 0..=4000 {
            let q = -2.0 * PI + 4.0 * PI * f64::from(k) / 4000.0;
            chain.update(&mut s, &[q]).unwrap();
            let v = e.value_gradient(&chain, &s, &mut g);
            assert!(v.is_finite() && (0.0..=PI).contains(&v), "q = {q}: β = {v}");
            assert!(
                g[0].is_finite() && g[0].abs() <= 1.0 + 1e-12,
                "q = {q}: {g:?}"
            );
        }
        // Just off the tip the gradient is already the full ±1.
        chain.update(&mut s, &[1e-9]).unwrap();
        e.value_gradient(&chain, &s, &mut g);
        assert!((g[0] - 1.0).abs() <= 1e-9, "{g:?}");
        // Coincident links: β = 0 with a zero gradient, no NaN.
        let same = Elevation::new(&chain, "base", "gh", [0.0, 0.0, -1.0]).unwrap();
        assert_eq!(same.value_gradient(&chain, &s, &mut g), 0.0);
        assert_eq!(g[0], 0.0);
    }

    #[test]
    fn elevation_errors_name_the_culprit() {
        let chain = arm();
        for (reference, what) in [([0.0; 3], "zero"), ([f64::NAN, 0.0, 1.0], "not finite")] {
            let err = Elevation::new(&chain, "gh", "elbow", reference).unwrap_err();
            assert!(
                err.to_string().contains("gh -> elbow") && err.to_string().contains(what),
                "{err}"
            );
        }
        let err = Elevation::new(&chain, "gh", "gh", [0.0, 0.0, 1.0]).unwrap_err();
        assert!(err.to_string().contains("same link"), "{err}");
        let err = Elevation::new(&chain, "gh", "wrist", [0.0, 0.0, 1.0]).unwrap_err();
        assert_eq!(err, Error::LinkNotOnChain("wrist".into()));
    }

    #[test]
    fn inputs_describe_and_read_values() {
        let chain = arm();
        let e = Elevation::new(&chain, "gh", "elbow", [0.0, 0.0, -1.0]).unwrap();
        assert_eq!(e.describe(), "elevation(gh -> elbow, [0,0,-1])");
        let u = Input::Elevation(e);
        assert_eq!(
            u.describe(),
            (
                "β".to_string(),
                Some("elevation(gh -> elbow, [0,0,-1])".to_string())
            )
        );
        assert!(u.source().is_none());
        let j = Input::joint(&chain, "shoulder").unwrap();
        assert_eq!(j.source(), Some(&0));
        assert_eq!(j.describe(), ("shoulder".to_string(), None));
        let mut s = chain.state();
        chain.update(&mut s, &[0.25]).unwrap();
        let mut g = [f64::NAN];
        assert_eq!(j.value_gradient(&chain, &s, &mut g), 0.25);
        assert_eq!(g, [1.0]);
        assert!((u.value(&chain, &s) - 0.25).abs() < 1e-12);
        assert!(Input::joint(&chain, "humerus").is_err());
    }
}
