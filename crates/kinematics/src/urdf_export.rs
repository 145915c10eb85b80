//! URDF export: any chain written as URDF joints (origin, axis, limits), so a
//! calibrated model goes back to the tools that gave the nominal one.
//!
//! Each joint's transform is split into a fixed part before the motion, the
//! motion about (or along) a local axis, and a fixed part after it; URDF puts
//! the motion last, so each joint's origin is the previous joint's after-part
//! times its own before-part times its home offset. Direction -1 flips the axis.

use std::fmt::Write;

use glam::DAffine3;

use crate::description::rpy_from_rotation;
use crate::link::JointKind;
use crate::robot::Robot;

fn escape(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

fn origin_element(t: &DAffine3) -> String {
    let p = t.translation;
    let r = rpy_from_rotation(&t.matrix3);
    format!(
        "<origin xyz=\"{} {} {}\" rpy=\"{} {} {}\"/>",
        p.x, p.y, p.z, r[0], r[1], r[2]
    )
}

impl Robot {
    /// The robot as URDF text: links `base_link`, `link_1..n`, `flange`, `tool0`.
    /// Dynamics are not modelled: limit effort and velocity are written as 0.
    pub fn to_urdf(&self) -> String {
        let mut out = String::new();
        let _ = writeln!(out, "<?xml version=\"1.0\"?>");
        let _ = writeln!(
            out,
            "<!-- {} -->",
            escape(&self.source).replace("--", "- -")
        );
        let _ = writeln!(out, "<robot name=\"{}\">", escape(&self.name));
        let _ = writeln!(out, "  <link name=\"base_link\"/>");
        let mut after = self.base;
        let mut parent = "base_link".to_string();
        for (i, joint) in self.joints.iter().enumerate() {
            let (before, axis, next_after) = joint.motion_split();
            let home = match joint.kind {
                JointKind::Revolute => DAffine3::from_axis_angle(axis, joint.offset),
                JointKind::Prismatic => DAffine3::from_translation(axis * joint.offset),
            };
            let origin = after * before * home;
            let axis = axis * joint.direction.signum();
            let child = format!("link_{}", i + 1);
            let kind = match joint.kind {
                JointKind::Revolute => "revolute",
                JointKind::Prismatic => "prismatic",
            };
            let _ = writeln!(out, "  <link name=\"{child}\"/>");
            let _ = writeln!(
                out,
                "  <joint name=\"{}\" type=\"{kind}\">\n    <parent link=\"{parent}\"/>\n    <child link=\"{child}\"/>\n    {}\n    <axis xyz=\"{} {} {}\"/>\n    <limit lower=\"{}\" upper=\"{}\" effort=\"0\" velocity=\"0\"/>\n  </joint>",
                escape(&joint.name),
                origin_element(&origin),
                axis.x,
                axis.y,
                axis.z,
                joint.limits.0,
                joint.limits.1
            );
            after = next_after;
            parent = child;
        }
        for (name, link, t) in [
            ("flange_fixed", "flange", after),
            ("tool_fixed", "tool0", self.tool),
        ] {
            let _ = writeln!(out, "  <link name=\"{link}\"/>");
            let _ = writeln!(
                out,
                "  <joint name=\"{name}\" type=\"fixed\">\n    <parent link=\"{parent}\"/>\n    <child link=\"{link}\"/>\n    {}\n  </joint>",
                origin_element(&t)
            );
            parent = link.to_string();
        }
        let _ = writeln!(out, "</robot>");
        out
    }
}

#[cfg(test)]
mod tests {
    use crate::{BUILTIN_NAMES, Geometry, Robot, builtin};
    use glam::{DAffine3, DVec3};

    #[test]
    fn export_then_import_keeps_the_kinematics() {
        let mut robots: Vec<Robot> = BUILTIN_NAMES.iter().map(|n| builtin(n).unwrap()).collect();
        // A calibrated-looking model: Hayati joint, flipped direction, base and tool.
        let mut odd = builtin("ur10").unwrap();
        odd.joints[1].geometry = Geometry::Hayati {
            d: 0.001,
            a: -0.612,
            alpha: 0.0002,
            beta: -0.0003,
        };
        odd.joints[2].direction = -1.0;
        odd.joints[3].offset = 0.01;
        odd.base =
            DAffine3::from_translation(DVec3::new(2.0, -1.0, 0.3)) * DAffine3::from_rotation_z(2.0);
        odd.tool =
            DAffine3::from_translation(DVec3::new(0.0, 0.01, 0.1)) * DAffine3::from_rotation_x(0.2);
        robots.push(odd);
        for robot in robots {
            let back = Robot::from_urdf(&robot.to_urdf(), "export.urdf", None).unwrap();
            assert_eq!(back.dof(), robot.dof());
            for k in 0..50 {
                let q: Vec<f64> = (0..robot.dof())
                    .map(|i| ((k * 7 + i * 3) as f64).sin() * 2.0)
                    .collect();
                let (a, b) = (robot.fk(&q).unwrap(), back.fk(&q).unwrap());
                assert!(a.abs_diff_eq(b, 1e-12), "{}: {a:?} vs {b:?}", robot.name);
            }
            for (a, b) in robot.joints.iter().zip(&back.joints) {
                assert_eq!(a.limits, b.limits);
            }
        }
    }
}
