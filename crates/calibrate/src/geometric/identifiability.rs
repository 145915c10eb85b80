//! Which parameters a pose set can identify, and how well.
//!
//! Columns of the identification Jacobian are scaled to unit length (so metres
//! and radians compare), then singular values tell dependencies: a parameter
//! whose effect is a combination of others' (joint 1's `d` and the base height)
//! gives a near-zero singular value, and is fixed at its nominal value.

use nalgebra::DMatrix;

/// Singular values below this fraction of the largest count as zero.
pub const DEPENDENCY_TOLERANCE: f64 = 1e-4;

/// What the analysis found.
#[derive(Clone, Debug, PartialEq)]
pub struct Identifiability {
    /// Indices (into the analysed columns) that are identified.
    pub active: Vec<usize>,
    /// Indices fixed because they have no effect or depend on others, in the order found.
    pub fixed: Vec<usize>,
    /// Largest over smallest singular value of the scaled Jacobian of `active`.
    pub condition_number: f64,
    /// Borm and Menq's observability index O1: geometric mean of the singular
    /// values over the square root of the pose count.
    pub observability_o1: f64,
}

/// Analyses `jacobian` (rows: residuals of `poses` poses). Of the parameters
/// taking part in a dependency the latest column is fixed, so order columns
/// from most to least wanted (base first keeps the registration general).
pub fn analyse(jacobian: &DMatrix<f64>, poses: usize) -> Identifiability {
    let columns = jacobian.ncols();
    let norms: Vec<f64> = (0..columns).map(|k| jacobian.column(k).norm()).collect();
    let largest = norms.iter().copied().fold(0.0, f64::max);
    let mut fixed: Vec<usize> = (0..columns)
        .filter(|&k| norms[k].is_nan() || norms[k] <= 1e-9 * largest)
        .collect();
    let mut active: Vec<usize> = (0..columns).filter(|k| !fixed.contains(k)).collect();
    loop {
        let scaled = scaled_columns(jacobian, &active, &norms);
        if active.is_empty() {
            return Identifiability {
                active,
                fixed,
                condition_number: f64::INFINITY,
                observability_o1: 0.0,
            };
        }
        let Some(svd) = scaled.try_svd(false, true, crate::SVD_EPSILON, crate::SVD_ITERATIONS)
        else {
            break;
        };
        let singular = &svd.singular_values;
        let (min_index, min) = singular
            .iter()
            .copied()
            .enumerate()
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .unwrap_or((0, 0.0));
        let max = singular.iter().copied().fold(0.0, f64::max);
        if min > DEPENDENCY_TOLERANCE * max {
            let p = singular.len() as f64;
            let geometric_mean = (singular.iter().map(|s| s.ln()).sum::<f64>() / p).exp();
            return Identifiability {
                active,
                fixed,
                condition_number: max / min,
                observability_o1: geometric_mean / (poses.max(1) as f64).sqrt(),
            };
        }
        // Every parameter with a sizeable share of the null direction takes part
        // in the dependency; fixing any of them removes it, so fix the latest.
        let Some(v_t) = svd.v_t else { break };
        let direction = v_t.row(min_index);
        let top = direction.iter().map(|v| v.abs()).fold(0.0, f64::max);
        let pick = (0..active.len())
            .rev()
            .find(|&k| direction[k].abs() >= 0.3 * top)
            .unwrap_or(0);
        fixed.push(active.remove(pick));
    }
    Identifiability {
        active,
        fixed,
        condition_number: f64::INFINITY,
        observability_o1: 0.0,
    }
}

fn scaled_columns(jacobian: &DMatrix<f64>, active: &[usize], norms: &[f64]) -> DMatrix<f64> {
    DMatrix::from_fn(jacobian.nrows(), active.len(), |r, c| {
        jacobian[(r, active[c])] / norms[active[c]]
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec3;

    #[test]
    fn overflowing_jacobians_end_instead_of_spinning() {
        // Values near f64's end overflow inside the SVD's sweeps; the bound on
        // them makes the analysis end, calling nothing identifiable it cannot show.
        let j = DMatrix::from_fn(12, 4, |r, c| if (r + c) % 3 == 0 { 1e300 } else { -1e-300 });
        let result = analyse(&j, 4);
        assert_eq!(result.active.len() + result.fixed.len(), 4);
        let registered = crate::registration::kabsch(
            &[DVec3::new(1e300, 0.0, 0.0), DVec3::Y, DVec3::Z],
            &[DVec3::new(-1e300, 1.0, 0.0), DVec3::X, DVec3::Z],
        );
        let _ = registered;
    }

    #[test]
    fn a_duplicated_column_is_fixed_and_the_rest_kept() {
        // Columns 0 and 2 move the residuals identically; column 3 does nothing.
        let j = DMatrix::from_row_slice(
            4,
            4,
            &[
                1.0, 0.0, 2.0, 0.0, //
                0.0, 1.0, 0.0, 0.0, //
                1.0, 1.0, 2.0, 0.0, //
                2.0, -1.0, 4.0, 0.0,
            ],
        );
        let found = analyse(&j, 4);
        assert_eq!(found.fixed, vec![3, 2]);
        assert_eq!(found.active, vec![0, 1]);
        assert!(found.condition_number.is_finite() && found.condition_number >= 1.0);
    }
}
