//! A robot description: a tree of links connected by joints. Chains are cut
//! out of it by choosing a base and a tip link.

use std::collections::HashMap;

use crate::chain::{Chain, MimicMode};
use crate::error::{Error, Result};
use crate::joint::{Joint, JointKind};

/// A robot as a tree of named links and joints (what a URDF describes).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Robot {
    /// Robot name.
    pub name: String,
    /// Link names.
    pub links: Vec<String>,
    /// Joints, each connecting a parent link to a child link.
    pub joints: Vec<Joint>,
}

/// Index structure of a validated robot.
pub(crate) struct TreeIndex<'a> {
    pub link_index: HashMap<&'a str, usize>,
    /// For each link, the joint whose child it is.
    pub parent_joint: Vec<Option<usize>>,
    pub joint_index: HashMap<&'a str, usize>,
}

impl Robot {
    /// An empty robot with a name.
    pub fn new(name: &str) -> Self {
        Self {
            name: name.to_string(),
            ..Default::default()
        }
    }

    /// Adds a link (builder style).
    pub fn with_link(mut self, name: &str) -> Self {
        self.links.push(name.to_string());
        self
    }

    /// Adds a joint (builder style).
    pub fn with_joint(mut self, joint: Joint) -> Self {
        self.joints.push(joint);
        self
    }

    /// Looks up a joint by name.
    pub fn joint(&self, name: &str) -> Option<&Joint> {
        self.joints.iter().find(|j| j.name == name)
    }

    /// Checks names, links, numbers, limits, the tree shape and mimic
    /// relations of the whole robot.
    pub fn validate(&self) -> Result<()> {
        self.index().map(|_| ())
    }

