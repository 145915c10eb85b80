//! Geometric sensitivities: per joint, the share of the joint correction that a
//! unit error of each geometric parameter calls for.
//!
//! A small deviation `dp_k` of parameter `k` (a link length, twist or joint
//! offset; the tool point) moves the tool by `T_k(q) dp_k`. The smallest joint
//! change that moves it back is `-J⁺ T_k dp_k`, with `J⁺ = Jᵀ(JJᵀ)⁻¹` the
//! position Jacobian's minimum-norm inverse. Offered as inputs to an inverse
//! correction (joint `j`'s program reads `(J⁺ T_k)_j` for every `k`), a linear
//! combination of them is exactly the first-order effect of any geometric
//! error, so evolution spends its nodes on what geometry cannot say (gears,
//! compliance) and the weights read as parameter errors in m and rad.
//!
//! `T_k` is a central difference over the one link (or tool) the parameter
//! changes, so every geometry convention is covered by `params::apply`.

use glam::{DAffine3, DMat3, DVec3};
use gpcal_kinematics::{Joint, Robot};

use crate::params::{self, Parameter, Part};

/// Step of the central difference (m or rad). The difference is exact to
/// about `STEP^2` relative (1e-8: the effects are smooth at arm scale), and
/// rounding enters as `1e-16 / STEP`, so an exporter that multiplies the
/// chain in another order agrees with gpcal to about 1e-12.
pub const STEP: f64 = 1e-4;

/// Below this `det(JJᵀ)` (m⁶) the position Jacobian is treated as singular
/// and the sensitivities as zero.
const MIN_DETERMINANT: f64 = 1e-18;

/// What one parameter changes, perturbed by `+STEP` and `-STEP`.
#[derive(Clone, Debug)]
enum Change {
    Joint {
        index: usize,
        plus: Joint,
        minus: Joint,
    },
    Tool {
        plus: DAffine3,
        minus: DAffine3,
    },
}

/// A link as `(before, after, offset)`: `Joint::motion_split` with the joint offset.
pub type LinkSplit = (DAffine3, DAffine3, f64);

/// The parameters a robot's inverse corrections get a sensitivity for.
#[derive(Clone, Debug)]
pub struct Sensitivities {
    parameters: Vec<Parameter>,
    changes: Vec<Change>,
}

impl Sensitivities {
    /// Joint geometry, joint offsets and the tool point of `robot` (the base
    /// is registered before any correction is fitted).
    pub fn new(robot: &Robot) -> Sensitivities {
        let parameters: Vec<Parameter> = params::layout(robot, 1, false)
            .into_iter()
            .filter(|p| p.part != Part::Base)
            .collect();
        let changes = parameters
            .iter()
            .map(|&p| {
                let plus = params::apply(robot, &[p], &[STEP]);
                let minus = params::apply(robot, &[p], &[-STEP]);
                match p.part {
                    Part::Joint(index) => Change::Joint {
                        index,
                        plus: plus.joints[index].clone(),
                        minus: minus.joints[index].clone(),
                    },
                    _ => Change::Tool {
                        plus: plus.tool,
                        minus: minus.tool,
                    },
                }
            })
            .collect();
        Sensitivities {
            parameters,
            changes,
        }
    }

    pub fn len(&self) -> usize {
        self.parameters.len()
    }

    pub fn is_empty(&self) -> bool {
        self.parameters.is_empty()
    }

    /// Input names, one per parameter: `g_j2_a`, `g_tool_x`.
    pub fn names(&self) -> Vec<String> {
        self.parameters
            .iter()
            .map(|p| format!("g_{}", p.to_string().replace('.', "_")))
            .collect()
    }

    /// The parameters, in input order.
    pub fn parameters(&self) -> &[Parameter] {
        &self.parameters
    }

    /// For exporters, per parameter: the joint whose link it changes (`None`:
    /// the tool) and, at `+STEP` then `-STEP`, that link's `(before, after,
    /// offset)` in [`Joint::motion_split`]'s form (the changed tool transform
    /// in `before` for the tool).
    pub fn perturbations(&self) -> Vec<(Option<usize>, [LinkSplit; 2])> {
        self.changes
            .iter()
            .map(|change| match change {
                Change::Joint { index, plus, minus } => {
                    let split = |j: &Joint| {
                        let (before, _, after) = j.motion_split();
                        (before, after, j.offset)
                    };
                    (Some(*index), [split(plus), split(minus)])
                }
                Change::Tool { plus, minus } => (
                    None,
                    [
                        (*plus, DAffine3::IDENTITY, 0.0),
                        (*minus, DAffine3::IDENTITY, 0.0),
                    ],
                ),
            })
            .collect()
    }

