//! `θ_dep = Σ a_k u^k` of one input u: the scapulohumeral rhythm
//! θ1 = 0.0036 β_h² + 0.085 β_h (degrees) is one.

use super::{Input, JointEquality, fmt_num};
use crate::chain::{Chain, KinematicState};
use crate::error::{ModelError as Error, Result};

/// Units in which the polynomial is written; they apply to both sides.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Units {
    /// Degrees: u and θ_dep are converted to degrees before evaluating.
    Degrees,
    /// Radians (or metres for prismatic joints): SI values as they are.
    Radians,
}

impl Units {
    /// Factor from SI (rad) to these units.
    pub fn scale(self) -> f64 {
        match self {
            Self::Degrees => 180.0 / std::f64::consts::PI,
            Self::Radians => 1.0,
        }
    }
    /// `deg` or `rad`.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Degrees => "deg",
            Self::Radians => "rad",
        }
    }
}

/// `θ_dep = Σ_k coefficients[k] · u^k`, in `units`.
#[derive(Debug, Clone)]
pub struct Polynomial {
    name: String,
    dependent: usize,
    sources: Vec<usize>,
    coefficients: Vec<f64>,
    units: Units,
    input: Input,
}

impl Polynomial {
    /// Builds the constraint on joint `joint` of `chain`.
    ///
    /// # Errors
    /// Unknown joint, empty or non-finite coefficients, self coupling.
    ///
    /// # Examples
    /// ```
    /// # use jointly_core::{Joint, JointKind, MimicMode, Robot};
    /// use jointly_core::constraint::{Input, JointEquality, Polynomial, Units};
    /// # let robot = Robot::new("r").with_link("a").with_link("b").with_link("c")
    /// #   .with_joint(Joint::new("j1", JointKind::Revolute, "a", "b"))
    /// #   .with_joint(Joint::new("j2", JointKind::Revolute, "b", "c"));
    /// # let chain = robot.chain(None, "c", MimicMode::Constraint)?;
    /// let u = Input::joint(&chain, "j1")?;
    /// let c = Polynomial::new(&chain, "j2", &[0.0, 0.085, 0.0036], Units::Degrees, u)?;
    /// let mut s = chain.state();
    /// chain.update(&mut s, &[30f64.to_radians(), 0.0])?;
    /// // θ̄ = 0.0036·30² + 0.085·30 = 5.79°
    /// assert!((c.target(&chain, &s).to_degrees() - 5.79).abs() < 1e-9);
    /// # Ok::<(), jointly_core::Error>(())
    /// ```
    pub fn new(
        chain: &Chain,
        joint: &str,
        coefficients: &[f64],
        units: Units,
        input: Input,
    ) -> Result<Self> {
        let dependent = chain.require_variable(joint)?;
        let bad = |message: &str| Error::BadConstraint {
            joint: joint.to_string(),
            message: message.to_string(),
        };
        if coefficients.is_empty() {
            return Err(bad("missing coefficients"));
        }
        if coefficients.iter().any(|c| !c.is_finite()) {
            return Err(bad("a coefficient is not finite"));
        }
        let sources: Vec<usize> = input.source().copied().into_iter().collect();
        if sources.contains(&dependent) {
            return Err(Error::SelfCoupling(joint.to_string()));
        }
        Ok(Self {
            name: joint.to_string(),
            dependent,
            sources,
            coefficients: coefficients.to_vec(),
            units,
            input,
        })
    }

    /// f(u) and f'(u), both in the polynomial's units (Horner).
    #[inline]
    fn eval(&self, u: f64) -> (f64, f64) {
        let mut f = 0.0;
        let mut df = 0.0;
        for &a in self.coefficients.iter().rev() {
            df = df * u + f;
            f = f * u + a;
        }
        (f, df)
    }
}

