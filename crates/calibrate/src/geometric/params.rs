//! The geometric parameters calibration identifies, by name, and how a vector
//! of deviations turns a robot into another robot.
//!
//! Per joint: the joint offset and the link geometry (`d, a, alpha` for DH, plus
//! Hayati's `beta` where the next axis is nearly parallel, since DH's `d` is
//! ill-defined there; `a, alpha, d` for modified DH; the six origin coordinates
//! for URDF-style joints). Then the base (measurement frame to robot base, six
//! numbers) and each marker on the flange (three, or six when orientation is
//! measured): `tool.x` is the first marker's, `tool2.x` the second's.
//! Deviations are in m and rad. Base and tool deviations act in their own frames
//! (robot base, tool), so a base rotation about z is exactly a joint-1 offset on a
//! DH robot; joint deviations act on the joint's own numbers.

use std::fmt;

use glam::{DAffine3, DMat3, DVec3};
use gpcal_kinematics::{Geometry, Robot};

/// Where a parameter lives.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Part {
    Base,
    /// Joint index, from 0.
    Joint(usize),
    /// A marker on the flange (the measured "tool"), by index from 0.
    Tool(usize),
}

/// Which number of that part.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Quantity {
    Offset,
    D,
    A,
    Alpha,
    Beta,
    /// Translation along x, y, z (base, tool, URDF origins).
    X,
    Y,
    Z,
    /// Small rotation about x, y, z (rotation vector components).
    Rx,
    Ry,
    Rz,
}

impl Quantity {
    /// Whether the parameter is a length (m); otherwise an angle (rad).
    pub fn is_length(self) -> bool {
        matches!(
            self,
            Quantity::D | Quantity::A | Quantity::X | Quantity::Y | Quantity::Z
        )
    }

    fn label(self) -> &'static str {
        match self {
            Quantity::Offset => "offset",
            Quantity::D => "d",
            Quantity::A => "a",
            Quantity::Alpha => "alpha",
            Quantity::Beta => "beta",
            Quantity::X => "x",
            Quantity::Y => "y",
            Quantity::Z => "z",
            Quantity::Rx => "rx",
            Quantity::Ry => "ry",
            Quantity::Rz => "rz",
        }
    }
}

/// One identifiable number.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Parameter {
    pub part: Part,
    pub quantity: Quantity,
}

impl fmt::Display for Parameter {
    /// `j2.alpha`, `base.x`, `tool.rz`: the names reports and truth files use.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.part {
            Part::Base => write!(f, "base.{}", self.quantity.label()),
            Part::Tool(0) => write!(f, "tool.{}", self.quantity.label()),
            Part::Tool(k) => write!(f, "tool{}.{}", k + 1, self.quantity.label()),
            Part::Joint(i) => write!(f, "j{}.{}", i + 1, self.quantity.label()),
        }
    }
}

impl Parameter {
    /// Parses a name written by `Display`.
    pub fn parse(name: &str) -> Option<Parameter> {
        let (part, quantity) = name.split_once('.')?;
        let part = match part {
            "base" => Part::Base,
            "tool" => Part::Tool(0),
            _ if part.starts_with("tool") => {
                let number: usize = part.strip_prefix("tool")?.parse().ok()?;
                // `tool1` would be a second name for `tool`.
                Part::Tool(number.checked_sub(1).filter(|&k| k > 0)?)
            }
            _ => {
                let index: usize = part.strip_prefix('j')?.parse().ok()?;
                Part::Joint(index.checked_sub(1)?)
            }
        };
        let quantity = ALL_QUANTITIES.into_iter().find(|q| q.label() == quantity)?;
        Some(Parameter { part, quantity })
    }
}

const ALL_QUANTITIES: [Quantity; 11] = [
    Quantity::Offset,
    Quantity::D,
    Quantity::A,
    Quantity::Alpha,
    Quantity::Beta,
    Quantity::X,
    Quantity::Y,
    Quantity::Z,
    Quantity::Rx,
    Quantity::Ry,
    Quantity::Rz,
];

const POSE: [Quantity; 6] = [
    Quantity::X,
    Quantity::Y,
    Quantity::Z,
    Quantity::Rx,
    Quantity::Ry,
    Quantity::Rz,
];

/// Consecutive axes closer to parallel than this get Hayati's `beta` (10 degrees).
const NEARLY_PARALLEL_RAD: f64 = 0.1745;

