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

        // Wrist centre: the flange pulled back along the last link (joint 6 rotates
        // about it). The last link is rigid, so its inverse is a transpose.
        let last_rotation = rotation_x(alpha6);
        let wrist_rotation = flange.matrix3 * last_rotation.transpose();
        let wrist = flange.translation - wrist_rotation * DVec3::new(a6, 0.0, d6);

        // Offset of the wrist centre along axis 2, constant over joints 2 and 3.
        let lateral = d2 + d3 + d4 * c_alpha3;
        let rho = (wrist.x * wrist.x + wrist.y * wrist.y).sqrt();
        let k = (lateral - (wrist.z - d1) * c_alpha1) / s_alpha1;
        if rho < k.abs() {
            return Vec::new();
        }
        let psi = atan2(wrist.y, wrist.x);
        let asin = (k / rho).clamp(-1.0, 1.0).asin();
        // Joint 3's contribution in its own plane: u = (a3, -d4 sin(alpha3)).
        let u = (a3, -d4 * s_alpha3);
        let u_len_squared = u.0 * u.0 + u.1 * u.1;
        let phi = atan2(u.1, u.0);
        let elbow_scale = 1.0 / (2.0 * a2 * u_len_squared.sqrt());

        // The four arm branches (shoulder x elbow) are independent chains of
        // sin_cos / atan2 calls; computed stage by stage over all branches, the
        // CPU overlaps them instead of waiting on one chain at a time.
        let theta1 = [psi + asin, psi + PI - asin];
        let trig1 = theta1.map(sin_cos);
        let mut reachable = [false; 2];
        let mut elbow = [0.0; 2];
        let mut towards_wrist = [0.0; 2];
        let mut wrist_in_frame1 = [DMat3::IDENTITY; 2];
        for s in 0..2 {
            let (s1, c1) = trig1[s];
            // Wrist centre in frame 1.
            let qx = wrist.x * c1 + wrist.y * s1 - a1;
            let py_rot = -wrist.x * s1 + wrist.y * c1;
            let pz = wrist.z - d1;
            let qy = py_rot * c_alpha1 + pz * s_alpha1;
            let cos_elbow = (qx * qx + qy * qy - a2 * a2 - u_len_squared) * elbow_scale;
            reachable[s] = cos_elbow.abs() <= 1.0 + 1e-12;
            elbow[s] = cos_elbow.clamp(-1.0, 1.0).acos();
            towards_wrist[s] = atan2(qy, qx);
            // The wrist rotation seen from frame 1: Rz(t1) Rx(alpha1) is shared by both elbows.
            let frame1 = DMat3::from_cols(
                DVec3::new(c1, s1, 0.0),
                DVec3::new(-s1 * c_alpha1, c1 * c_alpha1, s_alpha1),
                DVec3::new(s1 * s_alpha1, -c1 * s_alpha1, c_alpha1),
            );
            wrist_in_frame1[s] = frame1.transpose() * wrist_rotation;
        }
        // Branch b: shoulder b / 2, elbow b % 2.
        let theta3: [f64; 4] = std::array::from_fn(|b| {
            -phi + if b % 2 == 0 {
                elbow[b / 2]
            } else {
                -elbow[b / 2]
            }
        });
        let trig3 = theta3.map(sin_cos);
        let theta2: [f64; 4] = std::array::from_fn(|b| {
            let (s3, c3) = trig3[b];
            let w = (u.0 * c3 - u.1 * s3, u.0 * s3 + u.1 * c3);
            towards_wrist[b / 2] - atan2(w.1, a2 + w.0)
        });
        // Axes 2 and 3 are parallel (alpha2 = 0): frame 3 in frame 1 is Rz(t2 + t3) Rx(alpha3).
        let trig23: [(f64, f64); 4] = std::array::from_fn(|b| sin_cos(theta2[b] + theta3[b]));
        let wrists: [(f64, f64, f64, bool); 4] = std::array::from_fn(|b| {
            let (s23, c23) = trig23[b];
            let frame3 = DMat3::from_cols(
                DVec3::new(c23, s23, 0.0),
                DVec3::new(-s23 * c_alpha3, c23 * c_alpha3, s_alpha3),
                DVec3::new(s23 * s_alpha3, -c23 * s_alpha3, c_alpha3),
            );
            wrist_angles(
                &(frame3.transpose() * wrist_in_frame1[b / 2]),
                alpha4,
                alpha5,
            )
        });

        let mut solutions = Vec::with_capacity(8);
        for b in (0..4).filter(|b| reachable[b / 2]) {
            let (theta4, theta5, theta6, singular) = wrists[b];
            // The flipped wrist is (t4 + pi, -t5, t6 + pi): the same rotation, as
            // Rz(pi) conjugation flips both right-angle twists. It saves three atan2.
            let flipped = (theta4 + PI, -theta5, theta6 + PI);
            let arm = [wrap(theta1[b / 2]), wrap(theta2[b]), wrap(theta3[b])];
            let branch_bits = ((b / 2) as u8) << 2 | ((b % 2) as u8) << 1;
            for (wrist_bit, (t4, t5, t6)) in [(0u8, (theta4, theta5, theta6)), (1u8, flipped)] {
                solutions.push((
                    [arm[0], arm[1], arm[2], wrap(t4), wrap(t5), wrap(t6)],
                    Configuration::from_bits(branch_bits | wrist_bit),
                    singular,
                ));
            }
        }
        solutions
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
    // atan2 only needs the sign of the common factor (s5 > 0 here).
    let (k4, k6) = (sa5.signum(), sa4.signum());
    let theta4 = atan2(m.z_axis.y * k4, m.z_axis.x * k4);
    let theta6 = atan2(-m.y_axis.z * k6, m.x_axis.z * k6);
    (theta4, theta5, theta6, false)
}
