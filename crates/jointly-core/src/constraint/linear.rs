//! Linear couplings `θ_dep = Σ m_k θ_k + offset` (URDF `<mimic>` is one) and
//! the mirror `θ_dep = −θ_of` of a parallelogram's virtual joint.

use super::{JointEquality, fmt_num};
use crate::chain::{Chain, KinematicState};
use crate::error::{ModelError as Error, Result};

/// `θ_dep = Σ m_k θ_k + offset`. Zero sources lock the joint at `offset`.
#[derive(Debug, Clone)]
pub struct Linear {
    name: String,
    dependent: usize,
    sources: Vec<usize>,
    multipliers: Vec<f64>,
    offset: f64,
}

impl Linear {
    /// Builds the constraint from joint names on `chain`.
    ///
    /// # Errors
    /// Unknown joints, non-finite numbers, or a joint coupled to itself.
    ///
    /// # Examples
    /// ```
    /// # use jointly_core::{Joint, JointKind, MimicMode, Robot};
    /// use jointly_core::constraint::{JointEquality, Linear};
    /// # let robot = Robot::new("r").with_link("a").with_link("b").with_link("c")
    /// #   .with_joint(Joint::new("j1", JointKind::Revolute, "a", "b"))
    /// #   .with_joint(Joint::new("j2", JointKind::Revolute, "b", "c"));
    /// # let chain = robot.chain(None, "c", MimicMode::Constraint)?;
    /// let c = Linear::new(&chain, "j2", &[("j1", -1.0)], 0.1)?;
    /// let mut s = chain.state();
    /// chain.update(&mut s, &[0.3, -0.2])?;
    /// assert!(c.residual(&chain, &s).abs() < 1e-12);
    /// # Ok::<(), jointly_core::Error>(())
    /// ```
    pub fn new(chain: &Chain, joint: &str, sources: &[(&str, f64)], offset: f64) -> Result<Self> {
        let dependent = chain.require_variable(joint)?;
        let bad = |message: String| Error::BadConstraint {
            joint: joint.to_string(),
            message,
        };
        if !offset.is_finite() {
            return Err(bad("offset is not finite".into()));
        }
        let mut idx = Vec::with_capacity(sources.len());
        let mut mult = Vec::with_capacity(sources.len());
        for (name, m) in sources {
            if *name == joint {
                return Err(Error::SelfCoupling(joint.to_string()));
            }
            if !m.is_finite() {
                return Err(bad(format!("multiplier of source '{name}' is not finite")));
            }
            idx.push(chain.require_variable(name)?);
            mult.push(*m);
        }
        Ok(Self {
            name: joint.to_string(),
            dependent,
            sources: idx,
            multipliers: mult,
            offset,
        })
    }

    /// Source variables and their multipliers.
    pub fn terms(&self) -> impl Iterator<Item = (usize, f64)> + '_ {
        self.sources
            .iter()
            .copied()
            .zip(self.multipliers.iter().copied())
    }

    /// The offset.
    pub fn offset(&self) -> f64 {
        self.offset
    }
}

impl JointEquality for Linear {
    fn name(&self) -> &str {
        &self.name
    }
    fn kind(&self) -> &'static str {
        "linear"
    }
    fn dependent(&self) -> usize {
        self.dependent
    }
    fn sources(&self) -> &[usize] {
        &self.sources
    }
    #[inline]
    fn residual(&self, _chain: &Chain, state: &KinematicState) -> f64 {
        let q = state.q();
        let mut f = self.offset;
        for (s, m) in self.sources.iter().zip(&self.multipliers) {
            f += m * q[*s];
        }
        q[self.dependent] - f
    }
    fn residual_gradient(&self, chain: &Chain, state: &KinematicState, g: &mut [f64]) -> f64 {
        g.fill(0.0);
        g[self.dependent] = 1.0;
        for (s, m) in self.sources.iter().zip(&self.multipliers) {
            g[*s] -= m;
        }
        self.residual(chain, state)
    }
    fn is_affine(&self) -> bool {
        true
    }
    fn describe(&self, chain: &Chain) -> String {
        let mut s = format!("{} =", self.name);
        if self.sources.is_empty() {
            return format!("{s} {} (locked)", fmt_num(self.offset));
        }
        for (i, (v, m)) in self.terms().enumerate() {
            let name = chain.variable_joint(v).name.as_str();
            let mag = fmt_num(m.abs());
            match (i, m < 0.0) {
                (0, false) => s.push_str(&format!(" {mag}·{name}")),
                (0, true) => s.push_str(&format!(" -{mag}·{name}")),
                (_, false) => s.push_str(&format!(" + {mag}·{name}")),
                (_, true) => s.push_str(&format!(" - {mag}·{name}")),
            }
        }
        if self.offset != 0.0 {
            let sign = if self.offset < 0.0 { "-" } else { "+" };
            s.push_str(&format!(" {sign} {}", fmt_num(self.offset.abs())));
        }
        s
    }
}

