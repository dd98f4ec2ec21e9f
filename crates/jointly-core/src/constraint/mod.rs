//! Joint equality constraints `c(q) = θ_dep − f(inputs(q)) = 0`.
//!
//! A constraint makes one joint of the chain (the *dependent* joint) a
//! function of other quantities: joint values ([`Linear`], [`Mirror`]) or a
//! geometric input such as the elevation of a link axis ([`Polynomial`] of an
//! [`Input::Elevation`]). Users add their own by implementing
//! [`JointEquality`]; the solvers only see residuals and gradient rows.

mod input;
mod linear;
mod polynomial;
mod projector;
mod set;

pub use input::{Elevation, Input};
pub use linear::{Linear, Mirror};
pub use polynomial::{Polynomial, Units};
pub use projector::Projector;
pub use set::ConstraintSet;

use crate::chain::{Chain, KinematicState};

/// A joint equality constraint on one dependent joint.
///
/// Implementations read a [`KinematicState`] already computed for the
/// current q, so constraints on geometric quantities cost no extra forward
/// kinematics. They must be cheap and allocation-free: the solvers call them
/// every iteration.
///
/// # Examples
/// A user-defined constraint keeping joint 1 at twice joint 0:
/// ```
/// use jointly_core::{Chain, KinematicState, constraint::JointEquality};
/// #[derive(Debug)]
/// struct Double { sources: [usize; 1] }
/// impl JointEquality for Double {
///     fn name(&self) -> &str { "double" }
///     fn kind(&self) -> &'static str { "double" }
///     fn dependent(&self) -> usize { 1 }
///     fn sources(&self) -> &[usize] { &self.sources }
///     fn residual(&self, _c: &Chain, s: &KinematicState) -> f64 { s.q()[1] - 2.0 * s.q()[0] }
///     fn residual_gradient(&self, c: &Chain, s: &KinematicState, g: &mut [f64]) -> f64 {
///         g.fill(0.0); g[1] = 1.0; g[0] = -2.0; self.residual(c, s)
///     }
///     fn describe(&self, _c: &Chain) -> String { "q1 = 2·q0".into() }
/// }
/// let c = Double { sources: [0] };
/// assert_eq!(c.dependent(), 1);
/// ```
pub trait JointEquality: Send + Sync + std::fmt::Debug {
    /// A name for reports (by convention the dependent joint's name).
    fn name(&self) -> &str;

    /// The kind, for display (`linear`, `mirror`, `polynomial`, …).
    fn kind(&self) -> &'static str;

    /// The variable index (into q) of the dependent joint.
    fn dependent(&self) -> usize;

    /// Variables that the constraint reads explicitly as joint inputs (used to
    /// detect cycles among constraints). Geometric inputs are not listed.
    fn sources(&self) -> &[usize];

    /// The residual `c = θ_dep − f(inputs)`.
    fn residual(&self, chain: &Chain, state: &KinematicState) -> f64;

    /// Writes the full gradient row `dc/dq` (length dof) into `gradient` and
    /// returns the residual.
    fn residual_gradient(&self, chain: &Chain, state: &KinematicState, gradient: &mut [f64])
    -> f64;

    /// The target value θ̄ of the dependent joint: `f(inputs)` (paper Eq. 10-11).
    fn target(&self, chain: &Chain, state: &KinematicState) -> f64 {
        state.q()[self.dependent()] - self.residual(chain, state)
    }

    /// A readable form, e.g. `j4 = -1·j2 - 1·j3 + 0`.
    fn describe(&self, chain: &Chain) -> String;

    /// Whether `c` is affine in q (a coupling of joint values with constant
    /// multipliers). A step that meets the linearised coupling then holds it
    /// exactly, and the solvers do not restore it after each step (see
    /// [`crate::solver::StepRule::restoration`]). Default false: a
    /// constraint that does not say is restored.
    fn is_affine(&self) -> bool {
        false
    }
}

pub(crate) use crate::format::compact as fmt_num;

/// A serial chain of four revolute z joints `j1`..`j4` (links `l0`..`l4`)
/// for the unit tests of the constraints.
#[cfg(test)]
#[allow(clippy::unwrap_used)]
pub(crate) fn test_chain() -> Chain {
    use crate::chain::MimicMode;
    use crate::joint::{Joint, JointKind};
    use crate::robot::Robot;
    let mut r = Robot::new("r").with_link("l0");
    for k in 1..=4 {
        r = r.with_link(&format!("l{k}")).with_joint(Joint::new(
            &format!("j{k}"),
            JointKind::Revolute,
            &format!("l{}", k - 1),
            &format!("l{k}"),
        ));
    }
    r.chain(None, "l4", MimicMode::Constraint).unwrap()
}
