//! The independent reference of the CLI tests: a link's frame as the plain
//! product of the URDF's joint origins and motions (base → link), computed
//! from the parsed robot tree without jointly's chain.

use std::collections::HashMap;

use jointly::core::{JointKind, Robot};
use nalgebra::{Matrix3, Rotation3, Unit, Vector3};

#[derive(Clone, Copy)]
pub struct T {
    pub r: Matrix3<f64>,
    pub p: Vector3<f64>,
}

impl T {
    fn then(&self, o: &T) -> T {
        T {
            r: self.r * o.r,
            p: self.p + self.r * o.p,
        }
    }
}

/// A rigid transform (rotation, translation). from the URDF tree: base → link, each joint its
/// origin then its motion.
pub fn urdf_fk(robot: &Robot, base: &str, link: &str, q: &HashMap<String, f64>) -> T {
    let by_child: HashMap<&str, &jointly::core::Joint> =
        robot.joints.iter().map(|j| (j.child.as_str(), j)).collect();
    let mut path = Vec::new();
    let mut l = link;
    while l != base {
        let j = by_child[l];
        path.push(j);
        l = &j.parent;
    }
    let mut t = T {
        r: Matrix3::identity(),
        p: Vector3::zeros(),
    };
    for j in path.iter().rev() {
        t = t.then(&T {
            r: j.origin.rotation,
            p: j.origin.translation,
        });
        let v = q.get(&j.name).copied().unwrap_or(0.0);
        let axis = Unit::new_normalize(j.axis);
        let motion = match j.kind {
            JointKind::Revolute | JointKind::Continuous => T {
                r: *Rotation3::from_axis_angle(&axis, v).matrix(),
                p: Vector3::zeros(),
            },
            JointKind::Prismatic => T {
                r: Matrix3::identity(),
                p: axis.into_inner() * v,
            },
            _ => T {
                r: Matrix3::identity(),
                p: Vector3::zeros(),
            },
        };
        t = t.then(&motion);
    }
    t
}
