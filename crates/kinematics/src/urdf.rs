//! URDF import for serial chains.
//!
//! Each movable joint becomes a [`Geometry::Origin`] joint (its `<origin>` and
//! `<axis>`), fixed joints fold into the next movable joint's origin, and fixed
//! joints after the last movable one become the tool transform. Continuous
//! joints get limits of ±2 pi.

use std::collections::HashMap;
use std::f64::consts::TAU;
use std::path::Path;

use glam::{DAffine3, DVec3};

use crate::description::{DescriptionError, rotation_from_rpy};
use crate::link::{Geometry, Joint, JointKind};
use crate::robot::Robot;

impl Robot {
    /// Read a URDF file as a serial chain from its root link to its single leaf
    /// (or to `tip` when the tree branches).
    pub fn from_urdf_file(path: &Path, tip: Option<&str>) -> Result<Robot, DescriptionError> {
        let text = crate::description::read_description(path)?;
        Robot::from_urdf(&text, &path.display().to_string(), tip)
    }

    /// Parse URDF text; `path` labels errors.
    pub fn from_urdf(text: &str, path: &str, tip: Option<&str>) -> Result<Robot, DescriptionError> {
        let fail = |message: String| DescriptionError::Robot {
            path: path.to_string(),
            message,
        };
        let urdf = urdf_rs::read_from_string(text).map_err(|e| DescriptionError::Syntax {
            path: path.to_string(),
            message: e
                .to_string()
                .split_whitespace()
                .collect::<Vec<_>>()
                .join(" "),
        })?;
        let mut by_child: HashMap<&str, &urdf_rs::Joint> = HashMap::new();
        for j in &urdf.joints {
            if let Some(first) = by_child.insert(j.child.link.as_str(), j) {
                return Err(fail(format!(
                    "link `{}` is the child of two joints (`{}` and `{}`): not a tree",
                    j.child.link, first.name, j.name
                )));
            }
        }
        let roots: Vec<&str> = urdf
            .links
            .iter()
            .map(|l| l.name.as_str())
            .filter(|name| !by_child.contains_key(name))
            .collect();
        let [root] = roots[..] else {
            return Err(fail(format!(
                "expected one root link, found {}: {}",
                roots.len(),
                roots.join(", ")
            )));
        };
        // The chain of joints from the root to the tip, in order.
        let tip = match tip {
            Some(tip) => tip.to_string(),
            None => {
                let mut link = root.to_string();
                // A walk down a tree meets each joint once; more steps mean a cycle.
                let mut steps = 0;
                loop {
                    steps += 1;
                    if steps > urdf.joints.len() + 1 {
                        return Err(fail(format!(
                            "the joints form a cycle through link `{link}`"
                        )));
                    }
                    let children: Vec<&urdf_rs::Joint> = urdf
                        .joints
                        .iter()
                        .filter(|j| j.parent.link == link)
                        .collect();
                    match children[..] {
                        [] => break link,
                        [only] => link = only.child.link.clone(),
                        _ => {
                            return Err(fail(format!(
                                "the tree branches at link `{link}` ({} child joints): name the tip link",
                                children.len()
                            )));
                        }
                    }
                }
            }
        };
        let mut chain = Vec::new();
        let mut link = tip.as_str();
        while link != root {
            let joint = by_child
                .get(link)
                .ok_or_else(|| fail(format!("link `{link}` is not connected to `{root}`")))?;
            if chain.len() > urdf.joints.len() {
                return Err(fail(format!(
                    "the joints form a cycle through link `{link}`"
                )));
            }
            chain.push(*joint);
            link = joint.parent.link.as_str();
        }
        chain.reverse();

        let mut joints = Vec::new();
        let mut pending = DAffine3::IDENTITY;
        for j in chain {
            let fail_joint = |message: String| fail(format!("joint `{}`: {message}", j.name));
            let local = pose(&j.origin).map_err(fail_joint)?;
            let origin = pending * local;
            let kind = match j.joint_type {
                urdf_rs::JointType::Fixed => {
                    pending = origin;
                    continue;
                }
                urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous => {
                    JointKind::Revolute
                }
                urdf_rs::JointType::Prismatic => JointKind::Prismatic,
                ref other => {
                    return Err(fail(format!(
                        "joint `{}`: {other:?} joints are not serial-chain joints",
                        j.name
                    )));
                }
            };
            let axis = DVec3::from_array(j.axis.xyz.0);
            if !axis.is_finite() || axis.length() < 1e-9 {
                return Err(fail(format!(
                    "joint `{}`: axis {:?} is not a direction",
                    j.name, j.axis.xyz.0
                )));
            }
            let limits = if j.joint_type == urdf_rs::JointType::Continuous {
                (-TAU, TAU)
            } else {
                (j.limit.lower, j.limit.upper)
            };
            if !(limits.0.is_finite() && limits.1.is_finite() && limits.0 < limits.1) {
                return Err(fail(format!(
                    "joint `{}`: limits [{}, {}] are not a finite range",
                    j.name, limits.0, limits.1
                )));
            }
            joints.push(Joint {
                name: j.name.clone(),
                kind,
                geometry: Geometry::Origin {
                    origin,
                    axis: axis.normalize(),
                },
                offset: 0.0,
                direction: 1.0,
                limits,
            });
            pending = DAffine3::IDENTITY;
        }
        if joints.is_empty() {
            return Err(fail(
                "no movable joints between the root and the tip".into(),
            ));
        }
        let robot = Robot {
            name: urdf.name.clone(),
            source: format!("URDF {path}, chain {root} -> {tip}"),
            joints,
            base: DAffine3::IDENTITY,
            tool: pending,
        };
        robot
            .check_description()
            .map_err(|(joint, message)| match joint {
                0 => fail(message),
                j => fail(format!("joint `{}`: {message}", robot.joints[j - 1].name)),
            })?;
        Ok(robot)
    }
}

/// An `<origin>`, refused when a number is not finite.
fn pose(p: &urdf_rs::Pose) -> Result<DAffine3, String> {
    if let Some(v) = p.xyz.0.iter().chain(&p.rpy.0).find(|v| !v.is_finite()) {
        return Err(format!("<origin> has {v}, not a finite number"));
    }
    Ok(DAffine3 {
        matrix3: rotation_from_rpy(p.rpy.0),
        translation: DVec3::from_array(p.xyz.0),
    })
}
