//! Damped least squares IK for any chain, with joint limits.

use glam::{DAffine3, DMat3, DQuat, DVec3};

use super::IkError;
use crate::robot::Robot;

/// Settings for the numeric solver.
#[derive(Clone, Debug)]
pub struct Options {
    pub max_iterations: usize,
    /// Converged when the position error is below this (m)...
    pub position_tolerance: f64,
    /// ...and the orientation error below this (rad).
    pub orientation_tolerance: f64,
    /// Solve for position only (3 equations) instead of the full pose.
    pub position_only: bool,
    /// Initial Levenberg-Marquardt damping (adapted every step).
    pub damping: f64,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            max_iterations: 200,
            position_tolerance: 1e-10,
            orientation_tolerance: 1e-10,
            position_only: false,
            damping: 1e-3,
        }
    }
}

/// Pose error `[dp; dw]` taking `current` to `target` (world frame).
fn pose_error(current: &DAffine3, target: &DAffine3) -> (DVec3, DVec3) {
    let dp = target.translation - current.translation;
    (
        dp,
        rotation_vector(target.matrix3 * current.matrix3.transpose()),
    )
}

/// Axis times angle of a rotation matrix, accurate for small angles (where
/// `acos` of the trace or of a quaternion's `w` loses half the digits).
pub fn rotation_vector(r: DMat3) -> DVec3 {
    let skew = DVec3::new(
        r.y_axis.z - r.z_axis.y,
        r.z_axis.x - r.x_axis.z,
        r.x_axis.y - r.y_axis.x,
    ) * 0.5;
    let sin = skew.length();
    let cos = (r.x_axis.x + r.y_axis.y + r.z_axis.z - 1.0) * 0.5;
    if cos > -0.9 {
        let angle = sin.atan2(cos);
        if sin < 1e-300 {
            DVec3::ZERO
        } else {
            skew * (angle / sin)
        }
    } else {
        // Near a half turn the skew part vanishes: the quaternion is well conditioned there.
        let (axis, angle) = DQuat::from_mat3(&r).normalize().to_axis_angle();
        axis * angle
    }
}

/// Joint values reaching the tool pose `target`, starting from `seed`.
///
/// Levenberg-Marquardt: each step solves `(J Jᵀ + λ² I) y = e`, `dq = Jᵀ y`,
/// accepting it only if the error falls (then λ shrinks) and otherwise growing λ.
/// Joint values are clamped into their limits after every step.
pub fn solve(
    robot: &Robot,
    target: &DAffine3,
    seed: &[f64],
    options: &Options,
) -> Result<Vec<f64>, IkError> {
    if !target.is_finite() {
        return Err(IkError::NonFiniteTarget);
    }
    if seed.len() != robot.dof() {
        return Err(IkError::SeedLength {
            robot: robot.name.clone(),
            expected: robot.dof(),
            got: seed.len(),
        });
    }
    let clamp = |q: &mut [f64]| {
        for (v, j) in q.iter_mut().zip(&robot.joints) {
            *v = v.clamp(j.limits.0, j.limits.1);
        }
    };
    let rows = if options.position_only { 3 } else { 6 };
    let weight = |e: &(DVec3, DVec3)| {
        if options.position_only {
            e.0.length_squared()
        } else {
            e.0.length_squared() + e.1.length_squared()
        }
    };
    let mut q = seed.to_vec();
    clamp(&mut q);
    let mut error = pose_error(&robot.fk(&q).expect("length checked"), target);
    let mut lambda = options.damping;
    for _ in 0..options.max_iterations {
        if error.0.length() < options.position_tolerance
            && (options.position_only || error.1.length() < options.orientation_tolerance)
        {
            return Ok(q);
        }
        let jacobian = robot.jacobian(&q).expect("length checked");
        let e = [
            error.0.x, error.0.y, error.0.z, error.1.x, error.1.y, error.1.z,
        ];
        let mut improved = false;
        for _ in 0..10 {
            // A = J Jᵀ + λ² I (rows x rows, symmetric positive definite).
            let mut a = [[0.0; 6]; 6];
            for (r, row) in a.iter_mut().enumerate().take(rows) {
                for (c, cell) in row.iter_mut().enumerate().take(rows) {
                    *cell = jacobian
                        .columns
                        .iter()
                        .map(|col| col[r] * col[c])
                        .sum::<f64>();
                }
                row[r] += lambda * lambda;
            }
            let Some(y) = cholesky_solve(&a, &e, rows) else {
                lambda *= 10.0;
                continue;
            };
            let mut trial: Vec<f64> = q
                .iter()
                .zip(&jacobian.columns)
                .map(|(v, col)| v + (0..rows).map(|r| col[r] * y[r]).sum::<f64>())
                .collect();
            clamp(&mut trial);
            let trial_error = pose_error(&robot.fk(&trial).expect("length checked"), target);
            if weight(&trial_error) < weight(&error) {
                q = trial;
                error = trial_error;
                lambda = (lambda * 0.3).max(1e-12);
                improved = true;
                break;
            }
            lambda *= 10.0;
        }
        if !improved {
            break;
        }
    }
    let converged = error.0.length() < options.position_tolerance
        && (options.position_only || error.1.length() < options.orientation_tolerance);
    if converged {
        Ok(q)
    } else {
        Err(IkError::NotConverged {
            residual_m: error.0.length(),
            residual_rad: if options.position_only {
                0.0
            } else {
                error.1.length()
            },
            iterations: options.max_iterations,
        })
    }
}

