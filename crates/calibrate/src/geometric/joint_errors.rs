//! A joint-space error model: the errors a joint itself makes, as a linear
//! combination of a few functions of the pose.
//!
//! Per joint: the first and second harmonics of its angle (gear and encoder
//! eccentricity repeat once and twice per turn) and its gravity torque on the
//! nominal model (compliance: deflection = torque / stiffness). A geometric
//! calibration that cannot express these bends link lengths and twists to
//! absorb them; identified alongside the geometry they keep it honest, and they
//! tell an inverse correction which of the corrections that explain a
//! position-only measurement the robot most likely needs.

use gpcal_kinematics::Robot;

use crate::gravity::MassModel;

/// Basis functions per joint.
pub const TERMS: usize = 5;

/// Prior standard deviation of a term's coefficient (rad): gear and
/// compliance errors of industrial arms are arcseconds to about an arcminute.
pub const PRIOR_RAD: f64 = 1e-4;

/// Prior standard deviation of a joint's constant offset (rad), where one is
/// fitted with the terms (no geometric calibration below it).
pub const OFFSET_PRIOR_RAD: f64 = 1e-3;

/// Term names, in basis order.
pub const TERM_NAMES: [&str; TERMS] = ["sin", "cos", "sin2", "cos2", "torque"];

/// Evaluates the basis for one robot; torques are scaled by the largest the
/// fitting poses see, so every coefficient is in radians.
#[derive(Clone, Debug)]
pub struct JointErrorBasis {
    robot: Robot,
    masses: MassModel,
    torque_scale: Vec<f64>,
}

impl JointErrorBasis {
    /// The basis on `nominal` (its masses), scaled over the poses `qs`.
    pub fn new<'a>(nominal: &Robot, qs: impl Iterator<Item = &'a [f64]>) -> JointErrorBasis {
        let masses = MassModel::for_robot(nominal);
        let mut torque_scale = vec![0.0f64; nominal.dof()];
        for q in qs {
            for (s, t) in torque_scale
                .iter_mut()
                .zip(masses.gravity_torques(nominal, q))
            {
                *s = s.max(t.abs());
            }
        }
        for s in &mut torque_scale {
            if !(*s > 0.0 && s.is_finite()) {
                *s = 1.0;
            }
        }
        JointErrorBasis {
            robot: nominal.clone(),
            masses,
            torque_scale,
        }
    }

    pub fn dof(&self) -> usize {
        self.torque_scale.len()
    }

    /// `TERMS` values per joint at joints `q` (joint-major).
    pub fn values(&self, q: &[f64]) -> Vec<[f64; TERMS]> {
        let torques = self.masses.gravity_torques(&self.robot, q);
        q.iter()
            .zip(torques)
            .zip(&self.torque_scale)
            .map(|((&angle, torque), scale)| {
                let (s, c) = angle.sin_cos();
                [s, c, 2.0 * s * c, c * c - s * s, torque / scale]
            })
            .collect()
    }

    /// The joint deviations `coefficients` (joint-major, `TERMS` per joint)
    /// give at basis `values`.
    pub fn deviation(values: &[[f64; TERMS]], coefficients: &[f64]) -> Vec<f64> {
        values
            .iter()
            .zip(coefficients.chunks(TERMS))
            .map(|(v, c)| v.iter().zip(c).map(|(a, b)| a * b).sum())
            .collect()
    }
}

/// `(joint number from 1, term name, coefficient in rad)` for every term,
/// largest first.
pub fn terms(coefficients: &[f64]) -> Vec<(usize, &'static str, f64)> {
    let mut out: Vec<(usize, &'static str, f64)> = coefficients
        .iter()
        .enumerate()
        .map(|(k, &v)| (k / TERMS + 1, TERM_NAMES[k % TERMS], v))
        .collect();
    out.sort_by(|a, b| b.2.abs().total_cmp(&a.2.abs()));
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn harmonics_are_the_double_angle_identities() {
        let robot = gpcal_kinematics::builtin::builtin("puma560").unwrap();
        let q = [0.3, -0.7, 1.1, 0.2, -0.4, 2.5];
        let basis = JointErrorBasis::new(&robot, std::iter::once(&q[..]));
        let values = basis.values(&q);
        for (v, angle) in values.iter().zip(q) {
            assert!((v[2] - (2.0 * angle).sin()).abs() < 1e-12);
            assert!((v[3] - (2.0 * angle).cos()).abs() < 1e-12);
            assert!(v[4].abs() <= 1.0 + 1e-12);
        }
        let mut coefficients = vec![0.0; 6 * TERMS];
        coefficients[TERMS] = 2.0; // joint 2, sin term
        let d = JointErrorBasis::deviation(&values, &coefficients);
        assert!((d[1] - 2.0 * q[1].sin()).abs() < 1e-12);
        assert!(d[0] == 0.0 && d[2] == 0.0);
    }
}