impl JointEquality for Polynomial {
    fn name(&self) -> &str {
        &self.name
    }
    fn kind(&self) -> &'static str {
        "polynomial"
    }
    fn dependent(&self) -> usize {
        self.dependent
    }
    fn sources(&self) -> &[usize] {
        &self.sources
    }
    #[inline]
    fn residual(&self, chain: &Chain, state: &KinematicState) -> f64 {
        let s = self.units.scale();
        let u = self.input.value(chain, state);
        let (f, _) = self.eval(u * s);
        state.q()[self.dependent] - f / s
    }
    fn residual_gradient(&self, chain: &Chain, state: &KinematicState, g: &mut [f64]) -> f64 {
        let s = self.units.scale();
        let u = self.input.value_gradient(chain, state, g);
        let (f, df) = self.eval(u * s);
        // d(f(s u)/s)/dq = f'(s u) du/dq
        for v in g.iter_mut() {
            *v *= -df;
        }
        g[self.dependent] += 1.0;
        state.q()[self.dependent] - f / s
    }
    fn describe(&self, _chain: &Chain) -> String {
        let (sym, def) = self.input.describe();
        let mut terms = Vec::new();
        for (k, &a) in self.coefficients.iter().enumerate().rev() {
            if a == 0.0 {
                continue;
            }
            let t = match k {
                0 => fmt_num(a),
                1 => format!("{}·{sym}", fmt_num(a)),
                2 => format!("{}·{sym}²", fmt_num(a)),
                3 => format!("{}·{sym}³", fmt_num(a)),
                _ => format!("{}·{sym}^{k}", fmt_num(a)),
            };
            terms.push(t);
        }
        if terms.is_empty() {
            terms.push("0".into());
        }
        let mut s = format!(
            "{} = {} [{}]",
            self.name,
            terms.join(" + "),
            self.units.as_str()
        );
        s = s.replace("+ -", "- ");
        if let Some(d) = def {
            s.push_str(&format!(", {sym} = {d}"));
        }
        s
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]

    use super::*;
    use crate::chain::MimicMode;
    use crate::constraint::Elevation;
    use crate::frame::Frame;
    use crate::joint::{Joint, JointKind};
    use crate::robot::Robot;

    /// A Harmony-like shoulder: elevation joint above GH, abduction at GH,
    /// elbow 0.3 below.
    fn shoulder() -> Chain {
        Robot::new("harmony")
            .with_link("base")
            .with_link("right_scapula")
            .with_link("right_gh")
            .with_link("right_upper_arm")
            .with_link("right_elbow")
            .with_joint(
                Joint::new(
                    "right_scapular_elevation",
                    JointKind::Revolute,
                    "base",
                    "right_scapula",
                )
                .with_axis([-1.0, 0.0, 0.0]),
            )
            .with_joint(
                Joint::new(
                    "right_gh_fixed",
                    JointKind::Fixed,
                    "right_scapula",
                    "right_gh",
                )
                .with_origin(Frame::from_xyz_rpy([0.0, -0.17, 0.0], [0.0; 3])),
            )
            .with_joint(
                Joint::new(
                    "right_shoulder_abduction",
                    JointKind::Revolute,
                    "right_gh",
                    "right_upper_arm",
                )
                .with_axis([1.0, 0.0, 0.0]),
            )
            .with_joint(
                Joint::new(
                    "right_humerus",
                    JointKind::Fixed,
                    "right_upper_arm",
                    "right_elbow",
                )
                .with_origin(Frame::from_xyz_rpy([0.0, 0.0, -0.3], [0.0; 3])),
            )
            .chain(None, "right_elbow", MimicMode::Constraint)
            .unwrap()
    }

    fn shr(chain: &Chain) -> Polynomial {
        let beta = Elevation::new(chain, "right_gh", "right_elbow", [0.0, 0.0, -1.0]).unwrap();
        Polynomial::new(
            chain,
            "right_scapular_elevation",
            &[0.0, 0.085, 0.0036],
            Units::Degrees,
            Input::Elevation(beta),
        )
        .unwrap()
    }

    #[test]
    fn shr_describe_is_exact() {
        let chain = shoulder();
        assert_eq!(
            shr(&chain).describe(&chain),
            "right_scapular_elevation = 0.0036·β² + 0.085·β [deg], β = elevation(right_gh -> right_elbow, [0,0,-1])"
        );
    }

    #[test]
    fn describe_signs_powers_and_constants() {
        let chain = shoulder();
        let u = || Input::joint(&chain, "right_shoulder_abduction").unwrap();
        let p = Polynomial::new(
            &chain,
            "right_scapular_elevation",
            &[1.0, -2.0, -0.5, 0.25, 3.0],
            Units::Radians,
            u(),
        )
        .unwrap();
        assert_eq!(
            p.describe(&chain),
            "right_scapular_elevation = 3·right_shoulder_abduction^4 + 0.25·right_shoulder_abduction³ \
             - 0.5·right_shoulder_abduction² - 2·right_shoulder_abduction + 1 [rad]"
        );
        let p = Polynomial::new(
            &chain,
            "right_scapular_elevation",
            &[0.0],
            Units::Degrees,
            u(),
        )
        .unwrap();
        assert_eq!(p.describe(&chain), "right_scapular_elevation = 0 [deg]");
        assert_eq!(p.kind(), "polynomial");
        assert_eq!(p.sources(), &[1]);
    }

    #[test]
    fn shr_values_in_degrees() {
        let chain = shoulder();
        let c = shr(&chain);
        let mut s = chain.state();
        // θ1 = 0, abduction 30°: β = 30°, θ̄ = 0.0036·900 + 0.085·30 = 5.79°.
        chain.update(&mut s, &[0.0, 30f64.to_radians()]).unwrap();
        assert!((c.target(&chain, &s).to_degrees() - 5.79).abs() < 1e-9);
        assert!((c.residual(&chain, &s).to_degrees() + 5.79).abs() < 1e-9);
        // β includes θ1 (axes −x and +x): θ1 = 10°, abduction 40° gives β = 30° again.
        chain
            .update(&mut s, &[10f64.to_radians(), 40f64.to_radians()])
            .unwrap();
        assert!((c.residual(&chain, &s).to_degrees() - (10.0 - 5.79)).abs() < 1e-9);
        // Its gradient row: dc/dθ1 = 1 − f'(β)·dβ/dθ1 with dβ/dθ1 = −1, f'(30°) = 0.301.
        let mut g = [f64::NAN; 2];
        let r = c.residual_gradient(&chain, &s, &mut g);
        assert_eq!(r, c.residual(&chain, &s));
        assert!((g[0] - (1.0 + 0.301)).abs() < 1e-12, "{g:?}");
        assert!((g[1] + 0.301).abs() < 1e-12, "{g:?}");
    }

    #[test]
    fn polynomial_errors_name_the_joint() {
        let chain = shoulder();
        let u = || Input::joint(&chain, "right_shoulder_abduction").unwrap();
        let err = Polynomial::new(&chain, "right_scapular_elevation", &[], Units::Degrees, u())
            .unwrap_err();
        assert!(
            err.to_string().contains("'right_scapular_elevation'")
                && err.to_string().contains("missing coefficients"),
            "{err}"
        );
        let err = Polynomial::new(
            &chain,
            "right_scapular_elevation",
            &[0.0, f64::NAN],
            Units::Degrees,
            u(),
        )
        .unwrap_err();
        assert!(err.to_string().contains("not finite"), "{err}");
        let own = Input::joint(&chain, "right_scapular_elevation").unwrap();
        let err = Polynomial::new(
            &chain,
            "right_scapular_elevation",
            &[0.0, 1.0],
            Units::Radians,
            own,
        )
        .unwrap_err();
        assert_eq!(err, Error::SelfCoupling("right_scapular_elevation".into()));
        let err = Polynomial::new(&chain, "right_gh", &[1.0], Units::Radians, u()).unwrap_err();
        assert!(
            err.to_string().contains("'right_gh'") && err.to_string().contains("link name"),
            "{err}"
        );
    }
}
