//! The Levenberg-Marquardt step: a Cholesky factorisation of the damped
//! normal matrix, solved for the step, in buffers the search reuses.
//!
//! The matrices are small (a program's constants, 10-60) and factored about
//! ten times per optimised program, so a general library's allocation and
//! index arithmetic per entry cost more than the arithmetic. The factor is
//! the lower triangle of a row-major buffer: every inner loop runs along one
//! contiguous row.

use gpcal_vm::SimdLevel;

/// Working memory for [`DampedSolver::solve`].
#[derive(Default)]
pub(crate) struct DampedSolver {
    /// The damped matrix by rows, then its lower factor.
    factor: Vec<f64>,
    /// The column being eliminated.
    column: Vec<f64>,
    step: Vec<f64>,
}

impl DampedSolver {
    /// The step `-(N + lambda diag(N))^-1 g` for the symmetric `p` x `p`
    /// matrix `normal` (either storage order) and gradient `g`, if the damped
    /// matrix is positive definite and the step finite. A diagonal entry
    /// below 1e-12 is damped as 1e-12, so a constant the residuals do not
    /// depend on still gets a definite (zero) step.
    pub(crate) fn solve(
        &mut self,
        normal: &[f64],
        gradient: &[f64],
        lambda: f64,
        p: usize,
    ) -> Option<&[f64]> {
        debug_assert!(normal.len() >= p * p && gradient.len() >= p);
        let (a, column) = (&mut self.factor, &mut self.column);
        a.clear();
        a.extend_from_slice(&normal[..p * p]);
        column.clear();
        column.resize(p, 0.0);
        for c in 0..p {
            a[c * p + c] += lambda * normal[c * p + c].max(1e-12);
        }
        let factored = match SimdLevel::detect() {
            // SAFETY: `detect` found AVX2 and FMA on this CPU.
            #[cfg(target_arch = "x86_64")]
            SimdLevel::Avx2 | SimdLevel::Avx512 => unsafe { factor_fma(a, column, p) },
            _ => factor::<false>(a, column, p),
        };
        if !factored {
            return None;
        }
        // L y = -g, then L^T x = y (column by column, along L's rows).
        let step = &mut self.step;
        step.clear();
        step.resize(p, 0.0);
        for i in 0..p {
            let row = &a[i * p..i * p + i + 1];
            step[i] = (-gradient[i] - dot(&row[..i], &step[..i])) / row[i];
        }
        for i in (0..p).rev() {
            let row = &a[i * p..i * p + i + 1];
            step[i] /= row[i];
            let x = step[i];
            for (s, l) in step[..i].iter_mut().zip(&row[..i]) {
                *s -= l * x;
            }
        }
        step.iter().all(|s| s.is_finite()).then_some(&step[..])
    }
}

/// Factors the row-major `p` x `p` matrix `a` in place into its lower
/// triangle, column by column (right-looking): each column's trailing update
/// is one independent multiply-subtract per entry, along the rows (fused
/// with `FUSED`; an entry's update is one operation at any vector width, so
/// AVX2 and AVX-512 give the same bits). False if a pivot is not positive.
#[inline(always)]
fn factor<const FUSED: bool>(a: &mut [f64], column: &mut [f64], p: usize) -> bool {
    for j in 0..p {
        let pivot = a[j * p + j];
        if !(pivot > 0.0 && pivot.is_finite()) {
            return false;
        }
        let root = pivot.sqrt();
        a[j * p + j] = root;
        let inverse = 1.0 / root;
        for i in j + 1..p {
            a[i * p + j] *= inverse;
            column[i] = a[i * p + j];
        }
        for i in j + 1..p {
            let l = column[i];
            let row = &mut a[i * p + j + 1..i * p + i + 1];
            for (x, &c) in row.iter_mut().zip(&column[j + 1..=i]) {
                *x = if FUSED {
                    (-l).mul_add(c, *x)
                } else {
                    *x - l * c
                };
            }
        }
    }
    true
}

/// [`factor`] with fused multiply-adds (compiled to instructions here, where
/// elsewhere `mul_add` would call libm's software fma).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn factor_fma(a: &mut [f64], column: &mut [f64], p: usize) -> bool {
    factor::<true>(a, column, p)
}

/// `a . b` in four partial sums (independent chains the compiler can keep
/// in vector registers), then the tail.
#[inline(always)]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    let mut lanes = [0.0; 4];
    let (a4, b4) = (a.chunks_exact(4), b.chunks_exact(4));
    let tail: f64 = a4
        .remainder()
        .iter()
        .zip(b4.remainder())
        .map(|(x, y)| x * y)
        .sum();
    for (x, y) in a4.zip(b4) {
        for l in 0..4 {
            lanes[l] += x[l] * y[l];
        }
    }
    (lanes[0] + lanes[1]) + (lanes[2] + lanes[3]) + tail
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{DMatrix, DVector};

    /// A random symmetric positive semi-definite matrix `J^T J` (rank `rank`).
    fn gram(p: usize, rank: usize, seed: u64) -> DMatrix<f64> {
        let mut state = seed;
        let mut next = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let j = DMatrix::from_fn(rank, p, |_, _| next());
        j.transpose() * j
    }

    /// The step solves the damped system (checked by its residual), for
    /// sizes around the vector width and for rank-deficient matrices, and
    /// agrees with a general library's Cholesky.
    #[test]
    fn solves_the_damped_system() {
        let mut solver = DampedSolver::default();
        for (p, rank) in [
            (1, 1),
            (3, 3),
            (4, 2),
            (7, 20),
            (21, 30),
            (22, 10),
            (60, 80),
        ] {
            for lambda in [1e-4, 1e-1, 3.0] {
                let normal = gram(p, rank, p as u64 * 31 + rank as u64);
                let g = DVector::from_fn(p, |i, _| (i as f64 * 0.7).sin());
                let step = DVector::from_column_slice(
                    solver
                        .solve(normal.as_slice(), g.as_slice(), lambda, p)
                        .unwrap(),
                );
                let mut damped = normal.clone();
                for c in 0..p {
                    damped[(c, c)] += lambda * normal[(c, c)].max(1e-12);
                }
                let residual = (&damped * &step + &g).norm();
                assert!(
                    residual < 1e-9 * (1.0 + g.norm()),
                    "p {p}: residual {residual}"
                );
                let library = damped.cholesky().unwrap().solve(&(-&g));
                assert!(
                    (library - &step).norm() < 1e-8 * (1.0 + step.norm()),
                    "p {p}"
                );
            }
        }
    }

    /// A matrix that is not positive definite (negative diagonal, or NaN)
    /// gives no step.
    #[test]
    fn an_indefinite_or_broken_matrix_gives_no_step() {
        let mut solver = DampedSolver::default();
        let indefinite = [1.0, 2.0, 2.0, 1.0];
        assert!(solver.solve(&indefinite, &[1.0, 1.0], 1e-4, 2).is_none());
        let broken = [1.0, f64::NAN, f64::NAN, 1.0];
        assert!(solver.solve(&broken, &[1.0, 1.0], 1e-4, 2).is_none());
        // A reused solver still solves after a failure.
        let fine = [2.0, 0.0, 0.0, 4.0];
        let step = solver.solve(&fine, &[2.0, 4.0], 0.0, 2).unwrap();
        assert!(step.iter().all(|s| (s + 1.0).abs() < 1e-15), "{step:?}");
    }
}
