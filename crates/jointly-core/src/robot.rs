//! A robot description: a tree of links connected by joints. Chains are cut
//! out of it by choosing a base and a tip link.

use std::collections::HashMap;

use crate::chain::{Chain, MimicMode};
use crate::error::{ModelError as Error, Result};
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
    /// For each joint, the index of its parent link.
    pub parent_link: Vec<usize>,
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

    /// Builds the name indexes and checks the whole robot, in time linear in
    /// the number of links and joints (each link and each mimic relation is
    /// walked once).
    pub(crate) fn index(&self) -> Result<TreeIndex<'_>> {
        let mut link_index = HashMap::with_capacity(self.links.len());
        for (i, l) in self.links.iter().enumerate() {
            if link_index.insert(l.as_str(), i).is_some() {
                return Err(Error::DuplicateLink(l.clone()));
            }
        }
        let mut joint_index = HashMap::with_capacity(self.joints.len());
        let mut parent_joint: Vec<Option<usize>> = vec![None; self.links.len()];
        let mut parent_link = Vec::with_capacity(self.joints.len());
        for (ji, j) in self.joints.iter().enumerate() {
            if joint_index.insert(j.name.as_str(), ji).is_some() {
                return Err(Error::DuplicateJoint(j.name.clone()));
            }
            let Some(&p) = link_index.get(j.parent.as_str()) else {
                return Err(Error::UnknownLink {
                    joint: j.name.clone(),
                    role: "parent",
                    link: j.parent.clone(),
                });
            };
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
            parent_link.push(p);
            validate_joint(j)?;
        }
        // Cycles of links: every link has at most one parent, so following
        // parents from a link either reaches a root or enters a cycle.
        // Links already known to reach a root end a walk early.
        let up = |link: usize| parent_joint[link].map(|ji| parent_link[ji]);
        if let Some(l) = first_cycle(self.links.len(), up) {
            return Err(Error::LinkCycle(self.links[l].clone()));
        }
        // Mimic sources exist and do not form cycles (same walk over the
        // "mimics" relation).
        let mut source = Vec::with_capacity(self.joints.len());
        for j in &self.joints {
            source.push(match &j.mimic {
                None => None,
                Some(m) => match joint_index.get(m.joint.as_str()) {
                    Some(&si) => Some(si),
                    None => {
                        return Err(Error::UnknownMimicSource {
                            joint: j.name.clone(),
                            source_joint: m.joint.clone(),
                        });
                    }
                },
            });
        }
        if let Some(ji) = first_cycle(self.joints.len(), |ji| source[ji]) {
            return Err(Error::MimicCycle(self.joints[ji].name.clone()));
        }
        Ok(TreeIndex {
            link_index,
            parent_joint,
            parent_link,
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
        self.tree(base, &[tip], mimic)
    }

    /// Cuts the tree of the paths from `base` (default: the root link) to
    /// every link of `tips`: the joints they share appear once, and the
    /// first tip is the chain's [`Chain::tip`]. With one tip this is
    /// [`Robot::chain`].
    ///
    /// # Errors
    /// Unknown links, a tip not below the base, no tip, or an unsupported
    /// joint type on a path.
    ///
    /// # Examples
    /// ```
    /// use jointly_core::{Frame, Joint, JointKind, MimicMode, Robot};
    /// let robot = Robot::new("two arms")
    ///     .with_link("trunk").with_link("torso").with_link("l").with_link("r")
    ///     .with_joint(Joint::new("waist", JointKind::Revolute, "trunk", "torso"))
    ///     .with_joint(Joint::new("left", JointKind::Revolute, "torso", "l")
    ///         .with_origin(Frame::from_xyz_rpy([0.0, 0.3, 0.0], [0.0; 3])))
    ///     .with_joint(Joint::new("right", JointKind::Revolute, "torso", "r")
    ///         .with_origin(Frame::from_xyz_rpy([0.0, -0.3, 0.0], [0.0; 3])));
    /// let tree = robot.tree(None, &["l", "r"], MimicMode::Constraint)?;
    /// assert_eq!(tree.dof(), 3); // the waist appears once
    /// assert!(!tree.is_serial());
    /// # Ok::<(), jointly_core::ModelError>(())
    /// ```
    pub fn tree(&self, base: Option<&str>, tips: &[&str], mimic: MimicMode) -> Result<Chain> {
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
        if tips.is_empty() {
            return Err(Error::UnknownChainLink {
                role: "tip",
                link: String::new(),
            });
        }
        // A link named twice (two tasks on one link) is one tip.
        let mut unique: Vec<&str> = Vec::with_capacity(tips.len());
        for &t in tips {
            if !unique.contains(&t) {
                unique.push(t);
            }
        }
        let tips = &unique[..];
        let mut paths = Vec::with_capacity(tips.len());
        for &tip in tips {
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
                link = idx.parent_link[ji];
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
            paths.push(path);
        }
        Chain::from_paths(self, &idx, base, tips, &paths, mimic)
    }
}

