//! The Harmony upper-limb exoskeleton as a `jointly` model.
//!
//! Harmony (Kim and Deshpande, IJRR 2017) has 7 joints per arm. Its shoulder
//! girdle mechanism contains a parallelogram that a serial IK solver cannot
//! express, so the serial model adds one virtual joint after scapular
//! protraction (8 joints per arm), tied to protraction by the mirror
//! constraint θ2′ = −θ2 (paper Eq. 8). Scapular elevation follows the
//! scapulohumeral rhythm θ1 = 0.0036 β² + 0.085 β, in degrees (paper Eq. 7).
//!
//! This module generates the URDF of either arm from the user's sizes
//! ([`urdf`]), generates the matching model file ([`model_toml`]) and ships
//! the files generated with [`Sizes::default`] ([`RIGHT_URDF`], [`LEFT_URDF`],
//! [`RIGHT_MODEL_TOML`], [`LEFT_MODEL_TOML`]). Which parameters are facts
//! about the real robot and which are assumptions is listed in
//! `models/harmony/README.md`.
use std::fmt;
use std::fmt::Write as _;

/// The shipped right-arm URDF, equal to `urdf(&Sizes::default(), Side::Right)`.
pub const RIGHT_URDF: &str = include_str!("../harmony/harmony-right.urdf");
/// The shipped left-arm URDF, equal to `urdf(&Sizes::default(), Side::Left)`.
pub const LEFT_URDF: &str = include_str!("../harmony/harmony-left.urdf");
/// The shipped right-arm model file, equal to `model_toml(Side::Right)`.
pub const RIGHT_MODEL_TOML: &str = include_str!("../harmony/harmony-right.toml");
/// The shipped left-arm model file, equal to `model_toml(Side::Left)`.
pub const LEFT_MODEL_TOML: &str = include_str!("../harmony/harmony-left.toml");
/// The shipped two-arm URDF, equal to `bimanual_urdf(&Sizes::default())`.
pub const BIMANUAL_URDF: &str = include_str!("../harmony/harmony-bimanual.urdf");
/// The shipped two-arm model file, equal to `bimanual_model_toml(false)`.
pub const BIMANUAL_MODEL_TOML: &str = include_str!("../harmony/harmony-bimanual.toml");
/// The shipped two-arm model file with the symmetry coupling, equal to
/// `bimanual_model_toml(true)`.
pub const BIMANUAL_SYMMETRIC_MODEL_TOML: &str =
    include_str!("../harmony/harmony-bimanual-symmetric.toml");

/// Lateral distance (m) from the sternal notch to the scapular elevation
/// pivot (assumption: the pivot sits near the sternoclavicular joint).
pub const SC_PIVOT_OFFSET: f64 = 0.03;

/// Distance (m) from the wrist joint to the palm centre along the forearm
/// axis, where the tip frame `<side>_hand` is placed (assumption: a typical
/// adult hand).
pub const HAND_OFFSET: f64 = 0.08;

/// Home posture written to the model file, in radians: (joint name without
/// side prefix, value). Unlisted joints are 0. The hand is in front of the
/// body with the elbow flexed about 80° and the humerus elevated about 35°;
/// `jointly` projects the home posture onto the constraints.
pub const HOME: [(&str, f64); 3] = [
    ("shoulder_abduction", 0.3),
    ("shoulder_flexion", 0.5),
    ("elbow_flexion", -1.4),
];

/// Coefficients a0, a1, a2 of the scapulohumeral rhythm
/// θ1 = a0 + a1 β + a2 β², both angles in degrees (paper Eq. 7).
pub const SHR_COEFFICIENTS_DEG: [f64; 3] = [0.0, 0.085, 0.0036];

/// User sizes that parameterise the model, in metres.
///
/// The real robot takes these four sizes per user at run time (in mm, see
/// [`Sizes::from_mm`]). The defaults describe a seated adult.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sizes {
    /// Height of the sternal notch above the robot's world frame.
    /// Default 1.20 m (a seated adult).
    pub shoulder_height: f64,
    /// Distance between the two glenohumeral (GH) joint centres. Each GH
    /// lies `shoulder_breadth / 2` lateral of the sternal notch: the
    /// scapular pivot at [`SC_PIVOT_OFFSET`] plus the remainder.
    /// Default 0.40 m (GH 0.20 m lateral: 0.03 + 0.17).
    pub shoulder_breadth: f64,
    /// GH joint centre to elbow joint centre. Default 0.30 m.
    pub humeral_length: f64,
    /// Elbow joint centre to wrist joint centre. Default 0.25 m.
    pub forearm_length: f64,
}

