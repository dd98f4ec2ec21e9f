//! The movable joints on the paths from a base link to one or more tip links
//! of a robot tree: a serial chain (one tip) or a tree (several, sharing
//! their trunk). Runs of fixed joints are merged away and every link on a
//! path stays addressable by name.

use nalgebra::{Matrix3, Matrix6xX, Vector3};

use crate::error::{ModelError as Error, Result, SolveError};
use crate::frame::Frame;
use crate::joint::{JointKind, Limits, Mimic};
use crate::robot::{Robot, TreeIndex};
use crate::warning::Warning;

/// How URDF `<mimic>` joints on the chain are treated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum MimicMode {
    /// Every mimic joint stays a variable of q; the model turns each mimic
    /// into a `Linear` equality constraint.
    #[default]
    Constraint,
    /// Mimic joints are removed from q: their value is computed from their
    /// source and their Jacobian column is folded into the source's column,
    /// multiplier applied (as Pinocchio does).
    Eliminate,
}

/// A movable joint of a chain.
#[derive(Debug, Clone)]
pub struct ChainJoint {
    /// Joint name.
    pub name: String,
    /// Revolute, continuous or prismatic.
    pub kind: JointKind,
    /// Unit axis in the joint frame.
    pub axis: Vector3<f64>,
    /// Pose of the joint frame in the previous movable joint's frame (fixed
    /// joints in between merged in).
    pub origin: Frame,
    /// Limits of the joint itself.
    pub limits: Limits,
    /// Mimic relation from the URDF, if any.
    pub mimic: Option<Mimic>,
    /// The nearest movable joint above this one (`None`: the base).
    pub parent: Option<usize>,
    /// The variable of q that drives this joint.
    pub variable: usize,
    /// `joint value = multiplier · q[variable] + offset`.
    pub multiplier: f64,
    /// See `multiplier`.
    pub offset: f64,
    // The joint's frame is stored axis-aligned (its z axis is the joint
    // axis), and each aligned frame is turned about its own z axis so that
    // the next joint's frame is reached by a translation, a rotation about x
    // and a rotation about z only (modified Denavit-Hartenberg, derived from
    // the URDF at construction):
    //   frame_i = frame_{i-1} · Trans(translation) · Rx(tilt) · Rz(v + delta)
    // for a revolute joint (Trans_z(v) · Rz(delta) for a prismatic one).
    // Each rotation is a mix of two columns of the running 3×3.
    translation: Vector3<f64>,
    has_translation: bool,
    /// (cos, sin) of the tilt about x; `tilted` is false for a zero tilt.
    tilt: (f64, f64),
    tilted: bool,
    /// Angle added to the joint value for the rotation about z (rad).
    delta: f64,
    angular: bool,
    /// The running frame must be reloaded from the parent's (the previous
    /// joint is not the parent: a branch of a tree).
    reload: bool,
    /// (cos, sin) of a rotation about z applied before the translation, for
    /// a second branch whose parent's frame was turned for the first one.
    pre: Option<(f64, f64)>,
}

impl ChainJoint {
    /// True for revolute and continuous joints.
    #[inline]
    pub fn is_angular(&self) -> bool {
        self.angular
    }
}

/// A link on the chain: the frame of movable joint `after` (or the base when
/// `None`) composed with a fixed offset.
#[derive(Debug, Clone)]
pub struct ChainLink {
    /// Link name.
    pub name: String,
    /// Index of the last movable joint above this link, `None` for links
    /// fixed to the base.
    pub after: Option<usize>,
    /// Fixed offset from that joint's frame to the link frame.
    pub offset: Frame,
    /// The offset has a translation (else the link's origin is the joint's).
    offset_moves: bool,
}

/// Index of a link on a chain, obtained from [`Chain::link_id`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct LinkId(pub usize);

/// A kinematic chain from base to tip. Immutable after construction; share
/// it freely between threads.
#[derive(Debug, Clone)]
pub struct Chain {
    base: String,
    tip: String,
    /// Every tip the chain was cut to (the first is `tip`).
    tips: Vec<String>,
    /// The joint above the first tip (`None`: fixed to the base).
    tip_after: Option<usize>,
    /// Every joint's parent is the joint before it.
    serial: bool,
    joints: Vec<ChainJoint>,
    variables: Vec<usize>,
    variable_limits: Vec<Limits>,
    links: Vec<ChainLink>,
    tip_offset: Frame,
    /// Rotation of the frame the first joint's translation and tilt start
    /// from (a rotation about the base z axis, often the identity).
    start: Matrix3<f64>,
    mimic_mode: MimicMode,
    warnings: Vec<Warning>,
    /// Identifies the chain (and its clones) for constraint sets and
    /// kinematic states built on it.
    id: u64,
    /// Variable index by joint name ([`Chain::variable_index`] in O(1): a
    /// scan made name loops over long chains quadratic).
    variable_by_name: std::collections::HashMap<String, usize>,
}

/// Source of [`Chain::id`].
static NEXT_CHAIN_ID: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(1);

/// The kinematic state of a chain at one q: every joint frame, the world axes
/// and the tip frame. Built once with [`Chain::state`], filled in place by
/// [`Chain::update`]; no allocation after construction.
#[derive(Debug, Clone)]
pub struct KinematicState {
    q: Vec<f64>,
    joint_values: Vec<f64>,
    /// frames[0] = base, frames[i + 1] = stored (axis-aligned) frame of
    /// movable joint i after its motion, see `ChainJoint::tilt`.
    frames: Vec<Frame>,
    /// World (base) axis of each movable joint.
    axes: Vec<Vector3<f64>>,
    tip: Frame,
}

impl KinematicState {
    /// The variables q this state was computed at.
    pub fn q(&self) -> &[f64] {
        &self.q
    }
    /// The value of every movable joint (equals q unless mimics are eliminated).
    pub fn joint_values(&self) -> &[f64] {
        &self.joint_values
    }
    /// The tip frame in base coordinates.
    pub fn tip(&self) -> &Frame {
        &self.tip
    }
    /// A frame of movable joint `i` (after its motion) in base coordinates:
    /// its origin is the joint origin and its z axis the joint axis (the
    /// URDF joint frame rotated so that z is the axis, with x and y chosen
    /// by jointly to make the next joint cheap; use [`Chain::link_frame`] for
    /// the frame of the joint's child link).
    pub fn joint_frame(&self, i: usize) -> &Frame {
        &self.frames[i + 1]
    }
    /// The base-frame axis of every movable joint, base to tip.
    pub fn axes(&self) -> &[Vector3<f64>] {
        &self.axes
    }
    /// The frame of every movable joint (see [`KinematicState::joint_frame`]).
    pub fn joint_frames(&self) -> &[Frame] {
        &self.frames[1..]
    }
    /// The axis of movable joint `i` in base coordinates.
    pub fn joint_axis(&self, i: usize) -> &Vector3<f64> {
        &self.axes[i]
    }
}

