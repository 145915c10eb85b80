//! Local constant optimisation: Levenberg-Marquardt on a program's constants
//! (and its linear scaling), with the exact Jacobian from the VM's forward-mode
//! derivatives. The improved constants are written back into the program
//! (Lamarckian learning): children inherit them.

mod damped_step;
mod normal_equations;
pub(crate) mod stage;

use damped_step::DampedSolver;
use gpcal_vm::{Dataset, Program, Real, ValidProgram};
use normal_equations::{NormalScratch, jacobian_normal_equations};

use crate::evaluation::row_totals::{RowTotals, Whole};

/// How much local search a run does.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LocalSearch {
    /// Levenberg-Marquardt iterations per optimised individual. An iteration
    /// is one trial step, accepted or not (as in Ceres' TinySolver, which
    /// Operon uses), so the budget bounds the evaluations made.
    pub iterations: usize,
    /// Probability that an individual is optimised.
    pub probability: f64,
    /// Take each step's Jacobian on a fixed random sample of this many
    /// training rows (when there are more): the normal equations cost rows x
    /// constants^2, and a sample of thousands of rows estimates them as well
    /// as all; every trial step is still accepted or rejected on all rows.
    /// `None`: all rows.
    pub jacobian_rows: Option<usize>,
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
    let mut scratch = SearchScratch::default();
    optimise_constants_in(
        &mut scratch,
        program,
        data,
        target,
        None,
        iterations,
        scaling,
    )
}

/// Working memory of the search. A worker keeps one for every program it
/// optimises: a fresh one per program would allocate and zero its buffers
/// (the tangents alone are stack depth x block rows x constants) each time.
pub struct SearchScratch<T> {
    normal: NormalScratch<T>,
    vm: gpcal_vm::Scratch<T>,
    values: Vec<T>,
    solver: DampedSolver,
}

impl<T: Real> Default for SearchScratch<T> {
    fn default() -> Self {
        SearchScratch {
            normal: NormalScratch::default(),
            vm: gpcal_vm::Scratch::new(),
            values: Vec::new(),
            solver: DampedSolver::default(),
        }
    }
}

/// [`optimise_constants`] in `scratch` (the result does not depend on what
/// it held before), with the Jacobian taken on `sample` (a subset of the
/// rows of `data` and its target) when given, instead of all rows. Its normal
/// equations are scaled up to the full row count, so the damped step and the
/// reduction it predicts are on the same footing as the cost over all rows,
/// which decides whether a step is accepted.
pub fn optimise_constants_in<T: Real + Into<f64>>(
    scratch: &mut SearchScratch<T>,
    program: &ValidProgram,
    data: &Dataset<T>,
    target: &[f64],
    sample: Option<(&Dataset<T>, &[f64])>,
    iterations: usize,
    scaling: bool,
) -> Optimised {
    optimise_constants_over(
        &Whole, scratch, program, data, target, sample, iterations, scaling,
    )
}