/// `θ_dep = −θ_of`: the virtual joint that splits a parallelogram (paper Eq. 8).
#[derive(Debug, Clone)]
pub struct Mirror {
    inner: Linear,
}

impl Mirror {
    /// Builds `joint = −of` on `chain`.
    ///
    /// # Errors
    /// Unknown joints, or `joint == of`.
    pub fn new(chain: &Chain, joint: &str, of: &str) -> Result<Self> {
        Ok(Self {
            inner: Linear::new(chain, joint, &[(of, -1.0)], 0.0)?,
        })
    }
}

impl JointEquality for Mirror {
    fn name(&self) -> &str {
        self.inner.name()
    }
    fn kind(&self) -> &'static str {
        "mirror"
    }
    fn dependent(&self) -> usize {
        self.inner.dependent()
    }
    fn sources(&self) -> &[usize] {
        self.inner.sources()
    }
    #[inline]
    fn residual(&self, chain: &Chain, state: &KinematicState) -> f64 {
        self.inner.residual(chain, state)
    }
    fn residual_gradient(&self, chain: &Chain, state: &KinematicState, g: &mut [f64]) -> f64 {
        self.inner.residual_gradient(chain, state, g)
    }
    fn is_affine(&self) -> bool {
        true
    }
    fn describe(&self, chain: &Chain) -> String {
        let of = chain.variable_joint(self.inner.sources[0]).name.as_str();
        format!("{} = -{of} (mirror)", self.inner.name)
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]

    use super::*;

    use super::super::test_chain as chain;

    #[test]
    fn describe_linear_and_mirror() {
        let c = chain();
        let l = Linear::new(&c, "j4", &[("j2", -1.0), ("j3", -1.0)], 0.0).unwrap();
        assert_eq!(l.describe(&c), "j4 = -1·j2 - 1·j3");
        let l = Linear::new(&c, "j4", &[("j1", 0.5), ("j2", 2.0), ("j3", -0.25)], -0.1).unwrap();
        assert_eq!(l.describe(&c), "j4 = 0.5·j1 + 2·j2 - 0.25·j3 - 0.1");
        let l = Linear::new(&c, "j1", &[], 0.3).unwrap();
        assert_eq!(l.describe(&c), "j1 = 0.3 (locked)");
        let m = Mirror::new(&c, "j3", "j2").unwrap();
        assert_eq!(m.describe(&c), "j3 = -j2 (mirror)");
        assert_eq!(
            (m.kind(), m.name(), m.dependent(), m.sources()),
            ("mirror", "j3", 2, &[1][..])
        );
    }

    #[test]
    fn residual_gradient_and_target() {
        let c = chain();
        let l = Linear::new(&c, "j4", &[("j1", 0.5), ("j3", -2.0)], 0.1).unwrap();
        let mut s = c.state();
        c.update(&mut s, &[0.2, 0.9, -0.3, 1.0]).unwrap();
        let f = 0.5 * 0.2 - 2.0 * -0.3 + 0.1;
        assert!((l.residual(&c, &s) - (1.0 - f)).abs() < 1e-15);
        assert!((l.target(&c, &s) - f).abs() < 1e-15);
        let mut g = [f64::NAN; 4];
        assert_eq!(l.residual_gradient(&c, &s, &mut g), l.residual(&c, &s));
        assert_eq!(g, [-0.5, 0.0, 2.0, 1.0]);
        let m = Mirror::new(&c, "j2", "j1").unwrap();
        assert!((m.residual(&c, &s) - 1.1).abs() < 1e-15);
        m.residual_gradient(&c, &s, &mut g);
        assert_eq!(g, [1.0, 1.0, 0.0, 0.0]);
        let locked = Linear::new(&c, "j1", &[], -0.4).unwrap();
        assert!((locked.target(&c, &s) + 0.4).abs() < 1e-15);
    }

    #[test]
    fn linear_errors_name_the_culprit() {
        let c = chain();
        assert_eq!(
            Linear::new(&c, "j2", &[("j2", 1.0)], 0.0).unwrap_err(),
            Error::SelfCoupling("j2".into())
        );
        assert_eq!(
            Mirror::new(&c, "j2", "j2").unwrap_err(),
            Error::SelfCoupling("j2".into())
        );
        let err = Linear::new(&c, "j2", &[("j1", f64::NAN)], 0.0).unwrap_err();
        assert!(
            err.to_string().contains("'j2'") && err.to_string().contains("'j1'"),
            "{err}"
        );
        let err = Linear::new(&c, "j2", &[("j1", 1.0)], f64::INFINITY).unwrap_err();
        assert!(err.to_string().contains("offset"), "{err}");
        let err = Linear::new(&c, "j2", &[("j9", 1.0)], 0.0).unwrap_err();
        assert!(err.to_string().contains("'j9'"), "{err}");
        let err = Linear::new(&c, "j9", &[("j1", 1.0)], 0.0).unwrap_err();
        assert!(err.to_string().contains("'j9'"), "{err}");
    }
}