impl Chain {
    pub(crate) fn from_paths(
        robot: &Robot,
        idx: &TreeIndex<'_>,
        base: &str,
        tips: &[&str],
        paths: &[Vec<usize>],
        mimic_mode: MimicMode,
    ) -> Result<Chain> {
        // Pass 1: the movable joints (origin in the parent movable joint's
        // URDF frame, fixed runs merged in) and, for every link, the last
        // movable joint above it and its offset from that joint's URDF
        // frame. Paths share their common prefix (the trunk); a link seen
        // on an earlier path keeps its state.
        let mut joints: Vec<ChainJoint> = Vec::new();
        let mut link_offsets: Vec<(String, Option<usize>, Frame)> =
            vec![(base.to_string(), None, Frame::identity())];
        let mut seen: std::collections::HashMap<&str, usize> = std::collections::HashMap::new();
        seen.insert(base, 0);
        for path in paths {
            let (mut after, mut pending): (Option<usize>, Frame) = (None, Frame::identity());
            for &ji in path {
                let j = &robot.joints[ji];
                if let Some(&li) = seen.get(j.child.as_str()) {
                    (after, pending) = (link_offsets[li].1, link_offsets[li].2);
                    continue;
                }
                if j.kind.is_movable() {
                    let origin = pending.compose(&j.origin);
                    let limits = if j.kind == JointKind::Continuous {
                        Limits {
                            velocity: j.limits.velocity,
                            ..Limits::UNLIMITED
                        }
                    } else {
                        j.limits
                    };
                    let axis = crate::frame::normalize_scaled(&[j.axis.x, j.axis.y, j.axis.z])
                        .ok_or_else(|| Error::ZeroAxis(j.name.clone()))?;
                    joints.push(ChainJoint {
                        name: j.name.clone(),
                        kind: j.kind.clone(),
                        axis: Vector3::new(axis[0], axis[1], axis[2]),
                        origin,
                        limits,
                        mimic: j.mimic.clone(),
                        parent: after,
                        variable: joints.len(),
                        multiplier: 1.0,
                        offset: 0.0,
                        translation: Vector3::zeros(),
                        has_translation: false,
                        tilt: (1.0, 0.0),
                        tilted: false,
                        delta: 0.0,
                        angular: j.kind.is_angular(),
                        reload: false,
                        pre: None,
                    });
                    after = Some(joints.len() - 1);
                    pending = Frame::identity();
                } else {
                    pending = pending.compose(&j.origin);
                }
                seen.insert(j.child.as_str(), link_offsets.len());
                link_offsets.push((j.child.clone(), after, pending));
            }
        }
        let serial = joints
            .iter()
            .enumerate()
            .all(|(i, j)| j.parent == i.checked_sub(1));
        for (i, j) in joints.iter_mut().enumerate() {
            j.reload = j.parent != i.checked_sub(1);
        }
        // Pass 2: the aligned frames. `aligns[i]` rotates joint i's URDF
        // frame to its stored frame (z = axis); see `ChainJoint::tilt`.
        let (start, aligns) = align_frames(&mut joints);
        let align_of = |after: Option<usize>| after.map_or(Matrix3::identity(), |i| aligns[i]);
        let links: Vec<ChainLink> = link_offsets
            .into_iter()
            .map(|(name, after, offset)| ChainLink {
                name,
                after,
                offset_moves: offset.translation != Vector3::zeros(),
                offset: Frame::new(align_of(after).transpose(), Vector3::zeros()).compose(&offset),
            })
            .collect();
        let tip = tips.first().map_or_else(String::new, |t| t.to_string());
        let tip_link = links.iter().find(|l| l.name == tip);
        let tip_offset = tip_link.map_or(Frame::identity(), |l| l.offset);
        let tip_after = tip_link.and_then(|l| l.after);
        let mut warnings = Vec::new();
        // Variables: identity in constraint mode; mimic joints folded into
        // their (root) source in eliminate mode.
        let mut variables = Vec::new();
        let names: Vec<String> = joints.iter().map(|cj| cj.name.clone()).collect();
        // A map, not a scan: a scan per joint made long chains quadratic.
        let positions: std::collections::HashMap<&str, usize> = names
            .iter()
            .enumerate()
            .map(|(i, n)| (n.as_str(), i))
            .collect();
        let position = |name: &str| positions.get(name).copied();
        let mut mapping = Vec::with_capacity(joints.len());
        for cj in &joints {
            let mut mult = 1.0;
            let mut off = 0.0;
            let mut source = cj.name.as_str();
            if mimic_mode == MimicMode::Eliminate {
                // Resolve transitively: value = mult · root + off.
                let mut cur = robot.joints[idx.joint_index[cj.name.as_str()]]
                    .mimic
                    .as_ref();
                while let Some(m) = cur {
                    // value = mult·src + off with src = m·src' + o
                    // => value = (mult·m)·src' + (mult·o + off).
                    off += mult * m.offset;
                    mult *= m.multiplier;
                    source = m.joint.as_str();
                    cur = robot.joints[idx.joint_index[source]].mimic.as_ref();
                }
                if source != cj.name && position(source).is_none() {
                    warnings.push(Warning::MimicSourceOffChain {
                        joint: cj.name.clone(),
                        source: source.to_string(),
                        consequence: "kept as an independent joint",
                    });
                    source = cj.name.as_str();
                    mult = 1.0;
                    off = 0.0;
                }
            }
            mapping.push((source.to_string(), mult, off));
        }
        for (i, (source, _, _)) in mapping.iter().enumerate() {
            if *source == joints[i].name {
                variables.push(i);
            }
        }
        let mut variable_of = vec![0; joints.len()];
        for (v, &ji) in variables.iter().enumerate() {
            variable_of[ji] = v;
        }
        for (i, (source, mult, off)) in mapping.into_iter().enumerate() {
            let src_joint = position(&source).unwrap_or(i);
            let var = variable_of[src_joint];
            joints[i].variable = var;
            joints[i].multiplier = mult;
            joints[i].offset = off;
        }
        let variable_limits = variables.iter().map(|&ji| joints[ji].limits).collect();
        let variable_by_name = variables
            .iter()
            .enumerate()
            .map(|(v, &ji)| (joints[ji].name.clone(), v))
            .collect();
        for cj in &joints {
            if let Some(m) = &cj.mimic
                && mimic_mode == MimicMode::Constraint
                && position(&m.joint).is_none()
            {
                warnings.push(Warning::MimicSourceOffChain {
                    joint: cj.name.clone(),
                    source: m.joint.clone(),
                    consequence: "left uncoupled",
                });
            }
        }
        Ok(Chain {
            base: base.to_string(),
            tip,
            tips: tips.iter().map(|t| t.to_string()).collect(),
            tip_after,
            serial,
            joints,
            variables,
            variable_limits,
            links,
            tip_offset,
            start,
            mimic_mode,
            warnings,
            id: NEXT_CHAIN_ID.fetch_add(1, std::sync::atomic::Ordering::Relaxed),
            variable_by_name,
        })
    }

