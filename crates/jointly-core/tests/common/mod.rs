//! Shared proptest strategies and helpers: random serial robots (1-12 movable
//! joints of mixed kinds with runs of fixed joints between them, random
//! origins and non-normalised axes, an unsupported joint on a side branch off
//! the chain), random q, random URDF-style mimic relations, and random
//! constraint sets of every built-in kind that respect the validation rules
//! (no joint dependent twice, no self coupling, no cycles: dependents only
//! read joints that are not dependents).

// Each test binary uses a subset of these helpers.
#![allow(dead_code, clippy::unwrap_used, clippy::expect_used)]

use std::f64::consts::PI;

use jointly_core::constraint::{
    Elevation, Input, JointEquality, Linear, Mirror, Polynomial, Units,
};
use jointly_core::{Chain, Frame, Joint, JointKind, Limits, LinkId, MimicMode, Robot};
use nalgebra::{Matrix3, Vector3};
use proptest::prelude::*;
use proptest::sample::Index;

/// Kind of a generated joint.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    Revolute,
    Continuous,
    Prismatic,
    Fixed,
}

/// One generated joint.
#[derive(Debug, Clone)]
pub struct JointSpec {
    pub kind: Kind,
    pub xyz: [f64; 3],
    pub rpy: [f64; 3],
    /// Not normalised (norm in [0.1, √3]).
    pub axis: [f64; 3],
    /// `(source movable index, multiplier, offset)`.
    pub mimic: Option<(usize, f64, f64)>,
}

/// A serial arm: links `l0` (base) .. `lN` (tip); joint k joins `l{k}` to
/// `l{k+1}`. Movable joints are named `j{m}` (m = index among movable joints,
/// which is the variable index in constraint mode), fixed ones `f{k}`.
/// With `side_branch`, link `l1` also carries an off-chain `floating` joint.
#[derive(Debug, Clone)]
pub struct ArmSpec {
    pub joints: Vec<JointSpec>,
    pub side_branch: bool,
}

