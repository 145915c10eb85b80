//! Levenberg-Marquardt for small dense least-squares problems (tens of
//! parameters, thousands of residuals), on nalgebra.

use nalgebra::{DMatrix, DVector};

/// Settings for [`levenberg_marquardt`].
#[derive(Clone, Debug)]
pub struct LmOptions {
    pub max_iterations: usize,
    /// Stop when an accepted step lowers the cost by less than this fraction.
    pub relative_tolerance: f64,
    pub initial_damping: f64,
    /// Also stop when every parameter moves by less than this many of its
    /// standard errors (from `s^2 (JᵀJ)^-1`): further steps are below what the
    /// data can tell. Real robots carry errors no geometric model has, and
    /// without this the fit creeps along flat valleys for hundreds of steps.
    pub step_tolerance_sigma: f64,
}

impl Default for LmOptions {
    fn default() -> Self {
        LmOptions {
            max_iterations: 100,
            relative_tolerance: 1e-12,
            initial_damping: 1e-3,
            step_tolerance_sigma: 1e-3,
        }
    }
}

/// Where the solver stopped.
#[derive(Clone, Debug)]
pub struct LmResult {
    pub x: Vec<f64>,
    /// Sum of squared residuals at `x`.
    pub cost: f64,
    pub iterations: usize,
    pub converged: bool,
    /// Jacobian at `x` (rows: residuals, columns: parameters).
    pub jacobian: DMatrix<f64>,
}

/// Minimises `|r(x)|^2` from `x0`. Each step solves
/// `(JᵀJ + λ diag(JᵀJ)) δ = -Jᵀr` (Marquardt's scaling makes the damping
/// independent of parameter units); a step is kept only if the cost falls.
pub fn levenberg_marquardt(
    residuals: impl Fn(&[f64]) -> Vec<f64>,
    jacobian: impl Fn(&[f64]) -> DMatrix<f64>,
    x0: &[f64],
    options: &LmOptions,
) -> LmResult {
    let mut x = x0.to_vec();
    let mut r = DVector::from_vec(residuals(&x));
    let mut cost = r.norm_squared();
    let mut j = jacobian(&x);
    let mut lambda = options.initial_damping;
    let mut iterations = 0;
    let mut converged = x.is_empty();
    while iterations < options.max_iterations && !converged {
        iterations += 1;
        let jt = j.transpose();
        let normal = &jt * &j;
        let gradient = &jt * &r;
        let diagonal: Vec<f64> = (0..x.len()).map(|k| normal[(k, k)].max(1e-30)).collect();
        let degrees_of_freedom = r.len().saturating_sub(x.len()).max(1) as f64;
        let variances: Option<Vec<f64>> = normal.clone().try_inverse().map(|inverse| {
            (0..x.len())
                .map(|k| inverse[(k, k)].max(0.0) * cost / degrees_of_freedom)
                .collect()
        });
        let mut improved = false;
        for _ in 0..30 {
            let mut damped = normal.clone();
            for (k, d) in diagonal.iter().enumerate() {
                damped[(k, k)] += lambda * d;
            }
            let Some(cholesky) = damped.cholesky() else {
                lambda *= 10.0;
                continue;
            };
            let step = cholesky.solve(&(-&gradient));
            let trial: Vec<f64> = x.iter().zip(step.iter()).map(|(a, b)| a + b).collect();
            let trial_r = DVector::from_vec(residuals(&trial));
            let trial_cost = trial_r.norm_squared();
            if trial_cost.is_finite() && trial_cost < cost {
                let gain = (cost - trial_cost) / cost.max(f64::MIN_POSITIVE);
                let small_step = variances.as_ref().is_some_and(|v| {
                    step.iter()
                        .zip(v)
                        .all(|(d, var)| d.abs() <= options.step_tolerance_sigma * var.sqrt())
                });
                x = trial;
                r = trial_r;
                cost = trial_cost;
                lambda = (lambda / 3.0).max(1e-12);
                improved = true;
                converged = gain < options.relative_tolerance || small_step;
                break;
            }
            lambda *= 4.0;
        }
        if !improved {
            // No step lowers the cost: at a minimum to working precision.
            converged = true;
            break;
        }
        j = jacobian(&x);
    }
    LmResult {
        x,
        cost,
        iterations,
        converged,
        jacobian: j,
    }
}

/// Central-difference Jacobian of `residuals` at `x` with per-parameter steps,
/// columns computed in parallel (each is independent, so the result does not
/// depend on the thread count).
pub fn central_difference_jacobian(
    residuals: &(impl Fn(&[f64]) -> Vec<f64> + Sync),
    x: &[f64],
    steps: &[f64],
    rows: usize,
) -> DMatrix<f64> {
    use rayon::prelude::*;
    let columns: Vec<Vec<f64>> = (0..x.len())
        .into_par_iter()
        .map(|k| {
            let mut up = x.to_vec();
            let mut down = x.to_vec();
            up[k] += steps[k];
            down[k] -= steps[k];
            let (a, b) = (residuals(&up), residuals(&down));
            a.iter()
                .zip(&b)
                .map(|(u, d)| (u - d) / (2.0 * steps[k]))
                .collect()
        })
        .collect();
    DMatrix::from_fn(rows, x.len(), |row, column| columns[column][row])
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Rosenbrock as least squares: r = (10 (y - x^2), 1 - x), minimum at (1, 1).
    #[test]
    fn finds_the_rosenbrock_minimum() {
        let residuals = |p: &[f64]| vec![10.0 * (p[1] - p[0] * p[0]), 1.0 - p[0]];
        let jacobian = |p: &[f64]| DMatrix::from_row_slice(2, 2, &[-20.0 * p[0], 10.0, -1.0, 0.0]);
        let result = levenberg_marquardt(residuals, jacobian, &[-1.2, 1.0], &LmOptions::default());
        assert!(result.converged);
        assert!((result.x[0] - 1.0).abs() < 1e-9 && (result.x[1] - 1.0).abs() < 1e-9);
    }

    #[test]
    fn central_differences_match_the_analytic_jacobian() {
        let residuals = |p: &[f64]| vec![p[0].sin() * p[1], p[1].exp(), p[0] * p[0]];
        let j = central_difference_jacobian(&residuals, &[0.4, -0.3], &[1e-6, 1e-6], 3);
        let expected = [
            0.4f64.cos() * -0.3,
            0.4f64.sin(),
            0.0,
            (-0.3f64).exp(),
            0.8,
            0.0,
        ];
        for (k, e) in expected.iter().enumerate() {
            assert!((j[(k / 2, k % 2)] - e).abs() < 1e-8, "{k}");
        }
    }
}