    /// An identifier shared by this chain and its clones only (constraint
    /// sets and models check they were built on the same chain).
    pub fn id(&self) -> u64 {
        self.id
    }

    /// Base link name.
    pub fn base(&self) -> &str {
        &self.base
    }
    /// Tip link name.
    pub fn tip(&self) -> &str {
        &self.tip
    }
    /// Number of variables (the length of q).
    pub fn dof(&self) -> usize {
        self.variables.len()
    }
    /// Movable joints on the path, base to tip (including eliminated mimics).
    pub fn joints(&self) -> &[ChainJoint] {
        &self.joints
    }
    /// The joint driving variable `v`.
    ///
    /// # Panics
    /// If `v >= self.dof()`; [`Chain::get_variable_joint`] is the checked
    /// form.
    pub fn variable_joint(&self, v: usize) -> &ChainJoint {
        &self.joints[self.variables[v]]
    }

    /// The joint driving variable `v`, `None` when `v >= self.dof()`.
    pub fn get_variable_joint(&self, v: usize) -> Option<&ChainJoint> {
        self.variables.get(v).map(|&j| &self.joints[j])
    }
    /// Names of the variables of q, base to tip.
    pub fn variable_names(&self) -> impl Iterator<Item = &str> {
        self.variables.iter().map(|&i| self.joints[i].name.as_str())
    }
    /// Index of the variable named `name`.
    pub fn variable_index(&self, name: &str) -> Option<usize> {
        self.variable_by_name.get(name).copied()
    }
    /// Limits of each variable.
    pub fn limits(&self) -> &[Limits] {
        &self.variable_limits
    }
    /// Every link on the path, base first.
    pub fn links(&self) -> &[ChainLink] {
        &self.links
    }
    /// Looks up a link on the path by name.
    pub fn link_id(&self, name: &str) -> Option<LinkId> {
        self.links.iter().position(|l| l.name == name).map(LinkId)
    }
    /// Fixed transform from the last movable joint's frame to the tip.
    pub fn tip_offset(&self) -> &Frame {
        &self.tip_offset
    }
    /// The mimic mode the chain was built with.
    pub fn mimic_mode(&self) -> MimicMode {
        self.mimic_mode
    }
    /// Warnings found while building the chain.
    pub fn warnings(&self) -> &[Warning] {
        &self.warnings
    }

    /// A state sized for this chain, at q = 0.
    pub fn state(&self) -> KinematicState {
        let n = self.joints.len();
        let mut s = KinematicState {
            q: vec![0.0; self.dof()],
            joint_values: vec![0.0; n],
            frames: vec![Frame::identity(); n + 1],
            axes: vec![Vector3::zeros(); n],
            tip: Frame::identity(),
        };
        self.update_unchecked(&mut s);
        s
    }

    /// Forward kinematics of every frame at `q`, in place.
    ///
    /// # Errors
    /// A q of the wrong length or with a non-finite value.
    pub fn update(&self, state: &mut KinematicState, q: &[f64]) -> Result<(), SolveError> {
        if q.len() != self.dof() {
            return crate::error::check_input("q", q, self.dof());
        }
        if state.frames.len() != self.joints.len() + 1 || state.q.len() != q.len() {
            *state = self.state();
        }
        // copy and check finiteness in one pass
        for (index, (d, v)) in state.q.iter_mut().zip(q).enumerate() {
            if !v.is_finite() {
                return Err(SolveError::NonFiniteInput { what: "q", index });
            }
            *d = *v;
        }
        self.update_unchecked(state);
        Ok(())
    }

    fn update_unchecked(&self, s: &mut KinematicState) {
        if !self.serial {
            self.update_tree(s);
            return;
        }
        // The running frame stays in registers; each joint's frame is
        // written once (no read-back, no bounds checks in the loop).
        let mut c0 = self.start.column(0).into_owned();
        let mut c1 = self.start.column(1).into_owned();
        let mut c2 = self.start.column(2).into_owned();
        let mut pos = s.frames[0].translation;
        let q = &s.q;
        let rows = self
            .joints
            .iter()
            .zip(s.joint_values.iter_mut())
            .zip(s.frames[1..].iter_mut().zip(s.axes.iter_mut()));
        for ((j, value), (frame, axis)) in rows {
            let v = j.multiplier * q[j.variable] + j.offset;
            *value = v;
            if j.has_translation {
                let t = &j.translation;
                pos += c0 * t.x + c1 * t.y + c2 * t.z;
            }
            if j.tilted {
                // · Rx(tilt)
                let (cs, sn) = j.tilt;
                (c1, c2) = (c1 * cs + c2 * sn, c2 * cs - c1 * sn);
            }
            let angle = if j.angular {
                v + j.delta
            } else {
                pos += c2 * v;
                j.delta
            };
            if j.angular || j.delta != 0.0 {
                // · Rz(angle)
                let (sn, cs) = crate::fastmath::sin_cos(angle);
                (c0, c1) = (c0 * cs + c1 * sn, c1 * cs - c0 * sn);
            }
            *axis = c2;
            *frame = Frame {
                rotation: Matrix3::from_columns(&[c0, c1, c2]),
                translation: pos,
            };
        }
        s.tip = if self.tip_after == self.joints.len().checked_sub(1) {
            Frame::new(Matrix3::from_columns(&[c0, c1, c2]), pos).compose(&self.tip_offset)
        } else {
            // the first tip hangs from an earlier joint (another tip, on
            // the same path or fixed to it, is further out)
            match self.tip_after {
                Some(k) => s.frames[k + 1].compose(&self.tip_offset),
                None => Frame::new(Matrix3::identity(), s.frames[0].translation)
                    .compose(&self.tip_offset),
            }
        };
    }

    /// FK of a tree: as the serial loop, but a joint whose parent is not
    /// the joint before it starts from its parent's frame (read back), and
    /// a second branch may turn about z first (`pre`).
    fn update_tree(&self, s: &mut KinematicState) {
        let base = s.frames[0].translation;
        let (mut c0, mut c1, mut c2, mut pos) = (
            self.start.column(0).into_owned(),
            self.start.column(1).into_owned(),
            self.start.column(2).into_owned(),
            base,
        );
        for (i, j) in self.joints.iter().enumerate() {
            if j.reload {
                let r = match j.parent {
                    Some(k) => &s.frames[k + 1],
                    None => &s.frames[0],
                };
                let rot = match j.parent {
                    Some(_) => r.rotation,
                    None => self.start,
                };
                c0 = rot.column(0).into_owned();
                c1 = rot.column(1).into_owned();
                c2 = rot.column(2).into_owned();
                pos = r.translation;
            }
            if let Some((cs, sn)) = j.pre {
                (c0, c1) = (c0 * cs + c1 * sn, c1 * cs - c0 * sn);
            }
            let v = j.multiplier * s.q[j.variable] + j.offset;
            s.joint_values[i] = v;
            if j.has_translation {
                let t = &j.translation;
                pos += c0 * t.x + c1 * t.y + c2 * t.z;
            }
            if j.tilted {
                let (cs, sn) = j.tilt;
                (c1, c2) = (c1 * cs + c2 * sn, c2 * cs - c1 * sn);
            }
            let angle = if j.angular {
                v + j.delta
            } else {
                pos += c2 * v;
                j.delta
            };
            if j.angular || j.delta != 0.0 {
                let (sn, cs) = crate::fastmath::sin_cos(angle);
                (c0, c1) = (c0 * cs + c1 * sn, c1 * cs - c0 * sn);
            }
            s.axes[i] = c2;
            s.frames[i + 1] = Frame {
                rotation: Matrix3::from_columns(&[c0, c1, c2]),
                translation: pos,
            };
        }
        s.tip = match self.tip_after {
            Some(k) => s.frames[k + 1].compose(&self.tip_offset),
            None => Frame::new(Matrix3::identity(), base).compose(&self.tip_offset),
        };
    }