/// [`optimise_constants_in`] with its totals over rows made by `over`: for
/// a data-parallel run's shard, over every rank's rows (collective; a
/// `sample` is then the same gathered rows on every rank).
#[allow(clippy::too_many_arguments)]
pub(crate) fn optimise_constants_over<T: Real + Into<f64>>(
    over: &impl RowTotals,
    scratch: &mut SearchScratch<T>,
    program: &ValidProgram,
    data: &Dataset<T>,
    target: &[f64],
    sample: Option<(&Dataset<T>, &[f64])>,
    iterations: usize,
    scaling: bool,
) -> Optimised {
    let k = program.constants().len();
    let rows = over.total_rows(data.rows());
    let cost_per_pass = (program.len() * rows) as u64;
    let sample = sample.filter(|(d, t)| d.rows() > 0 && d.rows() == t.len());
    let jacobian_rows = sample.map_or(rows, |(d, _)| d.rows());
    let jacobian_pass = (program.len() * jacobian_rows) as u64;
    let to_full = rows as f64 / jacobian_rows.max(1) as f64;
    // Scaling by 1 (no sample) is exact, so one path serves both.
    let normal_equations = |scratch: &mut NormalScratch<T>, at: &ValidProgram, line| {
        let (mut normal, mut gradient) = match sample {
            Some((d, t)) => jacobian_normal_equations(&Whole, scratch, at, d, t, scaling, line),
            None => jacobian_normal_equations(over, scratch, at, data, target, scaling, line),
        };
        normal *= to_full;
        gradient *= to_full;
        (normal, gradient)
    };
    let unchanged = |node_evals| Optimised {
        program: program.program().clone(),
        node_evals,
    };
    if k == 0 || iterations == 0 || rows == 0 {
        return unchanged(0);
    }
    // Trials reuse one program and one constants buffer: only the constants
    // differ, and an accepted trial swaps places with the current program.
    let mut current = program.clone();
    let mut trial = program.clone();
    let mut constants = Vec::with_capacity(k);
    let SearchScratch {
        normal: scratch,
        vm: vm_scratch,
        values,
        solver,
    } = scratch;
    // The start's values set the scaling and the cost; then every trial
    // reuses the buffer (each evaluation overwrites all of it).
    values.resize(data.rows(), T::ZERO);
    if current.evaluate(data, values, vm_scratch).is_err() {
        return unchanged(0);
    }
    // With row weights (the data's), every sum below counts each row by its weight.
    let weights = data.weights();
    let mut line = if scaling {
        weighted_line(over, values, target, weights)
    } else {
        (1.0, 0.0)
    };
    let mut cost = sse(over, values, target, weights, line);
    let (mut normal, mut gradient) = normal_equations(scratch, &current, line);
    let mut node_evals = cost_per_pass + jacobian_pass;
    let p = k + if scaling { 2 } else { 0 };
    // Damping `lambda` (relative to the diagonal) and its growth factor on a
    // rejected step, updated from the gain ratio (Madsen, Nielsen & Tingleff).
    let (mut lambda, mut growth) = (1e-4, 2.0);
    for iteration in 0..iterations {
        if cost == 0.0 {
            break;
        }
        let Some(step) = solver.solve(normal.as_slice(), gradient.as_slice(), lambda, p) else {
            (lambda, growth) = (lambda * growth, growth * 2.0);
            continue;
        };
        let norm = step.iter().map(|s| s * s).sum::<f64>().sqrt();
        let size: f64 = current
            .constants()
            .iter()
            .map(|c| c * c)
            .sum::<f64>()
            .sqrt();
        if norm <= STEP_TOLERANCE * (size + STEP_TOLERANCE) {
            break;
        }
        constants.clear();
        constants.extend(current.constants().iter().zip(step).map(|(c, s)| c + s));
        if trial.set_constants(&constants).is_err() {
            break;
        }
        let trial_line = if scaling {
            (line.0 + step[k], line.1 + step[k + 1])
        } else {
            (1.0, 0.0)
        };
        // Trials need values only: the VM's interpreter is far cheaper than
        // the derivatives, which are computed once a step is accepted.
        if trial.evaluate(data, values, vm_scratch).is_err() {
            break;
        }
        node_evals += cost_per_pass;
        let trial_cost = sse(over, values, target, weights, trial_line);
        if !(trial_cost.is_finite() && trial_cost < cost) {
            (lambda, growth) = (lambda * growth, growth * 2.0);
            continue;
        }
        // The reduction the linearised model predicts, `-g.s + lambda s.D.s`
        // (both terms positive for the damped Gauss-Newton step).
        let damping: f64 = (0..p)
            .map(|c| lambda * normal[(c, c)].max(1e-12) * step[c] * step[c])
            .sum();
        let along: f64 = gradient.iter().zip(step).map(|(g, s)| g * s).sum();
        let predicted = -along + damping;
        let gain = (cost - trial_cost) / predicted.max(f64::MIN_POSITIVE);
        std::mem::swap(&mut current, &mut trial);
        line = trial_line;
        cost = trial_cost;
        if iteration + 1 < iterations {
            (normal, gradient) = normal_equations(scratch, &current, line);
            node_evals += jacobian_pass;
        }
        let shrink = 1.0 - (2.0 * gain - 1.0).powi(3);
        (lambda, growth) = ((lambda * shrink.max(1.0 / 3.0)).max(1e-12), 2.0);
    }
    Optimised {
        program: current.into_program(),
        node_evals,
    }
}