impl Default for Sizes {
    /// shoulder_height 1.20, shoulder_breadth 0.40, humeral_length 0.30,
    /// forearm_length 0.25 (metres).
    fn default() -> Self {
        Self {
            shoulder_height: 1.20,
            shoulder_breadth: 0.40,
            humeral_length: 0.30,
            forearm_length: 0.25,
        }
    }
}

impl Sizes {
    /// Sizes from millimetres, the unit the real robot's interface uses.
    ///
    /// The values are not validated here; see [`Sizes::validate`].
    #[must_use]
    pub fn from_mm(
        shoulder_height_mm: f64,
        shoulder_breadth_mm: f64,
        humeral_length_mm: f64,
        forearm_length_mm: f64,
    ) -> Self {
        Self {
            shoulder_height: shoulder_height_mm / 1000.0,
            shoulder_breadth: shoulder_breadth_mm / 1000.0,
            humeral_length: humeral_length_mm / 1000.0,
            forearm_length: forearm_length_mm / 1000.0,
        }
    }

    /// Checks that every size is positive and finite and that the GH joint
    /// lies lateral of the scapular pivot (`shoulder_breadth / 2 > 0.03`).
    ///
    /// # Errors
    /// [`SizeError::NotPositiveFinite`] naming the first bad field, or
    /// [`SizeError::BreadthTooSmall`].
    pub fn validate(&self) -> Result<(), SizeError> {
        let fields = [
            ("shoulder_height", self.shoulder_height),
            ("shoulder_breadth", self.shoulder_breadth),
            ("humeral_length", self.humeral_length),
            ("forearm_length", self.forearm_length),
        ];
        for (field, value) in fields {
            if !(value.is_finite() && value > 0.0) {
                return Err(SizeError::NotPositiveFinite { field, value });
            }
        }
        if self.shoulder_breadth / 2.0 <= SC_PIVOT_OFFSET {
            return Err(SizeError::BreadthTooSmall {
                value: self.shoulder_breadth,
            });
        }
        Ok(())
    }
}

/// Why a [`Sizes`] value was rejected.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SizeError {
    /// A size is zero, negative, NaN or infinite.
    NotPositiveFinite {
        /// The name of the field at fault, e.g. `"humeral_length"`.
        field: &'static str,
        /// The rejected value, in metres.
        value: f64,
    },
    /// `shoulder_breadth / 2` does not exceed the scapular pivot offset
    /// ([`SC_PIVOT_OFFSET`]), so the GH joint would not be lateral of it.
    BreadthTooSmall {
        /// The rejected `shoulder_breadth`, in metres.
        value: f64,
    },
}

impl fmt::Display for SizeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::NotPositiveFinite { field, value } => {
                write!(
                    f,
                    "harmony size `{field}` must be positive and finite, got {value} m"
                )
            }
            Self::BreadthTooSmall { value } => write!(
                f,
                "harmony size `shoulder_breadth` must exceed {} m (twice the scapular pivot offset), got {value} m",
                2.0 * SC_PIVOT_OFFSET
            ),
        }
    }
}

impl std::error::Error for SizeError {}

/// Which arm of the exoskeleton.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Side {
    /// The right arm (joint and link names start with `right_`).
    Right,
    /// The left arm (names start with `left_`), the mirror image of the
    /// right arm in the sagittal plane.
    Left,
}

impl Side {
    /// The lower-case side name, `"right"` or `"left"`.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Right => "right",
            Self::Left => "left",
        }
    }
}

/// One joint of the right-arm kinematics (names without side prefix).
struct JointSpec {
    name: &'static str,
    parent: &'static str,
    child: &'static str,
    xyz: [f64; 3],
    /// `None` for a fixed joint.
    revolute: Option<Revolute>,
}

struct Revolute {
    axis: [f64; 3],
    lower_deg: f64,
    upper_deg: f64,
}

const VELOCITY: f64 = 2.0;
const EFFORT: f64 = 100.0;