fn norm3(a: &[f64; 3]) -> f64 {
    (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt()
}

/// A random non-normalised direction with norm at least 0.1.
pub fn direction() -> impl Strategy<Value = [f64; 3]> {
    prop::array::uniform3(-1.0f64..1.0).prop_filter("direction too short", |a| norm3(a) > 0.1)
}

fn joint_spec(kind: impl Strategy<Value = Kind>) -> impl Strategy<Value = JointSpec> {
    (
        kind,
        prop::array::uniform3(-0.5f64..0.5),
        prop::array::uniform3(-PI..PI),
        direction(),
    )
        .prop_map(|(kind, xyz, rpy, axis)| JointSpec {
            kind,
            xyz,
            rpy,
            axis,
            mimic: None,
        })
}

fn movable_kind() -> impl Strategy<Value = Kind> {
    prop_oneof![
        Just(Kind::Revolute),
        Just(Kind::Continuous),
        Just(Kind::Prismatic)
    ]
}

/// A random arm with `min..=max` movable joints, each preceded by a run of
/// 0-2 fixed joints, and 0-2 fixed joints before the tip.
pub fn arm_with(min: usize, max: usize) -> impl Strategy<Value = ArmSpec> {
    let segment = (
        prop::collection::vec(joint_spec(Just(Kind::Fixed)), 0..=2),
        joint_spec(movable_kind()),
    );
    (
        prop::collection::vec(segment, min..=max),
        prop::collection::vec(joint_spec(Just(Kind::Fixed)), 0..=2),
        any::<bool>(),
    )
        .prop_map(|(segments, tail, side_branch)| {
            let mut joints = Vec::new();
            for (fixed, movable) in segments {
                joints.extend(fixed);
                joints.push(movable);
            }
            joints.extend(tail);
            ArmSpec {
                joints,
                side_branch,
            }
        })
}

/// A random arm of 1-12 movable joints.
pub fn arm() -> impl Strategy<Value = ArmSpec> {
    arm_with(1, 12)
}

/// Scales raw values in [-1, 1] to q: ±π for angles, ±0.5 m for prismatic.
fn scale(kinds: &[Kind], raw: &[f64]) -> Vec<f64> {
    kinds
        .iter()
        .zip(raw)
        .map(|(k, r)| {
            if *k == Kind::Prismatic {
                0.5 * r
            } else {
                PI * r
            }
        })
        .collect()
}

/// A random arm and a random q for its constraint-mode chain.
pub fn arm_and_q() -> impl Strategy<Value = (ArmSpec, Vec<f64>)> {
    arm()
        .prop_flat_map(|a| {
            let n = a.dof();
            (Just(a), prop::collection::vec(-1.0f64..1.0, n))
        })
        .prop_map(|(a, raw)| {
            let q = scale(&a.movable_kinds(), &raw);
            (a, q)
        })
}

/// A random arm (2-12 movable joints) with random mimic relations (possibly
/// transitive, acyclic, multipliers in ±2, offsets in ±0.5) and a random q
/// for its eliminate-mode chain.
pub fn mimic_arm_and_q() -> impl Strategy<Value = (ArmSpec, Vec<f64>)> {
    arm_with(2, 12)
        .prop_flat_map(|a| {
            let n = a.dof();
            let order: Vec<usize> = (0..n).collect();
            (
                Just(a),
                Just(order).prop_shuffle(),
                prop::collection::vec(
                    (any::<bool>(), any::<Index>(), -2.0f64..2.0, -0.5f64..0.5),
                    n,
                ),
                prop::collection::vec(-1.0f64..1.0, n),
            )
        })
        .prop_map(|(mut a, order, picks, raw)| {
            // The joint at position p of `order` may mimic one at a position < p.
            let mut mimic = vec![None; order.len()];
            for (p, &m) in order.iter().enumerate().skip(1) {
                let (on, idx, mult, off) = &picks[p];
                if *on {
                    mimic[m] = Some((order[idx.index(p)], *mult, *off));
                }
            }
            for (j, m) in a
                .joints
                .iter_mut()
                .filter(|j| j.kind != Kind::Fixed)
                .zip(mimic)
            {
                j.mimic = m;
            }
            let free: Vec<Kind> = a
                .joints
                .iter()
                .filter(|j| j.kind != Kind::Fixed && j.mimic.is_none())
                .map(|j| j.kind)
                .collect();
            let q = scale(&free, &raw[..free.len()]);
            (a, q)
        })
}

impl ArmSpec {
    /// Number of movable joints.
    pub fn dof(&self) -> usize {
        self.joints.iter().filter(|j| j.kind != Kind::Fixed).count()
    }

    /// Kinds of the movable joints, base to tip.
    pub fn movable_kinds(&self) -> Vec<Kind> {
        self.joints
            .iter()
            .filter(|j| j.kind != Kind::Fixed)
            .map(|j| j.kind)
            .collect()
    }

    /// Name of link k (`l0` is the base).
    pub fn link(k: usize) -> String {
        format!("l{k}")
    }

    /// Name of the tip link.
    pub fn tip(&self) -> String {
        Self::link(self.joints.len())
    }

    /// The robot tree.
    pub fn robot(&self) -> Robot {
        let mut robot = Robot::new("random");
        for k in 0..=self.joints.len() {
            robot = robot.with_link(&Self::link(k));
        }
        let mut m = 0;
        for (k, js) in self.joints.iter().enumerate() {
            let (name, kind) = match js.kind {
                Kind::Fixed => (format!("f{k}"), JointKind::Fixed),
                Kind::Revolute => (format!("j{m}"), JointKind::Revolute),
                Kind::Continuous => (format!("j{m}"), JointKind::Continuous),
                Kind::Prismatic => (format!("j{m}"), JointKind::Prismatic),
            };
            if js.kind != Kind::Fixed {
                m += 1;
            }
            let limits = match js.kind {
                Kind::Revolute => Limits::position(-PI, PI),
                Kind::Prismatic => Limits::position(-0.5, 0.5),
                _ => Limits::UNLIMITED,
            };
            let mut joint = Joint::new(&name, kind, &Self::link(k), &Self::link(k + 1))
                .with_origin(Frame::from_xyz_rpy(js.xyz, js.rpy))
                .with_axis(js.axis)
                .with_limits(limits);
            if let Some((src, mult, off)) = js.mimic {
                joint = joint.with_mimic(&format!("j{src}"), mult, off);
            }
            robot = robot.with_joint(joint);
        }
        if self.side_branch && !self.joints.is_empty() {
            robot = robot.with_link("side").with_joint(Joint::new(
                "side_float",
                JointKind::Unsupported("floating".into()),
                "l1",
                "side",
            ));
        }
        robot
    }

    /// Reference FK, independent of `Chain`: the frame of every link l0 …
    /// l_n at the movable-joint values `q` (no mimics), as the plain URDF
    /// product of origin · motion with nalgebra's axis-angle rotation.
    pub fn reference_link_frames(&self, q: &[f64]) -> Vec<Frame> {
        let mut frames = vec![Frame::identity()];
        let mut values = q.iter();
        for js in &self.joints {
            let mut f = frames[frames.len() - 1].compose(&Frame::from_xyz_rpy(js.xyz, js.rpy));
            let axis = Vector3::from(js.axis).normalize();
            match js.kind {
                Kind::Fixed => {}
                Kind::Revolute | Kind::Continuous => {
                    let v = *values.next().unwrap();
                    let r = nalgebra::Rotation3::from_axis_angle(
                        &nalgebra::Unit::new_normalize(axis),
                        v,
                    );
                    f = f.compose(&Frame::new(*r.matrix(), Vector3::zeros()));
                }
                Kind::Prismatic => {
                    let v = *values.next().unwrap();
                    f = f.compose(&Frame::new(Matrix3::identity(), axis * v));
                }
            }
            frames.push(f);
        }
        frames
    }

    /// The chain base -> tip.
    pub fn chain(&self, mode: MimicMode) -> Chain {
        self.robot().chain(None, &self.tip(), mode).unwrap()
    }
}

/// `‖a − b‖∞` of two slices.
pub fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// Tolerance for two computations of the same quantity that differ only in
/// rounding: 1e-12 relative to the magnitude of the values (`scale`, e.g.
/// the largest entry), with an absolute floor of 1e-12. Long random chains
/// with mimic multipliers near 2 reach Jacobian entries of 5-10, where the
/// rounding of two summation orders already exceeds an absolute 1e-12
/// (regression: kinematics_props found 1.3e-12 on a 28-joint mimic chain).
pub fn rounding_tol(scale: f64) -> f64 {
    1e-12 * (1.0 + scale.abs())
}

/// The largest `|x|` of a slice.
pub fn max_abs(a: &[f64]) -> f64 {
    a.iter().fold(0.0, |m, x| m.max(x.abs()))
}

/// The vee of the skew part of `m`: for `m = R(q+h)·R(q−h)ᵀ` divided by 2h
/// it is the finite-difference angular velocity.
pub fn vee_skew(m: &Matrix3<f64>) -> Vector3<f64> {
    Vector3::new(
        m[(2, 1)] - m[(1, 2)],
        m[(0, 2)] - m[(2, 0)],
        m[(1, 0)] - m[(0, 1)],
    ) / 2.0
}

/// Central finite-difference 6-row Jacobian (column-major 6 × n) of a frame
/// function of q.
pub fn fd_frame_jacobian(q: &[f64], h: f64, mut f: impl FnMut(&[f64]) -> Frame) -> Vec<f64> {
    let n = q.len();
    let mut out = vec![0.0; 6 * n];
    let mut qp = q.to_vec();
    for i in 0..n {
        qp[i] = q[i] + h;
        let fp = f(&qp);
        qp[i] = q[i] - h;
        let fm = f(&qp);
        qp[i] = q[i];
        let dp = (fp.translation - fm.translation) / (2.0 * h);
        let w = vee_skew(&(fp.rotation * fm.rotation.transpose())) / (2.0 * h);
        out[6 * i..6 * i + 3].copy_from_slice(dp.as_slice());
        out[6 * i + 3..6 * i + 6].copy_from_slice(w.as_slice());
    }
    out
}

// ---------------------------------------------------------------- constraints

/// A small deterministic generator (SplitMix64) so that a constraint set is a
/// function of the chain and one proptest-chosen seed.
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Self(seed)
    }
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [lo, hi).
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        let u = (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
        lo + (hi - lo) * u
    }
    /// Uniform in 0..n (n > 0).
    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n as u64) as usize
    }
    pub fn shuffle<T>(&mut self, v: &mut [T]) {
        for i in (1..v.len()).rev() {
            let j = self.below(i + 1);
            v.swap(i, j);
        }
    }
    pub fn direction(&mut self) -> [f64; 3] {
        loop {
            let d = [
                self.uniform(-1.0, 1.0),
                self.uniform(-1.0, 1.0),
                self.uniform(-1.0, 1.0),
            ];
            if norm3(&d) > 0.1 {
                return d;
            }
        }
    }
}

