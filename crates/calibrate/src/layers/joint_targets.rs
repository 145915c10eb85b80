//! Joint-space targets for an inverse correction that only constrain what was
//! measured.
//!
//! A position-only measurement fixes three of a pose's joint-correction
//! components (to first order, `J_p dq = b`); the other `dof - 3` are free.
//! The seed paper's target, `q_command - IK(measured position, nominal
//! orientation)`, picks one point of that set: the one that keeps the model's
//! orientation, which routes every error through the inverse wrist Jacobian
//! (a `1 / sin q5` term, and q4/q6 pairs that cancel). Per-joint programs fit
//! that badly. Here the target is instead the point of each pose's solution
//! set nearest the current fit, so the programs and the targets settle
//! together on simple per-joint functions that reach the measured positions.
//! With orientation measured the set is a single point and nothing is free.

use nalgebra::{DMatrix, DVector};

/// Relative singular-value cut-off of the constraint pseudo-inverse.
const RANK_TOLERANCE: f64 = 1e-9;

/// Position noise (m) against which the additive model's prior is weighed:
/// a tracker's order of magnitude.
const NOISE_M: f64 = 1e-5;

/// One pose's constraint `A dq = b`, stored as its projector.
#[derive(Clone, Debug)]
struct PoseConstraint {
    a: DMatrix<f64>,
    b: DVector<f64>,
    /// `A^+ A`: the part of a joint correction the measurement sees.
    seen: DMatrix<f64>,
    /// `A^+ b`: the smallest correction that explains the measurement.
    least: DVector<f64>,
}

/// The solution sets of every fitting pose.
#[derive(Clone, Debug)]
pub struct JointTargets {
    poses: Vec<PoseConstraint>,
    dof: usize,
}

impl JointTargets {
    /// `rows[i]` are pose i's measured Jacobian rows (each `dof` long: the
    /// position rows, plus the orientation rows when orientation was
    /// measured) and `observed[i]` the joint correction it was measured to
    /// need; that correction is where the pose's set passes through.
    pub fn new(rows: &[Vec<Vec<f64>>], observed: &[Vec<f64>], dof: usize) -> JointTargets {
        let poses = rows
            .iter()
            .zip(observed)
            .map(|(rows, dq)| {
                let a = DMatrix::from_fn(rows.len(), dof, |r, c| rows[r][c]);
                let b = &a * DVector::from_column_slice(dq);
                let pinv = a
                    .clone()
                    .try_svd(true, true, crate::SVD_EPSILON, crate::SVD_ITERATIONS)
                    .and_then(|svd| {
                        let largest = svd.singular_values.max();
                        svd.pseudo_inverse(largest * RANK_TOLERANCE).ok()
                    })
                    .unwrap_or_else(|| DMatrix::zeros(dof, rows.len()));
                PoseConstraint {
                    seen: &pinv * &a,
                    least: &pinv * &b,
                    a,
                    b,
                }
            })
            .collect();
        JointTargets { poses, dof }
    }

    /// Per joint (outer) and pose (inner): the point of each pose's set
    /// nearest `fit` (same layout), `fit + A^+ (b - A fit)`.
    pub fn nearest(&self, fit: &[Vec<f64>]) -> Vec<Vec<f64>> {
        let mut out = vec![Vec::with_capacity(self.poses.len()); self.dof];
        for (i, pose) in self.poses.iter().enumerate() {
            let f = DVector::from_fn(self.dof, |j, _| fit[j][i]);
            let target = &pose.least + &f - &pose.seen * &f;
            for (column, v) in out.iter_mut().zip(target.iter()) {
                column.push(*v);
            }
        }
        out
    }

    /// Per joint and pose, the correction of the joint-space error model that
    /// best explains every pose at once: joint j's correction a linear
    /// combination of its own basis functions (`basis[j][k][pose]`, each of
    /// magnitude about 1; `prior_rad(k)` is the prior standard deviation of
    /// term k's coefficient), fitted by regularised least squares on the
    /// measured rows. Physical joint errors (offsets, gear harmonics,
    /// compliance) are functions of that kind, so this picks the free
    /// components the way the robot does.
    pub fn additive(
        &self,
        basis: &[Vec<Vec<f64>>],
        prior_rad: impl Fn(usize) -> f64,
    ) -> Vec<Vec<f64>> {
        let Some(coefficients) = self.additive_coefficients(basis, |_, k| prior_rad(k)) else {
            return self.least();
        };
        (0..self.dof)
            .map(|j| {
                (0..self.poses.len())
                    .map(|i| {
                        basis.get(j).map_or(0.0, |functions| {
                            functions
                                .iter()
                                .zip(&coefficients[j])
                                .map(|(f, c)| c * f[i])
                                .sum()
                        })
                    })
                    .collect()
            })
            .collect()
    }

