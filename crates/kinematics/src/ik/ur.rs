//! Closed-form IK for UR-type arms: axes 2, 3 and 4 parallel, an offset wrist
//! (`alpha = [±pi/2, 0, 0, ±pi/2, ∓pi/2, 0]`, `a = [0, a2, a3, 0, 0, 0]`),
//! derived on standard DH parameters.
//!
//! 1. Joint 1: frame 5's origin sits at the constant offset `d2 + d3 + d4` along
//!    axis 2 (two roots).
//! 2. Joint 5: the tool axis's component along axis 2 is `cos(t5)`-scaled by `d6` (two roots).
//! 3. Joint 6: axis 2 seen from the flange.
//! 4. Joints 2-4: the planar three-link problem in frame 1 (two roots).

use glam::{DAffine3, DVec3};

use super::{Configuration, STRUCTURE_TOLERANCE, dh_table, wrap};
use crate::link::dh_with;
use crate::robot::Robot;
use crate::trig::{atan2, sin_cos, twist_sin_cos};

#[derive(Clone, Debug)]
pub struct UrArm {
    table: [(f64, f64, f64); 6],
}

const WRIST_SINGULAR: f64 = 1e-9;

/// Standard DH link transform for a joint angle given as `(sin, cos)`.
fn dh(trig: (f64, f64), (d, a, alpha): (f64, f64, f64)) -> DAffine3 {
    dh_with(trig, d, a, alpha)
}

/// Inverse of a rotation-plus-translation: the transpose, no determinant.
fn rigid_inverse(t: &DAffine3) -> DAffine3 {
    let r = t.matrix3.transpose();
    DAffine3 {
        matrix3: r,
        translation: -(r * t.translation),
    }
}

impl UrArm {
    pub fn new(robot: &Robot) -> Option<Self> {
        let table = dh_table(robot)?;
        let zero = |v: f64| v.abs() < STRUCTURE_TOLERANCE;
        let right_angle =
            |v: f64| (v.abs() - std::f64::consts::FRAC_PI_2).abs() < STRUCTURE_TOLERANCE;
        let fits = right_angle(table[0].2)
            && zero(table[0].1)
            && zero(table[1].2)
            && zero(table[2].2)
            && !zero(table[1].1)
            && !zero(table[2].1)
            && right_angle(table[3].2)
            && zero(table[3].1)
            && right_angle(table[4].2)
            && zero(table[4].1)
            && zero(table[5].1)
            && zero(table[5].2)
            && !zero(table[5].0)
            && zero(table[1].0 + table[2].0)
            && (table[3].2.sin() * table[4].2.sin() + 1.0).abs() < STRUCTURE_TOLERANCE;
        fits.then_some(UrArm { table })
    }

