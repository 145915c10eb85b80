//! A serial chain: base, joints, tool; forward kinematics and the Jacobian.

use crate::mass::Masses;
use glam::{DAffine3, DVec3};

use crate::error::KinematicsError;
use crate::link::{Joint, JointKind};
use crate::trig::sin_cos;

/// A serial robot: `base * A_1(q_1) * ... * A_n(q_n)` is the flange, `* tool` the tool point.
#[derive(Clone, Debug, PartialEq)]
pub struct Robot {
    pub name: String,
    /// Where the parameters come from (datasheet, toolbox, calibration run).
    pub source: String,
    pub joints: Vec<Joint>,
    /// World (or robot-base) frame to the first joint's base frame.
    pub base: DAffine3,
    /// Flange to tool centre point.
    pub tool: DAffine3,
    /// Link masses and payload, where the description gives them.
    pub masses: Masses,
}

/// The geometric Jacobian: column `i` is `[linear; angular]` velocity of the
/// tool point per unit velocity of joint `i`, in world coordinates.
#[derive(Clone, Debug, PartialEq)]
pub struct Jacobian {
    pub columns: Vec<[f64; 6]>,
}

impl Jacobian {
    /// Entry at `row` (0..6: vx, vy, vz, wx, wy, wz) and joint `column`.
    pub fn get(&self, row: usize, column: usize) -> f64 {
        self.columns[column][row]
    }
}

impl Robot {
    pub fn dof(&self) -> usize {
        self.joints.len()
    }

    /// Each joint's kind, in order (what its values measure: angles or lengths).
    pub fn joint_kinds(&self) -> Vec<JointKind> {
        self.joints.iter().map(|j| j.kind).collect()
    }

    fn check(&self, q: &[f64]) -> Result<(), KinematicsError> {
        if q.len() != self.joints.len() {
            return Err(KinematicsError::JointCount {
                robot: self.name.clone(),
                expected: self.joints.len(),
                got: q.len(),
            });
        }
        if let Some(index) = q.iter().position(|v| !v.is_finite()) {
            return Err(KinematicsError::NonFiniteJoint {
                index,
                value: q[index],
            });
        }
        Ok(())
    }

    /// Flange pose for joint values `q` (controller units: rad, m).
    pub fn flange(&self, q: &[f64]) -> Result<DAffine3, KinematicsError> {
        self.check(q)?;
        const SHORT: usize = 8;
        if self.joints.len() > SHORT {
            return Ok(self
                .joints
                .iter()
                .zip(q)
                .fold(self.base, |t, (joint, &qi)| joint.then(&t, qi)));
        }
        // Every joint's sin/cos first: independent of the chain, they overlap in
        // the pipeline instead of waiting on the previous link's product.
        let mut trig = [(0.0, 1.0); SHORT];
        for ((slot, joint), &qi) in trig.iter_mut().zip(&self.joints).zip(q) {
            *slot = sin_cos(joint.motion(qi));
        }
        Ok(self
            .joints
            .iter()
            .zip(q)
            .zip(trig)
            .fold(self.base, |t, ((joint, &qi), sc)| {
                joint.then_with(&t, qi, sc)
            }))
    }

    /// Tool pose (the flange when the tool is the identity).
    pub fn fk(&self, q: &[f64]) -> Result<DAffine3, KinematicsError> {
        let flange = self.flange(q)?;
        // Most models carry no tool: skip the 3x4 product (a third of fk's cost).
        Ok(if self.tool == DAffine3::IDENTITY {
            flange
        } else {
            flange * self.tool
        })
    }

    /// Every frame: `[base, after joint 1, ..., after joint n (flange), tool]`.
    pub fn frames(&self, q: &[f64]) -> Result<Vec<DAffine3>, KinematicsError> {
        self.check(q)?;
        let mut frames = Vec::with_capacity(self.joints.len() + 2);
        let mut t = self.base;
        frames.push(t);
        for (joint, &qi) in self.joints.iter().zip(q) {
            t = joint.then(&t, qi);
            frames.push(t);
        }
        frames.push(t * self.tool);
        Ok(frames)
    }

    /// Tool poses for many joint vectors (`q` holds `dof` values per pose).
    pub fn fk_batch(&self, q: &[f64]) -> Result<Vec<DAffine3>, KinematicsError> {
        let n = self.dof().max(1);
        if !q.len().is_multiple_of(n) {
            return Err(KinematicsError::JointCount {
                robot: self.name.clone(),
                expected: n,
                got: q.len() % n,
            });
        }
        q.chunks_exact(n).map(|qi| self.fk(qi)).collect()
    }

    /// Geometric Jacobian of the tool point.
    pub fn jacobian(&self, q: &[f64]) -> Result<Jacobian, KinematicsError> {
        let frames = self.frames(q)?;
        let tip = frames[frames.len() - 1].translation;
        let columns = self
            .joints
            .iter()
            .enumerate()
            .map(|(i, joint)| {
                let (point, axis) = joint.world_axis(&frames[i], &frames[i + 1]);
                let (linear, angular) = match joint.kind {
                    JointKind::Revolute => (axis.cross(tip - point), axis),
                    JointKind::Prismatic => (axis, DVec3::ZERO),
                };
                let (linear, angular) = (linear * joint.direction, angular * joint.direction);
                [
                    linear.x, linear.y, linear.z, angular.x, angular.y, angular.z,
                ]
            })
            .collect();
        Ok(Jacobian { columns })
    }

    /// Whether `q` is inside every joint's limits.
    pub fn within_limits(&self, q: &[f64]) -> bool {
        q.len() == self.joints.len()
            && self
                .joints
                .iter()
                .zip(q)
                .all(|(j, &v)| v >= j.limits.0 && v <= j.limits.1)
    }
}
