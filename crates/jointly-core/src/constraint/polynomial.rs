//! `θ_dep = Σ a_k u^k` of one input u: the scapulohumeral rhythm
//! θ1 = 0.0036 β_h² + 0.085 β_h (degrees) is one.

use super::{Input, JointEquality, fmt_num};
use crate::chain::{Chain, KinematicState};
use crate::error::{Error, Result};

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
        let mut s = format!("{} = {} [{}]", self.name, terms.join(" + "), self.units.as_str());
        s = s.replace("+ -", "- ");
        if let Some(d) = def {
            s.push_str(&format!(", {sym} = {d}"));
        }
        s
    }
}
