//! The URDF reader against an independent one: on every URDF of the
//! repository that urdf-rs reads (fixtures, shipped models, the public
//! robots of `tests/data`), jointly reads the same links and the same joints
//! (kind, parent, child, origin, axis, limits, mimic), and on every URDF
//! urdf-rs rejects for an element IK does not use, jointly still loads.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::{Path, PathBuf};

use jointly_core::{Frame, JointKind, Limits};
use jointly_urdf::read_urdf_str;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// Every `.urdf` under `dir` (not recursing into `bad/` directories).
fn urdfs(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries {
        let p = e.unwrap().path();
        if p.is_dir() {
            if !matches!(
                p.file_name().and_then(|n| n.to_str()),
                Some("bad" | "target" | "bad_inputs")
            ) {
                urdfs(&p, out);
            }
        } else if p.extension().is_some_and(|x| x == "urdf") {
            out.push(p);
        }
    }
}

fn all_urdfs() -> Vec<PathBuf> {
    let mut v = Vec::new();
    for d in ["crates/jointly-urdf/tests/fixtures", "models", "tests/data"] {
        urdfs(&root().join(d), &mut v);
    }
    v.sort();
    v
}

/// What urdf-rs's joint means under jointly's documented conventions.
fn expected_limits(j: &urdf_rs::Joint, kind: &JointKind) -> Limits {
    let l = &j.limit;
    let velocity = if l.velocity == 0.0 {
        f64::INFINITY
    } else {
        l.velocity
    };
    match kind {
        JointKind::Continuous => Limits {
            velocity,
            ..Limits::UNLIMITED
        },
        JointKind::Revolute | JointKind::Prismatic if l.lower == 0.0 && l.upper == 0.0 => Limits {
            velocity,
            ..Limits::UNLIMITED
        },
        JointKind::Revolute | JointKind::Prismatic => Limits {
            lower: l.lower,
            upper: l.upper,
            velocity,
        },
        _ => Limits::UNLIMITED,
    }
}

#[test]
fn joints_read_equal_urdf_rs_on_every_urdf_it_reads() {
    let files = all_urdfs();
    assert!(files.len() >= 15, "{} URDFs found", files.len());
    let mut compared = 0;
    let mut joints = 0;
    for path in &files {
        let text = std::fs::read_to_string(path).unwrap();
        let name = path.display().to_string();
        let ours = read_urdf_str(&text, &name)
            .unwrap_or_else(|e| panic!("jointly rejects {name}: {e}"))
            .robot;
        let Ok(theirs) = urdf_rs::read_from_string(&text) else {
            // urdf-rs rejects it (the iCub's empty <texture/>, Romeo's
            // meshes): jointly reading it is the point.
            continue;
        };
        compared += 1;
        let links: Vec<&str> = theirs.links.iter().map(|l| l.name.as_str()).collect();
        assert_eq!(ours.links, links, "{name}: links");
        assert_eq!(
            ours.joints.len(),
            theirs.joints.len(),
            "{name}: joint count"
        );
        assert_eq!(ours.name, theirs.name, "{name}: robot name");
        for (a, b) in ours.joints.iter().zip(&theirs.joints) {
            joints += 1;
            let at = format!("{name}: joint '{}'", b.name);
            assert_eq!(a.name, b.name, "{at}");
            use urdf_rs::JointType as T;
            let kind = match b.joint_type {
                T::Revolute => JointKind::Revolute,
                T::Continuous => JointKind::Continuous,
                T::Prismatic => JointKind::Prismatic,
                T::Fixed => JointKind::Fixed,
                T::Floating => JointKind::Unsupported("floating".into()),
                T::Planar => JointKind::Unsupported("planar".into()),
                T::Spherical => JointKind::Unsupported("spherical".into()),
            };
            assert_eq!(a.kind, kind, "{at}");
            assert_eq!(a.parent, b.parent.link, "{at}");
            assert_eq!(a.child, b.child.link, "{at}");
            let origin = Frame::from_xyz_rpy(b.origin.xyz.0, b.origin.rpy.0);
            assert_eq!(a.origin.translation, origin.translation, "{at}");
            assert!(
                (a.origin.rotation - origin.rotation).abs().max() < 1e-15,
                "{at}: {:?} vs {:?}",
                a.origin.rotation,
                origin.rotation
            );
            assert_eq!(a.axis.as_slice(), &b.axis.xyz.0[..], "{at}");
            assert_eq!(a.limits, expected_limits(b, &kind), "{at}");
            let mimic = b.mimic.as_ref().map(|m| {
                (
                    m.joint.clone(),
                    m.multiplier.unwrap_or(1.0),
                    m.offset.unwrap_or(0.0),
                )
            });
            let ours_mimic = a
                .mimic
                .as_ref()
                .map(|m| (m.joint.clone(), m.multiplier, m.offset));
            assert_eq!(ours_mimic, mimic, "{at}");
        }
    }
    // Most files are compared; the public ones urdf-rs rejects are not.
    assert!(
        compared + 2 >= files.len(),
        "{compared} of {} compared",
        files.len()
    );
    assert!(joints > 200, "{joints} joints compared");
}
