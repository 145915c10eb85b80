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
use crate::mass::{LinkMass, Masses};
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
        let tree = Tree::of(&urdf).map_err(fail)?;
        let tip = match tip {
            Some(tip) => tip.to_string(),
            None => tree.only_leaf(&urdf).map_err(fail)?,
        };
        let chain = tree.chain_to(&tip, urdf.joints.len()).map_err(fail)?;
        let (joints, tool) = serial_joints(&chain).map_err(fail)?;
        let links = chain_masses(&urdf, &chain).map_err(fail)?;
        let robot = Robot {
            name: urdf.name.clone(),
            source: format!("URDF {path}, chain {} -> {tip}", tree.root),
            joints,
            base: DAffine3::IDENTITY,
            tool,
            masses: Masses {
                links,
                payload: None,
            },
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
pub(crate) fn pose(p: &urdf_rs::Pose) -> Result<DAffine3, String> {
    if let Some(v) = p.xyz.0.iter().chain(&p.rpy.0).find(|v| !v.is_finite()) {
        return Err(format!("<origin> has {v}, not a finite number"));
    }
    Ok(DAffine3 {
        matrix3: rotation_from_rpy(p.rpy.0),
        translation: DVec3::from_array(p.xyz.0),
    })
}

/// A URDF's joint tree: each link's parent joint, and the one root link.
struct Tree<'a> {
    by_child: HashMap<&'a str, &'a urdf_rs::Joint>,
    root: &'a str,
}

impl<'a> Tree<'a> {
    fn of(urdf: &'a urdf_rs::Robot) -> Result<Tree<'a>, String> {
        let mut by_child: HashMap<&str, &urdf_rs::Joint> = HashMap::new();
        for j in &urdf.joints {
            if let Some(first) = by_child.insert(j.child.link.as_str(), j) {
                return Err(format!(
                    "link `{}` is the child of two joints (`{}` and `{}`): not a tree",
                    j.child.link, first.name, j.name
                ));
            }
        }
        let roots: Vec<&str> = urdf
            .links
            .iter()
            .map(|l| l.name.as_str())
            .filter(|name| !by_child.contains_key(name))
            .collect();
        let [root] = roots[..] else {
            return Err(format!(
                "expected one root link, found {}: {}",
                roots.len(),
                roots.join(", ")
            ));
        };
        Ok(Tree { by_child, root })
    }

    /// The tip when none is named: the end of the only path down from the root.
    fn only_leaf(&self, urdf: &urdf_rs::Robot) -> Result<String, String> {
        let mut link = self.root.to_string();
        // A walk down a tree meets each joint once; more steps mean a cycle.
        let mut steps = 0;
        loop {
            steps += 1;
            if steps > urdf.joints.len() + 1 {
                return Err(format!("the joints form a cycle through link `{link}`"));
            }
            let children: Vec<&urdf_rs::Joint> = urdf
                .joints
                .iter()
                .filter(|j| j.parent.link == link)
                .collect();
            match children[..] {
                [] => return Ok(link),
                [only] => link = only.child.link.clone(),
                _ => {
                    return Err(format!(
                        "the tree branches at link `{link}` ({} child joints): name the tip link",
                        children.len()
                    ));
                }
            }
        }
    }

    /// The joints from the root to `tip`, in order (`joints` bounds the walk).
    fn chain_to(&self, tip: &str, joints: usize) -> Result<Vec<&'a urdf_rs::Joint>, String> {
        let mut chain = Vec::new();
        let mut link = tip;
        while link != self.root {
            let joint = self
                .by_child
                .get(link)
                .ok_or_else(|| format!("link `{link}` is not connected to `{}`", self.root))?;
            if chain.len() > joints {
                return Err(format!("the joints form a cycle through link `{link}`"));
            }
            chain.push(*joint);
            link = joint.parent.link.as_str();
        }
        chain.reverse();
        Ok(chain)
    }
}

