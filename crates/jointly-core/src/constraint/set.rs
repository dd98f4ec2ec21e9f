//! A validated set of constraints on one chain.

use std::sync::Arc;

use super::JointEquality;
use crate::chain::{Chain, KinematicState};
use crate::error::{ModelError as Error, Result};
use crate::solver::linalg::RowMatrix;

/// The constraints of a model, validated together: no joint is dependent
/// twice, none is coupled to itself, and explicit joint dependencies form no
/// cycle.
#[derive(Debug, Clone, Default)]
pub struct ConstraintSet {
    items: Vec<Arc<dyn JointEquality>>,
    names: Arc<[String]>,
    /// [`Chain::id`] of the chain the set was validated on.
    chain: u64,
}

impl ConstraintSet {
    /// An empty set.
    pub fn empty() -> Self {
        Self::default()
    }

    /// Validates `items` on `chain`.
    ///
    /// # Errors
    /// [`Error::DependentTwice`], [`Error::SelfCoupling`],
    /// [`Error::ConstraintCycle`], or a dependent index out of range.
    pub fn new(chain: &Chain, items: Vec<Box<dyn JointEquality>>) -> Result<Self> {
        Self::from_arcs(chain, items.into_iter().map(Arc::from).collect())
    }

    /// This set plus `extra` constraints, validated together (e.g. a user's
    /// own constraints next to those of a shipped model).
    ///
    /// # Errors
    /// As [`ConstraintSet::new`].
    pub fn extended(&self, chain: &Chain, extra: Vec<Box<dyn JointEquality>>) -> Result<Self> {
        let mut items = self.items.clone();
        items.extend(extra.into_iter().map(Arc::<dyn JointEquality>::from));
        Self::from_arcs(chain, items)
    }

    /// A `Linear` constraint for every URDF `<mimic>` joint of the chain
    /// whose source is also on the chain, named after the mimic joint
    /// (empty in [`crate::MimicMode::Eliminate`], where mimics are not
    /// variables).
    ///
    /// # Errors
    /// As [`ConstraintSet::new`] (a mimic cycle cannot reach here: the robot
    /// rejects those).
    pub fn from_mimics(chain: &Chain) -> Result<Self> {
        let mut items: Vec<Box<dyn JointEquality>> = Vec::new();
        if chain.mimic_mode() == crate::MimicMode::Constraint {
            for cj in chain.joints() {
                let Some(m) = &cj.mimic else { continue };
                if chain.variable_index(&m.joint).is_none() {
                    continue;
                }
                items.push(Box::new(super::Linear::new(
                    chain,
                    &cj.name,
                    &[(&m.joint, m.multiplier)],
                    m.offset,
                )?));
            }
        }
        Self::new(chain, items)
    }

    /// The constraints, shared.
    pub fn arcs(&self) -> &[Arc<dyn JointEquality>] {
        &self.items
    }

    /// True when the set was validated on `chain` (or a clone of it).
    pub fn is_for(&self, chain: &Chain) -> bool {
        self.chain == chain.id() || self.items.is_empty()
    }

    /// Validates shared constraints on `chain` (see [`ConstraintSet::new`]).
    ///
    /// # Errors
    /// As [`ConstraintSet::new`].
    pub fn from_arcs(chain: &Chain, items: Vec<Arc<dyn JointEquality>>) -> Result<Self> {
        let n = chain.dof();
        let mut owner: Vec<Option<usize>> = vec![None; n];
        for (k, c) in items.iter().enumerate() {
            let d = c.dependent();
            if d >= n {
                return Err(Error::NotOnChain {
                    joint: c.name().to_string(),
                    hint: String::new(),
                });
            }
            if let Some(prev) = owner[d] {
                return Err(Error::DependentTwice {
                    joint: chain.variable_joint(d).name.clone(),
                    first: items[prev].name().to_string(),
                    second: c.name().to_string(),
                });
            }
            if c.sources().contains(&d) {
                return Err(Error::SelfCoupling(chain.variable_joint(d).name.clone()));
            }
            if c.sources().iter().any(|&s| s >= n) {
                return Err(Error::NotOnChain {
                    joint: c.name().to_string(),
                    hint: " (a source is out of range)".into(),
                });
            }
            owner[d] = Some(k);
        }
        // Cycle detection over "dependent -> source that is itself dependent".
        // 0 = unvisited, 1 = on stack, 2 = done.
        let mut mark = vec![0u8; items.len()];
        let mut stack_path: Vec<usize> = Vec::new();
        fn visit(
            k: usize,
            items: &[Arc<dyn JointEquality>],
            owner: &[Option<usize>],
            mark: &mut [u8],
            path: &mut Vec<usize>,
            chain: &Chain,
        ) -> Result<()> {
            mark[k] = 1;
            path.push(k);
            for &s in items[k].sources() {
                if let Some(o) = owner[s] {
                    if mark[o] == 1 {
                        let start = path.iter().position(|&p| p == o).unwrap_or(0);
                        let mut names: Vec<String> = path[start..]
                            .iter()
                            .map(|&p| chain.variable_joint(items[p].dependent()).name.clone())
                            .collect();
                        names.push(chain.variable_joint(items[o].dependent()).name.clone());
                        return Err(Error::ConstraintCycle(names));
                    }
                    if mark[o] == 0 {
                        visit(o, items, owner, mark, path, chain)?;
                    }
                }
            }
            path.pop();
            mark[k] = 2;
            Ok(())
        }
        for k in 0..items.len() {
            if mark[k] == 0 {
                visit(k, &items, &owner, &mut mark, &mut stack_path, chain)?;
            }
        }
        let names: Arc<[String]> = items.iter().map(|c| c.name().to_string()).collect();
        Ok(Self {
            items,
            names,
            chain: chain.id(),
        })
    }

