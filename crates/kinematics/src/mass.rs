//! What a robot description says about mass: each link's mass and centre of
//! mass, and the payload its tool carries. Gravity terms (joint compliance,
//! the calibration's torque features) are computed from these, never looked
//! up by the robot's name.

use glam::DAffine3;

/// A link's mass and its centre of mass in the frame its joint moves (the
/// frame `Robot::frames(q)[i + 1]` places for joint `i`; a URDF child link's
/// frame).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LinkMass {
    pub mass_kg: f64,
    pub com_m: [f64; 3],
}

/// What the tool carries: its mass and centre of mass in the tool frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Payload {
    pub mass_kg: f64,
    pub com_m: [f64; 3],
}

/// The masses a description gives (both parts optional).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Masses {
    /// One per joint, in order; `None` when the description gives none.
    pub links: Option<Vec<LinkMass>>,
    pub payload: Option<Payload>,
}

impl Masses {
    /// Whether gravity loads any joint.
    pub fn any(&self) -> bool {
        self.links
            .as_ref()
            .is_some_and(|l| l.iter().any(|m| m.mass_kg > 0.0))
            || self.payload.is_some_and(|p| p.mass_kg > 0.0)
    }

    /// Why the numbers cannot be masses, if they cannot: a mass that is
    /// negative or not finite, a centre of mass that is not finite.
    pub fn check(&self, dof: usize) -> Result<(), String> {
        let bad_mass = |m: f64| !(m.is_finite() && m >= 0.0);
        let bad_com = |c: &[f64; 3]| c.iter().any(|v| !v.is_finite() || v.abs() > 100.0);
        if let Some(links) = &self.links {
            if links.len() != dof {
                return Err(format!("{} link masses for {dof} joints", links.len()));
            }
            for (i, l) in links.iter().enumerate() {
                if bad_mass(l.mass_kg) {
                    return Err(format!(
                        "joint {}: mass_kg {} is not a mass",
                        i + 1,
                        l.mass_kg
                    ));
                }
                if bad_com(&l.com_m) {
                    return Err(format!(
                        "joint {}: com {:?} is not a point on the link",
                        i + 1,
                        l.com_m
                    ));
                }
            }
        }
        if let Some(p) = &self.payload {
            if bad_mass(p.mass_kg) {
                return Err(format!("payload: mass_kg {} is not a mass", p.mass_kg));
            }
            if bad_com(&p.com_m) {
                return Err(format!(
                    "payload: com {:?} is not a point on the tool",
                    p.com_m
                ));
            }
        }
        Ok(())
    }
}

/// Mass of the links beyond a chain's last joint (flange, tool plates)
/// moves with it: their combined mass and centre of mass, in `frame`'s
/// coordinates, each part given with its pose in that frame.
pub fn lumped(parts: &[(f64, DAffine3, [f64; 3])]) -> Option<LinkMass> {
    let mass: f64 = parts.iter().map(|p| p.0).sum();
    if mass <= 0.0 {
        return None;
    }
    let mut com = glam::DVec3::ZERO;
    for (m, pose, c) in parts {
        com += pose.transform_point3(glam::DVec3::from_array(*c)) * *m;
    }
    Some(LinkMass {
        mass_kg: mass,
        com_m: (com / mass).to_array(),
    })
}
