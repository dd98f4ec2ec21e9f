//! Reading a URDF (with urdf-rs) into a [`jointly_core::Robot`].
//!
//! Conventions and choices:
//! - joint kinds revolute, continuous, prismatic, fixed are kept; floating,
//!   planar and spherical become [`JointKind::Unsupported`] (an error only
//!   when such a joint is on the chosen chain);
//! - a missing `<axis>` is the URDF default `1 0 0` (urdf-rs applies it);
//! - urdf-rs reads a missing `<limit>` as `lower = upper = 0`: continuous
//!   joints are always unlimited; a revolute or prismatic joint with
//!   `lower = upper = 0` gets a warning and is treated as unlimited;
//! - velocity `0` (or missing `<limit>`) means no velocity limit;
//! - NaN anywhere, and infinite origins, axes or limits, are errors naming
//!   the joint (URDF ≥ 1.2 files may omit limits: urdf-rs then reads ±inf,
//!   which means unlimited);
//! - `<mimic>` is kept on the joint (multiplier default 1, offset default 0).

use std::path::Path;

use jointly_core::warning::Range;
use jointly_core::{Frame, Joint, JointKind, Limits, Mimic, Robot, Warning};

use crate::error::{LoadError, LoadErrorKind, one_line};

/// A robot read from a URDF, with the warnings found while reading it.
#[derive(Debug, Clone)]
pub struct UrdfRobot {
    /// The robot tree (validated).
    pub robot: Robot,
    /// Warnings (missing limits, contradictory mimic limits, skipped
    /// elements); those naming a joint are kept by a model only when the
    /// joint is on its chain.
    pub warnings: Vec<Warning>,
}

/// Reads and validates a URDF file.
///
/// # Errors
/// A missing or unreadable file, or any error of [`read_urdf_str`].
pub fn read_urdf_file(path: &Path) -> Result<UrdfRobot, LoadError> {
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path)
        .map_err(|e| LoadError::new(&file, LoadErrorKind::Io(e.to_string())))?;
    read_urdf_str(&text, &file)
}

/// Reads and validates a URDF from a string; `file` names it in errors.
///
/// # Errors
/// Empty or malformed XML, an unknown joint type, NaN/inf numbers, and every
/// error of [`Robot::validate`] (unknown links, duplicate joints, link
/// cycles, zero axes, inverted limits, mimic of an unknown joint, mimic
/// cycles), each naming the file and the element.
///
/// # Examples
/// ```
/// let urdf = r#"<robot name="r">
///   <link name="a"/><link name="b"/>
///   <joint name="j" type="continuous"><parent link="a"/><child link="b"/></joint>
/// </robot>"#;
/// let r = jointly_urdf::read_urdf_str(urdf, "r.urdf")?;
/// assert_eq!(r.robot.joints[0].axis, nalgebra::Vector3::x()); // URDF default axis
/// # Ok::<(), jointly_urdf::LoadError>(())
/// ```
pub fn read_urdf_str(text: &str, file: &str) -> Result<UrdfRobot, LoadError> {
    let err = |kind| LoadError::new(file, kind);
    if text.trim().is_empty() {
        return Err(err(LoadErrorKind::Empty));
    }
    let parsed = urdf_rs::read_from_string(text).map_err(|e| err(map_urdf_error(text, &e)))?;
    let v12 = urdf_version_at_least_1_2(parsed.version.as_deref());
    let mut robot = Robot::new(&parsed.name);
    let mut warnings = Vec::new();
    for l in &parsed.links {
        robot.links.push(l.name.clone());
    }
    for j in &parsed.joints {
        let joint = convert_joint(j, v12, &mut warnings).map_err(err)?;
        robot.joints.push(joint);
    }
    robot.validate().map_err(|e| err(LoadErrorKind::from(e)))?;
    mimic_range_warnings(&robot, &mut warnings);
    Ok(UrdfRobot { robot, warnings })
}

fn urdf_version_at_least_1_2(v: Option<&str>) -> bool {
    let Some((maj, min)) = v.and_then(|s| s.trim().split_once('.')) else {
        return false;
    };
    match (maj.parse::<u32>(), min.parse::<u32>()) {
        (Ok(a), Ok(b)) => (a, b) >= (1, 2),
        _ => false,
    }
}