    /// The frame of a link on the chain, in base coordinates, `None` when
    /// the link id or the state belongs to another chain.
    pub fn try_link_frame(&self, state: &KinematicState, link: LinkId) -> Option<Frame> {
        let l = self.links.get(link.0)?;
        if state.frames.len() != self.joints.len() + 1 {
            return None;
        }
        let f = match l.after {
            Some(i) => &state.frames[i + 1],
            None => &state.frames[0],
        };
        Some(f.compose(&l.offset))
    }

    /// The frame of a link on the chain, in base coordinates.
    ///
    /// # Panics
    /// If the link id or the state belongs to a longer chain;
    /// [`Chain::try_link_frame`] is the checked form.
    pub fn link_frame(&self, state: &KinematicState, link: LinkId) -> Frame {
        let l = &self.links[link.0];
        let f = match l.after {
            Some(i) => &state.frames[i + 1],
            None => &state.frames[0],
        };
        f.compose(&l.offset)
    }

    /// The origin of a link on the chain, in base coordinates (cheaper than
    /// [`Chain::link_frame`]).
    #[inline]
    pub fn link_origin(&self, state: &KinematicState, link: LinkId) -> Vector3<f64> {
        let l = &self.links[link.0];
        let f = match l.after {
            Some(i) => &state.frames[i + 1],
            None => &state.frames[0],
        };
        if l.offset_moves {
            f.transform_point(&l.offset.translation)
        } else {
            f.translation
        }
    }

    /// For a serial chain: the number of movable joints that move a link
    /// (joints `0..n` are those at or above it). On a tree the joints that
    /// move a link are not a prefix: use [`Chain::ancestors`].
    #[inline]
    pub fn joints_above(&self, link: LinkId) -> usize {
        self.links[link.0].after.map_or(0, |i| i + 1)
    }

