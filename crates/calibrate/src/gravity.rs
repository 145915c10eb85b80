//! Link masses and the gravity torque each joint carries: the load behind
//! joint compliance, and a physical input an evolved correction can use.

use glam::{DAffine3, DVec3};
use gpcal_kinematics::{JointKind, Robot};
use serde::{Deserialize, Serialize};

/// Standard gravity (m/s^2), along the robot base's -z.
pub const GRAVITY: f64 = 9.80665;

pub use gpcal_kinematics::LinkMass;

/// The masses a robot carries: one per link, plus a payload on the tool.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MassModel {
    pub links: Vec<LinkMass>,
    pub payload_kg: f64,
    /// The payload's centre of mass in the tool frame (m).
    #[serde(default)]
    pub payload_com_m: [f64; 3],
    /// Where the masses come from.
    pub source: String,
}

impl MassModel {
    /// The masses `robot`'s description gives (zero where it gives none: a
    /// robot without masses has no gravity terms).
    pub fn for_robot(robot: &Robot) -> MassModel {
        let n = robot.dof();
        let links = robot.masses.links.clone().unwrap_or_else(|| {
            vec![
                LinkMass {
                    mass_kg: 0.0,
                    com_m: [0.0; 3],
                };
                n
            ]
        });
        let payload = robot.masses.payload;
        MassModel {
            links,
            payload_kg: payload.map_or(0.0, |p| p.mass_kg),
            payload_com_m: payload.map_or([0.0; 3], |p| p.com_m),
            source: if robot.masses.any() {
                format!("the description of {}", robot.name)
            } else {
                "none: the description gives no masses".into()
            },
        }
    }

    /// Whether any mass loads a joint (otherwise gravity terms are all zero).
    pub fn any(&self) -> bool {
        self.payload_kg > 0.0 || self.links.iter().any(|l| l.mass_kg > 0.0)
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
        let payload = frames[n + 1].transform_point3(DVec3::from_array(self.payload_com_m));
        loads.push((payload, weight(self.payload_kg)));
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

    /// Masses come from the description: a renamed robot keeps its gravity
    /// torques, and one whose description gives none has none.
    #[test]
    fn masses_are_the_descriptions_not_the_names() {
        let robot = builtin("puma560").unwrap();
        let mut renamed = robot.clone();
        renamed.name = "my arm".into();
        let q = [0.3, -0.9, 0.6, 0.2, -0.5, 1.1];
        let torques = MassModel::for_robot(&robot).gravity_torques(&robot, &q);
        assert!(torques.iter().any(|t| t.abs() > 1.0), "{torques:?}");
        assert_eq!(
            MassModel::for_robot(&renamed).gravity_torques(&renamed, &q),
            torques
        );
        let mut bare = robot.clone();
        bare.masses = Default::default();
        let none = MassModel::for_robot(&bare);
        assert!(!none.any());
        assert!(none.gravity_torques(&bare, &q).iter().all(|t| *t == 0.0));
        // A payload alone loads the joints, at its centre of mass on the tool.
        bare.masses.payload = Some(gpcal_kinematics::Payload {
            mass_kg: 2.0,
            com_m: [0.0, 0.0, 0.1],
        });
        let payload = MassModel::for_robot(&bare);
        assert!(payload.any());
        let mut at_tcp = payload.clone();
        at_tcp.payload_com_m = [0.0; 3];
        assert_ne!(
            payload.gravity_torques(&bare, &q),
            at_tcp.gravity_torques(&bare, &q)
        );
    }
}
