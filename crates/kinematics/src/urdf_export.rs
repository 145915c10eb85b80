//! URDF export through urdf-rs: any chain written as URDF joints (origin,
//! axis, limits), and a calibrated robot written into the URDF its nominal
//! model came from, so it goes back to the tools that gave the nominal one.
//!
//! Each joint's transform is split into a fixed part before the motion, the
//! motion about (or along) a local axis, and a fixed part after it; URDF puts
//! the motion last, so each joint's origin is the previous joint's after-part
//! times its own before-part times its home offset. Direction -1 flips the axis.

use glam::DAffine3;
use urdf_rs::{Axis, JointLimit, JointType, LinkName, Pose, Vec3};

use crate::description::{DescriptionError, rpy_from_rotation};
use crate::link::{Geometry, JointKind};
use crate::robot::Robot;

fn pose_of(t: &DAffine3) -> Pose {
    Pose {
        xyz: Vec3(t.translation.to_array()),
        rpy: Vec3(rpy_from_rotation(&t.matrix3)),
    }
}

fn link(name: &str) -> urdf_rs::Link {
    urdf_rs::Link {
        name: name.into(),
        inertial: Default::default(),
        visual: Vec::new(),
        collision: Vec::new(),
    }
}

fn joint(
    name: &str,
    kind: JointType,
    (parent, child): (&str, &str),
    origin: &DAffine3,
) -> urdf_rs::Joint {
    urdf_rs::Joint {
        name: name.into(),
        joint_type: kind,
        origin: pose_of(origin),
        parent: LinkName {
            link: parent.into(),
        },
        child: LinkName { link: child.into() },
        axis: Axis::default(),
        limit: JointLimit::default(),
        calibration: None,
        dynamics: None,
        mimic: None,
        safety_controller: None,
    }
}

/// Joint `joint`'s origin with its home offset folded in (URDF has no offset).
fn home(joint: &crate::link::Joint, before: DAffine3, axis: glam::DVec3) -> DAffine3 {
    let home = match joint.kind {
        JointKind::Revolute => DAffine3::from_axis_angle(axis, joint.offset),
        JointKind::Prismatic => DAffine3::from_translation(axis * joint.offset),
    };
    before * home
}

fn written(urdf: &urdf_rs::Robot, label: &str) -> Result<String, DescriptionError> {
    let text = urdf_rs::write_to_string(urdf).map_err(|e| DescriptionError::Robot {
        path: label.into(),
        message: format!("cannot be written as URDF: {e}"),
    })?;
    Ok(format!("<?xml version=\"1.0\"?>\n{text}\n"))
}

impl Robot {
    /// The robot as URDF text: links `base_link`, `link_1..n`, `flange`, `tool0`.
    /// Limits carry no effort or velocity (0: a description has none), and
    /// links no inertials (a description's masses have no inertia tensor).
    pub fn to_urdf(&self) -> String {
        let mut urdf = urdf_rs::Robot {
            name: self.name.clone(),
            version: None,
            links: vec![link("base_link")],
            joints: Vec::new(),
            materials: Vec::new(),
        };
        let mut after = self.base;
        let mut parent = "base_link".to_string();
        for (i, j) in self.joints.iter().enumerate() {
            let (before, axis, next_after) = j.motion_split();
            let child = format!("link_{}", i + 1);
            let kind = match j.kind {
                JointKind::Revolute => JointType::Revolute,
                JointKind::Prismatic => JointType::Prismatic,
            };
            let mut written = joint(
                &j.name,
                kind,
                (&parent, &child),
                &(after * home(j, before, axis)),
            );
            written.axis = Axis {
                xyz: Vec3((axis * j.direction.signum()).to_array()),
            };
            written.limit.lower = j.limits.0;
            written.limit.upper = j.limits.1;
            urdf.links.push(link(&child));
            urdf.joints.push(written);
            after = next_after;
            parent = child;
        }
        for (name, child, t) in [
            ("flange_fixed", "flange", after),
            ("tool_fixed", "tool0", self.tool),
        ] {
            urdf.links.push(link(child));
            urdf.joints
                .push(joint(name, JointType::Fixed, (&parent, child), &t));
            parent = child.to_string();
        }
        // Built from plain names and finite numbers: serialising cannot fail.
        written(&urdf, &self.name).expect("a robot's URDF serialises")
    }

    /// `original` (the URDF this robot's nominal model was read from, with
    /// `tip` as there) with this robot's calibrated joints: each movable
    /// joint's origin (its home offset folded in) and axis change; names,
    /// links with their inertials, meshes and materials, limits with effort
    /// and velocity, mimic and fixed joints pass through as read. `label`
    /// names the original in errors.
    pub fn calibrated_urdf(
        &self,
        original: &str,
        label: &str,
        tip: Option<&str>,
    ) -> Result<String, DescriptionError> {
        let fail = |message: String| DescriptionError::Robot {
            path: label.into(),
            message,
        };
        let nominal = Robot::from_urdf(original, label, tip)?;
        if nominal.joint_kinds() != self.joint_kinds()
            || nominal
                .joints
                .iter()
                .zip(&self.joints)
                .any(|(a, b)| a.name != b.name)
        {
            return Err(fail(format!(
                "is not the description `{}` was calibrated from (its joints differ)",
                self.name
            )));
        }
        let mut urdf = urdf_rs::read_from_string(original).map_err(|e| fail(e.to_string()))?;
        let names: Vec<&str> = self.joints.iter().map(|j| j.name.as_str()).collect();
        // Fixed joints before a movable one were folded into its origin on
        // reading; they stay, and the movable joint takes what remains.
        let mut folded = std::collections::HashMap::new();
        for (nominal_joint, calibrated) in nominal.joints.iter().zip(&self.joints) {
            let (Geometry::Origin { origin: read, .. }, Geometry::Origin { origin, axis }) =
                (nominal_joint.geometry, calibrated.geometry)
            else {
                return Err(fail(format!(
                    "joint `{}` is not a URDF origin joint in the calibrated robot",
                    calibrated.name
                )));
            };
            let local = urdf
                .joints
                .iter()
                .find(|j| j.name == calibrated.name)
                .map(|j| crate::urdf::pose(&j.origin))
                .transpose()
                .map_err(fail)?
                .unwrap_or(DAffine3::IDENTITY);
            // read = pending * local, so pending = read * local^-1.
            let pending = read * local.inverse();
            let new_local = pending.inverse() * home(calibrated, origin, axis);
            folded.insert(
                calibrated.name.clone(),
                (new_local, axis * calibrated.direction.signum()),
            );
        }
        for j in urdf
            .joints
            .iter_mut()
            .filter(|j| names.contains(&j.name.as_str()))
        {
            let (origin, axis) = folded[&j.name];
            j.origin = pose_of(&origin);
            j.axis = Axis {
                xyz: Vec3(axis.to_array()),
            };
        }
        written(&urdf, label)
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