    /// The movable joints that move `link`, nearest first (each joint's
    /// index in [`Chain::joints`]).
    pub fn ancestors(&self, link: LinkId) -> impl Iterator<Item = usize> + '_ {
        let mut cur = self.links.get(link.0).and_then(|l| l.after);
        std::iter::from_fn(move || {
            let i = cur?;
            cur = self.joints[i].parent;
            Some(i)
        })
    }

    /// The movable joint a link hangs from (`None`: fixed to the base).
    pub fn link_after(&self, link: LinkId) -> Option<usize> {
        self.links.get(link.0).and_then(|l| l.after)
    }

    /// True when every joint's parent is the joint before it (one tip, or
    /// tips on one path).
    pub fn is_serial(&self) -> bool {
        self.serial
    }

    /// Every tip the chain was cut to (the first is [`Chain::tip`]).
    pub fn tips(&self) -> &[String] {
        &self.tips
    }

    /// Whether variable `i` is movable joint `i` with multiplier 1 and offset
    /// 0 for every joint (no eliminated mimic joints).
    #[inline]
    pub fn has_identity_map(&self) -> bool {
        self.variables.len() == self.joints.len()
    }

    /// Geometric Jacobian (6 × dof, rows vx vy vz wx wy wz, base axes) of the
    /// tip origin, written into `out` (a 6 × dof matrix; its other sizes
    /// are resized, which allocates).
    pub fn tip_jacobian_into(&self, state: &KinematicState, out: &mut Matrix6xX<f64>) {
        let p = state.tip.translation;
        self.fit(out);
        self.point_jacobian_into(state, self.tip_after, &p, out.as_mut_slice());
    }

    fn fit(&self, out: &mut Matrix6xX<f64>) {
        if out.ncols() != self.dof() {
            *out = Matrix6xX::zeros(self.dof());
        }
    }

    /// Geometric Jacobian of a point fixed in `link` (`point` in link
    /// coordinates), written into `out` (a 6 × dof matrix).
    ///
    /// # Panics
    /// If the link id belongs to another chain.
    pub fn link_jacobian_into(
        &self,
        state: &KinematicState,
        link: LinkId,
        point: &Vector3<f64>,
        out: &mut Matrix6xX<f64>,
    ) {
        let w = self.link_frame(state, link).transform_point(point);
        self.fit(out);
        self.point_jacobian_into(state, self.links[link.0].after, &w, out.as_mut_slice());
    }

    /// Jacobian of the world point `w` moved by joint `after` and the
    /// joints above it.
    fn point_jacobian_into(
        &self,
        state: &KinematicState,
        after: Option<usize>,
        w: &Vector3<f64>,
        out: &mut [f64],
    ) {
        if !self.serial {
            out.fill(0.0);
            let mut cur = after;
            while let Some(i) = cur {
                let j = &self.joints[i];
                let z = &state.axes[i];
                let col = &mut out[6 * j.variable..6 * j.variable + 6];
                let m = j.multiplier;
                if j.angular {
                    let l = z.cross(&(w - state.frames[i + 1].translation));
                    for (c, v) in col.iter_mut().zip([l.x, l.y, l.z, z.x, z.y, z.z]) {
                        *c += m * v;
                    }
                } else {
                    for (c, v) in col.iter_mut().zip([z.x, z.y, z.z]) {
                        *c += m * v;
                    }
                }
                cur = j.parent;
            }
            return;
        }
        let upto = after.map_or(0, |i| i + 1);
        if self.has_identity_map() {
            // identity map (no eliminated mimics): write each column once
            let (moving, still) = out.split_at_mut((6 * upto).min(out.len()));
            still.fill(0.0);
            let rows = moving
                .chunks_exact_mut(6)
                .zip(&self.joints)
                .zip(state.axes.iter().zip(&state.frames[1..]));
            for ((col, j), (z, f)) in rows {
                if j.angular {
                    let l = z.cross(&(w - f.translation));
                    col.copy_from_slice(&[l.x, l.y, l.z, z.x, z.y, z.z]);
                } else {
                    col.copy_from_slice(&[z.x, z.y, z.z, 0.0, 0.0, 0.0]);
                }
            }
            return;
        }
        out.fill(0.0);
        for (i, j) in self.joints[..upto].iter().enumerate() {
            let z = &state.axes[i];
            let col = &mut out[6 * j.variable..6 * j.variable + 6];
            let m = j.multiplier;
            if j.angular {
                let r = w - state.frames[i + 1].translation;
                let l = z.cross(&r);
                col[0] += m * l.x;
                col[1] += m * l.y;
                col[2] += m * l.z;
                col[3] += m * z.x;
                col[4] += m * z.y;
                col[5] += m * z.z;
            } else {
                col[0] += m * z.x;
                col[1] += m * z.y;
                col[2] += m * z.z;
            }
        }
    }

    /// The manipulability of `link`, m = log √det(J Jᵀ) with J the position
    /// rows of its Jacobian `jac` (as [`Chain::link_jacobian_into`] wrote it
    /// at `state`), returned, and its exact gradient dm/dq written into
    /// `grad` (length dof). A singular J gives m = −∞ and a zero gradient.
    ///
    /// dm/dq_k = Σ_j (G⁻¹J)_·j · ∂J_·j/∂q_k with G = JJᵀ and, for the
    /// columns of a geometric Jacobian, ∂J_j/∂q_k = z_k × J_j when joint k
    /// is revolute and moves joint j (or is j), z_j × J_k when joint j is
    /// revolute and moves joint k, and 0 otherwise. Needs the identity
    /// variable map (no eliminated mimics): `grad` is zero otherwise.
    pub fn manipulability_gradient(
        &self,
        state: &KinematicState,
        link: LinkId,
        jac: &Matrix6xX<f64>,
        grad: &mut [f64],
    ) -> f64 {
        grad.fill(0.0);
        let n = self.dof();
        if !self.has_identity_map() || jac.ncols() != n || grad.len() != n {
            return f64::NEG_INFINITY;
        }
        let jv = jac.fixed_rows::<3>(0);
        let g = jv * jv.transpose();
        let det = g.determinant();
        let Some(g_inv) = g.try_inverse().filter(|_| det > 0.0) else {
            return f64::NEG_INFINITY;
        };
        let m = g_inv * jv; // 3 × n
        // The joints that move the link, in a fixed-size walk (no allocation):
        // joint a "moves" joint b when a is b or an ancestor of b.
        let after = self.links.get(link.0).and_then(|l| l.after);
        let moves = |a: usize, b: usize| -> bool {
            let mut cur = Some(b);
            while let Some(i) = cur {
                if i == a {
                    return true;
                }
                if i < a {
                    return false;
                }
                cur = self.joints[i].parent;
            }
            false
        };
        let on_path = |i: usize| after.is_some_and(|a| moves(i, a));
        for (k, gk) in grad.iter_mut().enumerate() {
            if !on_path(k) {
                continue;
            }
            let zk = state.axes[k];
            let mut s = 0.0;
            for j in 0..n {
                if !on_path(j) {
                    continue;
                }
                let jj = jv.column(j).into_owned();
                let d = if moves(k, j) {
                    if self.joints[k].angular {
                        zk.cross(&jj)
                    } else {
                        Vector3::zeros()
                    }
                } else if moves(j, k) {
                    if self.joints[j].angular {
                        state.axes[j].cross(&jv.column(k).into_owned())
                    } else {
                        Vector3::zeros()
                    }
                } else {
                    Vector3::zeros()
                };
                s += m.column(j).dot(&d);
            }
            *gk = s;
        }
        0.5 * det.ln()
    }

    /// Convenience: the tip frame at q (allocates a state).
    ///
    /// # Errors
    /// A q of the wrong length or with a non-finite value.
    pub fn fk(&self, q: &[f64]) -> Result<Frame, SolveError> {
        let mut s = self.state();
        self.update(&mut s, q)?;
        Ok(s.tip)
    }

    /// Convenience: the tip Jacobian at q as a 6 × dof matrix (allocates).
    ///
    /// # Errors
    /// A q of the wrong length or with a non-finite value.
    pub fn jacobian(&self, q: &[f64]) -> Result<nalgebra::Matrix6xX<f64>, SolveError> {
        let mut s = self.state();
        self.update(&mut s, q)?;
        let mut j = nalgebra::Matrix6xX::zeros(self.dof());
        self.tip_jacobian_into(&s, &mut j);
        Ok(j)
    }

    /// Checks that a name is a variable of the chain, with a helpful error.
    pub fn require_variable(&self, name: &str) -> Result<usize> {
        if let Some(v) = self.variable_index(name) {
            return Ok(v);
        }
        let hint = if self.joints.iter().any(|j| j.name == name) {
            " (it is an eliminated mimic joint)".to_string()
        } else if self.links.iter().any(|l| l.name == name) {
            " (that is a link name)".to_string()
        } else {
            String::new()
        };
        Err(Error::NotOnChain {
            joint: name.to_string(),
            hint,
        })
    }

    /// Checks that a name is a link on the chain.
    pub fn require_link(&self, name: &str) -> Result<LinkId> {
        self.link_id(name)
            .ok_or_else(|| Error::LinkNotOnChain(name.to_string()))
    }
}