/// The input of a generated polynomial.
#[derive(Debug, Clone)]
pub enum InputSpec {
    /// A variable index.
    Joint(usize),
    /// Elevation between two links (indices into `chain.links()`).
    Elevation {
        from: usize,
        to: usize,
        reference: [f64; 3],
    },
}

/// A generated constraint (variable indices of a constraint-mode chain).
#[derive(Debug, Clone)]
pub enum ConstraintSpec {
    Linear {
        dep: usize,
        sources: Vec<(usize, f64)>,
        offset: f64,
    },
    Mirror {
        dep: usize,
        of: usize,
    },
    Polynomial {
        dep: usize,
        coefficients: Vec<f64>,
        degrees: bool,
        input: InputSpec,
    },
}

impl ConstraintSpec {
    /// The dependent variable.
    pub fn dep(&self) -> usize {
        match self {
            Self::Linear { dep, .. } | Self::Mirror { dep, .. } | Self::Polynomial { dep, .. } => {
                *dep
            }
        }
    }

    /// True when `target()` does not depend on q[dep]: every kind but an
    /// elevation whose links are moved by the dependent joint.
    pub fn is_explicit(&self, chain: &Chain) -> bool {
        match self {
            Self::Polynomial {
                dep,
                input: InputSpec::Elevation { from, to, .. },
                ..
            } => {
                *dep >= chain
                    .joints_above(LinkId(*from))
                    .max(chain.joints_above(LinkId(*to)))
            }
            _ => true,
        }
    }