    pub(crate) fn index(&self) -> Result<TreeIndex<'_>> {
        let mut link_index = HashMap::with_capacity(self.links.len());
        for (i, l) in self.links.iter().enumerate() {
            if link_index.insert(l.as_str(), i).is_some() {
                return Err(Error::DuplicateLink(l.clone()));
            }
        }
        let mut joint_index = HashMap::with_capacity(self.joints.len());
        let mut parent_joint: Vec<Option<usize>> = vec![None; self.links.len()];
        for (ji, j) in self.joints.iter().enumerate() {
            if joint_index.insert(j.name.as_str(), ji).is_some() {
                return Err(Error::DuplicateJoint(j.name.clone()));
            }
            if !link_index.contains_key(j.parent.as_str()) {
                return Err(Error::UnknownLink {
                    joint: j.name.clone(),
                    role: "parent",
                    link: j.parent.clone(),
                });
            }
            let Some(&c) = link_index.get(j.child.as_str()) else {
                return Err(Error::UnknownLink {
                    joint: j.name.clone(),
                    role: "child",
                    link: j.child.clone(),
                });
            };
            if let Some(prev) = parent_joint[c] {
                return Err(Error::TwoParents {
                    link: j.child.clone(),
                    first: self.joints[prev].name.clone(),
                    second: j.name.clone(),
                });
            }
            parent_joint[c] = Some(ji);
            validate_joint(j)?;
        }
        // Cycles: walking up from any link must reach a root within n steps.
        for start in 0..self.links.len() {
            let mut link = start;
            let mut steps = 0;
            while let Some(ji) = parent_joint[link] {
                link = link_index[self.joints[ji].parent.as_str()];
                steps += 1;
                if steps > self.links.len() {
                    return Err(Error::LinkCycle(self.links[start].clone()));
                }
            }
        }
        // Mimic sources exist and do not form cycles.
        for j in &self.joints {
            let mut cur = j;
            let mut steps = 0;
            while let Some(m) = &cur.mimic {
                let Some(&si) = joint_index.get(m.joint.as_str()) else {
                    return Err(Error::UnknownMimicSource {
                        joint: cur.name.clone(),
                        source_joint: m.joint.clone(),
                    });
                };
                cur = &self.joints[si];
                steps += 1;
                if steps > self.joints.len() {
                    return Err(Error::MimicCycle(j.name.clone()));
                }
            }
        }
        Ok(TreeIndex {
            link_index,
            parent_joint,
            joint_index,
        })
    }

    /// The root link: the only link that is no joint's child.
    pub fn root(&self) -> Result<&str> {
        let idx = self.index()?;
        self.root_with(&idx)
    }

    fn root_with(&self, idx: &TreeIndex<'_>) -> Result<&str> {
        let mut roots = self
            .links
            .iter()
            .enumerate()
            .filter(|(i, _)| idx.parent_joint[*i].is_none());
        let Some((_, first)) = roots.next() else {
            return Err(Error::NoRoot);
        };
        if let Some((_, second)) = roots.next() {
            return Err(Error::SeveralRoots(first.clone(), second.clone()));
        }
        Ok(first)
    }

    /// Cuts the chain from `base` (default: the root link) to `tip`.
    ///
    /// # Examples
    /// ```
    /// use jointly_core::{Frame, Joint, JointKind, MimicMode, Robot};
    /// let robot = Robot::new("arm")
    ///     .with_link("base").with_link("l1").with_link("tip")
    ///     .with_joint(Joint::new("j1", JointKind::Revolute, "base", "l1"))
    ///     .with_joint(Joint::new("tip_fixed", JointKind::Fixed, "l1", "tip")
    ///         .with_origin(Frame::from_xyz_rpy([0.5, 0.0, 0.0], [0.0; 3])));
    /// let chain = robot.chain(None, "tip", MimicMode::Constraint)?;
    /// assert_eq!(chain.dof(), 1);
    /// let tip = chain.fk(&[std::f64::consts::FRAC_PI_2])?;
    /// assert!((tip.translation.y - 0.5).abs() < 1e-12);
    /// # Ok::<(), jointly_core::Error>(())
    /// ```
    pub fn chain(&self, base: Option<&str>, tip: &str, mimic: MimicMode) -> Result<Chain> {
        let idx = self.index()?;
        let base = match base {
            Some(b) => b,
            None => self.root_with(&idx)?,
        };
        let Some(&base_i) = idx.link_index.get(base) else {
            return Err(Error::UnknownChainLink {
                role: "base",
                link: base.to_string(),
            });
        };
        let Some(&tip_i) = idx.link_index.get(tip) else {
            return Err(Error::UnknownChainLink {
                role: "tip",
                link: tip.to_string(),
            });
        };
        // Walk up from the tip to the base.
        let mut path = Vec::new();
        let mut link = tip_i;
        while link != base_i {
            let Some(ji) = idx.parent_joint[link] else {
                return Err(Error::TipNotBelowBase {
                    base: base.to_string(),
                    tip: tip.to_string(),
                });
            };
            path.push(ji);
            link = idx.link_index[self.joints[ji].parent.as_str()];
        }
        path.reverse();
        for &ji in &path {
            let j = &self.joints[ji];
            if let JointKind::Unsupported(kind) = &j.kind {
                return Err(Error::UnsupportedJoint {
                    joint: j.name.clone(),
                    kind: kind.clone(),
                });
            }
        }
        Chain::from_path(self, &idx, base, &path, mimic)
    }
}

fn validate_joint(j: &Joint) -> Result<()> {
    let non_finite = |field| Error::NonFiniteJoint {
        joint: j.name.clone(),
        field,
    };
    if !j.origin.is_finite() {
        return Err(non_finite("origin"));
    }
    if !j.axis.iter().all(|v| v.is_finite()) {
        return Err(non_finite("axis"));
    }
    if j.kind.is_movable() && j.axis.norm() < 1e-12 {
        return Err(Error::ZeroAxis(j.name.clone()));
    }
    let l = &j.limits;
    if l.lower.is_nan() || l.upper.is_nan() || l.velocity.is_nan() {
        return Err(non_finite("limit"));
    }
    if (l.lower.is_infinite() && l.lower > 0.0) || (l.upper.is_infinite() && l.upper < 0.0) {
        return Err(non_finite("limit"));
    }
    if l.lower > l.upper {
        return Err(Error::InvertedLimits {
            joint: j.name.clone(),
            lower: l.lower,
            upper: l.upper,
        });
    }
    if let Some(m) = &j.mimic
        && !(m.multiplier.is_finite() && m.offset.is_finite())
    {
        return Err(Error::NonFiniteMimic(j.name.clone()));
    }
    Ok(())
}
