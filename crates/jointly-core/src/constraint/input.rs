//! Inputs of a constraint: a joint value, or a geometric quantity read from
//! the kinematic state.

use nalgebra::Vector3;

use crate::chain::{Chain, KinematicState, LinkId};
use crate::error::{Error, Result};

/// The elevation of a link axis: the angle β ∈ [0, π] between the vector from
/// the origin of link `from` to the origin of link `to` (base axes) and a
/// fixed reference direction. The humeral elevation β_h of the scapulohumeral
/// rhythm is the elevation of GH → elbow from the downward vertical `[0,0,-1]`.
///
/// β is computed as `atan2(|v × r|, v · r)`, finite everywhere. Its gradient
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
}

impl Elevation {
    /// Builds the input from two link names on `chain` and a reference
    /// direction (normalised here).
    ///
    /// # Errors
    /// Unknown links, a zero or non-finite reference, or `from == to`.
    pub fn new(chain: &Chain, from: &str, to: &str, reference: [f64; 3]) -> Result<Self> {
        let r = Vector3::new(reference[0], reference[1], reference[2]);
        let bad = |message: String| Error::BadConstraint {
            joint: format!("elevation({from} -> {to})"),
            message,
        };
        if !r.iter().all(|v| v.is_finite()) {
            return Err(bad("reference direction is not finite".into()));
        }
        if r.norm() < 1e-12 {
            return Err(bad("reference direction is zero".into()));
        }
        if from == to {
            return Err(bad("'from' and 'to' are the same link".into()));
        }
        Ok(Self {
            from: chain.require_link(from)?,
            to: chain.require_link(to)?,
            from_name: from.to_string(),
            to_name: to.to_string(),
            reference: r / r.norm(),
        })
    }

    /// β in radians.
    #[inline]
    pub fn value(&self, chain: &Chain, state: &KinematicState) -> f64 {
        let v = chain.link_origin(state, self.to) - chain.link_origin(state, self.from);
        v.cross(&self.reference).norm().atan2(v.dot(&self.reference))
    }

    /// β (rad), with dβ/dq written into `g` (length dof).
    pub fn value_gradient(&self, chain: &Chain, state: &KinematicState, g: &mut [f64]) -> f64 {
        g.fill(0.0);
        let p_to = chain.link_origin(state, self.to);
        let p_from = chain.link_origin(state, self.from);
        let v = p_to - p_from;
        let r = &self.reference;
        let beta = v.cross(r).norm().atan2(v.dot(r));
        let len = v.norm();
        if len < 1e-300 {
            return beta;
        }
        let u = v / len;
        // dβ/dv = −r⊥ / (|r⊥| |v|), r⊥ = r − (r·u) u, |r⊥| = sin β.
        let r_perp = r - u * r.dot(&u);
        let s = r_perp.norm();
        if s < 1e-12 {
            return beta;
        }
        let dbeta_dv = -r_perp / (s * len);
        let n_to = chain.joints_above(self.to);
        let n_from = chain.joints_above(self.from);
        for (i, j) in chain.joints()[..n_to.max(n_from)].iter().enumerate() {
            let z = state.joint_axis(i);
            let d = if j.kind.is_angular() {
                let p_j = state.joint_frame(i).translation;
                let mut dv = Vector3::zeros();
                if i < n_to {
                    dv += z.cross(&(p_to - p_j));
                }
                if i < n_from {
                    dv -= z.cross(&(p_from - p_j));
                }
                dv
            } else {
                let on_to = if i < n_to { 1.0 } else { 0.0 };
                let on_from = if i < n_from { 1.0 } else { 0.0 };
                z * (on_to - on_from)
            };
            g[j.variable] += j.multiplier * dbeta_dv.dot(&d);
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