fn convert_joint(
    j: &urdf_rs::Joint,
    v12: bool,
    warnings: &mut Vec<Warning>,
) -> Result<Joint, LoadErrorKind> {
    use urdf_rs::JointType as T;
    let kind = match j.joint_type {
        T::Revolute => JointKind::Revolute,
        T::Continuous => JointKind::Continuous,
        T::Prismatic => JointKind::Prismatic,
        T::Fixed => JointKind::Fixed,
        T::Floating => JointKind::Unsupported("floating".into()),
        T::Planar => JointKind::Unsupported("planar".into()),
        T::Spherical => JointKind::Unsupported("spherical".into()),
    };
    let non_finite = |field: &str| LoadErrorKind::NonFinite {
        item: format!("joint '{}'", j.name),
        field: field.to_string(),
    };
    let finite3 = |v: &[f64; 3]| v.iter().all(|x| x.is_finite());
    if !finite3(&j.origin.xyz) {
        return Err(non_finite("origin xyz"));
    }
    if !finite3(&j.origin.rpy) {
        return Err(non_finite("origin rpy"));
    }
    if !finite3(&j.axis.xyz) {
        return Err(non_finite("axis"));
    }
    let l = &j.limit;
    if l.lower.is_nan() || l.upper.is_nan() {
        return Err(non_finite("limit"));
    }
    if l.velocity.is_nan() {
        return Err(non_finite("velocity limit"));
    }
    if !v12 && (l.lower.is_infinite() || l.upper.is_infinite()) {
        return Err(non_finite("limit"));
    }
    if !v12 && l.velocity.is_infinite() {
        return Err(non_finite("velocity limit"));
    }
    let velocity = if l.velocity == 0.0 {
        f64::INFINITY
    } else {
        l.velocity
    };
    let limits = match kind {
        JointKind::Continuous => Limits {
            velocity,
            ..Limits::UNLIMITED
        },
        JointKind::Revolute | JointKind::Prismatic if l.lower == 0.0 && l.upper == 0.0 => {
            warnings.push(Warning::NoLimits {
                joint: j.name.clone(),
            });
            Limits {
                velocity,
                ..Limits::UNLIMITED
            }
        }
        JointKind::Revolute | JointKind::Prismatic => Limits {
            lower: l.lower,
            upper: l.upper,
            velocity,
        },
        _ => Limits::UNLIMITED,
    };
    let mimic = j.mimic.as_ref().map(|m| Mimic {
        joint: m.joint.clone(),
        multiplier: m.multiplier.unwrap_or(1.0),
        offset: m.offset.unwrap_or(0.0),
    });
    if let Some(m) = &mimic
        && !(m.multiplier.is_finite() && m.offset.is_finite())
    {
        return Err(non_finite("mimic multiplier or offset"));
    }
    Ok(Joint {
        name: j.name.clone(),
        kind,
        parent: j.parent.link.clone(),
        child: j.child.link.clone(),
        origin: Frame::from_xyz_rpy(j.origin.xyz.0, j.origin.rpy.0),
        axis: nalgebra::Vector3::new(j.axis.xyz[0], j.axis.xyz[1], j.axis.xyz[2]),
        limits,
        mimic,
    })
}

/// Warns when a mimic joint's own limits do not contain the range of its
/// source mapped through `multiplier · source + offset` (the Robotiq 2F-85
/// inner fingers: multiplier −1, source 0…0.8, own limits [0, 0.8757]).
fn mimic_range_warnings(robot: &Robot, warnings: &mut Vec<Warning>) {
    for j in &robot.joints {
        let Some(m) = &j.mimic else { continue };
        let Some(src) = robot.joint(&m.joint) else {
            continue;
        };
        if !j.kind.is_movable() || !src.kind.is_movable() {
            continue;
        }
        if !(j.limits.is_bounded() && src.limits.is_bounded()) {
            continue;
        }
        let a = m.multiplier * src.limits.lower + m.offset;
        let b = m.multiplier * src.limits.upper + m.offset;
        let (lo, hi) = (a.min(b), a.max(b));
        let tol = 1e-9;
        if lo < j.limits.lower - tol || hi > j.limits.upper + tol {
            let angular = j.kind.is_angular();
            warnings.push(Warning::MimicLimitsContradict {
                joint: j.name.clone(),
                source: m.joint.clone(),
                multiplier: m.multiplier,
                own: Range {
                    lower: j.limits.lower,
                    upper: j.limits.upper,
                    angular,
                },
                implied: Range {
                    lower: lo,
                    upper: hi,
                    angular,
                },
            });
        }
    }
}

/// Maps a urdf-rs error to ours, recognising unknown joint types and naming
/// the joint when it can be found in the text.
fn map_urdf_error(text: &str, e: &urdf_rs::UrdfError) -> LoadErrorKind {
    let msg = one_line(&e.to_string());
    if msg.contains("unknown variant") && msg.contains("revolute") {
        // serde: "unknown variant `foo`, expected one of `revolute`, ..."
        let bad = msg
            .split("unknown variant `")
            .nth(1)
            .and_then(|s| s.split('`').next())
            .unwrap_or("?")
            .to_string();
        let joint = find_joint_with_type(text, &bad).unwrap_or_else(|| "?".into());
        return LoadErrorKind::UnknownJointType {
            joint,
            detail: format!(
                " '{bad}' (expected revolute, continuous, prismatic, fixed, floating, planar or spherical)"
            ),
        };
    }
    LoadErrorKind::Xml(msg)
}

/// Finds `<joint name="X" type="bad">` (attributes in any order) in raw XML.
fn find_joint_with_type(text: &str, bad: &str) -> Option<String> {
    for chunk in text.split("<joint").skip(1) {
        let head = chunk.split('>').next().unwrap_or("");
        let ty = attr(head, "type");
        if ty.as_deref() == Some(bad) {
            return attr(head, "name");
        }
    }
    None
}

fn attr(head: &str, name: &str) -> Option<String> {
    for quote in ['"', '\''] {
        let pat = format!("{name}={quote}");
        let mut rest = head;
        while let Some(i) = rest.find(&pat) {
            let before = rest[..i].chars().last();
            let after = &rest[i + pat.len()..];
            if before.is_none_or(|c| c.is_whitespace()) {
                return after.split(quote).next().map(str::to_string);
            }
            rest = after;
        }
    }
    None
}