    /// Tool displacement per unit deviation of each parameter at joints `q`
    /// (robot base frame), or `None` when `q` does not fit the robot.
    pub fn displacements(&self, robot: &Robot, q: &[f64]) -> Option<Vec<DVec3>> {
        let frames = robot.frames(q).ok()?;
        let n = robot.dof();
        let tip = frames[n + 1].translation;
        // The tip in each joint's frame: a change of link i moves what is after it rigidly.
        let local: Vec<DVec3> = (1..=n)
            .map(|i| frames[i].inverse().transform_point3(tip))
            .collect();
        let scale = 0.5 / STEP;
        Some(
            self.changes
                .iter()
                .map(|change| match change {
                    Change::Joint { index, plus, minus } => {
                        let at = |joint: &Joint| {
                            (frames[*index] * joint.transform(q[*index]))
                                .transform_point3(local[*index])
                        };
                        (at(plus) - at(minus)) * scale
                    }
                    Change::Tool { plus, minus } => {
                        (frames[n].transform_point3(plus.translation)
                            - frames[n].transform_point3(minus.translation))
                            * scale
                    }
                })
                .collect(),
        )
    }

    /// `out[j][k] = (J⁺ T_k)_j` at joints `q`: joint `j`'s share of undoing a
    /// unit deviation of parameter `k`. Zeros where `q` is singular or invalid.
    pub fn joint_shares(&self, robot: &Robot, q: &[f64]) -> Vec<Vec<f64>> {
        let n = robot.dof();
        let mut out = vec![vec![0.0; self.len()]; n];
        let (Some(moves), Ok(jacobian)) = (self.displacements(robot, q), robot.jacobian(q)) else {
            return out;
        };
        let columns: Vec<DVec3> = jacobian
            .columns
            .iter()
            .map(|c| DVec3::new(c[0], c[1], c[2]))
            .collect();
        let mut normal = DMat3::ZERO;
        for c in &columns {
            normal += DMat3::from_cols(*c * c.x, *c * c.y, *c * c.z);
        }
        let det = normal.determinant();
        // Also false for NaN: a non-finite Jacobian gives zeros too.
        if det.abs().partial_cmp(&MIN_DETERMINANT) != Some(std::cmp::Ordering::Greater) {
            return out;
        }
        let inverse = normal.inverse();
        for (k, displacement) in moves.iter().enumerate() {
            let y = inverse * *displacement;
            for (j, c) in columns.iter().enumerate() {
                out[j][k] = c.dot(y);
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn puma() -> Robot {
        gpcal_kinematics::builtin("puma560").unwrap()
    }

    #[test]
    fn displacements_match_a_perturbed_robot() {
        let robot = puma();
        let s = Sensitivities::new(&robot);
        let q = [0.3, -0.7, 0.4, 1.1, -0.5, 0.9];
        let moves = s.displacements(&robot, &q).unwrap();
        for (k, p) in s.parameters().iter().enumerate() {
            let h = 1e-5;
            let moved = params::apply(&robot, &[*p], &[h])
                .fk(&q)
                .unwrap()
                .translation;
            let expected = (moved - robot.fk(&q).unwrap().translation) / h;
            let error = (moves[k] - expected).length();
            assert!(error < 1e-4, "{p}: {:?} vs {expected:?}", moves[k]);
        }
    }

    #[test]
    fn shares_undo_a_geometric_error_to_first_order() {
        let robot = puma();
        let s = Sensitivities::new(&robot);
        let q = [0.3, -0.7, 0.4, 1.1, -0.5, 0.9];
        let deltas: Vec<f64> = (0..s.len())
            .map(|k| 1e-4 * ((k as f64 * 1.7).sin()))
            .collect();
        let wrong = params::apply(&robot, s.parameters(), &deltas);
        let shares = s.joint_shares(&robot, &q);
        // The correction the shares give: dq_j = -sum_k shares[j][k] delta_k.
        let dq: Vec<f64> = shares
            .iter()
            .map(|row| -row.iter().zip(&deltas).map(|(a, b)| a * b).sum::<f64>())
            .collect();
        let corrected: Vec<f64> = q.iter().zip(&dq).map(|(a, b)| a + b).collect();
        let target = robot.fk(&q).unwrap().translation;
        let before = (wrong.fk(&q).unwrap().translation - target).length();
        let after = (wrong.fk(&corrected).unwrap().translation - target).length();
        assert!(before > 1e-4, "{before}");
        assert!(after < 0.01 * before, "{after} vs {before}");
    }
}