/// A step shorter than this, relative to the constants' norm, ends the search:
/// the constants have converged as far as the data's precision shows.
const STEP_TOLERANCE: f64 = 1e-8;

/// Partial sums in [`sse`]: lane i takes rows i mod LANES, enough independent
/// chains to hide the add latency; a fixed count keeps the bits the same at any SIMD width.
const LANES: usize = 32;

/// Sum of squared residuals `a v + b - t` (each times its row's weight when
/// weighted), chunk by chunk ([`RowTotals`]).
fn sse<T: Real + Into<f64>>(
    over: &impl RowTotals,
    values: &[T],
    target: &[f64],
    weights: Option<&[T]>,
    line: (f64, f64),
) -> f64 {
    let [total] = over.total(values.len(), |r| {
        let w = weights.map(|w| &w[r.clone()]);
        [chunk_sse(&values[r.clone()], &target[r], w, line)]
    });
    total
}

/// [`sse`] over one chunk, in [`LANES`] partial sums.
fn chunk_sse<T: Real + Into<f64>>(
    values: &[T],
    target: &[f64],
    weights: Option<&[T]>,
    (a, b): (f64, f64),
) -> f64 {
    if let Some(weights) = weights {
        // The unweighted sum's lanes and tail, so weights of one give its bits.
        let mut partial = [0.0; LANES];
        let whole = values.len() - values.len() % LANES;
        let term = |i: usize| {
            let e = a * values[i].into() + b - target[i];
            weights[i].into() * (e * e)
        };
        let tail: f64 = (whole..values.len()).map(term).sum();
        for start in (0..whole).step_by(LANES) {
            for (i, lane) in partial.iter_mut().enumerate() {
                *lane += term(start + i);
            }
        }
        return partial.iter().sum::<f64>() + tail;
    }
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

/// The weighted least-squares `(slope, intercept)` of `target` on `values`,
/// or [`least_squares_line`] without weights.
///
/// Totals chunk by chunk ([`RowTotals`]): the means first, then the
/// centred sums.
fn weighted_line<T: Copy + Into<f64>>(
    over: &impl RowTotals,
    values: &[T],
    target: &[f64],
    weights: Option<&[T]>,
) -> (f64, f64) {
    let n = values.len();
    let w = |i: usize| -> f64 { weights.map_or(1.0, |w| w[i].into()) };
    let [total, sum_v, sum_t] = over.total(n, |r| {
        r.fold([0.0; 3], |[w_sum, v_sum, t_sum], i| match weights {
            Some(_) => [
                w_sum + w(i),
                v_sum + w(i) * values[i].into(),
                t_sum + w(i) * target[i],
            ],
            None => [w_sum, v_sum + values[i].into(), t_sum + target[i]],
        })
    });
    let total = match weights {
        Some(_) => total,
        None => over.total_rows(n).max(1) as f64,
    };
    let (mean_v, mean_t) = (sum_v / total, sum_t / total);
    let [cov, var] = over.total(n, |r| {
        r.fold([0.0; 2], |[cov, var], i| {
            let (v, t) = (values[i].into(), target[i]);
            match weights {
                Some(_) => [
                    cov + w(i) * (v - mean_v) * (t - mean_t),
                    var + w(i) * (v - mean_v) * (v - mean_v),
                ],
                None => [
                    cov + (v - mean_v) * (t - mean_t),
                    var + (v - mean_v) * (v - mean_v),
                ],
            }
        })
    });
    let slope = if var > 0.0 { cov / var } else { 0.0 };
    (slope, mean_t - slope * mean_v)
}

/// The least-squares `(slope, intercept)` of `target` on `values`.
pub fn least_squares_line<T: Copy + Into<f64>>(values: &[T], target: &[f64]) -> (f64, f64) {
    weighted_line(&Whole, values, target, None)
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

    /// A worker's scratch, after a longer program on more rows (and more
    /// variables), gives each search the bits a fresh one gives.
    #[test]
    fn a_reused_search_scratch_gives_the_bits_of_a_fresh_one() {
        let names: Vec<String> = ["x", "z"].iter().map(|s| s.to_string()).collect();
        let data = |n: usize| {
            let x: Vec<f64> = (0..n).map(|i| i as f64 / 97.0 - 2.0).collect();
            let z: Vec<f64> = x.iter().map(|v| (3.0 * v).cos()).collect();
            Dataset::from_columns(names.clone(), vec![x, z]).unwrap()
        };
        let target = |d: &Dataset<f64>| -> Vec<f64> {
            let x = &d.columns()[0];
            x.iter().map(|v| (1.3 * v).sin() * v + 0.3).collect()
        };
        let program = |text: &str| parse(text, &names).unwrap().validate(2).unwrap();
        let long = program("sin(0.7 * x + 0.2) * (1.1 * z - 0.4 * x * x) + cos(0.5 * z * x) * 2.1");
        let short = program("sin(1.1 * x) * x + 0.1");
        let (big, small) = (data(1300), data(77));
        let mut reused = SearchScratch::default();
        optimise_constants_in(&mut reused, &long, &big, &target(&big), None, 10, true);
        for scaling in [true, false] {
            let fresh = optimise_constants(&short, &small, &target(&small), 10, scaling);
            let again = optimise_constants_in(
                &mut reused,
                &short,
                &small,
                &target(&small),
                None,
                10,
                scaling,
            );
            assert_eq!(fresh.program, again.program);
            assert_eq!(fresh.node_evals, again.node_evals);
            assert_ne!(fresh.program, *short.program(), "the search moved nothing");
        }
    }

    /// An iteration is one trial step: the evaluations stay within the budget
    /// (one value pass and one Jacobian pass to start, then at most one trial
    /// and one Jacobian per iteration), even where no step can succeed.
    #[test]
    fn iterations_bound_the_evaluations() {
        let names = vec!["x".to_string()];
        let x: Vec<f64> = (0..500).map(|i| i as f64 / 100.0 - 2.5).collect();
        let y: Vec<f64> = x.iter().map(|v| (2.3 * v).cos() * v).collect();
        let data = Dataset::from_columns(names.clone(), vec![x]).unwrap();
        let program = parse("sin(0.4 * x + 0.1) * 1.5 + 0.2 * x", &names)
            .unwrap()
            .validate(1)
            .unwrap();
        let pass = (program.len() * data.rows()) as u64;
        for iterations in [1, 3, 10, 40] {
            let found = optimise_constants(&program, &data, &y, iterations, true);
            assert!(found.node_evals >= 3 * pass, "{iterations}: no trial made");
            assert!(
                found.node_evals <= (2 + 2 * iterations as u64) * pass,
                "{iterations} iterations: {} passes",
                found.node_evals / pass
            );
        }
    }

    /// With the Jacobian taken on a tenth of the rows the search still lands
    /// on the true constants (each step is checked on all rows), and its
    /// Jacobian passes cost a tenth.
    #[test]
    fn a_sampled_jacobian_finds_the_same_constants() {
        let names = vec!["x".to_string()];
        let x: Vec<f64> = (0..3000).map(|i| i as f64 / 500.0 - 3.0).collect();
        let y: Vec<f64> = x.iter().map(|v| (1.7 * v).sin() + 0.4 * v * v).collect();
        let data = Dataset::from_columns(names.clone(), vec![x]).unwrap();
        let rows: Vec<usize> = (0..3000).step_by(10).collect();
        let sample = data.select_rows(&rows);
        let sample_y: Vec<f64> = rows.iter().map(|&r| y[r]).collect();
        let start = parse("sin(1.2 * x) + 0.1 * square(x)", &names)
            .unwrap()
            .validate(1)
            .unwrap();
        for scaling in [false, true] {
            let full = optimise_constants(&start, &data, &y, 50, scaling);
            let sampled = optimise_constants_in(
                &mut SearchScratch::default(),
                &start,
                &data,
                &y,
                Some((&sample, &sample_y)),
                50,
                scaling,
            );
            let constants = &sampled.program.constants;
            assert!((constants[0] - 1.7).abs() < 1e-8, "{constants:?}");
            assert!((constants[1] - 0.4).abs() < 1e-8, "{constants:?}");
            assert!(sampled.node_evals < full.node_evals);
        }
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
