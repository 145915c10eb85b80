//! Local constant optimisation: Levenberg-Marquardt on a program's constants
//! (and its linear scaling), with the exact Jacobian from the VM's forward-mode
//! derivatives. The improved constants are written back into the program
//! (Lamarckian learning): children inherit them.

use gpcal_vm::gradient::{GradientScratch, constant_jacobian_with};
use gpcal_vm::{Dataset, Program, Real, ValidProgram};
// Values from the interpreter and from the derivative pass are the same bits
// (gradient.rs tests it), so mixing them keeps the search deterministic.
use nalgebra::{DMatrix, DVector};

/// How much local search a run does.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LocalSearch {
    /// Levenberg-Marquardt iterations per optimised individual.
    pub iterations: usize,
    /// Probability that an individual is optimised.
    pub probability: f64,
}

/// The outcome for one program.
pub struct Optimised {
    pub program: Program,
    /// Program length x rows over every evaluation the search made.
    pub node_evals: u64,
}

/// Minimises the squared error of `slope * program + intercept` (or of the
/// program itself without `scaling`) against `target` over the constants.
///
/// Values and derivatives are computed in the run's precision `T` (f32 doubles
/// the SIMD lanes); the target, the normal equations and the costs are f64.
pub fn optimise_constants<T: Real + Into<f64>>(
    program: &ValidProgram,
    data: &Dataset<T>,
    target: &[f64],
    iterations: usize,
    scaling: bool,
) -> Optimised {
    let k = program.constants().len();
    let rows = data.rows();
    let cost_per_pass = (program.len() * rows) as u64;
    if k == 0 || iterations == 0 || rows == 0 {
        return Optimised {
            program: program.program().clone(),
            node_evals: 0,
        };
    }
    let mut current = program.clone();
    let mut scratch = GradientScratch::default();
    let (mut values, mut jacobian) = (vec![T::ZERO; rows], vec![T::ZERO; rows * k]);
    let mut trial_values = vec![T::ZERO; rows];
    // The Jacobian's columns and the values in f64, for the normal equations.
    let mut columns = vec![0.0; rows * (k + 1)];
    let mut vm_scratch = gpcal_vm::Scratch::new();
    constant_jacobian_with(
        &mut scratch,
        &current,
        data,
        0..rows,
        &mut values,
        &mut jacobian,
    );
    let mut node_evals = cost_per_pass;
    let mut line = if scaling {
        least_squares_line(&values, target)
    } else {
        (1.0, 0.0)
    };
    let mut cost = sse(&values, target, line);
    let mut lambda = 1e-3;
    let p = k + if scaling { 2 } else { 0 };
    for iteration in 0..iterations {
        let (a, b) = line;
        widen(&jacobian, &values, &mut columns);
        let (jacobian64, values64) = columns.split_at(rows * k);
        let (normal, gradient) = normal_equations(jacobian64, values64, target, k, scaling, line);
        let mut improved = false;
        for _ in 0..8 {
            let mut damped = normal.clone();
            for c in 0..p {
                damped[(c, c)] += lambda * normal[(c, c)].max(1e-12);
            }
            let Some(cholesky) = damped.cholesky() else {
                lambda *= 10.0;
                continue;
            };
            let step = cholesky.solve(&(-&gradient));
            if !step.iter().all(|s| s.is_finite()) {
                lambda *= 10.0;
                continue;
            }
            let constants: Vec<f64> = current
                .constants()
                .iter()
                .zip(step.iter())
                .map(|(c, s)| c + s)
                .collect();
            let mut trial = current.clone();
            if trial.set_constants(&constants).is_err() {
                break;
            }
            let trial_line = if scaling {
                (a + step[k], b + step[k + 1])
            } else {
                (1.0, 0.0)
            };
            // Trials need values only: the VM's interpreter is far cheaper than
            // the derivatives, which are computed once a step is accepted.
            if trial
                .evaluate(data, &mut trial_values, &mut vm_scratch)
                .is_err()
            {
                break;
            }
            node_evals += cost_per_pass;
            let trial_cost = sse(&trial_values, target, trial_line);
            if trial_cost.is_finite() && trial_cost < cost {
                current = trial;
                std::mem::swap(&mut values, &mut trial_values);
                if iteration + 1 < iterations {
                    constant_jacobian_with(
                        &mut scratch,
                        &current,
                        data,
                        0..rows,
                        &mut values,
                        &mut jacobian,
                    );
                    node_evals += cost_per_pass;
                }
                line = trial_line;
                cost = trial_cost;
                lambda = (lambda / 3.0).max(1e-12);
                improved = true;
                break;
            }
            lambda *= 4.0;
        }
        if !improved {
            break;
        }
    }
    Optimised {
        program: current.into_program(),
        node_evals,
    }
}

