//! Inverse kinematics: closed-form solution sets for the two common industrial
//! classes, and damped least squares for any chain.
//!
//! - [`spherical_wrist`]: the OPW class (Puma 560, IRB 120/140, KR5, KR6): axes
//!   2 and 3 parallel, axes 4-6 meeting in a wrist centre.
//! - [`ur`]: the UR class: axes 2, 3 and 4 parallel, offset wrist.
//! - [`numeric`]: Levenberg-Marquardt-damped least squares with joint limits,
//!   for any chain (a calibrated robot is no longer exactly analytic).
//!
//! [`Robot::ik`] picks the analytic solver when the model fits a class and falls
//! back to numeric IK otherwise; [`Robot::ik_all`] returns every analytic solution.

pub mod numeric;
pub mod spherical_wrist;
pub mod ur;

use std::f64::consts::TAU;

use glam::DAffine3;
use smallvec::SmallVec;
use thiserror::Error;

use crate::link::{Geometry, JointKind};
use crate::robot::Robot;
use crate::trig::round_nearest;

/// Which branch of each closed-form choice a solution took.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Configuration {
    /// Shoulder branch (first or second root for joint 1).
    pub shoulder: Branch,
    /// Elbow branch (the two roots for joint 3).
    pub elbow: Branch,
    /// Wrist branch (the sign of joint 5).
    pub wrist: Branch,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Branch {
    A,
    B,
}

impl Configuration {
    /// The configuration with every branch index from `bits` (shoulder = bit 2, elbow = bit 1, wrist = bit 0).
    pub fn from_bits(bits: u8) -> Self {
        let branch = |b: u8| if bits & b != 0 { Branch::B } else { Branch::A };
        Configuration {
            shoulder: branch(4),
            elbow: branch(2),
            wrist: branch(1),
        }
    }

    /// Short label such as `"shoulder A; elbow B; wrist A"` (no commas: it sits in CSV cells).
    pub fn label(&self) -> String {
        format!(
            "shoulder {:?}; elbow {:?}; wrist {:?}",
            self.shoulder, self.elbow, self.wrist
        )
    }
}

/// Joint values held inline up to eight joints: a solution set is built without
/// a heap allocation per solution (allocation was a fifth of `ik_all`).
pub type JointValues = SmallVec<[f64; 8]>;

/// One inverse-kinematics solution in controller units.
#[derive(Clone, Debug, PartialEq)]
pub struct Solution {
    pub q: JointValues,
    pub configuration: Configuration,
    /// Near a singularity (wrist: joint 5 near 0; then joints 4 and 6 share one rotation).
    pub singular: bool,
}

/// Why no (acceptable) solution was returned.
#[derive(Clone, Debug, PartialEq, Error)]
pub enum IkError {
    #[error(
        "target is out of reach: the nearest reachable position is {distance_m:.6} m away \
         (0 when only the orientation cannot be reached there)"
    )]
    Unreachable { distance_m: f64 },
    #[error(
        "every solution violates a joint limit (closest: joint {joint} is {excess:.6} beyond its limit; \
         within the limits the nearest reachable position is {distance_m:.6} m away)"
    )]
    OutsideLimits {
        joint: usize,
        excess: f64,
        distance_m: f64,
    },
    #[error("no solution has the configuration {configuration} within the joint limits")]
    ConfigurationUnavailable { configuration: String },
    #[error(
        "numeric IK did not converge: {residual_m:.3e} m / {residual_rad:.3e} rad left after {iterations} iterations"
    )]
    NotConverged {
        residual_m: f64,
        residual_rad: f64,
        iterations: usize,
    },
    #[error("robot `{robot}` needs {expected} seed values, got {got}")]
    SeedLength {
        robot: String,
        expected: usize,
        got: usize,
    },
    #[error("target pose is not finite")]
    NonFiniteTarget,
}

/// Which analytic solver a robot's structure allows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AnalyticClass {
    SphericalWrist,
    Ur,
}

/// How close structural zeros must be for a closed form to apply.
pub(crate) const STRUCTURE_TOLERANCE: f64 = 1e-12;

/// Standard DH parameters `(d, a, alpha)` of a 6-joint robot whose joints are all
/// revolute standard DH (a Hayati joint with beta = 0 counts).
pub(crate) fn dh_table(robot: &Robot) -> Option<[(f64, f64, f64); 6]> {
    if robot.joints.len() != 6 {
        return None;
    }
    let mut table = [(0.0, 0.0, 0.0); 6];
    for (slot, j) in table.iter_mut().zip(&robot.joints) {
        *slot = match (j.kind, j.geometry) {
            (JointKind::Revolute, Geometry::Dh { d, a, alpha }) => (d, a, alpha),
            (JointKind::Revolute, Geometry::Hayati { d, a, alpha, beta })
                if beta.abs() < STRUCTURE_TOLERANCE =>
            {
                (d, a, alpha)
            }
            _ => return None,
        };
    }
    Some(table)
}

/// Wrap a finite angle into `[-pi, pi]`.
#[inline]
pub(crate) fn wrap(angle: f64) -> f64 {
    angle - TAU * round_nearest(angle * INV_TAU)
}

/// `1 / (2 pi)`: turns counted by a multiply (a division costs as much as the rest).
const INV_TAU: f64 = 1.0 / TAU;

impl Robot {
    /// The closed-form class this robot's structure fits, if any.
    pub fn analytic_class(&self) -> Option<AnalyticClass> {
        if spherical_wrist::SphericalWrist::new(self).is_some() {
            Some(AnalyticClass::SphericalWrist)
        } else if ur::UrArm::new(self).is_some() {
            Some(AnalyticClass::Ur)
        } else {
            None
        }
    }