/// Distance (m) from `target` to the nearest pose the robot reaches, estimated by
/// position-only least squares from a few spread seeds.
pub fn distance_to_reach(robot: &Robot, target: &DAffine3) -> f64 {
    let options = Options {
        position_only: true,
        max_iterations: 100,
        ..Options::default()
    };
    let seeds: Vec<Vec<f64>> = (0..8)
        .map(|k| {
            robot
                .joints
                .iter()
                .enumerate()
                .map(|(i, j)| {
                    let t = ((k * 7 + i * 3) % 8) as f64 / 7.0;
                    j.limits.0 + t * (j.limits.1 - j.limits.0)
                })
                .collect()
        })
        .collect();
    seeds
        .iter()
        .map(|seed| match solve(robot, target, seed, &options) {
            Ok(_) => 0.0,
            Err(IkError::NotConverged { residual_m, .. }) => residual_m,
            Err(_) => f64::INFINITY,
        })
        .fold(f64::INFINITY, f64::min)
}

/// Solve `a x = b` for the leading `n x n` block of a symmetric positive definite `a`.
fn cholesky_solve(a: &[[f64; 6]; 6], b: &[f64; 6], n: usize) -> Option<[f64; 6]> {
    let mut l = [[0.0; 6]; 6];
    for i in 0..n {
        for j in 0..=i {
            let sum: f64 = (0..j).map(|k| l[i][k] * l[j][k]).sum();
            if i == j {
                let d = a[i][i] - sum;
                if d <= 0.0 || !d.is_finite() {
                    return None;
                }
                l[i][i] = d.sqrt();
            } else {
                l[i][j] = (a[i][j] - sum) / l[j][j];
            }
        }
    }
    let mut y = [0.0; 6];
    for i in 0..n {
        y[i] = (b[i] - (0..i).map(|k| l[i][k] * y[k]).sum::<f64>()) / l[i][i];
    }
    let mut x = [0.0; 6];
    for i in (0..n).rev() {
        x[i] = (y[i] - (i + 1..n).map(|k| l[k][i] * x[k]).sum::<f64>()) / l[i][i];
    }
    Some(x)
}

/// IK for `robot`, a perturbed version of the analytic `nominal` (a calibrated
/// model): each of the nominal closed-form solutions, nearest `near` first, seeds
/// the numeric solver until one converges.
pub fn solve_from_nominal(
    nominal: &Robot,
    robot: &Robot,
    target: &DAffine3,
    near: &[f64],
    options: &Options,
) -> Result<Vec<f64>, IkError> {
    let mut seeds: Vec<Vec<f64>> = match nominal.ik_all(target) {
        Ok(solutions) => solutions.into_iter().map(|s| s.q.into_vec()).collect(),
        Err(_) => Vec::new(),
    };
    let gap = |q: &[f64]| {
        q.iter()
            .zip(near)
            .map(|(a, b)| (a - b) * (a - b))
            .sum::<f64>()
    };
    seeds.sort_by(|a, b| gap(a).total_cmp(&gap(b)));
    seeds.push(near.to_vec());
    let mut last = Err(IkError::NotConverged {
        residual_m: f64::INFINITY,
        residual_rad: f64::INFINITY,
        iterations: 0,
    });
    for seed in &seeds {
        last = solve(robot, target, seed, options);
        if last.is_ok() {
            return last;
        }
    }
    last
}
