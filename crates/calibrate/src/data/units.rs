//! The units of cells: those a file's column names state, and the ones a user
//! chose for columns without a unit and for what gpcal writes.

use glam::{DAffine3, DVec3};
use gpcal_kinematics::{JointKind, rotation_from_rpy, rpy_from_rotation};

/// Angles in degrees instead of radians, lengths (and prismatic joints) in mm instead of m.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Units {
    pub degrees: bool,
    pub mm: bool,
}

impl Units {
    pub fn angle_suffix(&self) -> &'static str {
        if self.degrees { "deg" } else { "rad" }
    }

    pub fn length_suffix(&self) -> &'static str {
        if self.mm { "mm" } else { "m" }
    }

    /// The unit suffix of a joint of this kind: an angle, or a length for prismatic joints.
    pub fn joint_suffix(&self, kind: JointKind) -> &'static str {
        match kind {
            JointKind::Revolute => self.angle_suffix(),
            JointKind::Prismatic => self.length_suffix(),
        }
    }

    /// Factor from these units to SI (rad, m) for an angle.
    pub fn angle_factor(&self) -> f64 {
        if self.degrees {
            std::f64::consts::PI / 180.0
        } else {
            1.0
        }
    }

    /// Factor from these units to SI for a length.
    pub fn length_factor(&self) -> f64 {
        if self.mm { 1e-3 } else { 1.0 }
    }

    /// Factor from these units to SI for a joint of `kind`.
    pub fn joint_factor(&self, kind: JointKind) -> f64 {
        match kind {
            JointKind::Revolute => self.angle_factor(),
            JointKind::Prismatic => self.length_factor(),
        }
    }

    /// Joint values in these units, to SI.
    pub fn joints_to_si(&self, values: &[f64], kinds: &[JointKind]) -> Vec<f64> {
        values
            .iter()
            .zip(kinds)
            .map(|(&v, &k)| v * self.joint_factor(k))
            .collect()
    }

    /// Joint values in SI, to these units.
    pub fn joints_from_si(&self, values: &[f64], kinds: &[JointKind]) -> Vec<f64> {
        values
            .iter()
            .zip(kinds)
            .map(|(&v, &k)| v / self.joint_factor(k))
            .collect()
    }

    /// Joint column names: `q1_rad, ..., q3_m` (prismatic joints are lengths).
    pub fn joint_header(&self, kinds: &[JointKind]) -> Vec<String> {
        kinds
            .iter()
            .enumerate()
            .map(|(i, &k)| format!("q{}_{}", i + 1, self.joint_suffix(k)))
            .collect()
    }

    /// Pose column names: `x_m, y_m, z_m, roll_rad, pitch_rad, yaw_rad`.
    pub fn pose_header(&self) -> Vec<String> {
        let (l, a) = (self.length_suffix(), self.angle_suffix());
        ["x", "y", "z"]
            .map(|n| format!("{n}_{l}"))
            .into_iter()
            .chain(["roll", "pitch", "yaw"].map(|n| format!("{n}_{a}")))
            .collect()
    }

    /// A pose from `x, y, z, roll, pitch, yaw` in these units (fixed-axis roll-pitch-yaw).
    pub fn pose(&self, v: &[f64; 6]) -> DAffine3 {
        let (l, a) = (self.length_factor(), self.angle_factor());
        DAffine3 {
            matrix3: rotation_from_rpy([v[3] * a, v[4] * a, v[5] * a]),
            translation: DVec3::new(v[0] * l, v[1] * l, v[2] * l),
        }
    }

    /// `x, y, z, roll, pitch, yaw` of a pose in these units.
    pub fn pose_values(&self, t: &DAffine3) -> [f64; 6] {
        let (l, a) = (self.length_factor(), self.angle_factor());
        let rpy = rpy_from_rotation(&t.matrix3);
        [
            t.translation.x / l,
            t.translation.y / l,
            t.translation.z / l,
            rpy[0] / a,
            rpy[1] / a,
            rpy[2] / a,
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn prismatic_joints_are_lengths() {
        let kinds = [JointKind::Revolute, JointKind::Prismatic];
        let units = Units {
            degrees: true,
            mm: true,
        };
        assert_eq!(units.joint_header(&kinds), ["q1_deg", "q2_mm"]);
        let si = units.joints_to_si(&[90.0, 250.0], &kinds);
        assert!((si[0] - std::f64::consts::FRAC_PI_2).abs() < 1e-15);
        assert!((si[1] - 0.25).abs() < 1e-15);
        let back = units.joints_from_si(&si, &kinds);
        assert!((back[0] - 90.0).abs() < 1e-12 && (back[1] - 250.0).abs() < 1e-12);
        let degrees_only = Units {
            degrees: true,
            mm: false,
        };
        assert_eq!(
            degrees_only.joints_to_si(&[0.5], &[JointKind::Prismatic]),
            [0.5]
        );
    }

    #[test]
    fn poses_round_trip_in_every_unit() {
        for (degrees, mm) in [(false, false), (true, false), (false, true), (true, true)] {
            let units = Units { degrees, mm };
            let v = units.pose_values(&units.pose(&[1.0, -2.0, 3.0, 0.1, 0.2, 0.3]));
            assert!((v[0] - 1.0).abs() < 1e-12 && (v[5] - 0.3).abs() < 1e-12);
        }
    }
}