/// Per movable joint, the mass it moves: its child link's `<inertial>` and
/// those of the links fixed to it, lumped in its frame (`None` when the
/// chain's links carry no mass). Links before the first movable joint load
/// none. An inertial with mass needs a positive-definite inertia.
fn chain_masses(
    urdf: &urdf_rs::Robot,
    chain: &[&urdf_rs::Joint],
) -> Result<Option<Vec<LinkMass>>, String> {
    // Every link's inertial is checked, used or not: a bad number is a bad file.
    for link in &urdf.links {
        let inertial = &link.inertial;
        let mass = inertial.mass.value;
        if !(mass.is_finite() && mass >= 0.0) {
            return Err(format!("link `{}`: mass {mass} is not a mass", link.name));
        }
        pose(&inertial.origin).map_err(|m| format!("link `{}`: inertial: {m}", link.name))?;
        if mass > 0.0 {
            check_inertia(&inertial.inertia).map_err(|m| format!("link `{}`: {m}", link.name))?;
        }
    }
    let mut parts: Vec<Vec<(f64, DAffine3, [f64; 3])>> = Vec::new();
    let mut since = DAffine3::IDENTITY;
    for j in chain {
        if j.joint_type == urdf_rs::JointType::Fixed {
            if parts.is_empty() {
                continue;
            }
            since *= pose(&j.origin).map_err(|m| format!("joint `{}`: {m}", j.name))?;
        } else {
            parts.push(Vec::new());
            since = DAffine3::IDENTITY;
        }
        let Some(link) = urdf.links.iter().find(|l| l.name == j.child.link) else {
            continue;
        };
        if let Some(moved) = parts.last_mut() {
            moved.push((link.inertial.mass.value, since, link.inertial.origin.xyz.0));
        }
    }
    if parts.iter().flatten().all(|p| p.0 == 0.0) {
        return Ok(None);
    }
    Ok(Some(
        parts
            .iter()
            .map(|p| {
                crate::mass::lumped(p).unwrap_or(LinkMass {
                    mass_kg: 0.0,
                    com_m: [0.0; 3],
                })
            })
            .collect(),
    ))
}

/// Sylvester's criterion on the inertia tensor.
fn check_inertia(i: &urdf_rs::Inertia) -> Result<(), String> {
    let m = [
        [i.ixx, i.ixy, i.ixz],
        [i.ixy, i.iyy, i.iyz],
        [i.ixz, i.iyz, i.izz],
    ];
    let minor2 = m[0][0] * m[1][1] - m[0][1] * m[0][1];
    let det = m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
        - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
        + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
    if m[0][0] > 0.0 && minor2 > 0.0 && det > 0.0 {
        Ok(())
    } else {
        Err(format!(
            "inertia (ixx {} ixy {} ixz {} iyy {} iyz {} izz {}) is not positive-definite",
            i.ixx, i.ixy, i.ixz, i.iyy, i.iyz, i.izz
        ))
    }
}

/// The movable joints of `chain` (fixed joints folded into the next one's
/// origin) and the transform after the last (the tool).
fn serial_joints(chain: &[&urdf_rs::Joint]) -> Result<(Vec<Joint>, DAffine3), String> {
    let mut joints = Vec::new();
    let mut pending = DAffine3::IDENTITY;
    for j in chain {
        let local = pose(&j.origin).map_err(|m| format!("joint `{}`: {m}", j.name))?;
        let origin = pending * local;
        let kind = match j.joint_type {
            urdf_rs::JointType::Fixed => {
                pending = origin;
                continue;
            }
            urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous => JointKind::Revolute,
            urdf_rs::JointType::Prismatic => JointKind::Prismatic,
            ref other => {
                return Err(format!(
                    "joint `{}`: {other:?} joints are not serial-chain joints",
                    j.name
                ));
            }
        };
        let axis = DVec3::from_array(j.axis.xyz.0);
        if !axis.is_finite() || axis.length() < 1e-9 {
            return Err(format!(
                "joint `{}`: axis {:?} is not a direction",
                j.name, j.axis.xyz.0
            ));
        }
        let limits = if j.joint_type == urdf_rs::JointType::Continuous {
            (-TAU, TAU)
        } else {
            (j.limit.lower, j.limit.upper)
        };
        if !(limits.0.is_finite() && limits.1.is_finite() && limits.0 < limits.1) {
            return Err(format!(
                "joint `{}`: limits [{}, {}] are not a finite range",
                j.name, limits.0, limits.1
            ));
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
        return Err("no movable joints between the root and the tip".into());
    }
    Ok((joints, pending))
}