    /// Every closed-form solution for the tool pose `target`, within joint limits,
    /// each joint taken to the 2-pi turn nearest zero that fits its limits.
    pub fn ik_all(&self, target: &DAffine3) -> Result<Vec<Solution>, IkError> {
        if !target.is_finite() {
            return Err(IkError::NonFiniteTarget);
        }
        // Most models have no base or tool transform: skip the inversions then.
        let flange = if self.tool == DAffine3::IDENTITY {
            *target
        } else {
            *target * self.tool.inverse()
        };
        let local = if self.base == DAffine3::IDENTITY {
            flange
        } else {
            self.base.inverse() * flange
        };
        let raw = if let Some(solver) = spherical_wrist::SphericalWrist::new(self) {
            solver.solve(&local)
        } else if let Some(solver) = ur::UrArm::new(self) {
            solver.solve(&local)
        } else {
            // No closed form: the numeric solution from the zero pose stands alone.
            return numeric::solve(
                self,
                target,
                &vec![0.0; self.dof()],
                &numeric::Options::default(),
            )
            .map(|q| {
                vec![Solution {
                    q: q.into(),
                    configuration: Configuration::from_bits(0),
                    singular: false,
                }]
            });
        };
        if raw.is_empty() {
            return Err(IkError::Unreachable {
                distance_m: numeric::distance_to_reach(self, target),
            });
        }
        let mut accepted = Vec::with_capacity(raw.len());
        let mut closest = (usize::MAX, f64::INFINITY);
        for (angles, configuration, singular) in raw {
            match self.to_controller(&angles, None) {
                Ok(q) => accepted.push(Solution {
                    q,
                    configuration,
                    singular,
                }),
                Err((joint, excess)) if excess < closest.1 => closest = (joint, excess),
                Err(_) => {}
            }
        }
        if accepted.is_empty() {
            return Err(IkError::OutsideLimits {
                joint: closest.0 + 1,
                excess: closest.1,
                distance_m: numeric::distance_to_reach(self, target),
            });
        }
        Ok(accepted)
    }

    /// The solution nearest `seed` (in joint space, each joint on its nearest turn):
    /// closed-form when the robot fits a class, polished numerically when the model
    /// is a perturbed analytic one, numeric from `seed` otherwise.
    pub fn ik(&self, target: &DAffine3, seed: &[f64]) -> Result<Solution, IkError> {
        if seed.len() != self.dof() {
            return Err(IkError::SeedLength {
                robot: self.name.clone(),
                expected: self.dof(),
                got: seed.len(),
            });
        }
        if self.analytic_class().is_none() {
            let q = numeric::solve(self, target, seed, &numeric::Options::default())?;
            return Ok(Solution {
                q: q.into(),
                configuration: Configuration::from_bits(0),
                singular: false,
            });
        }
        let solutions = self.ik_all(target)?;
        let best = solutions
            .into_iter()
            .map(|s| {
                let q = self
                    .to_controller(&self.to_model(&s.q), Some(seed))
                    .unwrap_or(s.q.clone());
                Solution { q, ..s }
            })
            .min_by(|a, b| distance(&a.q, seed).total_cmp(&distance(&b.q, seed)))
            .expect("ik_all returns at least one solution");
        Ok(best)
    }

    /// The solution with a named configuration.
    pub fn ik_configuration(
        &self,
        target: &DAffine3,
        configuration: Configuration,
    ) -> Result<Solution, IkError> {
        self.ik_all(target)?
            .into_iter()
            .find(|s| s.configuration == configuration)
            .ok_or_else(|| IkError::ConfigurationUnavailable {
                configuration: configuration.label(),
            })
    }

    /// Model angles (DH theta) for controller values.
    pub(crate) fn to_model(&self, q: &[f64]) -> Vec<f64> {
        self.joints
            .iter()
            .zip(q)
            .map(|(j, &v)| j.motion(v))
            .collect()
    }

    /// Controller values for model angles, each on the 2-pi turn that fits the limits
    /// and lies nearest `near` (or zero). On failure: the joint and how far outside it is.
    pub(crate) fn to_controller(
        &self,
        angles: &[f64],
        near: Option<&[f64]>,
    ) -> Result<JointValues, (usize, f64)> {
        let mut q = JointValues::with_capacity(angles.len());
        for (i, (joint, &theta)) in self.joints.iter().zip(angles).enumerate() {
            // direction is +1 or -1 (validated), so it is its own reciprocal.
            let base = (theta - joint.offset) * joint.direction;
            let target = near.map_or(0.0, |n| n[i]);
            let (lo, hi) = joint.limits;
            // The turn nearest the target, else the nearest one either side that fits.
            let nearest = base + TAU * round_nearest((target - base) * INV_TAU);
            let inside = |v: f64| v >= lo - 1e-12 && v <= hi + 1e-12;
            let value = if inside(nearest) {
                nearest
            } else {
                // The neighbour turns lie farther from the target than `nearest`;
                // take the closer of those that fit.
                let (below, above) = (nearest - TAU, nearest + TAU);
                match (inside(below), inside(above)) {
                    (true, true) if (above - target).abs() < (below - target).abs() => above,
                    (true, _) => below,
                    (false, true) => above,
                    (false, false) => return Err((i, (lo - nearest).max(nearest - hi))),
                }
            };
            q.push(value.clamp(lo, hi));
        }
        Ok(q)
    }
}

fn distance(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum::<f64>()
}