/// In a functional graph on `0..n` (`next(i)` is the one successor of `i`,
/// or none), a node on a cycle, if there is one. Linear: every node is
/// entered once; nodes known to lead out of any cycle end later walks.
fn first_cycle(n: usize, next: impl Fn(usize) -> Option<usize>) -> Option<usize> {
    const NEW: u8 = 0;
    const ON_WALK: u8 = 1;
    const DONE: u8 = 2;
    let mut state = vec![NEW; n];
    let mut walk = Vec::new();
    for start in 0..n {
        let mut node = start;
        loop {
            match state[node] {
                DONE => break,
                ON_WALK => return Some(node),
                _ => {}
            }
            state[node] = ON_WALK;
            walk.push(node);
            match next(node) {
                Some(k) => node = k,
                None => break,
            }
        }
        for k in walk.drain(..) {
            state[k] = DONE;
        }
    }
    None
}

/// The largest magnitude jointly accepts for a joint's origin translation
/// (each of x, y, z, in m), its finite position limits (m or rad) and its
/// mimic multiplier and offset: 10⁶ (1000 km). Far beyond any robot, and far
/// below overflow: a path of a million joints at this bound still sums to
/// 10¹², whose square (in norms and Jacobian products) is 10²⁴ ≪ 10³⁰⁸.
/// Values above it (`1e308`) would make forward kinematics overflow to
/// `inf` and print `null`; they are rejected by [`Robot::validate`] with
/// the joint named.
pub const MAX_MAGNITUDE: f64 = 1e6;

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
    if j.kind.is_movable() && crate::frame::stable_norm(j.axis.as_slice()) < 1e-12 {
        return Err(Error::ZeroAxis(j.name.clone()));
    }
    let l = &j.limits;
    if l.lower.is_nan() || l.upper.is_nan() || l.velocity.is_nan() {
        return Err(non_finite("limit"));
    }
    if (l.lower.is_infinite() && l.lower > 0.0) || (l.upper.is_infinite() && l.upper < 0.0) {
        return Err(non_finite("limit"));
    }
    if l.velocity < 0.0 {
        return Err(Error::NegativeVelocity {
            joint: j.name.clone(),
            velocity: l.velocity,
        });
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
    let too_big = |field: &'static str, value: f64| Error::OutOfRange {
        joint: j.name.clone(),
        field,
        value,
        max: MAX_MAGNITUDE,
    };
    for (field, v) in ["origin x", "origin y", "origin z"]
        .into_iter()
        .zip(j.origin.translation.iter())
    {
        if v.abs() > MAX_MAGNITUDE {
            return Err(too_big(field, *v));
        }
    }
    for (field, v) in [("lower limit", l.lower), ("upper limit", l.upper)] {
        if v.is_finite() && v.abs() > MAX_MAGNITUDE {
            return Err(too_big(field, v));
        }
    }
    if let Some(m) = &j.mimic {
        for (field, v) in [
            ("mimic multiplier", m.multiplier),
            ("mimic offset", m.offset),
        ] {
            if v.abs() > MAX_MAGNITUDE {
                return Err(too_big(field, v));
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]

    use super::*;
    use crate::frame::Frame;
    use crate::joint::Limits;

    /// base -> j1 -> l1 -> j2 -> l2, and a second branch base -> k1 -> r1.
    fn tree() -> Robot {
        Robot::new("tree")
            .with_link("base")
            .with_link("l1")
            .with_link("l2")
            .with_link("r1")
            .with_joint(Joint::new("j1", JointKind::Revolute, "base", "l1"))
            .with_joint(Joint::new("j2", JointKind::Prismatic, "l1", "l2"))
            .with_joint(Joint::new("k1", JointKind::Continuous, "base", "r1"))
    }

    /// The error of `robot.chain(base, tip)`, checked to name `culprits`.
    #[track_caller]
    fn chain_err(robot: &Robot, base: Option<&str>, tip: &str, culprits: &[&str]) -> Error {
        let err = robot.chain(base, tip, MimicMode::Constraint).unwrap_err();
        let msg = err.to_string();
        for c in culprits {
            assert!(
                msg.contains(&format!("'{c}'")),
                "message {msg:?} does not name '{c}'"
            );
        }
        err
    }

    #[test]
    fn a_valid_tree_gives_chains_on_both_branches() {
        let r = tree();
        r.validate().unwrap();
        assert_eq!(r.root().unwrap(), "base");
        assert_eq!(r.chain(None, "l2", MimicMode::Constraint).unwrap().dof(), 2);
        assert_eq!(r.chain(None, "r1", MimicMode::Constraint).unwrap().dof(), 1);
        assert_eq!(
            r.chain(Some("l1"), "l2", MimicMode::Constraint)
                .unwrap()
                .dof(),
            1
        );
        assert_eq!(
            r.chain(Some("l2"), "l2", MimicMode::Constraint)
                .unwrap()
                .dof(),
            0
        );
        assert!(r.joint("k1").is_some() && r.joint("nope").is_none());
    }

    /// A serial chain l0 -> j1 -> l1 -> ... -> jn -> ln, 1 mm per joint.
    fn long_chain(n: usize) -> Robot {
        let mut r = Robot::new("long").with_link("l0");
        for i in 1..=n {
            r = r.with_link(&format!("l{i}")).with_joint(
                Joint::new(
                    &format!("j{i}"),
                    JointKind::Revolute,
                    &format!("l{}", i - 1),
                    &format!("l{i}"),
                )
                .with_origin(Frame::from_xyz_rpy([0.0, 0.0, 1e-3], [0.0; 3])),
            );
        }
        r
    }

    #[test]
    fn regression_index_is_linear_not_a_walk_to_the_root_per_link() {
        // 100 000 joints: the old walk took ~n²/2 = 5e9 steps (minutes); a
        // linear index takes milliseconds even unoptimised. The bound is
        // generous for a shared debug-build machine.
        let r = long_chain(100_000);
        let start = std::time::Instant::now();
        r.validate().unwrap();
        assert_eq!(r.root().unwrap(), "l0");
        let chain = r.chain(None, "l100000", MimicMode::Constraint).unwrap();
        assert_eq!(chain.dof(), 100_000);
        let took = start.elapsed();
        assert!(took.as_secs_f64() < 20.0, "took {took:?}");
        // Mimic relations chained along the whole robot are walked once too.
        let mut r = long_chain(20_000);
        for i in 2..=20_000 {
            r.joints[i - 1].mimic = Some(crate::joint::Mimic {
                joint: format!("j{}", i - 1),
                multiplier: 1.0,
                offset: 0.0,
            });
        }
        r.validate().unwrap();
        r.joints[0].mimic = Some(crate::joint::Mimic {
            joint: "j20000".into(),
            multiplier: 1.0,
            offset: 0.0,
        });
        assert!(matches!(r.validate().unwrap_err(), Error::MimicCycle(_)));
    }

    #[test]
    fn a_cycle_is_found_whatever_link_the_walk_starts_from() {
        // A tail (t2 -> t1 -> a) hanging off the cycle a -> b -> c -> a: the
        // link named is on the cycle.
        let mut r = Robot::new("c");
        for l in ["t2", "t1", "a", "b", "c"] {
            r = r.with_link(l);
        }
        for (name, p, c) in [
            ("j1", "t1", "t2"),
            ("j2", "a", "t1"),
            ("ab", "a", "b"),
            ("bc", "b", "c"),
            ("ca", "c", "a"),
        ] {
            r = r.with_joint(Joint::new(name, JointKind::Fixed, p, c));
        }
        match r.validate().unwrap_err() {
            Error::LinkCycle(l) => assert!(["a", "b", "c"].contains(&l.as_str()), "{l}"),
            e => panic!("{e}"),
        }
    }

    #[test]
    fn regression_huge_axis_rotates_about_its_direction_not_about_z() {
        // axis 1e200 1e200 0 used to be normalised to [0, 0, 0] (the squared
        // norm overflowed), and FK then rotated about z.
        let arm = |axis: [f64; 3]| {
            Robot::new("a")
                .with_link("base")
                .with_link("l1")
                .with_link("tip")
                .with_joint(Joint::new("j1", JointKind::Revolute, "base", "l1").with_axis(axis))
                .with_joint(
                    Joint::new("t", JointKind::Fixed, "l1", "tip")
                        .with_origin(Frame::from_xyz_rpy([0.0, 0.0, 1.0], [0.0; 3])),
                )
                .chain(None, "tip", MimicMode::Constraint)
                .unwrap()
        };
        let huge = arm([1e200, 1e200, 0.0]);
        let unit = arm([1.0, 1.0, 0.0]);
        let e = nalgebra::Vector3::new(1.0, 1.0, 0.0) / 2.0_f64.sqrt();
        assert!((huge.joints()[0].axis - e).norm() < 1e-15);
        for q in [0.0, 0.7, -2.0] {
            let (a, b) = (huge.fk(&[q]).unwrap(), unit.fk(&[q]).unwrap());
            assert!((a.translation - b.translation).norm() < 1e-15, "q = {q}");
        }
        // A rotation about (1,1,0)/√2 moves the tip off the z axis; one about
        // z would not.
        assert!(huge.fk(&[1.0]).unwrap().translation.x.abs() > 0.5);
        // Tiny but non-zero is still a zero axis (below 1e-12).
        let r = tree().with_link("x").with_joint(
            Joint::new("tiny", JointKind::Revolute, "l2", "x").with_axis([1e-13, 0.0, 0.0]),
        );
        assert_eq!(r.validate().unwrap_err(), Error::ZeroAxis("tiny".into()));
    }

    #[test]
    fn regression_origin_of_1e308_is_rejected_naming_the_joint() {
        let add = |j: Joint| tree().with_link("x").with_joint(j);
        let base = || Joint::new("far", JointKind::Prismatic, "l2", "x");
        for (joint, field) in [
            (
                base().with_origin(Frame::from_xyz_rpy([1e308, 0.0, 0.0], [0.0; 3])),
                "origin x",
            ),
            (
                base().with_origin(Frame::from_xyz_rpy([0.0, 0.0, -2e6], [0.0; 3])),
                "origin z",
            ),
            (
                base().with_limits(Limits::position(-1e300, 1.0)),
                "lower limit",
            ),
            (
                base().with_limits(Limits::position(0.0, 1e7)),
                "upper limit",
            ),
            (base().with_mimic("j1", 1e300, 0.0), "mimic multiplier"),
            (base().with_mimic("j1", 1.0, -1e9), "mimic offset"),
        ] {
            let err = chain_err(&add(joint), None, "l2", &["far"]);
            assert!(
                matches!(&err, Error::OutOfRange { field: f, .. } if *f == field),
                "{err}"
            );
            assert!(err.to_string().contains(field), "{err}");
        }
        // A 10 m crane boom and a 1 mm finger are fine, as are unlimited joints.
        for xyz in [
            [10.0, 0.0, 0.0],
            [0.0, 1e-3, 0.0],
            [0.0, 0.0, MAX_MAGNITUDE],
        ] {
            add(base().with_origin(Frame::from_xyz_rpy(xyz, [0.0; 3])))
                .validate()
                .unwrap();
        }
        add(base().with_limits(Limits::UNLIMITED))
            .validate()
            .unwrap();
    }

    #[test]
    fn duplicate_link_and_joint() {
        let r = tree().with_link("l1");
        assert_eq!(
            chain_err(&r, None, "l2", &["l1"]),
            Error::DuplicateLink("l1".into())
        );
        let r = tree()
            .with_link("x")
            .with_joint(Joint::new("j2", JointKind::Fixed, "l2", "x"));
        assert_eq!(
            chain_err(&r, None, "l2", &["j2"]),
            Error::DuplicateJoint("j2".into())
        );
    }

    #[test]
    fn unknown_parent_or_child_link() {
        let r = tree().with_joint(Joint::new("bad", JointKind::Fixed, "ghost", "l2"));
        let err = chain_err(&r, None, "l2", &["bad", "ghost"]);
        assert!(err.to_string().contains("parent"), "{err}");
        let r = tree().with_joint(Joint::new("bad", JointKind::Fixed, "l2", "ghost"));
        let err = chain_err(&r, None, "l2", &["bad", "ghost"]);
        assert!(err.to_string().contains("child"), "{err}");
    }

    #[test]
    fn two_parents() {
        let r = tree().with_joint(Joint::new("again", JointKind::Fixed, "r1", "l2"));
        let err = chain_err(&r, None, "l2", &["l2", "j2", "again"]);
        assert!(matches!(err, Error::TwoParents { .. }));
    }

    #[test]
    fn link_cycle() {
        // a -> b -> a, detached from the rooted tree.
        let r = tree()
            .with_link("a")
            .with_link("b")
            .with_joint(Joint::new("ab", JointKind::Fixed, "a", "b"))
            .with_joint(Joint::new("ba", JointKind::Fixed, "b", "a"));
        let err = r.validate().unwrap_err();
        assert!(
            err == Error::LinkCycle("a".into()) || err == Error::LinkCycle("b".into()),
            "{err}"
        );
        chain_err(&r, None, "l2", &["a"]);
    }

    #[test]
    fn no_root_and_several_roots() {
        let err = Robot::new("empty").root().unwrap_err();
        assert_eq!(err, Error::NoRoot);
        assert!(err.to_string().contains("no root"), "{err}");
        chain_err(&Robot::new("empty"), None, "x", &[]);
        let r = tree().with_link("loose");
        let err = chain_err(&r, None, "l2", &["base", "loose"]);
        assert!(matches!(err, Error::SeveralRoots(..)));
        // With an explicit base the loose link does not matter.
        assert_eq!(
            r.chain(Some("base"), "l2", MimicMode::Constraint)
                .unwrap()
                .dof(),
            2
        );
    }

    #[test]
    fn unknown_base_or_tip_and_tip_not_below_base() {
        let r = tree();
        let err = chain_err(&r, Some("nowhere"), "l2", &["nowhere"]);
        assert!(err.to_string().contains("base"), "{err}");
        let err = chain_err(&r, None, "nowhere", &["nowhere"]);
        assert!(err.to_string().contains("tip"), "{err}");
        let err = chain_err(&r, Some("l1"), "r1", &["l1", "r1"]);
        assert!(matches!(err, Error::TipNotBelowBase { .. }));
        // Upwards is not below either.
        chain_err(&r, Some("l2"), "base", &["l2", "base"]);
    }

    #[test]
    fn unsupported_joint_is_an_error_on_the_chain_only() {
        let r = tree().with_link("float").with_joint(Joint::new(
            "free",
            JointKind::Unsupported("floating".into()),
            "l2",
            "float",
        ));
        let err = chain_err(&r, None, "float", &["free"]);
        assert!(err.to_string().contains("floating"), "{err}");
        // Off the chain it is fine.
        assert_eq!(r.chain(None, "r1", MimicMode::Constraint).unwrap().dof(), 1);
        assert_eq!(r.chain(None, "l2", MimicMode::Constraint).unwrap().dof(), 2);
    }

    #[test]
    fn zero_axis_only_matters_for_movable_joints() {
        let r = tree()
            .with_link("x")
            .with_joint(Joint::new("zero", JointKind::Revolute, "l2", "x").with_axis([0.0; 3]));
        assert_eq!(
            chain_err(&r, None, "x", &["zero"]),
            Error::ZeroAxis("zero".into())
        );
        let r = tree()
            .with_link("x")
            .with_joint(Joint::new("weld", JointKind::Fixed, "l2", "x").with_axis([0.0; 3]));
        r.validate().unwrap();
    }

    #[test]
    fn non_finite_origin_axis_and_limits() {
        let add = |j: Joint| tree().with_link("x").with_joint(j);
        let base = || Joint::new("bad", JointKind::Revolute, "l2", "x");
        for (joint, field) in [
            (
                base().with_origin(Frame::from_xyz_rpy([f64::NAN, 0.0, 0.0], [0.0; 3])),
                "origin",
            ),
            (
                base().with_origin(Frame::from_xyz_rpy([0.0; 3], [0.0, f64::INFINITY, 0.0])),
                "origin",
            ),
            (base().with_axis([0.0, f64::NAN, 1.0]), "axis"),
            (base().with_limits(Limits::position(f64::NAN, 1.0)), "limit"),
            (
                base().with_limits(Limits::position(-1.0, f64::NAN)),
                "limit",
            ),
            (
                base().with_limits(Limits {
                    velocity: f64::NAN,
                    ..Limits::position(-1.0, 1.0)
                }),
                "limit",
            ),
            (
                base().with_limits(Limits::position(f64::INFINITY, f64::INFINITY)),
                "limit",
            ),
        ] {
            let err = chain_err(&add(joint), None, "l2", &["bad"]);
            assert_eq!(
                err,
                Error::NonFiniteJoint {
                    joint: "bad".into(),
                    field
                },
                "{err}"
            );
            assert!(err.to_string().contains(field), "{err}");
        }
        // Infinite bounds on the right side mean "unlimited" and are fine.
        add(base().with_limits(Limits::UNLIMITED))
            .validate()
            .unwrap();
    }

    #[test]
    fn lower_above_upper() {
        let r = tree().with_link("x").with_joint(
            Joint::new("inv", JointKind::Revolute, "l2", "x")
                .with_limits(Limits::position(1.0, -1.0)),
        );
        let err = chain_err(&r, None, "x", &["inv"]);
        assert!(
            matches!(
                err,
                Error::InvertedLimits {
                    lower: 1.0,
                    upper: -1.0,
                    ..
                }
            ),
            "{err}"
        );
        // lower == upper is allowed (a locked joint).
        let r = tree().with_link("x").with_joint(
            Joint::new("eq", JointKind::Revolute, "l2", "x")
                .with_limits(Limits::position(0.5, 0.5)),
        );
        r.validate().unwrap();
    }

    #[test]
    fn mimic_errors() {
        let r = tree().with_link("x").with_joint(
            Joint::new("m", JointKind::Revolute, "l2", "x").with_mimic("ghost", 1.0, 0.0),
        );
        let err = chain_err(&r, None, "x", &["m", "ghost"]);
        assert!(matches!(err, Error::UnknownMimicSource { .. }));

        let r = tree()
            .with_link("x")
            .with_link("y")
            .with_joint(Joint::new("m1", JointKind::Revolute, "l2", "x").with_mimic("m2", 1.0, 0.0))
            .with_joint(Joint::new("m2", JointKind::Revolute, "x", "y").with_mimic("m1", 1.0, 0.0));
        let err = chain_err(&r, None, "y", &["m1"]);
        assert_eq!(err, Error::MimicCycle("m1".into()));
        assert!(err.to_string().contains("cycle"), "{err}");
        // A joint mimicking itself is a cycle too.
        let r = tree().with_link("x").with_joint(
            Joint::new("me", JointKind::Revolute, "l2", "x").with_mimic("me", 1.0, 0.0),
        );
        assert_eq!(
            chain_err(&r, None, "x", &["me"]),
            Error::MimicCycle("me".into())
        );

        for (m, o) in [(f64::NAN, 0.0), (1.0, f64::INFINITY)] {
            let r = tree().with_link("x").with_joint(
                Joint::new("nf", JointKind::Revolute, "l2", "x").with_mimic("j1", m, o),
            );
            assert_eq!(
                chain_err(&r, None, "x", &["nf"]),
                Error::NonFiniteMimic("nf".into())
            );
        }
    }
}
