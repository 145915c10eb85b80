//! Closed-form IK for 6R arms with parallel axes 2-3 and a spherical wrist
//! (the OPW class), derived directly on standard DH parameters.
//!
//! With `a4 = a5 = d5 = 0` and `|alpha4| = |alpha5| = pi/2`, the wrist centre is
//! the origin of frame 4 and depends on joints 1-3 only:
//! 1. joint 1 from the constant offset of the wrist centre along axis 2 (two roots);
//! 2. joints 2-3 from the planar two-link problem in frame 1 (two roots);
//! 3. joints 4-6 as Euler angles of the wrist rotation (two roots, the wrist flip).

use std::f64::consts::PI;

use glam::{DAffine3, DMat3, DVec3};

use super::{Configuration, STRUCTURE_TOLERANCE, dh_table, wrap};
use crate::robot::Robot;
use crate::trig::{atan2, sin_cos, twist_sin_cos};

fn rotation_z(theta: f64) -> DMat3 {
    let (s, c) = sin_cos(theta);
    DMat3::from_cols(DVec3::new(c, s, 0.0), DVec3::new(-s, c, 0.0), DVec3::Z)
}

fn rotation_x(alpha: f64) -> DMat3 {
    let (s, c) = twist_sin_cos(alpha);
    DMat3::from_cols(DVec3::X, DVec3::new(0.0, c, s), DVec3::new(0.0, -s, c))
}

/// The DH constants the closed form needs.
#[derive(Clone, Debug)]
pub struct SphericalWrist {
    table: [(f64, f64, f64); 6],
}

/// Joint-5 sines below this count as the wrist singularity.
const WRIST_SINGULAR: f64 = 1e-9;

impl SphericalWrist {
    /// The solver, if `robot` has this structure.
    pub fn new(robot: &Robot) -> Option<Self> {
        let table = dh_table(robot)?;
        let zero = |v: f64| v.abs() < STRUCTURE_TOLERANCE;
        let right_angle =
            |v: f64| (v.abs() - std::f64::consts::FRAC_PI_2).abs() < STRUCTURE_TOLERANCE;
        let (_, _, alpha1) = table[0];
        let (_, a2, alpha2) = table[1];
        let (_, a3, alpha3) = table[2];
        let (_, a4, alpha4) = table[3];
        let (d5, a5, alpha5) = table[4];
        let fits = !zero(alpha1.sin())
            && zero(alpha2)
            && !zero(a2)
            && right_angle(alpha3)
            && zero(a4)
            && right_angle(alpha4)
            && zero(d5)
            && zero(a5)
            && right_angle(alpha5);
        // a3 may be zero (IRB 140), the arm then is a plain two-link chain to the wrist.
        let _ = a3;
        fits.then_some(SphericalWrist { table })
    }