fn rev(axis: [f64; 3], lower_deg: f64, upper_deg: f64) -> Option<Revolute> {
    Some(Revolute {
        axis,
        lower_deg,
        upper_deg,
    })
}

/// The right arm, base frame x anterior, y left, z up at the sternal notch.
fn right_arm(s: &Sizes) -> [JointSpec; 10] {
    let gh = s.shoulder_breadth / 2.0 - SC_PIVOT_OFFSET;
    [
        JointSpec {
            name: "base_fixed",
            parent: "world",
            child: "base",
            xyz: [0.0, 0.0, s.shoulder_height],
            revolute: None,
        },
        JointSpec {
            name: "scapular_elevation",
            parent: "base",
            child: "scapula",
            xyz: [0.0, -SC_PIVOT_OFFSET, 0.0],
            revolute: rev([-1.0, 0.0, 0.0], -10.0, 60.0),
        },
        JointSpec {
            name: "scapular_protraction",
            parent: "scapula",
            child: "protraction",
            xyz: [0.0, 0.0, 0.0],
            revolute: rev([0.0, 0.0, 1.0], -20.0, 20.0),
        },
        JointSpec {
            name: "scapular_protraction_virtual",
            parent: "protraction",
            child: "gh",
            xyz: [0.0, -gh, 0.0],
            revolute: rev([0.0, 0.0, 1.0], -20.0, 20.0),
        },
        JointSpec {
            name: "shoulder_abduction",
            parent: "gh",
            child: "shoulder_abduction_link",
            xyz: [0.0, 0.0, 0.0],
            // −x: a positive angle swings the hanging arm laterally (−y).
            revolute: rev([-1.0, 0.0, 0.0], -30.0, 100.0),
        },
        JointSpec {
            name: "shoulder_rotation",
            parent: "shoulder_abduction_link",
            child: "shoulder_rotation_link",
            xyz: [0.0, 0.0, 0.0],
            revolute: rev([0.0, 0.0, -1.0], -90.0, 90.0),
        },
        JointSpec {
            name: "shoulder_flexion",
            parent: "shoulder_rotation_link",
            child: "upper_arm",
            xyz: [0.0, 0.0, 0.0],
            // −y: a positive angle raises the hanging arm forward (+x).
            revolute: rev([0.0, -1.0, 0.0], -30.0, 150.0),
        },
        JointSpec {
            name: "elbow_flexion",
            parent: "upper_arm",
            child: "elbow",
            xyz: [0.0, 0.0, -s.humeral_length],
            // +y: a negative angle moves the hand of the hanging arm forward.
            revolute: rev([0.0, 1.0, 0.0], -135.0, 0.0),
        },
        JointSpec {
            name: "wrist_pronation",
            parent: "elbow",
            child: "wrist",
            xyz: [0.0, 0.0, -s.forearm_length],
            revolute: rev([0.0, 0.0, 1.0], -90.0, 90.0),
        },
        JointSpec {
            name: "hand_fixed",
            parent: "wrist",
            child: "hand",
            xyz: [0.0, 0.0, -HAND_OFFSET],
            revolute: None,
        },
    ]
}

/// Formats a number the one way used throughout the URDF (9 decimals, no
/// negative zero).
fn num(x: f64) -> String {
    format!("{:.9}", x + 0.0)
}

fn vec3(v: [f64; 3]) -> String {
    format!("{} {} {}", num(v[0]), num(v[1]), num(v[2]))
}

fn prefixed(side: Side, link: &str) -> String {
    if link == "world" {
        link.to_owned()
    } else {
        format!("{}_{link}", side.name())
    }
}