/// `J^T J` and `J^T r` for the residuals `r = a f + b - y`, whose Jacobian
/// columns are `a df/dc_k`, then `f` and `1` when fitting the scaling too.
///
/// Built from dot products of the Jacobian's contiguous per-constant columns,
/// never materialising `J` (the copy, its transpose and a general matrix
/// product took a fifth of the local search's time).
fn normal_equations(
    jacobian: &[f64],
    values: &[f64],
    target: &[f64],
    k: usize,
    scaling: bool,
    line: (f64, f64),
) -> (DMatrix<f64>, DVector<f64>) {
    // The sums run in the same order at every width; with FMA each product is
    // fused into its sum (one rounding fewer), so CPUs with FMA (AVX2 and
    // AVX-512 alike) agree bit for bit and a CPU without it may differ in the
    // last bits of the local search.
    #[cfg(target_arch = "x86_64")]
    match gpcal_vm::SimdLevel::detect() {
        // SAFETY: `detect` found these features on this CPU.
        gpcal_vm::SimdLevel::Avx512 => {
            return unsafe { normal_equations_avx512(jacobian, values, target, k, scaling, line) };
        }
        // SAFETY: as above.
        gpcal_vm::SimdLevel::Avx2 => {
            return unsafe { normal_equations_avx2(jacobian, values, target, k, scaling, line) };
        }
        gpcal_vm::SimdLevel::Baseline => {}
    }
    normal_equations_body::<false>(jacobian, values, target, k, scaling, line)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512vl,avx2,fma")]
unsafe fn normal_equations_avx512(
    jacobian: &[f64],
    values: &[f64],
    target: &[f64],
    k: usize,
    scaling: bool,
    line: (f64, f64),
) -> (DMatrix<f64>, DVector<f64>) {
    normal_equations_body::<true>(jacobian, values, target, k, scaling, line)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn normal_equations_avx2(
    jacobian: &[f64],
    values: &[f64],
    target: &[f64],
    k: usize,
    scaling: bool,
    line: (f64, f64),
) -> (DMatrix<f64>, DVector<f64>) {
    normal_equations_body::<true>(jacobian, values, target, k, scaling, line)
}

/// `FUSED`: the caller enabled FMA, so products fuse into their sums.
#[inline(always)]
fn normal_equations_body<const FUSED: bool>(
    jacobian: &[f64],
    values: &[f64],
    target: &[f64],
    k: usize,
    scaling: bool,
    (a, b): (f64, f64),
) -> (DMatrix<f64>, DVector<f64>) {
    let rows = values.len();
    let p = k + if scaling { 2 } else { 0 };
    let residual: Vec<f64> = values
        .iter()
        .zip(target)
        .map(|(v, t)| a * v + b - t)
        .collect();
    let ones = vec![1.0; if scaling { rows } else { 0 }];
    // Column c of J, before its factor (a for the constants, 1 for f and 1).
    let column = |c: usize| -> &[f64] {
        if c < k {
            &jacobian[c * rows..(c + 1) * rows]
        } else if c == k {
            values
        } else {
            &ones
        }
    };
    let factor = |c: usize| if c < k { a } else { 1.0 };
    // Every pair of columns, a band of rows at a time: the band stays in L1
    // across the pairs (a whole-column dot product per pair streamed the
    // Jacobian from L2 once per pair, which bounded this). Lane i still sums
    // rows i mod LANES in order, so the bits are those of one dot product per pair.
    const BAND: usize = 128;
    let full = rows - rows % LANES;
    let mut pairs = vec![[0.0; LANES]; p * p];
    let mut along = vec![[0.0; LANES]; p];
    for start in (0..full).step_by(BAND) {
        let end = (start + BAND).min(full);
        for c1 in 0..p {
            let x = &column(c1)[start..end];
            for c2 in c1..p {
                dot_into::<FUSED>(x, &column(c2)[start..end], &mut pairs[c1 * p + c2]);
            }
            dot_into::<FUSED>(x, &residual[start..end], &mut along[c1]);
        }
    }
    let tail = |x: &[f64], y: &[f64]| -> f64 {
        x[full..].iter().zip(&y[full..]).map(|(p, q)| p * q).sum()
    };
    let mut normal = DMatrix::zeros(p, p);
    let mut gradient = DVector::zeros(p);
    for c1 in 0..p {
        for c2 in c1..p {
            let sum = pairs[c1 * p + c2].iter().sum::<f64>() + tail(column(c1), column(c2));
            let v = factor(c1) * factor(c2) * sum;
            normal[(c1, c2)] = v;
            normal[(c2, c1)] = v;
        }
        let sum = along[c1].iter().sum::<f64>() + tail(column(c1), &residual);
        gradient[c1] = factor(c1) * sum;
    }
    (normal, gradient)
}

/// Partial sums per dot product: lane i takes rows i mod LANES. Enough
/// independent chains to hide the add latency (with eight, the loop waited on
/// its two AVX2 accumulators); a fixed count keeps the bits the same at any
/// SIMD width.
const LANES: usize = 32;

/// Add `x . y` into the partial sums (`x.len()` is a multiple of [`LANES`]).
#[inline(always)]
fn dot_into<const FUSED: bool>(x: &[f64], y: &[f64], partial: &mut [f64; LANES]) {
    for (xc, yc) in x.chunks_exact(LANES).zip(y.chunks_exact(LANES)) {
        for i in 0..LANES {
            partial[i] = if FUSED {
                xc[i].mul_add(yc[i], partial[i])
            } else {
                partial[i] + xc[i] * yc[i]
            };
        }
    }
}

/// Copy the Jacobian, then the values, into `out` as f64.
fn widen<T: Real + Into<f64>>(jacobian: &[T], values: &[T], out: &mut [f64]) {
    // Two plain loops rather than one over a chained iterator: they vectorise.
    let (head, tail) = out.split_at_mut(jacobian.len());
    for (o, &v) in head.iter_mut().zip(jacobian) {
        *o = v.into();
    }
    for (o, &v) in tail.iter_mut().zip(values) {
        *o = v.into();
    }
}

/// Sum of squared residuals `a v + b - t`, in [`LANES`] partial sums like [`dot_into`].
fn sse<T: Real + Into<f64>>(values: &[T], target: &[f64], (a, b): (f64, f64)) -> f64 {
    let mut partial = [0.0; LANES];
    let (vs, ts) = (values.chunks_exact(LANES), target.chunks_exact(LANES));
    let squared = |v: T, t: f64| {
        let e = a * v.into() + b - t;
        e * e
    };
    let tail: f64 = vs
        .remainder()
        .iter()
        .zip(ts.remainder())
        .map(|(&v, &t)| squared(v, t))
        .sum();
    for (vc, tc) in vs.zip(ts) {
        for i in 0..LANES {
            partial[i] += squared(vc[i], tc[i]);
        }
    }
    partial.iter().sum::<f64>() + tail
}

/// The least-squares `(slope, intercept)` of `target` on `values`.
pub fn least_squares_line<T: Copy + Into<f64>>(values: &[T], target: &[f64]) -> (f64, f64) {
    let n = values.len().max(1) as f64;
    let mean_v = values.iter().map(|&v| v.into()).sum::<f64>() / n;
    let mean_t = target.iter().sum::<f64>() / n;
    let (mut cov, mut var) = (0.0, 0.0);
    for (v, t) in values.iter().map(|&v| v.into()).zip(target) {
        cov += (v - mean_v) * (t - mean_t);
        var += (v - mean_v) * (v - mean_v);
    }
    let slope = if var > 0.0 { cov / var } else { 0.0 };
    (slope, mean_t - slope * mean_v)
}

#[cfg(test)]
mod tests {
    use super::*;
    use gpcal_vm::infix::parse;

    /// In f32 data the search still finds the constants to f32 precision.
    #[test]
    fn recovers_constants_in_f32() {
        let names = vec!["x".to_string()];
        let x: Vec<f32> = (0..300).map(|i| i as f32 / 50.0 - 3.0).collect();
        let y: Vec<f32> = x.iter().map(|v| (1.7 * v).sin() + 0.4 * v * v).collect();
        let data = Dataset::from_columns(names.clone(), vec![x]).unwrap();
        let start = parse("sin(1.2 * x) + 0.1 * square(x)", &names)
            .unwrap()
            .validate(1)
            .unwrap();
        let y: Vec<f64> = y.iter().map(|&v| v.into()).collect();
        let found = optimise_constants(&start, &data, &y, 50, false);
        let constants = &found.program.constants;
        assert!((constants[0] - 1.7).abs() < 1e-4, "{constants:?}");
        assert!((constants[1] - 0.4).abs() < 1e-4, "{constants:?}");
    }

    /// The right structure with wrong constants converges to the true ones.
    #[test]
    fn recovers_the_constants_of_a_known_formula() {
        let names = vec!["x".to_string()];
        let x: Vec<f64> = (0..300).map(|i| i as f64 / 50.0 - 3.0).collect();
        let y: Vec<f64> = x.iter().map(|v| (1.7 * v).sin() + 0.4 * v * v).collect();
        let data = Dataset::from_columns(names.clone(), vec![x]).unwrap();
        let start = parse("sin(1.2 * x) + 0.1 * square(x)", &names)
            .unwrap()
            .validate(1)
            .unwrap();
        for scaling in [false, true] {
            let found = optimise_constants(&start, &data, &y, 50, scaling);
            let constants = &found.program.constants;
            assert!((constants[0] - 1.7).abs() < 1e-8, "{constants:?}");
            assert!((constants[1] - 0.4).abs() < 1e-8, "{constants:?}");
            assert!(found.node_evals > 0);
        }
    }
}