    /// Number of constraints.
    pub fn len(&self) -> usize {
        self.items.len()
    }
    /// True when there is no constraint.
    pub fn is_empty(&self) -> bool {
        self.items.is_empty()
    }
    /// True when every constraint is affine in q
    /// ([`JointEquality::is_affine`]; true for an empty set).
    pub fn is_affine(&self) -> bool {
        self.items.iter().all(|c| c.is_affine())
    }
    /// The constraints.
    pub fn iter(&self) -> impl Iterator<Item = &dyn JointEquality> {
        self.items.iter().map(|c| c.as_ref())
    }
    /// The constraint names, shared (cloning the `Arc` does not allocate).
    pub fn names(&self) -> &Arc<[String]> {
        &self.names
    }

    /// Residuals into `out` (length = len()).
    pub fn residuals_into(&self, chain: &Chain, state: &KinematicState, out: &mut [f64]) {
        for (c, o) in self.items.iter().zip(out.iter_mut()) {
            *o = c.residual(chain, state);
        }
    }

    /// Residuals and the constraint Jacobian C, one row per constraint
    /// (`rows` is resized to len() × dof when it does not fit, which
    /// allocates).
    pub fn jacobian_into(
        &self,
        chain: &Chain,
        state: &KinematicState,
        residuals: &mut [f64],
        rows: &mut RowMatrix,
    ) {
        let n = chain.dof();
        if rows.cols() != n || rows.capacity() < self.len() {
            *rows = RowMatrix::zeros(self.len(), n);
        }
        rows.set_rows(self.len());
        for (k, c) in self.items.iter().enumerate() {
            residuals[k] = c.residual_gradient(chain, state, rows.row_mut(k));
        }
    }

    /// Largest |residual| at the state.
    pub fn max_abs_residual(&self, chain: &Chain, state: &KinematicState) -> f64 {
        self.items
            .iter()
            .map(|c| c.residual(chain, state).abs())
            .fold(0.0, f64::max)
    }

    /// Moves q onto the constraints by changing only the dependent joints
    /// (Newton on c(q) = 0 over the dependent variables, independent joints
    /// kept as given), falling back to a minimum-norm step over all joints
    /// if the dependent block is singular. Allocates its buffers; for a
    /// loop, keep a [`super::Projector`].
    ///
    /// # Errors
    /// A q of the wrong length or non-finite; `BadConstraint` if it does not
    /// converge to |c| < `tol` in 100 iterations.
    pub fn project(&self, chain: &Chain, q: &mut [f64], tol: f64) -> Result<(), crate::Error> {
        crate::error::check_input("q", q, chain.dof())?;
        if self.is_empty() {
            return Ok(());
        }
        if super::Projector::new(chain, self).project(chain, self, q, tol, 100) {
            return Ok(());
        }
        Err(Error::BadConstraint {
            joint: self.names.join(", "),
            message: "could not project the posture onto the constraints".into(),
        }
        .into())
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]

    use super::*;
    use crate::constraint::{Input, Linear, Mirror, Polynomial, Units};

    use super::super::test_chain as chain;