    /// The elevation input, if any, built on `chain`.
    pub fn elevation(&self, chain: &Chain) -> Option<Elevation> {
        match self {
            Self::Polynomial {
                input:
                    InputSpec::Elevation {
                        from,
                        to,
                        reference,
                    },
                ..
            } => Some(
                Elevation::new(
                    chain,
                    &chain.links()[*from].name,
                    &chain.links()[*to].name,
                    *reference,
                )
                .unwrap(),
            ),
            _ => None,
        }
    }

    /// The constraint object.
    pub fn build(&self, chain: &Chain) -> Box<dyn JointEquality> {
        let name = |v: usize| chain.variable_joint(v).name.clone();
        match self {
            Self::Linear {
                dep,
                sources,
                offset,
            } => {
                let names: Vec<(String, f64)> =
                    sources.iter().map(|(s, m)| (name(*s), *m)).collect();
                let refs: Vec<(&str, f64)> = names.iter().map(|(s, m)| (s.as_str(), *m)).collect();
                Box::new(Linear::new(chain, &name(*dep), &refs, *offset).unwrap())
            }
            Self::Mirror { dep, of } => {
                Box::new(Mirror::new(chain, &name(*dep), &name(*of)).unwrap())
            }
            Self::Polynomial {
                dep,
                coefficients,
                degrees,
                input,
            } => {
                let input = match input {
                    InputSpec::Joint(v) => Input::joint(chain, &name(*v)).unwrap(),
                    InputSpec::Elevation { .. } => Input::Elevation(self.elevation(chain).unwrap()),
                };
                let units = if *degrees {
                    Units::Degrees
                } else {
                    Units::Radians
                };
                Box::new(Polynomial::new(chain, &name(*dep), coefficients, units, input).unwrap())
            }
        }
    }
}

/// Random polynomial coefficients (1-4) of moderate size in the given units.
fn coefficients(rng: &mut Rng, degrees: bool, small: bool) -> Vec<f64> {
    if small {
        // |f'(u)| <= 0.2 + 2·0.05·π < 0.52 on u in [0, π] (radians).
        let n = 1 + rng.below(3);
        let bounds = [0.5, 0.2, 0.05];
        return (0..n).map(|k| rng.uniform(-bounds[k], bounds[k])).collect();
    }
    let n = 1 + rng.below(4);
    (0..n)
        .map(|k| {
            let b = if degrees {
                if k == 0 {
                    20.0
                } else {
                    1.5 / 60f64.powi(k as i32 - 1)
                }
            } else if k == 0 {
                0.5
            } else {
                1.0 / k as f64
            };
            rng.uniform(-b, b)
        })
        .collect()
}