/// Generates the URDF of one arm for the given user sizes.
///
/// Links and joints are prefixed with the side (`right_`/`left_`); the root
/// link is `world`. The left arm mirrors the right one in the sagittal plane
/// (y negated; every axis a replaced by −M·a with M = diag(1, −1, 1)), so equal
/// joint angles give mirror-image postures.
///
/// # Errors
/// The [`SizeError`] of [`Sizes::validate`].
///
/// # Examples
/// ```
/// use jointly_models::harmony::{Sizes, Side, urdf};
///
/// let sizes = Sizes::from_mm(1150.0, 380.0, 290.0, 240.0);
/// let text = urdf(&sizes, Side::Right)?;
/// assert!(text.contains(r#"<joint name="right_scapular_protraction_virtual" type="revolute">"#));
///
/// let bad = Sizes { humeral_length: -0.3, ..Sizes::default() };
/// assert!(urdf(&bad, Side::Left).unwrap_err().to_string().contains("humeral_length"));
/// # Ok::<(), jointly_models::harmony::SizeError>(())
/// ```
pub fn urdf(sizes: &Sizes, side: Side) -> Result<String, SizeError> {
    sizes.validate()?;
    let mut out = String::new();
    // Writing into a String cannot fail; the results are ignored on purpose.
    let _ = writeln!(out, r#"<?xml version="1.0"?>"#);
    let _ = writeln!(
        out,
        "<!-- Harmony exoskeleton, {} arm. Generated by jointly-harmony; do not edit. -->",
        side.name()
    );
    sizes_comment(&mut out, sizes);
    let _ = writeln!(out, r#"<robot name="harmony_{}">"#, side.name());
    let _ = writeln!(out, r#"  <link name="world"/>"#);
    arm_links(&mut out, sizes, side);
    arm_joints(&mut out, sizes, side);
    let _ = writeln!(out, "</robot>");
    Ok(out)
}

/// Generates the URDF of both arms on one base (`world`): a kinematic tree
/// with two branches, each arm as [`urdf`] writes it.
///
/// # Errors
/// The [`SizeError`] of [`Sizes::validate`].
///
/// # Examples
/// ```
/// use jointly_models::harmony::{Sizes, bimanual_urdf};
/// let text = bimanual_urdf(&Sizes::default())?;
/// assert!(text.contains("right_hand") && text.contains("left_hand"));
/// # Ok::<(), jointly_models::harmony::SizeError>(())
/// ```
pub fn bimanual_urdf(sizes: &Sizes) -> Result<String, SizeError> {
    sizes.validate()?;
    let mut out = String::new();
    let _ = writeln!(out, r#"<?xml version="1.0"?>"#);
    let _ = writeln!(
        out,
        "<!-- Harmony exoskeleton, both arms on one base. Generated by jointly-harmony; do not edit. -->"
    );
    sizes_comment(&mut out, sizes);
    let _ = writeln!(out, r#"<robot name="harmony_bimanual">"#);
    let _ = writeln!(out, r#"  <link name="world"/>"#);
    for side in [Side::Right, Side::Left] {
        arm_links(&mut out, sizes, side);
    }
    for side in [Side::Right, Side::Left] {
        arm_joints(&mut out, sizes, side);
    }
    let _ = writeln!(out, "</robot>");
    Ok(out)
}

fn sizes_comment(out: &mut String, sizes: &Sizes) {
    let _ = writeln!(
        out,
        "<!-- sizes (m): shoulder_height {} shoulder_breadth {} humeral_length {} forearm_length {} -->",
        num(sizes.shoulder_height),
        num(sizes.shoulder_breadth),
        num(sizes.humeral_length),
        num(sizes.forearm_length)
    );
}

fn arm_links(out: &mut String, sizes: &Sizes, side: Side) {
    for j in &right_arm(sizes) {
        let _ = writeln!(out, r#"  <link name="{}"/>"#, prefixed(side, j.child));
    }
}

fn arm_joints(out: &mut String, sizes: &Sizes, side: Side) {
    let mirror = |v: [f64; 3]| match side {
        Side::Right => v,
        Side::Left => [v[0], -v[1], v[2]],
    };
    // Axes are pseudo-vectors: under the mirror M they map to −M·a.
    let mirror_axis = |a: [f64; 3]| match side {
        Side::Right => a,
        Side::Left => [-a[0], a[1], -a[2]],
    };
    for j in &right_arm(sizes) {
        let name = prefixed(side, j.name);
        let kind = if j.revolute.is_some() {
            "revolute"
        } else {
            "fixed"
        };
        let _ = writeln!(out, r#"  <joint name="{name}" type="{kind}">"#);
        let _ = writeln!(out, r#"    <parent link="{}"/>"#, prefixed(side, j.parent));
        let _ = writeln!(out, r#"    <child link="{}"/>"#, prefixed(side, j.child));
        let _ = writeln!(
            out,
            r#"    <origin xyz="{}" rpy="{}"/>"#,
            vec3(mirror(j.xyz)),
            vec3([0.0; 3])
        );
        if let Some(r) = &j.revolute {
            let _ = writeln!(out, r#"    <axis xyz="{}"/>"#, vec3(mirror_axis(r.axis)));
            let _ = writeln!(
                out,
                r#"    <limit lower="{}" upper="{}" effort="{}" velocity="{}"/>"#,
                num(r.lower_deg.to_radians()),
                num(r.upper_deg.to_radians()),
                num(EFFORT),
                num(VELOCITY)
            );
        }
        let _ = writeln!(out, "  </joint>");
    }
}

/// Generates the model file (TOML) of one arm: tip, task, home posture and
/// the two constraints (mirror θ2′ = −θ2 and the scapulohumeral rhythm).
///
/// It refers to the URDF as `harmony-<side>.urdf` in the same directory.
#[must_use]
pub fn model_toml(side: Side) -> String {
    let s = side.name();
    let mut out = String::new();
    let _ = writeln!(
        out,
        "# Harmony exoskeleton, {s} arm. Generated by jointly-harmony; do not edit."
    );
    let _ = writeln!(out, r#"name = "harmony-{s}""#);
    let _ = writeln!(out, r#"urdf = "harmony-{s}.urdf""#);
    let _ = writeln!(out, r#"tip = "{s}_hand""#);
    let _ = writeln!(out, r#"task = "position""#);
    let _ = writeln!(out, r#"mimic = "constraint""#);
    let _ = writeln!(out);
    home_table(&mut out, &[side]);
    arm_constraints(&mut out, side);
    out
}

/// Generates the model file (TOML) of both arms: one position task per
/// hand at priority 1, each arm's mirror and SHR couplings, and with
/// `symmetric` the left/right symmetry coupling θ2,left = θ2,right (equal
/// protraction: mirror-image shoulder girdles, a coupling across the two
/// branches of the tree).
///
/// It refers to the URDF as `harmony-bimanual.urdf` in the same directory.
#[must_use]
pub fn bimanual_model_toml(symmetric: bool) -> String {
    let name = if symmetric {
        "harmony-bimanual-symmetric"
    } else {
        "harmony-bimanual"
    };
    let mut out = String::new();
    let _ = writeln!(
        out,
        "# Harmony exoskeleton, both arms{}. Generated by jointly-harmony; do not edit.",
        if symmetric {
            ", symmetric shoulder girdles"
        } else {
            ""
        }
    );
    let _ = writeln!(out, r#"name = "{name}""#);
    let _ = writeln!(out, r#"urdf = "harmony-bimanual.urdf""#);
    let _ = writeln!(out, r#"mimic = "constraint""#);
    let _ = writeln!(out);
    for side in [Side::Right, Side::Left] {
        let s = side.name();
        let _ = writeln!(out, "[[task]]");
        let _ = writeln!(out, r#"link = "{s}_hand""#);
        let _ = writeln!(out, r#"kind = "position""#);
        let _ = writeln!(out, "priority = 1");
        let _ = writeln!(out);
    }
    home_table(&mut out, &[Side::Right, Side::Left]);
    for side in [Side::Right, Side::Left] {
        arm_constraints(&mut out, side);
        let _ = writeln!(out);
    }
    if symmetric {
        let _ = writeln!(
            out,
            "# Symmetric bimanual motion: the left protraction follows the right one"
        );
        let _ = writeln!(out, "[[constraint]]");
        let _ = writeln!(out, r#"kind = "linear""#);
        let _ = writeln!(out, r#"joint = "left_scapular_protraction""#);
        let _ = writeln!(
            out,
            r#"sources = [{{ joint = "right_scapular_protraction", multiplier = 1.0 }}]"#
        );
    }
    out
}

fn home_table(out: &mut String, sides: &[Side]) {
    let _ = writeln!(
        out,
        "[home]  # radians; unlisted joints are 0; jointly projects home onto the constraints"
    );
    for side in sides {
        for (joint, value) in HOME {
            let _ = writeln!(out, "{}_{joint} = {value:?}", side.name());
        }
    }
    let _ = writeln!(out);
}

fn arm_constraints(out: &mut String, side: Side) {
    let s = side.name();
    let _ = writeln!(
        out,
        "# Closed-chain mechanism, paper Eq. 8: theta2' = -theta2"
    );
    let _ = writeln!(out, "[[constraint]]");
    let _ = writeln!(out, r#"kind = "mirror""#);
    let _ = writeln!(out, r#"joint = "{s}_scapular_protraction_virtual""#);
    let _ = writeln!(out, r#"of = "{s}_scapular_protraction""#);
    let _ = writeln!(out);
    let _ = writeln!(
        out,
        "# Scapulohumeral rhythm, paper Eq. 7: theta1 = 0.0036 beta^2 + 0.085 beta (degrees),"
    );
    let _ = writeln!(
        out,
        "# beta = angle between GH->elbow and the downward vertical"
    );
    let _ = writeln!(out, "[[constraint]]");
    let _ = writeln!(out, r#"kind = "polynomial""#);
    let _ = writeln!(out, r#"joint = "{s}_scapular_elevation""#);
    let _ = writeln!(out, r#"units = "deg""#);
    let c = SHR_COEFFICIENTS_DEG;
    let _ = writeln!(out, "coefficients = [{:?}, {:?}, {:?}]", c[0], c[1], c[2]);
    let _ = writeln!(
        out,
        r#"input = {{ kind = "elevation", from = "{s}_gh", to = "{s}_elbow", reference = [0.0, 0.0, -1.0] }}"#
    );
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]
    use super::*;

    type M3 = [[f64; 3]; 3];

    fn mat_mul(a: &M3, b: &M3) -> M3 {
        let mut c = [[0.0; 3]; 3];
        for i in 0..3 {
            for j in 0..3 {
                c[i][j] = (0..3).map(|k| a[i][k] * b[k][j]).sum();
            }
        }
        c
    }

    fn mat_vec(a: &M3, v: [f64; 3]) -> [f64; 3] {
        [0, 1, 2].map(|i| (0..3).map(|k| a[i][k] * v[k]).sum())
    }

    fn axis_angle(a: [f64; 3], t: f64) -> M3 {
        let (s, c) = t.sin_cos();
        let v = 1.0 - c;
        let [x, y, z] = a;
        [
            [c + x * x * v, x * y * v - z * s, x * z * v + y * s],
            [y * x * v + z * s, c + y * y * v, y * z * v - x * s],
            [z * x * v - y * s, z * y * v + x * s, c + z * z * v],
        ]
    }

    /// A tiny URDF reader for the generator's own output: (xyz, axis) per joint.
    fn parse(urdf: &str) -> Vec<([f64; 3], Option<[f64; 3]>)> {
        let grab = |line: &str, key: &str| -> [f64; 3] {
            let start = line.find(&format!("{key}=\"")).unwrap() + key.len() + 2;
            let rest = &line[start..];
            let v: Vec<f64> = rest[..rest.find('"').unwrap()]
                .split_whitespace()
                .map(|t| t.parse().unwrap())
                .collect();
            [v[0], v[1], v[2]]
        };
        let mut joints = Vec::new();
        for line in urdf.lines() {
            if line.contains("<origin") {
                joints.push((grab(line, "xyz"), None));
            } else if line.contains("<axis") {
                joints.last_mut().unwrap().1 = Some(grab(line, "xyz"));
            }
        }
        joints
    }

    /// Positions of every joint child frame origin, for the joint angles q.
    fn fk(urdf: &str, q: &[f64]) -> Vec<[f64; 3]> {
        let mut r: M3 = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        let mut p = [0.0; 3];
        let mut qi = q.iter();
        let mut out = Vec::new();
        for (xyz, axis) in parse(urdf) {
            let d = mat_vec(&r, xyz);
            p = [p[0] + d[0], p[1] + d[1], p[2] + d[2]];
            if let Some(a) = axis {
                r = mat_mul(&r, &axis_angle(a, *qi.next().unwrap()));
            }
            out.push(p);
        }
        assert!(qi.next().is_none());
        out
    }

    #[test]
    fn left_arm_mirrors_right_arm() {
        let sizes = Sizes::from_mm(1100.0, 420.0, 310.0, 260.0);
        let right = urdf(&sizes, Side::Right).unwrap();
        let left = urdf(&sizes, Side::Left).unwrap();
        // A small deterministic LCG: no dependency needed.
        let mut state: u64 = 0x9E37_79B9_7F4A_7C15;
        let mut rand = || {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1);
            (state >> 11) as f64 / (1u64 << 53) as f64 * 4.0 - 2.0
        };
        for _ in 0..20 {
            let q: Vec<f64> = (0..8).map(|_| rand()).collect();
            let pr = fk(&right, &q);
            let pl = fk(&left, &q);
            assert_eq!(pr.len(), 10);
            for (a, b) in pr.iter().zip(&pl) {
                assert!((a[0] - b[0]).abs() < 1e-12);
                assert!((a[1] + b[1]).abs() < 1e-12);
                assert!((a[2] - b[2]).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn signs_of_right_arm_joints() {
        let right = urdf(&Sizes::default(), Side::Right).unwrap();
        let hand = |q: &[f64]| *fk(&right, q).last().unwrap();
        let rest = hand(&[0.0; 8]);
        assert!((rest[0]).abs() < 1e-12 && (rest[1] + 0.2).abs() < 1e-12);
        assert!((rest[2] - (1.2 - 0.63)).abs() < 1e-12);
        // Abduction moves the hand laterally (−y), flexion forward (+x),
        // negative elbow flexion moves the hand forward, elevation raises GH.
        assert!(hand(&[0.0, 0.0, 0.0, 0.5, 0.0, 0.0, 0.0, 0.0])[1] < rest[1]);
        assert!(hand(&[0.0, 0.0, 0.0, 0.0, 0.0, 0.5, 0.0, 0.0])[0] > 0.1);
        assert!(hand(&[0.0, 0.0, 0.0, 0.0, 0.0, 0.0, -0.5, 0.0])[0] > 0.1);
        let gh = fk(&right, &[0.3, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])[3];
        assert!(gh[2] > 1.2);
    }

    #[test]
    fn sizes_are_validated() {
        assert_eq!(Sizes::default().validate(), Ok(()));
        let bad = Sizes {
            forearm_length: f64::NAN,
            ..Sizes::default()
        };
        let err = bad.validate().unwrap_err();
        assert!(err.to_string().contains("forearm_length"));
        let narrow = Sizes {
            shoulder_breadth: 0.06,
            ..Sizes::default()
        };
        assert_eq!(
            narrow.validate(),
            Err(SizeError::BreadthTooSmall { value: 0.06 })
        );
        assert_eq!(
            Sizes::from_mm(1200.0, 400.0, 300.0, 250.0),
            Sizes::default()
        );
    }

    #[test]
    fn no_negative_zero_in_output() {
        let left = urdf(&Sizes::default(), Side::Left).unwrap();
        assert!(!left.contains("-0.000000000"));
    }

    /// The shipped files equal the generator's output. Run with
    /// `JOINTLY_BLESS=1` to rewrite them after changing the generator.
    #[test]
    fn shipped_files_equal_generator() {
        let sizes = Sizes::default();
        let files = [
            (
                "harmony-right.urdf",
                urdf(&sizes, Side::Right).unwrap(),
                RIGHT_URDF,
            ),
            (
                "harmony-left.urdf",
                urdf(&sizes, Side::Left).unwrap(),
                LEFT_URDF,
            ),
            (
                "harmony-right.toml",
                model_toml(Side::Right),
                RIGHT_MODEL_TOML,
            ),
            ("harmony-left.toml", model_toml(Side::Left), LEFT_MODEL_TOML),
            (
                "harmony-bimanual.urdf",
                bimanual_urdf(&sizes).unwrap(),
                BIMANUAL_URDF,
            ),
            (
                "harmony-bimanual.toml",
                bimanual_model_toml(false),
                BIMANUAL_MODEL_TOML,
            ),
            (
                "harmony-bimanual-symmetric.toml",
                bimanual_model_toml(true),
                BIMANUAL_SYMMETRIC_MODEL_TOML,
            ),
        ];
        let bless = std::env::var("JOINTLY_BLESS").is_ok_and(|v| v == "1");
        for (name, generated, shipped) in files {
            if bless {
                let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
                    .join("harmony")
                    .join(name);
                std::fs::write(path, &generated).unwrap();
            } else {
                assert_eq!(
                    generated, shipped,
                    "{name} differs from the generator; rerun with JOINTLY_BLESS=1"
                );
            }
        }
    }
}