/// A rotation whose z column is the unit vector `a` (maps e_z to `a`).
/// Chooses the stored (axis-aligned) frame of every joint and fills the
/// joints' `translation`, `tilt` and `delta`: returns the start rotation and,
/// per joint, the rotation from its URDF frame to its stored frame.
///
/// Joint i's stored frame is reached from joint i−1's by its translation,
/// Rx(tilt_i) and Rz(v_i + delta_i). With M = A_{i−1}ᵀ·O_i (O_i the joint's
/// origin rotation, A_{i−1} the previous alignment) the axis in the previous
/// stored frame is w = M·axis = Rz(a)·Rx(b)·e_z: the Rz(a) is absorbed into
/// the previous joint (delta_{i−1} += a, or the start rotation for the first
/// joint), the tilt is b, and A_i = (Rz(a)ᵀ·M)ᵀ·Rx(b) maps e_z to the axis.
fn align_frames(joints: &mut [ChainJoint]) -> (Matrix3<f64>, Vec<Matrix3<f64>>) {
    // Below this, a rotation angle is taken as exactly zero (URDF rpy of
    // ±π/2 gives cos = 6e-17, not 0).
    const EPS: f64 = 1e-15;
    let mut start = Matrix3::identity();
    let mut aligns: Vec<Matrix3<f64>> = Vec::with_capacity(joints.len());
    // Whether the frame of joint k (None: the base) was already turned about
    // its z axis for a child: a second child (another branch) then turns
    // itself instead (`pre`).
    let mut turned = vec![false; joints.len()];
    let mut start_turned = false;
    for i in 0..joints.len() {
        let parent = joints[i].parent;
        let prev = parent.map_or(start, |k| aligns[k]);
        let mut m = prev.transpose() * joints[i].origin.rotation;
        let mut w = m * joints[i].axis;
        let s = w.x.hypot(w.y);
        if s > EPS {
            // Rz(a) with cos a = −w_y/s, sin a = w_x/s
            let (ca, sa) = (-w.y / s, w.x / s);
            let rz = Matrix3::new(ca, -sa, 0.0, sa, ca, 0.0, 0.0, 0.0, 1.0);
            if sa.abs() > EPS || ca < 0.0 {
                let free = match parent {
                    Some(k) => !turned[k],
                    None => !start_turned,
                };
                match (parent, free) {
                    (Some(k), true) => {
                        joints[k].delta += sa.atan2(ca);
                        aligns[k] *= rz;
                        turned[k] = true;
                    }
                    (None, true) => {
                        start = rz;
                        start_turned = true;
                    }
                    (_, false) => joints[i].pre = Some((ca, sa)),
                }
                m = rz.transpose() * m;
                w = rz.transpose() * w;
            } else if let Some(k) = parent {
                // This child needs no turn: later children must not turn
                // the parent either.
                turned[k] = true;
            } else {
                start_turned = true;
            }
        } else if let Some(k) = parent {
            turned[k] = true;
        } else {
            start_turned = true;
        }
        // The frame this joint's translation and tilt start from: the
        // parent's stored frame, turned by `pre` when present.
        let prev = {
            let p = parent.map_or(start, |k| aligns[k]);
            match joints[i].pre {
                Some((ca, sa)) => p * Matrix3::new(ca, -sa, 0.0, sa, ca, 0.0, 0.0, 0.0, 1.0),
                None => p,
            }
        };
        // w = (0, −sin b, cos b) with b ∈ [0, π]
        let (mut cb, mut sb) = (w.z, -w.y);
        if sb.abs() <= EPS {
            sb = 0.0;
            cb = cb.signum();
        }
        let r = cb.hypot(sb);
        (cb, sb) = (cb / r, sb / r);
        let rx = Matrix3::new(1.0, 0.0, 0.0, 0.0, cb, -sb, 0.0, sb, cb);
        aligns.push(m.transpose() * rx);
        let j = &mut joints[i];
        j.translation = prev.transpose() * j.origin.translation;
        j.has_translation = j.translation != Vector3::zeros();
        j.tilt = (cb, sb);
        j.tilted = sb != 0.0 || cb != 1.0;
    }
    (start, aligns)
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]

    use std::f64::consts::FRAC_PI_2;

    use super::*;
    use crate::joint::Joint;

    /// Planar arm: l1 = 1, l2 = 0.5, both axes z, tip on a fixed joint.
    fn planar() -> Chain {
        Robot::new("planar")
            .with_link("base")
            .with_link("upper")
            .with_link("fore")
            .with_link("tip")
            .with_joint(Joint::new("shoulder", JointKind::Revolute, "base", "upper"))
            .with_joint(
                Joint::new("elbow", JointKind::Revolute, "upper", "fore")
                    .with_origin(Frame::from_xyz_rpy([1.0, 0.0, 0.0], [0.0; 3])),
            )
            .with_joint(
                Joint::new("tip_fixed", JointKind::Fixed, "fore", "tip")
                    .with_origin(Frame::from_xyz_rpy([0.5, 0.0, 0.0], [0.0; 3])),
            )
            .chain(None, "tip", MimicMode::Constraint)
            .unwrap()
    }

    fn assert_close(a: &[f64], b: &[f64], tol: f64) {
        assert_eq!(a.len(), b.len());
        for (i, (x, y)) in a.iter().zip(b).enumerate() {
            assert!((x - y).abs() <= tol, "index {i}: {x} vs {y}\n{a:?}\n{b:?}");
        }
    }

    /// The plain URDF product of every link below the root (`values` by
    /// joint name), independent of the chain's aligned frames.
    fn urdf_frames(robot: &Robot, values: &[(String, f64)]) -> Vec<(String, Frame)> {
        let root = robot.root().unwrap().to_string();
        let mut out = vec![(root, Frame::identity())];
        loop {
            let mut added = false;
            for j in &robot.joints {
                if out.iter().any(|(n, _)| *n == j.child) {
                    continue;
                }
                let Some(parent) = out.iter().find(|(n, _)| *n == j.parent).map(|x| x.1) else {
                    continue;
                };
                let v = values
                    .iter()
                    .find(|(n, _)| *n == j.name)
                    .map_or(0.0, |x| x.1);
                let axis = nalgebra::Unit::new_normalize(j.axis);
                let motion = match j.kind {
                    JointKind::Revolute | JointKind::Continuous => Frame::new(
                        *nalgebra::Rotation3::from_axis_angle(&axis, v).matrix(),
                        Vector3::zeros(),
                    ),
                    JointKind::Prismatic => Frame::new(Matrix3::identity(), axis.into_inner() * v),
                    _ => Frame::identity(),
                };
                out.push((j.child.clone(), parent.compose(&j.origin).compose(&motion)));
                added = true;
            }
            if !added {
                return out;
            }
        }
    }

    /// Random trees (branches at joints and at the base, random axes and
    /// origins, prismatic joints, fixed links): every link frame equals the
    /// URDF product, so the second branch's `pre` turn and the reloads are
    /// right. A serial chain never needs them; this test would fail with
    /// `pre` ignored (checked by hand when written).
    #[test]
    fn random_trees_equal_the_urdf_product() {
        let mut rng = crate::rng::SplitMix64::new(11);
        let mut pre_used = 0;
        let mut manipulability_checked = 0;
        for case in 0..200 {
            let mut robot = Robot::new("tree").with_link("l0");
            let n = 3 + (rng.next_u64() % 6) as usize;
            for k in 1..=n {
                // parent: any earlier link (a random tree)
                let parent = (rng.next_u64() % k as u64) as usize;
                let kind = match rng.next_u64() % 5 {
                    0 => JointKind::Prismatic,
                    1 => JointKind::Fixed,
                    _ => JointKind::Revolute,
                };
                let axis = [
                    rng.range(-1.0, 1.0),
                    rng.range(-1.0, 1.0),
                    rng.range(-1.0, 1.0),
                ];
                let origin = Frame::from_xyz_rpy(
                    [
                        rng.range(-0.5, 0.5),
                        rng.range(-0.5, 0.5),
                        rng.range(-0.5, 0.5),
                    ],
                    [
                        rng.range(-3.0, 3.0),
                        rng.range(-1.5, 1.5),
                        rng.range(-3.0, 3.0),
                    ],
                );
                robot = robot.with_link(&format!("l{k}")).with_joint(
                    Joint::new(
                        &format!("j{k}"),
                        kind,
                        &format!("l{parent}"),
                        &format!("l{k}"),
                    )
                    .with_axis(axis)
                    .with_origin(origin),
                );
            }
            // tips: the leaves
            let leaves: Vec<String> = robot
                .links
                .iter()
                .filter(|l| !robot.joints.iter().any(|j| &j.parent == *l))
                .cloned()
                .collect();
            let tips: Vec<&str> = leaves.iter().map(String::as_str).collect();
            let chain = robot.tree(None, &tips, MimicMode::Constraint).unwrap();
            pre_used += chain.joints().iter().filter(|j| j.pre.is_some()).count();
            let q: Vec<f64> = (0..chain.dof()).map(|_| rng.range(-2.0, 2.0)).collect();
            let mut s = chain.state();
            chain.update(&mut s, &q).unwrap();
            let values: Vec<(String, f64)> = chain
                .variable_names()
                .map(str::to_string)
                .zip(q.iter().copied())
                .collect();
            for (name, expected) in urdf_frames(&robot, &values) {
                let Some(id) = chain.link_id(&name) else {
                    continue;
                };
                let f = chain.link_frame(&s, id);
                assert!(
                    (f.translation - expected.translation).norm() < 1e-12
                        && (f.rotation - expected.rotation).norm() < 1e-12,
                    "case {case}, link {name}"
                );
            }
            let first = chain.link_id(tips[0]).unwrap();
            assert!((s.tip().translation - chain.link_frame(&s, first).translation).norm() < 1e-12);
            // The manipulability gradient of the first tip against central
            // differences of m = log √det(JJᵀ).
            {
                let id = chain.link_id(tips[0]).unwrap();
                let mut jac = Matrix6xX::zeros(chain.dof());
                chain.link_jacobian_into(&s, id, &Vector3::zeros(), &mut jac);
                let mut g = vec![0.0; chain.dof()];
                let m = chain.manipulability_gradient(&s, id, &jac, &mut g);
                if m.is_finite() && m > -8.0 {
                    let mut s2 = chain.state();
                    let mut mg = vec![0.0; chain.dof()];
                    let mut at = |qq: &[f64]| {
                        chain.update(&mut s2, qq).unwrap();
                        chain.link_jacobian_into(&s2, id, &Vector3::zeros(), &mut jac);
                        chain.manipulability_gradient(&s2, id, &jac, &mut mg)
                    };
                    for k in 0..chain.dof() {
                        let h = 1e-6;
                        let mut qp = q.clone();
                        qp[k] += h;
                        let up = at(&qp);
                        qp[k] -= 2.0 * h;
                        let down = at(&qp);
                        let fd = (up - down) / (2.0 * h);
                        assert!(
                            (fd - g[k]).abs() < 1e-5 * (1.0 + fd.abs()),
                            "case {case}, manipulability joint {k}: {fd} vs {}",
                            g[k]
                        );
                    }
                    manipulability_checked += 1;
                }
            }
            // An elevation across two branches: its gradient (the walk over
            // both links' ancestors) against central differences.
            if tips.len() >= 2 && chain.dof() > 0 {
                let e = crate::constraint::Elevation::new(
                    &chain,
                    tips[0],
                    tips[tips.len() - 1],
                    [0.3, -0.2, -1.0],
                )
                .unwrap();
                let mut g = vec![0.0; chain.dof()];
                let beta = e.value_gradient(&chain, &s, &mut g);
                if (0.05..std::f64::consts::PI - 0.05).contains(&beta) {
                    let mut s2 = chain.state();
                    for k in 0..chain.dof() {
                        let h = 1e-6;
                        let mut qp = q.clone();
                        qp[k] += h;
                        chain.update(&mut s2, &qp).unwrap();
                        let up = e.value(&chain, &s2);
                        qp[k] -= 2.0 * h;
                        chain.update(&mut s2, &qp).unwrap();
                        let down = e.value(&chain, &s2);
                        let fd = (up - down) / (2.0 * h);
                        assert!(
                            (fd - g[k]).abs() < 1e-6,
                            "case {case}, joint {k}: {fd} vs {}",
                            g[k]
                        );
                    }
                }
            }
        }
        assert!(
            pre_used > 20,
            "the random trees exercised `pre` {pre_used} times"
        );
        assert!(
            manipulability_checked > 10,
            "manipulability gradients checked: {manipulability_checked}"
        );
    }

    #[test]
    fn golden_planar_arm_tip_positions() {
        let chain = planar();
        assert_eq!(chain.dof(), 2);
        assert_eq!(chain.base(), "base");
        assert_eq!(chain.tip(), "tip");
        for (q, p) in [
            ([0.0, 0.0], [1.5, 0.0, 0.0]),
            ([FRAC_PI_2, 0.0], [0.0, 1.5, 0.0]),
            ([FRAC_PI_2, -FRAC_PI_2], [0.5, 1.0, 0.0]),
        ] {
            let f = chain.fk(&q).unwrap();
            assert_close(f.translation.as_slice(), &p, 1e-12);
        }
    }

    #[test]
    fn golden_planar_arm_jacobian_by_hand() {
        let chain = planar();
        // q = (π/2, −π/2): tip (0.5, 1, 0), elbow (0, 1, 0).
        // col 1 = z × (tip − 0) = (−1, 0.5, 0); col 2 = z × (tip − elbow) = (0, 0.5, 0).
        let j = chain.jacobian(&[FRAC_PI_2, -FRAC_PI_2]).unwrap();
        let expected = [-1.0, 0.5, 0.0, 0.0, 0.0, 1.0, 0.0, 0.5, 0.0, 0.0, 0.0, 1.0];
        assert_close(j.as_slice(), &expected, 1e-12);
        // q = 0: col 1 = (0, 1.5, 0), col 2 = (0, 0.5, 0).
        let j = chain.jacobian(&[0.0, 0.0]).unwrap();
        let expected = [0.0, 1.5, 0.0, 0.0, 0.0, 1.0, 0.0, 0.5, 0.0, 0.0, 0.0, 1.0];
        assert_close(j.as_slice(), &expected, 1e-12);
    }

    #[test]
    fn fixed_runs_are_merged_and_every_link_is_addressable() {
        let o1 = Frame::from_xyz_rpy([0.1, 0.2, 0.3], [0.4, -0.5, 0.6]);
        let o2 = Frame::from_xyz_rpy([-0.3, 0.1, 0.7], [-1.0, 0.2, 2.0]);
        let o3 = Frame::from_xyz_rpy([0.0, 0.5, -0.2], [0.3, 0.3, -0.3]);
        let o4 = Frame::from_xyz_rpy([0.2, 0.0, 0.1], [0.0, 1.0, 0.0]);
        let chain = Robot::new("r")
            .with_link("base")
            .with_link("a")
            .with_link("b")
            .with_link("c")
            .with_link("d")
            .with_link("tip")
            .with_joint(
                Joint::new("j1", JointKind::Revolute, "base", "a").with_axis([1.0, 0.0, 0.0]),
            )
            .with_joint(Joint::new("f1", JointKind::Fixed, "a", "b").with_origin(o1))
            .with_joint(Joint::new("f2", JointKind::Fixed, "b", "c").with_origin(o2))
            .with_joint(
                Joint::new("j2", JointKind::Prismatic, "c", "d")
                    .with_origin(o3)
                    .with_axis([0.0, 2.0, 0.0]),
            )
            .with_joint(Joint::new("f3", JointKind::Fixed, "d", "tip").with_origin(o4))
            .chain(None, "tip", MimicMode::Constraint)
            .unwrap();
        assert_eq!(chain.dof(), 2);
        assert_eq!(chain.joints().len(), 2);
        let names: Vec<&str> = chain.links().iter().map(|l| l.name.as_str()).collect();
        assert_eq!(names, ["base", "a", "b", "c", "d", "tip"]);
        // The prismatic axis was normalised.
        assert!((chain.joints()[1].axis - Vector3::y()).norm() < 1e-15);
        let q = [0.7, 0.3];
        let mut s = chain.state();
        chain.update(&mut s, &q).unwrap();
        let rx = Frame::new(
            *nalgebra::Rotation3::from_axis_angle(&Vector3::x_axis(), 0.7).matrix(),
            Vector3::zeros(),
        );
        let slide = Frame::new(Matrix3::identity(), Vector3::new(0.0, 0.3, 0.0));
        let a = rx;
        let b = a.compose(&o1);
        let c = b.compose(&o2);
        let d = c.compose(&o3).compose(&slide);
        let tip = d.compose(&o4);
        for (name, expected) in [
            ("base", Frame::identity()),
            ("a", a),
            ("b", b),
            ("c", c),
            ("d", d),
            ("tip", tip),
        ] {
            let f = chain.link_frame(&s, chain.link_id(name).unwrap());
            assert!((f.rotation - expected.rotation).norm() < 1e-12, "{name}");
            assert!(
                (f.translation - expected.translation).norm() < 1e-12,
                "{name}"
            );
            let o = chain.link_origin(&s, chain.link_id(name).unwrap());
            assert!((o - expected.translation).norm() < 1e-12, "{name}");
        }
        assert!((s.tip().translation - tip.translation).norm() < 1e-12);
        // Links between fixed joints move with j1 only.
        assert_eq!(chain.joints_above(chain.link_id("b").unwrap()), 1);
        assert_eq!(chain.joints_above(chain.link_id("base").unwrap()), 0);
        assert_eq!(chain.joints_above(chain.link_id("tip").unwrap()), 2);
    }

    #[test]
    fn continuous_joints_are_unlimited() {
        let chain = Robot::new("r")
            .with_link("a")
            .with_link("b")
            .with_joint(
                Joint::new("c", JointKind::Continuous, "a", "b").with_limits(Limits {
                    lower: 0.0,
                    upper: 0.0,
                    velocity: 2.0,
                }),
            )
            .chain(None, "b", MimicMode::Constraint)
            .unwrap();
        assert_eq!(chain.limits()[0].lower, f64::NEG_INFINITY);
        assert_eq!(chain.limits()[0].upper, f64::INFINITY);
        assert_eq!(chain.limits()[0].velocity, 2.0);
    }

    /// Regression: transitive mimics composed their offsets in the wrong order
    /// (j2 = 3·(2·j0 + 0.3) + 0.2 came out as 6·j0 + 0.7).
    #[test]
    fn regression_transitive_mimic_offsets() {
        let robot = Robot::new("r")
            .with_link("a")
            .with_link("b")
            .with_link("c")
            .with_link("d")
            .with_joint(Joint::new("j0", JointKind::Revolute, "a", "b"))
            .with_joint(Joint::new("j1", JointKind::Revolute, "b", "c").with_mimic("j0", 2.0, 0.3))
            .with_joint(Joint::new("j2", JointKind::Revolute, "c", "d").with_mimic("j1", 3.0, 0.2));
        let chain = robot.chain(None, "d", MimicMode::Eliminate).unwrap();
        assert_eq!(chain.dof(), 1);
        assert_eq!(chain.variable_names().collect::<Vec<_>>(), ["j0"]);
        let mut s = chain.state();
        chain.update(&mut s, &[0.5]).unwrap();
        assert_close(s.joint_values(), &[0.5, 1.3, 4.1], 1e-12);
        let err = chain.require_variable("j2").unwrap_err();
        assert!(
            err.to_string().contains("'j2'") && err.to_string().contains("eliminated"),
            "{err}"
        );
        // Constraint mode keeps all three as variables.
        let full = robot.chain(None, "d", MimicMode::Constraint).unwrap();
        assert_eq!(full.dof(), 3);
    }

    #[test]
    fn mimic_of_a_joint_off_the_chain_is_a_warning() {
        let robot = Robot::new("r")
            .with_link("a")
            .with_link("b")
            .with_link("c")
            .with_joint(Joint::new("off", JointKind::Revolute, "a", "c"))
            .with_joint(
                Joint::new("on", JointKind::Revolute, "a", "b").with_mimic("off", 1.0, 0.0),
            );
        for mode in [MimicMode::Constraint, MimicMode::Eliminate] {
            let chain = robot.chain(None, "b", mode).unwrap();
            assert_eq!(chain.dof(), 1);
            assert!(
                chain.warnings().iter().any(|w| {
                    let w = w.to_string();
                    w.contains("'on'") && w.contains("'off'")
                }),
                "{:?}",
                chain.warnings()
            );
        }
    }

    #[test]
    fn bad_q_and_unknown_names_are_errors_naming_the_culprit() {
        let chain = planar();
        let err = chain.fk(&[0.0]).unwrap_err();
        assert_eq!(
            err,
            SolveError::Dimension {
                what: "q",
                expected: 2,
                got: 1
            }
        );
        assert!(err.to_string().contains("expected 2"), "{err}");
        let err = chain.fk(&[0.0, f64::NAN]).unwrap_err();
        assert_eq!(
            err,
            SolveError::NonFiniteInput {
                what: "q",
                index: 1
            }
        );
        assert!(err.to_string().contains("index 1"), "{err}");
        let err = chain.require_variable("wrist").unwrap_err();
        assert!(
            matches!(err, Error::NotOnChain { .. }) && err.to_string().contains("'wrist'"),
            "{err}"
        );
        let err = chain.require_variable("upper").unwrap_err();
        assert!(err.to_string().contains("link name"), "{err}");
        let err = chain.require_variable("tip_fixed").unwrap_err();
        assert!(err.to_string().contains("'tip_fixed'"), "{err}");
        let err = chain.require_link("hand").unwrap_err();
        assert_eq!(err, Error::LinkNotOnChain("hand".into()));
        assert!(err.to_string().contains("'hand'"), "{err}");
    }

    #[test]
    fn update_resizes_a_foreign_state() {
        let chain = planar();
        let other = Robot::new("one")
            .with_link("a")
            .with_link("b")
            .with_joint(Joint::new("j", JointKind::Revolute, "a", "b"))
            .chain(None, "b", MimicMode::Constraint)
            .unwrap();
        let mut s = other.state();
        chain.update(&mut s, &[FRAC_PI_2, 0.0]).unwrap();
        assert_close(s.tip().translation.as_slice(), &[0.0, 1.5, 0.0], 1e-12);
    }
}