    /// The coefficients of [`additive`](Self::additive)'s model, per joint in
    /// `basis` order (`prior_rad(j, k)`: joint j's term k); `None` when the
    /// normal equations are singular.
    pub fn additive_coefficients(
        &self,
        basis: &[Vec<Vec<f64>>],
        prior_rad: impl Fn(usize, usize) -> f64,
    ) -> Option<Vec<Vec<f64>>> {
        let offsets: Vec<usize> = basis
            .iter()
            .scan(0, |at, b| {
                let here = *at;
                *at += b.len();
                Some(here)
            })
            .collect();
        let unknowns: usize = basis.iter().map(Vec::len).sum();
        let rows: usize = self.poses.iter().map(|p| p.a.nrows()).sum();
        let mut design = DMatrix::zeros(rows, unknowns);
        let mut rhs = DVector::zeros(rows);
        let mut row = 0;
        for (i, pose) in self.poses.iter().enumerate() {
            for r in 0..pose.a.nrows() {
                for (j, functions) in basis.iter().enumerate() {
                    for (k, f) in functions.iter().enumerate() {
                        design[(row, offsets[j] + k)] = pose.a[(r, j)] * f[i];
                    }
                }
                rhs[row] = pose.b[r];
                row += 1;
            }
        }
        // A Gaussian prior on each coefficient (rad): directions the poses
        // barely see (a basis function that hardly varies over them, such as
        // cos q6 when q6 is held fixed) stay near zero instead of taking large
        // values that cancel on these poses and explode on others.
        let mut normal = design.transpose() * &design;
        for (j, functions) in basis.iter().enumerate() {
            for k in 0..functions.len() {
                let ratio = NOISE_M / prior_rad(j, k);
                normal[(offsets[j] + k, offsets[j] + k)] += ratio * ratio;
            }
        }
        let solution = normal.cholesky()?.solve(&(design.transpose() * rhs));
        Some(
            basis
                .iter()
                .enumerate()
                .map(|(j, functions)| {
                    (0..functions.len())
                        .map(|k| solution[offsets[j] + k])
                        .collect()
                })
                .collect(),
        )
    }

    /// The smallest correction explaining each pose (the start, `fit = 0`).
    pub fn least(&self) -> Vec<Vec<f64>> {
        (0..self.dof)
            .map(|j| self.poses.iter().map(|p| p.least[j]).collect())
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(values: &[f64]) -> Vec<f64> {
        values.to_vec()
    }

    #[test]
    fn nearest_point_satisfies_the_constraint_and_moves_least() {
        // One pose, 3 joints, one measured row: dq1 + 2 dq2 = 3 (observed 3,0,0).
        let targets = JointTargets::new(&[vec![row(&[1.0, 2.0, 0.0])]], &[vec![3.0, 0.0, 0.0]], 3);
        let least = targets.least();
        // Minimum-norm solution: (3/5, 6/5, 0).
        assert!((least[0][0] - 0.6).abs() < 1e-12 && (least[1][0] - 1.2).abs() < 1e-12);
        assert!(least[2][0].abs() < 1e-12);
        let fit = vec![vec![1.0], vec![0.0], vec![5.0]];
        let near = targets.nearest(&fit);
        let (a, b, c) = (near[0][0], near[1][0], near[2][0]);
        assert!((a + 2.0 * b - 3.0).abs() < 1e-12);
        // The unmeasured joint keeps the fit's value; the step is along (1, 2).
        assert!((c - 5.0).abs() < 1e-12);
        assert!(((a - 1.0) * 2.0 - b).abs() < 1e-12);
    }

    #[test]
    fn the_additive_model_recovers_a_joint_error_and_ignores_what_barely_varies() {
        // Two joints, one measured row per pose: dq1 + dq2 = b. The truth is a
        // joint-1 error of 2e-4 sin(q1); joint 2's basis function hardly varies
        // (1e-6 times noise), as cos q6 does when q6 is held fixed.
        let poses = 60;
        let q1: Vec<f64> = (0..poses).map(|i| i as f64 * 0.1).collect();
        let tiny: Vec<f64> = (0..poses)
            .map(|i| 1e-6 * ((i * 7919) % 13) as f64)
            .collect();
        let rows: Vec<Vec<Vec<f64>>> = (0..poses).map(|_| vec![vec![1.0, 1.0]]).collect();
        let observed: Vec<Vec<f64>> = q1.iter().map(|q| vec![2e-4 * q.sin(), 0.0]).collect();
        let targets = JointTargets::new(&rows, &observed, 2);
        let basis = vec![
            vec![q1.iter().map(|q| q.sin()).collect()],
            vec![tiny.clone()],
        ];
        let fit = targets.additive(&basis, |_| 1e-4);
        for i in 0..poses {
            assert!((fit[0][i] - 2e-4 * q1[i].sin()).abs() < 1e-6, "pose {i}");
            assert!(fit[1][i].abs() < 1e-9, "pose {i}: {}", fit[1][i]);
        }
    }

    #[test]
    fn a_fully_measured_pose_has_one_target() {
        let rows = vec![row(&[1.0, 0.0]), row(&[1.0, 1.0])];
        let targets = JointTargets::new(&[rows], &[vec![0.5, -0.25]], 2);
        let near = targets.nearest(&[vec![9.0], vec![-4.0]]);
        assert!((near[0][0] - 0.5).abs() < 1e-12 && (near[1][0] + 0.25).abs() < 1e-12);
    }
}