    /// Every solution (model angles, configuration, singular) for the flange pose
    /// `flange` in the robot's base frame.
    pub fn solve(&self, flange: &DAffine3) -> Vec<([f64; 6], Configuration, bool)> {
        let t = &self.table;
        let (d1, a1, alpha1) = t[0];
        let (d2, a2, _) = t[1];
        let (d3, a3, alpha3) = t[2];
        let (d4, _, alpha4) = t[3];
        let (_, _, alpha5) = t[4];
        let (d6, a6, alpha6) = t[5];
        let (s_alpha1, c_alpha1) = twist_sin_cos(alpha1);
        let (s_alpha3, c_alpha3) = twist_sin_cos(alpha3);

        // Wrist centre: the flange pulled back along the last link (joint 6 rotates about it).
        let last_link = DAffine3 {
            matrix3: rotation_x(alpha6),
            translation: DVec3::new(a6, 0.0, d6),
        };
        let wrist = (*flange * last_link.inverse()).translation;

        // Offset of the wrist centre along axis 2, constant over joints 2 and 3.
        let lateral = d2 + d3 + d4 * c_alpha3;
        let rho = wrist.x.hypot(wrist.y);
        let k = (lateral - (wrist.z - d1) * c_alpha1) / s_alpha1;
        if rho < k.abs() {
            return Vec::new();
        }
        let psi = atan2(wrist.y, wrist.x);
        let asin = (k / rho).clamp(-1.0, 1.0).asin();
        // Joint 3's contribution in its own plane: u = (a3, -d4 sin(alpha3)).
        let u = (a3, -d4 * s_alpha3);
        let u_len = u.0.hypot(u.1);
        let phi = atan2(u.1, u.0);

        let mut solutions = Vec::with_capacity(8);
        for (shoulder, theta1) in [(0u8, psi + asin), (4u8, psi + std::f64::consts::PI - asin)] {
            let (s1, c1) = sin_cos(theta1);
            // Wrist centre in frame 1.
            let px = wrist.x * c1 + wrist.y * s1 - a1;
            let py_rot = -wrist.x * s1 + wrist.y * c1;
            let pz = wrist.z - d1;
            let qx = px;
            let qy = py_rot * c_alpha1 + pz * s_alpha1;
            let r2 = qx * qx + qy * qy;
            let cos_elbow = (r2 - a2 * a2 - u_len * u_len) / (2.0 * a2 * u_len);
            if cos_elbow.abs() > 1.0 + 1e-12 {
                continue;
            }
            let elbow = cos_elbow.clamp(-1.0, 1.0).acos();
            let towards_wrist = atan2(qy, qx);
            for (elbow_bit, theta3) in [(0u8, -phi + elbow), (2u8, -phi - elbow)] {
                let (s3, c3) = sin_cos(theta3);
                let w = (u.0 * c3 - u.1 * s3, u.0 * s3 + u.1 * c3);
                let theta2 = towards_wrist - atan2(w.1, a2 + w.0);
                let r03 = self.arm_rotation([theta1, theta2, theta3]);
                let m = r03.transpose() * flange.matrix3 * rotation_x(alpha6).transpose();
                // The flipped wrist is (t4 + pi, -t5, t6 + pi): the same rotation, as
                // Rz(pi) conjugation flips both right-angle twists. It saves three atan2.
                let (theta4, theta5, theta6, singular) = wrist_angles(&m, alpha4, alpha5);
                let flipped = (theta4 + PI, -theta5, theta6 + PI);
                for (wrist_bit, (t4, t5, t6)) in [(0u8, (theta4, theta5, theta6)), (1u8, flipped)] {
                    solutions.push((
                        [
                            wrap(theta1),
                            wrap(theta2),
                            wrap(theta3),
                            wrap(t4),
                            wrap(t5),
                            wrap(t6),
                        ],
                        Configuration::from_bits(shoulder | elbow_bit | wrist_bit),
                        singular,
                    ));
                }
            }
        }
        solutions
    }

    /// Rotation of frame 3 for the first three angles.
    fn arm_rotation(&self, theta: [f64; 3]) -> DMat3 {
        (0..3).fold(DMat3::IDENTITY, |r, i| {
            r * rotation_z(theta[i]) * rotation_x(self.table[i].2)
        })
    }
}

/// Joints 4-6 from `m = Rz(t4) Rx(alpha4) Rz(t5) Rx(alpha5) Rz(t6)`, taking the
/// root of joint 5 in `[0, pi]`. At the singularity (sin t5 = 0) joint 4 is set
/// to 0 and joint 6 takes the whole rotation.
fn wrist_angles(m: &DMat3, alpha4: f64, alpha5: f64) -> (f64, f64, f64, bool) {
    let (sa4, sa5) = (twist_sin_cos(alpha4).0, twist_sin_cos(alpha5).0);
    // Third column: (c4 sa5 s5, s4 sa5 s5, -sa4 sa5 c5); third row: (sa4 s5 c6, -sa4 s5 s6, .).
    let c5 = (-m.z_axis.z / (sa4 * sa5)).clamp(-1.0, 1.0);
    let s5 = (1.0 - c5 * c5).max(0.0).sqrt();
    let theta5 = atan2(s5, c5);
    if s5.abs() < WRIST_SINGULAR {
        let theta4 = 0.0;
        let rest = (rotation_x(alpha4) * rotation_z(theta5) * rotation_x(alpha5)).transpose() * *m;
        return (theta4, theta5, atan2(rest.x_axis.y, rest.x_axis.x), true);
    }
    let theta4 = atan2(m.z_axis.y / (sa5 * s5), m.z_axis.x / (sa5 * s5));
    let theta6 = atan2(-m.y_axis.z / (sa4 * s5), m.x_axis.z / (sa4 * s5));
    (theta4, theta5, theta6, false)
}