/// The parameters of `robot` measured with `markers` markers: base, each
/// marker, then joints in order (the order in which identification prefers to
/// keep them). `tool_orientation` adds each marker's rotation (only observable
/// when orientation is measured).
pub fn layout(robot: &Robot, markers: usize, tool_orientation: bool) -> Vec<Parameter> {
    let mut out: Vec<Parameter> = POSE
        .iter()
        .map(|&quantity| Parameter {
            part: Part::Base,
            quantity,
        })
        .collect();
    let tool = if tool_orientation {
        &POSE[..]
    } else {
        &POSE[..3]
    };
    for k in 0..markers.max(1) {
        out.extend(tool.iter().map(|&quantity| Parameter {
            part: Part::Tool(k),
            quantity,
        }));
    }
    let last = robot.joints.len().saturating_sub(1);
    for (i, joint) in robot.joints.iter().enumerate() {
        let mut push = |quantity| {
            out.push(Parameter {
                part: Part::Joint(i),
                quantity,
            })
        };
        push(Quantity::Offset);
        match joint.geometry {
            Geometry::Dh { alpha, .. } => {
                push(Quantity::D);
                push(Quantity::A);
                push(Quantity::Alpha);
                if i < last && alpha.sin().abs() < NEARLY_PARALLEL_RAD.sin() {
                    push(Quantity::Beta);
                }
            }
            Geometry::Hayati { .. } => {
                for q in [Quantity::D, Quantity::A, Quantity::Alpha, Quantity::Beta] {
                    push(q);
                }
            }
            Geometry::ModifiedDh { .. } => {
                for q in [Quantity::A, Quantity::Alpha, Quantity::D] {
                    push(q);
                }
            }
            Geometry::Origin { .. } => POSE.iter().for_each(|&q| push(q)),
        }
    }
    out
}

/// `T(dp) R(dr)` from translation and rotation-vector deviations.
fn small_transform(dp: DVec3, dr: DVec3) -> DAffine3 {
    let angle = dr.length();
    let rotation = if angle > 0.0 {
        DMat3::from_axis_angle(dr / angle, angle)
    } else {
        DMat3::IDENTITY
    };
    DAffine3 {
        matrix3: rotation,
        translation: dp,
    }
}

/// Deviations of one pose-like part gathered from the vector.
#[derive(Default)]
struct PoseDelta {
    p: DVec3,
    r: DVec3,
    any: bool,
}

impl PoseDelta {
    fn add(&mut self, quantity: Quantity, value: f64) {
        self.any = true;
        match quantity {
            Quantity::X => self.p.x += value,
            Quantity::Y => self.p.y += value,
            Quantity::Z => self.p.z += value,
            Quantity::Rx => self.r.x += value,
            Quantity::Ry => self.r.y += value,
            Quantity::Rz => self.r.z += value,
            _ => {}
        }
    }
}

/// `markers` (flange <- marker `k`) with the marker deviations among
/// `parameters` applied; marker 0 is the robot's tool in [`apply`].
pub fn apply_markers(
    markers: &[DAffine3],
    parameters: &[Parameter],
    deltas: &[f64],
) -> Vec<DAffine3> {
    let mut changes: Vec<PoseDelta> = markers.iter().map(|_| PoseDelta::default()).collect();
    for (parameter, &value) in parameters.iter().zip(deltas) {
        if let Part::Tool(k) = parameter.part
            && let Some(change) = changes.get_mut(k)
        {
            change.add(parameter.quantity, value);
        }
    }
    markers
        .iter()
        .zip(&changes)
        .map(|(m, d)| {
            if d.any {
                *m * small_transform(d.p, d.r)
            } else {
                *m
            }
        })
        .collect()
}

