//! Link masses and the gravity torque each joint carries: the load behind
//! joint compliance, and a physical input an evolved correction can use.

use glam::{DAffine3, DVec3};
use gpcal_kinematics::{JointKind, Robot};
use serde::{Deserialize, Serialize};

/// Standard gravity (m/s^2), along the robot base's -z.
pub const GRAVITY: f64 = 9.80665;

/// Mass and centre of mass of the link a joint moves, in that joint's frame.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct LinkMass {
    pub mass_kg: f64,
    pub com_m: [f64; 3],
}

/// The masses a robot carries: one per link, plus a payload at the tool point.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MassModel {
    pub links: Vec<LinkMass>,
    pub payload_kg: f64,
    /// Where the table comes from.
    pub source: String,
}

fn table(masses: &[f64], coms: &[[f64; 3]], source: &str) -> MassModel {
    MassModel {
        links: masses
            .iter()
            .zip(coms)
            .map(|(&mass_kg, &com_m)| LinkMass { mass_kg, com_m })
            .collect(),
        payload_kg: 0.0,
        source: source.to_string(),
    }
}

impl MassModel {
    /// Approximate link masses for a robot: published dynamic parameters for the
    /// Puma 560 and UR arms; for others the datasheet total split over the links
    /// with each centre of mass halfway along the link's common normal.
    pub fn for_robot(robot: &Robot) -> MassModel {
        let key = robot.name.to_lowercase().replace([' ', '-', '_'], "");
        match key.as_str() {
            "puma560" => table(
                &[0.0, 17.4, 4.8, 0.82, 0.34, 0.09],
                &[
                    [0.0, 0.0, 0.0],
                    [-0.3638, 0.006, 0.2275],
                    [-0.0203, -0.0141, 0.070],
                    [0.0, 0.019, 0.0],
                    [0.0, 0.0, 0.0],
                    [0.0, 0.0, 0.032],
                ],
                "Armstrong, Khatib, Burdick 1986 (as in Corke's mdl_puma560)",
            ),
            "ur10" => table(
                &[7.1, 12.7, 4.27, 2.0, 2.0, 0.365],
                &[
                    [0.021, 0.0, 0.027],
                    [0.38, 0.0, 0.158],
                    [0.24, 0.0, 0.068],
                    [0.0, 0.007, 0.018],
                    [0.0, 0.007, 0.018],
                    [0.0, 0.0, -0.026],
                ],
                "Universal Robots published dynamics (UR10, CB-series)",
            ),
            "ur5" => table(
                &[3.7, 8.393, 2.275, 1.219, 1.219, 0.1879],
                &[
                    [0.0, -0.02561, 0.00193],
                    [0.2125, 0.0, 0.11336],
                    [0.15, 0.0, 0.0265],
                    [0.0, -0.0018, 0.01634],
                    [0.0, 0.0018, 0.01634],
                    [0.0, 0.0, -0.001159],
                ],
                "Universal Robots published dynamics (UR5, CB-series)",
            ),
            _ => {
                let total = match key.as_str() {
                    "abbirb120" | "irb120" => 25.0,
                    "abbirb140" | "irb140" => 98.0,
                    "kukakr5" | "kr5" => 127.0,
                    "kukakr6r700sixx" | "kr6r700" => 50.0,
                    _ => 30.0,
                };
                approximate(robot, total)
            }
        }
    }

    /// Joint frames' gravity torques (N m; N for prismatic joints) at `q`, in the
    /// controller's sign convention: the torque gravity applies to each joint.
    /// `robot.base` is ignored: gravity is the robot base's -z.
    pub fn gravity_torques(&self, robot: &Robot, q: &[f64]) -> Vec<f64> {
        let mut upright = robot.clone();
        upright.base = DAffine3::IDENTITY;
        let Ok(frames) = upright.frames(q) else {
            return vec![0.0; q.len()];
        };
        let n = robot.joints.len();
        let weight = |m: f64| DVec3::new(0.0, 0.0, -GRAVITY * m);
        // World centres of mass and weights of everything each joint carries.
        let mut loads: Vec<(DVec3, DVec3)> = (0..n.min(self.links.len()))
            .map(|j| {
                let link = &self.links[j];
                (
                    frames[j + 1].transform_point3(DVec3::from_array(link.com_m)),
                    weight(link.mass_kg),
                )
            })
            .collect();
        loads.push((frames[n + 1].translation, weight(self.payload_kg)));
        (0..n)
            .map(|i| {
                let joint = &robot.joints[i];
                let (point, axis) = joint.world_axis(&frames[i], &frames[i + 1]);
                let carried = loads.iter().enumerate().filter(|(j, _)| *j >= i);
                let torque: f64 = match joint.kind {
                    JointKind::Revolute => carried
                        .map(|(_, (c, w))| (*c - point).cross(*w).dot(axis))
                        .sum(),
                    JointKind::Prismatic => carried.map(|(_, (_, w))| w.dot(axis)).sum(),
                };
                torque * joint.direction
            })
            .collect()
    }
}

/// Total mass split 35/25/20/10/6/4 % over the first six links (evenly beyond),
/// each centre of mass halfway back along the link's common normal.
fn approximate(robot: &Robot, total_kg: f64) -> MassModel {
    const SHARE: [f64; 6] = [0.35, 0.25, 0.2, 0.1, 0.06, 0.04];
    let n = robot.joints.len();
    let links = robot
        .joints
        .iter()
        .enumerate()
        .map(|(i, joint)| {
            let share = if n == 6 { SHARE[i] } else { 1.0 / n as f64 };
            let a = match joint.geometry {
                gpcal_kinematics::Geometry::Dh { a, .. }
                | gpcal_kinematics::Geometry::Hayati { a, .. } => a,
                _ => 0.0,
            };
            LinkMass {
                mass_kg: total_kg * share,
                com_m: [-0.5 * a, 0.0, 0.0],
            }
        })
        .collect();
    MassModel {
        links,
        payload_kg: 0.0,
        source: format!("approximate: {total_kg} kg datasheet total split over the links"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use gpcal_kinematics::builtin;

    /// The torque is minus the derivative of potential energy: check against
    /// finite differences of sum(m g z).
    #[test]
    fn torques_are_the_gradient_of_potential_energy() {
        for name in ["puma560", "ur10", "irb140"] {
            let robot = builtin(name).unwrap();
            let mut masses = MassModel::for_robot(&robot);
            masses.payload_kg = 2.0;
            let potential = |q: &[f64]| -> f64 {
                let frames = robot.frames(q).unwrap();
                let n = robot.joints.len();
                let links: f64 = (0..n)
                    .map(|j| {
                        let c = frames[j + 1]
                            .transform_point3(DVec3::from_array(masses.links[j].com_m));
                        masses.links[j].mass_kg * GRAVITY * c.z
                    })
                    .sum();
                links + masses.payload_kg * GRAVITY * frames[n + 1].translation.z
            };
            let q = [0.3, -0.9, 0.6, 0.2, -0.5, 1.1];
            let torques = masses.gravity_torques(&robot, &q);
            for i in 0..6 {
                let h = 1e-6;
                let (mut up, mut down) = (q, q);
                up[i] += h;
                down[i] -= h;
                let expected = -(potential(&up) - potential(&down)) / (2.0 * h);
                assert!(
                    (torques[i] - expected).abs() < 1e-5 * (1.0 + expected.abs()),
                    "{name} joint {}: {} vs {expected}",
                    i + 1,
                    torques[i]
                );
            }
        }
    }
}