    pub fn solve(&self, flange: &DAffine3) -> Vec<([f64; 6], Configuration, bool)> {
        let t = &self.table;
        let (d1, _, alpha1) = t[0];
        let (_, a2, _) = t[1];
        let (_, a3, _) = t[2];
        let (d4, _, alpha4) = t[3];
        let (d6, _, _) = t[5];
        let sa1 = twist_sin_cos(alpha1).0;
        let sa4 = twist_sin_cos(alpha4).0;

        let p6 = flange.translation;
        let z6 = flange.matrix3.z_axis;
        let p5 = p6 - z6 * d6;
        // Axis 2 in the base frame is Rz(t1) Rx(alpha1) z = (sa1 s1, -sa1 c1, 0).
        let rho = p5.x.hypot(p5.y);
        let k = d4 / sa1;
        if rho < k.abs() {
            return Vec::new();
        }
        let psi = atan2(p5.y, p5.x);
        let asin = (k / rho).clamp(-1.0, 1.0).asin();

        // Stage by stage over the independent branches (shoulder, then wrist,
        // then elbow), so the CPU overlaps their sin_cos / atan2 chains.
        let theta1 = [psi + asin, psi + std::f64::consts::PI - asin];
        let trig1 = theta1.map(sin_cos);
        let mut c5 = [0.0; 2];
        let mut reachable = [false; 2];
        let mut axis2 = [DVec3::ZERO; 2];
        for s in 0..2 {
            let (s1, c1) = trig1[s];
            axis2[s] = DVec3::new(sa1 * s1, -sa1 * c1, 0.0);
            // Along axis 2 the flange sits at d4 + d6 cos(t5): z6 . axis2 = cos(t5)
            // because y4 = sin(alpha4) axis2 and sin(alpha4) sin(alpha5) = -1.
            let along = (p6 - DVec3::new(0.0, 0.0, d1)).dot(axis2[s]);
            let c = (along - d4) / d6;
            reachable[s] = c.abs() <= 1.0 + 1e-12;
            c5[s] = c.clamp(-1.0, 1.0);
        }
        let theta5_a = c5.map(f64::acos);
        // Wrist branch w = 2 s + (0: sin t5 >= 0, 1: sin t5 < 0).
        let sign = |w: usize| if w.is_multiple_of(2) { 1.0 } else { -1.0 };
        let s5: [f64; 4] =
            std::array::from_fn(|w| sign(w) * (1.0 - c5[w / 2] * c5[w / 2]).max(0.0).sqrt());
        let theta6: [f64; 4] = std::array::from_fn(|w| {
            // y4 in flange coordinates is (s5 c6, -s5 s6, -sin(alpha5) c5); atan2
            // needs only the sign of s5.
            let y4 = flange.matrix3.transpose() * (axis2[w / 2] * sa4);
            if s5[w].abs() < WRIST_SINGULAR {
                0.0
            } else {
                atan2(-y4.y * sign(w), y4.x * sign(w))
            }
        });
        let trig6 = theta6.map(sin_cos);
        let mut planar = [(0.0, 0.0, 0.0, 0.0); 4];
        for (w, slot) in planar.iter_mut().enumerate() {
            // Frame 4 in frame 1 (every link is rigid: inverses are transposes),
            // then the planar three-link chain.
            let t14 = rigid_inverse(&dh(trig1[w / 2], t[0]))
                * *flange
                * rigid_inverse(&dh(trig6[w], t[5]))
                * rigid_inverse(&dh((s5[w], c5[w / 2]), t[4]));
            let x4 = t14.matrix3.x_axis;
            let (px, py) = (t14.translation.x, t14.translation.y);
            *slot = (atan2(x4.y, x4.x), atan2(py, px), px, py);
        }
        let mut solutions = Vec::with_capacity(8);
        for w in 0..4 {
            let s = w / 2;
            if !reachable[s] {
                continue;
            }
            let (theta234, towards, px, py) = planar[w];
            let cos3 = (px * px + py * py - a2 * a2 - a3 * a3) / (2.0 * a2 * a3);
            if cos3.abs() > 1.0 + 1e-12 {
                continue;
            }
            let cos3 = cos3.clamp(-1.0, 1.0);
            let elbow = cos3.acos();
            let sin3 = (1.0 - cos3 * cos3).max(0.0).sqrt();
            let theta5 = sign(w) * theta5_a[s];
            let singular = s5[w].abs() < WRIST_SINGULAR;
            let wrist_bit = (w % 2) as u8;
            for (elbow_bit, theta3, s3) in [(0u8, elbow, sin3), (2u8, -elbow, -sin3)] {
                let theta2 = towards - atan2(a3 * s3, a2 + a3 * cos3);
                let theta4 = theta234 - theta2 - theta3;
                solutions.push((
                    [
                        wrap(theta1[s]),
                        wrap(theta2),
                        wrap(theta3),
                        wrap(theta4),
                        wrap(theta5),
                        wrap(theta6[w]),
                    ],
                    Configuration::from_bits(((s as u8) << 2) | elbow_bit | wrist_bit),
                    singular,
                ));
            }
        }
        solutions
    }
}