/// `robot` with `deltas[k]` added to `parameters[k]` (its tool is the first
/// marker; other markers' deviations are [`apply_markers`]'). A DH joint given
/// a `beta` becomes a Hayati joint.
pub fn apply(robot: &Robot, parameters: &[Parameter], deltas: &[f64]) -> Robot {
    let mut out = robot.clone();
    let mut base = PoseDelta::default();
    let mut tool = PoseDelta::default();
    let mut origins: Vec<PoseDelta> = robot.joints.iter().map(|_| PoseDelta::default()).collect();
    for (parameter, &value) in parameters.iter().zip(deltas) {
        match parameter.part {
            Part::Base => base.add(parameter.quantity, value),
            Part::Tool(0) => tool.add(parameter.quantity, value),
            Part::Tool(_) => {}
            Part::Joint(i) => {
                let joint = &mut out.joints[i];
                if parameter.quantity == Quantity::Offset {
                    joint.offset += value;
                    continue;
                }
                joint.geometry = match (joint.geometry, parameter.quantity) {
                    (Geometry::Dh { d, a, alpha }, Quantity::Beta) => Geometry::Hayati {
                        d,
                        a,
                        alpha,
                        beta: value,
                    },
                    (Geometry::Dh { d, a, alpha }, q) => Geometry::Dh {
                        d: d + if q == Quantity::D { value } else { 0.0 },
                        a: a + if q == Quantity::A { value } else { 0.0 },
                        alpha: alpha + if q == Quantity::Alpha { value } else { 0.0 },
                    },
                    (Geometry::Hayati { d, a, alpha, beta }, q) => Geometry::Hayati {
                        d: d + if q == Quantity::D { value } else { 0.0 },
                        a: a + if q == Quantity::A { value } else { 0.0 },
                        alpha: alpha + if q == Quantity::Alpha { value } else { 0.0 },
                        beta: beta + if q == Quantity::Beta { value } else { 0.0 },
                    },
                    (Geometry::ModifiedDh { a, alpha, d }, q) => Geometry::ModifiedDh {
                        a: a + if q == Quantity::A { value } else { 0.0 },
                        alpha: alpha + if q == Quantity::Alpha { value } else { 0.0 },
                        d: d + if q == Quantity::D { value } else { 0.0 },
                    },
                    (geometry @ Geometry::Origin { .. }, q) => {
                        origins[i].add(q, value);
                        geometry
                    }
                };
            }
        }
    }
    for (joint, delta) in out.joints.iter_mut().zip(&origins) {
        if let (true, Geometry::Origin { origin, axis }) = (delta.any, joint.geometry) {
            joint.geometry = Geometry::Origin {
                origin: origin * small_transform(delta.p, delta.r),
                axis,
            };
        }
    }
    if base.any {
        out.base = robot.base * small_transform(base.p, base.r);
    }
    if tool.any {
        out.tool = robot.tool * small_transform(tool.p, tool.r);
    }
    out
}

/// The nominal value of a parameter on `robot` (0 for base, tool and beta deviations
/// of a DH joint, which are deviations from the current frame).
pub fn current_value(robot: &Robot, parameter: Parameter) -> f64 {
    let Part::Joint(i) = parameter.part else {
        return 0.0;
    };
    let joint = &robot.joints[i];
    match (joint.geometry, parameter.quantity) {
        (_, Quantity::Offset) => joint.offset,
        (Geometry::Dh { d, .. } | Geometry::Hayati { d, .. }, Quantity::D) => d,
        (Geometry::Dh { a, .. } | Geometry::Hayati { a, .. }, Quantity::A) => a,
        (Geometry::Dh { alpha, .. } | Geometry::Hayati { alpha, .. }, Quantity::Alpha) => alpha,
        (Geometry::Hayati { beta, .. }, Quantity::Beta) => beta,
        (Geometry::ModifiedDh { a, .. }, Quantity::A) => a,
        (Geometry::ModifiedDh { alpha, .. }, Quantity::Alpha) => alpha,
        (Geometry::ModifiedDh { d, .. }, Quantity::D) => d,
        _ => 0.0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use gpcal_kinematics::builtin;

    #[test]
    fn names_round_trip() {
        let robot = builtin("ur10").unwrap();
        for p in layout(&robot, 3, true) {
            assert_eq!(Parameter::parse(&p.to_string()), Some(p));
        }
        assert_eq!(
            Parameter::parse("tool2.x").map(|p| p.part),
            Some(Part::Tool(1))
        );
        assert_eq!(
            Parameter::parse("tool1.x"),
            None,
            "the first marker is `tool`"
        );
        assert_eq!(Parameter::parse("j0.d"), None);
        assert_eq!(Parameter::parse("base.q"), None);
    }

    #[test]
    fn beta_only_where_axes_are_nearly_parallel() {
        let names = |r: &str| -> Vec<String> {
            layout(&builtin(r).unwrap(), 1, false)
                .iter()
                .filter(|p| p.quantity == Quantity::Beta)
                .map(|p| p.to_string())
                .collect()
        };
        assert_eq!(names("puma560"), ["j2.beta"]);
        assert_eq!(names("ur10"), ["j2.beta", "j3.beta"]);
    }

    #[test]
    fn zero_deltas_change_nothing_and_deltas_move_the_tool() {
        let robot = builtin("puma560").unwrap();
        let parameters = layout(&robot, 1, false);
        let q = [0.3, -0.2, 0.5, 0.1, 0.7, -0.4];
        let same = apply(&robot, &parameters, &vec![0.0; parameters.len()]);
        assert!(
            (same.fk(&q).unwrap().translation - robot.fk(&q).unwrap().translation).length() < 1e-15
        );
        let k = parameters
            .iter()
            .position(|p| p.to_string() == "base.z")
            .unwrap();
        let mut deltas = vec![0.0; parameters.len()];
        deltas[k] = 1e-3;
        let moved = apply(&robot, &parameters, &deltas);
        let shift = moved.fk(&q).unwrap().translation - robot.fk(&q).unwrap().translation;
        // The builtin base is the identity, so its z is the world's.
        assert!((shift - DVec3::new(0.0, 0.0, 1e-3)).length() < 1e-15);
    }
}