/// Random constraints of every kind on a constraint-mode `chain`, from `seed`.
///
/// Dependents are a random subset of the variables; sources are chosen only
/// among the other variables, so there is no double dependent, no self
/// coupling and no cycle. With `projectable`, the dependent block of the
/// constraint Jacobian is lower triangular (in chain order) with diagonal
/// entries ≥ 0.48: elevation inputs moved by their own dependent joint move
/// both links (so |dβ/dθ_dep| ≤ 1) with small radian coefficients, and no
/// other dependent lies between that joint and the links.
pub fn random_constraints(chain: &Chain, seed: u64, projectable: bool) -> Vec<ConstraintSpec> {
    let mut rng = Rng::new(seed);
    let n = chain.dof();
    let nlinks = chain.links().len();
    let mut vars: Vec<usize> = (0..n).collect();
    rng.shuffle(&mut vars);
    let ndep = 1 + rng.below((n / 2).max(1));
    let deps: Vec<usize> = vars[..ndep].to_vec();
    let indep: Vec<usize> = vars[ndep..].to_vec();
    let above = |l: usize| chain.joints_above(LinkId(l));
    let mut out = Vec::with_capacity(ndep);
    for &dep in &deps {
        let mut kind = rng.below(4);
        if indep.is_empty() && (kind == 1 || kind == 2) {
            kind = if rng.below(2) == 0 { 0 } else { 3 };
        }
        let spec = match kind {
            0 => {
                let k = rng.below(indep.len().min(3) + 1);
                let mut src = indep.clone();
                rng.shuffle(&mut src);
                ConstraintSpec::Linear {
                    dep,
                    sources: src[..k]
                        .iter()
                        .map(|&s| (s, rng.uniform(-2.0, 2.0)))
                        .collect(),
                    offset: rng.uniform(-1.0, 1.0),
                }
            }
            1 => ConstraintSpec::Mirror {
                dep,
                of: indep[rng.below(indep.len())],
            },
            2 => {
                let degrees = rng.below(2) == 0;
                ConstraintSpec::Polynomial {
                    dep,
                    coefficients: coefficients(&mut rng, degrees, false),
                    degrees,
                    input: InputSpec::Joint(indep[rng.below(indep.len())]),
                }
            }
            _ => {
                let mut pick = || {
                    let from = rng.below(nlinks);
                    let mut to = rng.below(nlinks - 1);
                    if to >= from {
                        to += 1;
                    }
                    (from, to)
                };
                let (mut from, mut to) = pick();
                let mut small = false;
                if projectable {
                    // Accept links not moved by dep, or moved together by dep
                    // with no other dependent in between.
                    let ok = |from: usize, to: usize| {
                        let hi = above(from).max(above(to));
                        let lo = above(from).min(above(to));
                        dep >= hi
                            || (dep < lo && !deps.iter().any(|&d| d != dep && d > dep && d < hi))
                    };
                    let mut tries = 0;
                    while !ok(from, to) && tries < 20 {
                        (from, to) = pick();
                        tries += 1;
                    }
                    if !ok(from, to) {
                        // Links fixed to the base: never moved.
                        from = 0;
                        to = 0;
                        while to == 0 || above(to) > 0 {
                            to += 1;
                            if to == nlinks {
                                break;
                            }
                        }
                        if to == nlinks {
                            // No second base-fixed link: lock the joint instead.
                            out.push(ConstraintSpec::Linear {
                                dep,
                                sources: Vec::new(),
                                offset: rng.uniform(-1.0, 1.0),
                            });
                            continue;
                        }
                    }
                    small = dep < above(from).max(above(to));
                }
                let degrees = !small && rng.below(2) == 0;
                ConstraintSpec::Polynomial {
                    dep,
                    coefficients: coefficients(&mut rng, degrees, small),
                    degrees,
                    input: InputSpec::Elevation {
                        from,
                        to,
                        reference: rng.direction(),
                    },
                }
            }
        };
        out.push(spec);
    }
    out
}

/// Builds every spec.
pub fn build_all(chain: &Chain, specs: &[ConstraintSpec]) -> Vec<Box<dyn JointEquality>> {
    specs.iter().map(|s| s.build(chain)).collect()
}

/// A random arm (constraint mode), a random q and a seed for
/// [`random_constraints`].
pub fn constrained_case() -> impl Strategy<Value = (ArmSpec, Vec<f64>, u64)> {
    (arm_and_q(), any::<u64>()).prop_map(|((a, q), seed)| (a, q, seed))
}