    /// A user constraint that (wrongly) lists its own dependent as a source.
    #[derive(Debug)]
    struct SelfLoop([usize; 1]);
    impl JointEquality for SelfLoop {
        fn name(&self) -> &str {
            "loop"
        }
        fn kind(&self) -> &'static str {
            "custom"
        }
        fn dependent(&self) -> usize {
            self.0[0]
        }
        fn sources(&self) -> &[usize] {
            &self.0
        }
        fn residual(&self, _: &Chain, _: &KinematicState) -> f64 {
            0.0
        }
        fn residual_gradient(&self, _: &Chain, _: &KinematicState, g: &mut [f64]) -> f64 {
            g.fill(0.0);
            0.0
        }
        fn describe(&self, _: &Chain) -> String {
            "loop".into()
        }
    }

    #[test]
    fn dependent_twice() {
        let c = chain();
        let items: Vec<Box<dyn JointEquality>> = vec![
            Box::new(Mirror::new(&c, "j2", "j1").unwrap()),
            Box::new(Linear::new(&c, "j2", &[("j3", 1.0)], 0.0).unwrap()),
        ];
        let err = ConstraintSet::new(&c, items).unwrap_err();
        assert!(matches!(err, Error::DependentTwice { .. }), "{err}");
        assert!(
            err.to_string().contains("'j2'") && err.to_string().contains("twice"),
            "{err}"
        );
    }

    #[test]
    fn self_coupling() {
        let c = chain();
        let err = ConstraintSet::new(&c, vec![Box::new(SelfLoop([2]))]).unwrap_err();
        assert_eq!(err, Error::SelfCoupling("j3".into()));
        assert!(err.to_string().contains("'j3'"), "{err}");
    }

    #[test]
    fn cycles_name_every_joint() {
        let c = chain();
        // j1 = f(j2), j2 = f(j1).
        let items: Vec<Box<dyn JointEquality>> = vec![
            Box::new(Linear::new(&c, "j1", &[("j2", 0.5)], 0.0).unwrap()),
            Box::new(
                Polynomial::new(
                    &c,
                    "j2",
                    &[0.0, 2.0],
                    Units::Degrees,
                    Input::joint(&c, "j1").unwrap(),
                )
                .unwrap(),
            ),
        ];
        let err = ConstraintSet::new(&c, items).unwrap_err();
        assert!(matches!(err, Error::ConstraintCycle(_)), "{err}");
        let msg = err.to_string();
        assert!(
            msg.contains("j1") && msg.contains("j2") && !msg.contains("j3"),
            "{msg}"
        );
        // A longer cycle j4 <- j3 <- j2 <- j4, with an innocent j1 = f(j2) on the side.
        let items: Vec<Box<dyn JointEquality>> = vec![
            Box::new(Mirror::new(&c, "j1", "j2").unwrap()),
            Box::new(Mirror::new(&c, "j4", "j3").unwrap()),
            Box::new(Mirror::new(&c, "j3", "j2").unwrap()),
            Box::new(Mirror::new(&c, "j2", "j4").unwrap()),
        ];
        let msg = ConstraintSet::new(&c, items).unwrap_err().to_string();
        assert!(
            msg.contains("j2") && msg.contains("j3") && msg.contains("j4"),
            "{msg}"
        );
        // A chain without a cycle (j4 = f(j3), j3 = f(j2)) is fine.
        let items: Vec<Box<dyn JointEquality>> = vec![
            Box::new(Mirror::new(&c, "j4", "j3").unwrap()),
            Box::new(Mirror::new(&c, "j3", "j2").unwrap()),
        ];
        let set = ConstraintSet::new(&c, items).unwrap();
        assert_eq!(set.len(), 2);
        assert_eq!(&set.names()[..], ["j4".to_string(), "j3".to_string()]);
    }

    #[test]
    fn project_a_chained_set() {
        let c = chain();
        let items: Vec<Box<dyn JointEquality>> = vec![
            Box::new(Linear::new(&c, "j4", &[("j3", 2.0)], 0.1).unwrap()),
            Box::new(Mirror::new(&c, "j3", "j2").unwrap()),
        ];
        let set = ConstraintSet::new(&c, items).unwrap();
        let mut q = [0.3, 0.4, 0.0, 0.0];
        set.project(&c, &mut q, 1e-12).unwrap();
        assert_eq!(&q[..2], &[0.3, 0.4]);
        assert!(
            (q[2] + 0.4).abs() < 1e-12 && (q[3] - (-0.8 + 0.1)).abs() < 1e-12,
            "{q:?}"
        );
        let err = set.project(&c, &mut [0.0; 3], 1e-12).unwrap_err();
        assert!(
            matches!(
                err,
                crate::Error::Solve(crate::SolveError::Dimension {
                    expected: 4,
                    got: 3,
                    ..
                })
            ),
            "{err}"
        );
        ConstraintSet::empty().project(&c, &mut q, 1e-12).unwrap();
    }
}
