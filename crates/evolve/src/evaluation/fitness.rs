//! Error measures between predictions and a target, with optional linear scaling.
//!
//! Fitness is always "lower is better"; R^2 is ranked as `1 - R^2`. Two passes:
//! sums of deviations from the first prediction (a pivot among the values, so
//! the centred sums keep their digits), then the residuals of the scaled
//! predictions, summed directly so near-perfect fits keep theirs (a closed
//! form from the first pass would lose them to cancellation, and its rounding
//! made weighted rows and repeated rows rank programs differently).
//! Non-finite predictions (impossible for
//! valid programs on finite data, but cheap to guard) get the worst fitness,
//! `f64::INFINITY`, never a NaN. Every total is made of fixed chunks of
//! rows added exactly ([`SUM_CHUNK`]), so a split of the rows at chunk
//! boundaries scores every program to the same bits.

use super::exact_sum::ExactSum;
use super::row_totals::{RowTotals, Whole};
use crate::shards::Shard;

/// Which error to minimise.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Metric {
    Mse,
    Rmse,
    Mae,
    /// MSE divided by the target's variance.
    Nmse,
    /// Ranked as `1 - R^2`.
    R2,
}

/// Fitness of `predictions` against `targets`, and the scaling `(slope, intercept)`
/// applied (Keijzer's least-squares fit of the target on the predictions when
/// `linear_scaling`, else `(1, 0)`).
pub fn evaluate<T: Copy + Into<f64>>(
    predictions: &[T],
    targets: &[T],
    metric: Metric,
    linear_scaling: bool,
) -> (f64, (f64, f64)) {
    let n = predictions.len().min(targets.len());
    let stats = TargetStats::new(&targets[..n]);
    evaluate_with(predictions, targets, None, &stats, metric, linear_scaling)
}

/// The target's mean and sum of squared deviations: the same for every
/// program, so a population is scored against them computed once.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TargetStats {
    mean: f64,
    spread: f64,
    /// Sum of deviations from the mean (zero but for rounding; taken in the
    /// prediction sums' lanes so centred sums use the same bits).
    centred: f64,
    rows: usize,
    /// What the error sums are divided by: the row count, or with weights
    /// their sum (a weighted mean error).
    total: f64,
}

impl TargetStats {
    pub fn new<T: Copy + Into<f64>>(targets: &[T]) -> Self {
        Self::weighted(targets, None)
    }

    /// The statistics with each row counted by its weight (one per target).
    pub fn weighted<T: Copy + Into<f64>>(targets: &[T], weights: Option<&[T]>) -> Self {
        Self::weighted_over(&Whole, targets, weights)
    }

    /// [`TargetStats::weighted`] over every rank's rows of a data-parallel
    /// run (`targets` and `weights` this rank's). Collective.
    pub fn sharded<T: Copy + Into<f64>>(
        shard: &Shard,
        targets: &[T],
        weights: Option<&[T]>,
    ) -> Self {
        Self::weighted_over(shard, targets, weights)
    }

    fn weighted_over<T: Copy + Into<f64>>(
        over: &impl RowTotals,
        targets: &[T],
        weights: Option<&[T]>,
    ) -> Self {
        let rows = over.total_rows(targets.len());
        // The same lanes as the prediction sums, so the bits do not depend on
        // whether the statistics were computed apart.
        let total = match weights {
            None => rows as f64,
            Some(w) => sums(over, w, w, None, |w, _| [w])[0],
        };
        let [sum] = sums(over, targets, targets, weights, |t, _| [t]);
        let mean = sum / if rows == 0 { 1.0 } else { total };
        let [centred, spread] = sums(over, targets, targets, weights, |t, _| {
            [t - mean, (t - mean) * (t - mean)]
        });
        TargetStats {
            mean,
            spread,
            centred,
            rows,
            total,
        }
    }
}

/// [`evaluate`] with each row counted by its weight when `weights` are
/// given, and the target's statistics computed beforehand (from the same
/// `targets` and `weights`, [`TargetStats::weighted`]).
pub fn evaluate_with<T: Copy + Into<f64>>(
    predictions: &[T],
    targets: &[T],
    weights: Option<&[T]>,
    stats: &TargetStats,
    metric: Metric,
    linear_scaling: bool,
) -> (f64, (f64, f64)) {
    let n = predictions.len().min(targets.len());
    let (predictions, targets) = (&predictions[..n], &targets[..n]);
    debug_assert_eq!(stats.rows, n, "statistics of other targets");
    // The same lanes and operations at every width (no fused multiply-adds),
    // so every CPU gets the same bits; wider vectors only take more lanes per
    // instruction.
    let rows = Scored {
        weights,
        stats,
        metric,
        linear_scaling,
        pivot: None,
    };
    dispatch(&Whole, predictions, targets, &rows)
}

/// [`evaluate_with`] over every rank's rows of a data-parallel run, its
/// totals made by `over` (the run's [`Shard`], or a batch's staged totals):
/// `predictions`, `targets` and `weights` are this rank's, `stats` are over
/// all ranks ([`TargetStats::sharded`]), `pivot` is the prediction at the
/// run's first row (whichever rank holds it). Collective.
#[allow(clippy::too_many_arguments)]
pub fn evaluate_sharded<T: Copy + Into<f64>>(
    over: &impl RowTotals,
    predictions: &[T],
    targets: &[T],
    weights: Option<&[T]>,
    stats: &TargetStats,
    metric: Metric,
    linear_scaling: bool,
    pivot: f64,
) -> (f64, (f64, f64)) {
    debug_assert_eq!(
        stats.rows,
        over.total_rows(predictions.len()),
        "statistics of other targets"
    );
    let rows = Scored {
        weights,
        stats,
        metric,
        linear_scaling,
        pivot: Some(pivot),
    };
    dispatch(over, predictions, targets, &rows)
}

/// What a score takes besides the predictions and targets.
struct Scored<'a, T> {
    weights: Option<&'a [T]>,
    stats: &'a TargetStats,
    metric: Metric,
    linear_scaling: bool,
    /// The prediction the deviations are taken from; `None`: the first.
    pivot: Option<f64>,
}

#[inline(always)]
fn dispatch<T: Copy + Into<f64>>(
    over: &impl RowTotals,
    predictions: &[T],
    targets: &[T],
    scored: &Scored<T>,
) -> (f64, (f64, f64)) {
    #[cfg(target_arch = "x86_64")]
    match gpcal_vm::SimdLevel::detect() {
        // SAFETY: `detect` found these features on this CPU.
        gpcal_vm::SimdLevel::Avx512 => unsafe {
            return evaluate_avx512(over, predictions, targets, scored);
        },
        // SAFETY: as above.
        gpcal_vm::SimdLevel::Avx2 => unsafe {
            return evaluate_avx2(over, predictions, targets, scored);
        },
        gpcal_vm::SimdLevel::Baseline => {}
    }
    evaluate_body(over, predictions, targets, scored)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512vl,avx2")]
unsafe fn evaluate_avx512<T: Copy + Into<f64>>(
    over: &impl RowTotals,
    predictions: &[T],
    targets: &[T],
    scored: &Scored<T>,
) -> (f64, (f64, f64)) {
    evaluate_body(over, predictions, targets, scored)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn evaluate_avx2<T: Copy + Into<f64>>(
    over: &impl RowTotals,
    predictions: &[T],
    targets: &[T],
    scored: &Scored<T>,
) -> (f64, (f64, f64)) {
    evaluate_body(over, predictions, targets, scored)
}

/// Partial sums per total: lane i takes rows i mod LANES, so the loops
/// vectorise (one running sum would force one addition after another; this
/// took half of a run's time without local search).
const LANES: usize = 32;

/// Rows per block of [`lane_sums`] (a multiple of [`LANES`]): each total takes
/// its own pass over a block while the block sits in L1, so a loop holds one
/// total's partial sums in registers. Two totals' 2 x 32 f64 lanes fill all
/// sixteen AVX2 registers, and the loop that carried both spilled them every
/// chunk; split, `benches/engine.rs`'s fitness of 10,000 rows went from 8.8 to
/// 7.3 µs (f32) and 5.5 to 5.2 µs (f64). The same additions in the same order
/// per lane: the same bits.
const SUM_BLOCK: usize = 1024;
const _: () = assert!(SUM_BLOCK.is_multiple_of(LANES));

/// Adds `f(p, t)` over all pairs into `K` totals, in [`LANES`] partial sums each.
#[inline(always)]
fn lane_sums<T: Copy + Into<f64>, const K: usize>(
    predictions: &[T],
    targets: &[T],
    f: impl Fn(f64, f64) -> [f64; K],
) -> [f64; K] {
    let mut partial = [[0.0; LANES]; K];
    let n = predictions.len().min(targets.len());
    let whole = n - n % LANES;
    for start in (0..whole).step_by(SUM_BLOCK) {
        let end = (start + SUM_BLOCK).min(whole);
        let (p_block, t_block) = (&predictions[start..end], &targets[start..end]);
        for (k, lanes) in partial.iter_mut().enumerate() {
            for (pc, tc) in p_block.chunks_exact(LANES).zip(t_block.chunks_exact(LANES)) {
                for i in 0..LANES {
                    lanes[i] += f(pc[i].into(), tc[i].into())[k];
                }
            }
        }
    }
    for (i, (&p, &t)) in predictions[whole..n]
        .iter()
        .zip(&targets[whole..n])
        .enumerate()
    {
        let values = f(p.into(), t.into());
        for k in 0..K {
            partial[k][i] += values[k];
        }
    }
    std::array::from_fn(|k| partial[k].iter().sum())
}

/// Adds `f(p, t)`, times each row's weight when there are weights, over all
/// rows into `K` totals. A weight of 1 multiplies exactly, so weights of
/// ones give the unweighted bits.
#[inline(always)]
fn sums<T: Copy + Into<f64>, const K: usize>(
    over: &impl RowTotals,
    predictions: &[T],
    targets: &[T],
    weights: Option<&[T]>,
    f: impl Fn(f64, f64) -> [f64; K],
) -> [f64; K] {
    match weights {
        None => {
            let n = predictions.len().min(targets.len());
            over.total(n, |r| {
                lane_sums_fast(&predictions[r.clone()], &targets[r], &f)
            })
        }
        Some(weights) => {
            let n = predictions.len().min(targets.len()).min(weights.len());
            over.total(n, |r| {
                let (p, t, w) = (&predictions[r.clone()], &targets[r.clone()], &weights[r]);
                weighted_lane_sums_fast(p, t, w, &f)
            })
        }
    }
}

/// The row-sum kernels compiled for AVX2 where the CPU has it: their
/// partial sums (two or three totals of 16-32 f64 lanes) fit AVX2's sixteen
/// 4-lane registers, where the baseline's 2-lane SSE2 ones spilled them to
/// the stack on every row. AVX2 without FMA performs the same additions and
/// multiplications per lane in the same order: the same bits on every CPU.
/// (A kernel called through a closure stayed outside the AVX2 function; each
/// has its own `_avx2` twin, into which the inline kernel is compiled.)
fn avx2() -> bool {
    // Both levels above the baseline have AVX2.
    cfg!(target_arch = "x86_64") && gpcal_vm::SimdLevel::detect() != gpcal_vm::SimdLevel::Baseline
}

#[inline(always)]
fn lane_sums_fast<T: Copy + Into<f64>, const K: usize, F: Fn(f64, f64) -> [f64; K]>(
    predictions: &[T],
    targets: &[T],
    f: &F,
) -> [f64; K] {
    #[cfg(target_arch = "x86_64")]
    if avx2() {
        // SAFETY: `avx2` found AVX2 on this CPU.
        return unsafe { lane_sums_avx2(predictions, targets, f) };
    }
    lane_sums(predictions, targets, f)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn lane_sums_avx2<T: Copy + Into<f64>, const K: usize, F: Fn(f64, f64) -> [f64; K]>(
    predictions: &[T],
    targets: &[T],
    f: &F,
) -> [f64; K] {
    lane_sums(predictions, targets, f)
}

#[inline(always)]
fn weighted_lane_sums_fast<T: Copy + Into<f64>, const K: usize, F: Fn(f64, f64) -> [f64; K]>(
    predictions: &[T],
    targets: &[T],
    weights: &[T],
    f: &F,
) -> [f64; K] {
    #[cfg(target_arch = "x86_64")]
    if avx2() {
        // SAFETY: `avx2` found AVX2 on this CPU.
        return unsafe { weighted_lane_sums_avx2(predictions, targets, weights, f) };
    }
    weighted_lane_sums(predictions, targets, weights, f)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn weighted_lane_sums_avx2<
    T: Copy + Into<f64>,
    const K: usize,
    F: Fn(f64, f64) -> [f64; K],
>(
    predictions: &[T],
    targets: &[T],
    weights: &[T],
    f: &F,
) -> [f64; K] {
    weighted_lane_sums(predictions, targets, weights, f)
}

#[inline(always)]
fn deviation_sums_fast<T: Copy + Into<f64>>(
    predictions: &[T],
    targets: &[T],
    weights: Option<&[T]>,
    pivot: f64,
    mean_t: f64,
) -> [f64; 3] {
    #[cfg(target_arch = "x86_64")]
    if avx2() {
        // SAFETY: `avx2` found AVX2 on this CPU.
        return unsafe { deviation_sums_avx2(predictions, targets, weights, pivot, mean_t) };
    }
    deviation_sums_in(predictions, targets, weights, pivot, mean_t)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn deviation_sums_avx2<T: Copy + Into<f64>>(
    predictions: &[T],
    targets: &[T],
    weights: Option<&[T]>,
    pivot: f64,
    mean_t: f64,
) -> [f64; 3] {
    deviation_sums_in(predictions, targets, weights, pivot, mean_t)
}

/// Rows per chunk of every row sum: a total is the exact sum ([`ExactSum`])
/// of its chunks' plain sums, so rows split at chunk boundaries (among
/// threads, among MPI ranks) give the same bits as the whole. A multiple of
/// the summing block and of every lane count, so a chunk's lanes and blocks are
/// the whole's; large enough that the exact additions cost nothing beside
/// the chunk's own.
pub const SUM_CHUNK: usize = 16 * SUM_BLOCK;
const _: () =
    assert!(SUM_CHUNK.is_multiple_of(SUM_BLOCK) && SUM_CHUNK.is_multiple_of(DEVIATION_LANES));

/// `part`'s `K` totals over each chunk of `n` rows (given the chunk's row
/// range), the chunks added exactly. One chunk is its own total, as its
/// exact sum would be (zero signless, NaN canonical).
#[inline(always)]
pub(crate) fn chunked<const K: usize>(
    n: usize,
    mut part: impl FnMut(std::ops::Range<usize>) -> [f64; K],
) -> [f64; K] {
    if n <= SUM_CHUNK {
        return part(0..n).map(|v| if v.is_nan() { f64::NAN } else { v + 0.0 });
    }
    let mut totals: [ExactSum; K] = std::array::from_fn(|_| ExactSum::new());
    for start in (0..n).step_by(SUM_CHUNK) {
        let values = part(start..(start + SUM_CHUNK).min(n));
        for (total, v) in totals.iter_mut().zip(values) {
            total.add(v);
        }
    }
    totals.map(|t| t.value())
}

/// [`lane_sums`] of `w * f(p, t)`: the same lanes, blocks and order.
#[inline(always)]
fn weighted_lane_sums<T: Copy + Into<f64>, const K: usize>(
    predictions: &[T],
    targets: &[T],
    weights: &[T],
    f: impl Fn(f64, f64) -> [f64; K],
) -> [f64; K] {
    let mut partial = [[0.0; LANES]; K];
    let n = predictions.len().min(targets.len()).min(weights.len());
    let whole = n - n % LANES;
    for start in (0..whole).step_by(SUM_BLOCK) {
        let end = (start + SUM_BLOCK).min(whole);
        let (p_block, t_block) = (&predictions[start..end], &targets[start..end]);
        let w_block = &weights[start..end];
        for (k, lanes) in partial.iter_mut().enumerate() {
            let rows = p_block
                .chunks_exact(LANES)
                .zip(t_block.chunks_exact(LANES))
                .zip(w_block.chunks_exact(LANES));
            for ((pc, tc), wc) in rows {
                for i in 0..LANES {
                    let w: f64 = wc[i].into();
                    lanes[i] += w * f(pc[i].into(), tc[i].into())[k];
                }
            }
        }
    }
    for i in whole..n {
        let w: f64 = weights[i].into();
        let values = f(predictions[i].into(), targets[i].into());
        for k in 0..K {
            partial[k][i - whole] += w * values[k];
        }
    }
    std::array::from_fn(|k| partial[k].iter().sum())
}

/// Partial sums per total of [`deviation_sums`]: its three totals of
/// sixteen f64 lanes take twelve of AVX2's sixteen registers, so one pass
/// carries all three without spilling (at 32 lanes it needed three passes).
const DEVIATION_LANES: usize = 16;

/// `sum w d`, `sum w d (t - mean_t)` and `sum w d^2` for `d = p - pivot`, in
/// one pass of [`DEVIATION_LANES`] partial sums each (lane i takes rows i mod
/// the lane count, so every SIMD width gives the same bits).
#[inline(always)]
fn deviation_sums<T: Copy + Into<f64>>(
    over: &impl RowTotals,
    predictions: &[T],
    targets: &[T],
    weights: Option<&[T]>,
    pivot: f64,
    mean_t: f64,
) -> [f64; 3] {
    let n = predictions.len().min(targets.len());
    over.total(n, |r| {
        let w = weights.map(|w| &w[r.clone()]);
        deviation_sums_fast(&predictions[r.clone()], &targets[r], w, pivot, mean_t)
    })
}

/// [`deviation_sums`] over one chunk.
#[inline(always)]
fn deviation_sums_in<T: Copy + Into<f64>>(
    predictions: &[T],
    targets: &[T],
    weights: Option<&[T]>,
    pivot: f64,
    mean_t: f64,
) -> [f64; 3] {
    const L: usize = DEVIATION_LANES;
    let mut partial = [[0.0f64; L]; 3];
    let n = predictions.len().min(targets.len());
    let whole = n - n % L;
    let terms = |p: T, t: T| {
        let d = p.into() - pivot;
        let dt = t.into() - mean_t;
        [d, d * dt, d * d]
    };
    match weights {
        None => {
            let rows = predictions[..whole]
                .chunks_exact(L)
                .zip(targets[..whole].chunks_exact(L));
            for (pc, tc) in rows {
                for i in 0..L {
                    let [a, b, c] = terms(pc[i], tc[i]);
                    partial[0][i] += a;
                    partial[1][i] += b;
                    partial[2][i] += c;
                }
            }
            for i in whole..n {
                let [a, b, c] = terms(predictions[i], targets[i]);
                partial[0][i - whole] += a;
                partial[1][i - whole] += b;
                partial[2][i - whole] += c;
            }
        }
        Some(weights) => {
            // The same lanes; a weight of one multiplies exactly.
            for i in 0..n {
                let w: f64 = weights[i].into();
                let [a, b, c] = terms(predictions[i], targets[i]);
                let lane = if i < whole { i % L } else { i - whole };
                partial[0][lane] += w * a;
                partial[1][lane] += w * b;
                partial[2][lane] += w * c;
            }
        }
    }
    partial.map(|lanes| lanes.iter().sum())
}

#[inline(always)]
fn evaluate_body<T: Copy + Into<f64>>(
    over: &impl RowTotals,
    predictions: &[T],
    targets: &[T],
    scored: &Scored<T>,
) -> (f64, (f64, f64)) {
    let &Scored {
        weights,
        stats,
        metric,
        linear_scaling,
        pivot,
    } = scored;
    if stats.rows == 0 {
        return (f64::INFINITY, (1.0, 0.0));
    }
    // Deviations from the first prediction, a pivot among the values: their
    // sums give the mean and the centred sums in one pass instead of two,
    // and (the pivot being one of the values) the variance loses at most a
    // factor of the row count in relative precision to the shift.
    let pivot: f64 = pivot.unwrap_or_else(|| predictions[0].into());
    let (mean_t, var_t) = (stats.mean, stats.spread);
    let [sum_d, sum_dt, sum_dd] =
        deviation_sums(over, predictions, targets, weights, pivot, mean_t);
    // A non-finite prediction makes its sum non-finite (and so does an
    // overflowing one, whose error would be infinite anyway).
    if !(sum_d.is_finite() && sum_dd.is_finite() && pivot.is_finite()) {
        return (f64::INFINITY, (1.0, 0.0));
    }
    let count = stats.total;
    let mean_d = sum_d / count;
    let mean_p = pivot + mean_d;
    // sum w (d - mean_d)(t - mean_t) and sum w (d - mean_d)^2.
    let cov = sum_dt - mean_d * stats.centred;
    let var_p = (sum_dd - mean_d * sum_d).max(0.0);
    let scaling = if !linear_scaling {
        (1.0, 0.0)
    } else if var_p > 0.0 && var_p.is_finite() {
        let slope = cov / var_p;
        (slope, mean_t - slope * mean_p)
    } else {
        // Constant predictions: the best affine map is the target's mean.
        (0.0, mean_t)
    };
    let (a, b) = scaling;
    let [sse, sae] = if metric == Metric::Mae {
        sums(over, predictions, targets, weights, |p, t| {
            let r = a * p + b - t;
            [r * r, r.abs()]
        })
    } else {
        let [sse] = sums(over, predictions, targets, weights, |p, t| {
            let r = a * p + b - t;
            [r * r]
        });
        [sse, 0.0]
    };
    let value = match metric {
        Metric::Mse => sse / count,
        Metric::Rmse => (sse / count).sqrt(),
        Metric::Mae => sae / count,
        Metric::Nmse => {
            if var_t > 0.0 {
                sse / var_t
            } else {
                sse / count
            }
        }
        Metric::R2 => {
            if var_t > 0.0 {
                sse / var_t
            } else {
                f64::INFINITY
            }
        }
    };
    (
        if value.is_finite() {
            value
        } else {
            f64::INFINITY
        },
        scaling,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The AVX2 kernels give the baseline kernels' bits (the same additions
    /// and multiplications per lane), in f32 and f64, weighted or not, over
    /// lengths that leave partial lanes and blocks.
    #[test]
    fn avx2_sums_give_the_baseline_bits() {
        for n in [0, 1, 15, 17, 1023, 1025, 3001] {
            let p: Vec<f64> = (0..n)
                .map(|i| ((i * 37) % 101) as f64 * 0.173 - 8.0)
                .collect();
            let t: Vec<f64> = (0..n)
                .map(|i| ((i * 53) % 97) as f64 * 0.291 - 9.0)
                .collect();
            let w: Vec<f64> = (0..n).map(|i| ((i * 7) % 5) as f64 * 0.5).collect();
            let narrow = |v: &[f64]| v.iter().map(|&x| x as f32).collect::<Vec<f32>>();
            let (p32, t32, w32) = (narrow(&p), narrow(&t), narrow(&w));
            let f = |a: f64, b: f64| [a * b, a - b];
            let bits = |v: [f64; 2]| v.map(f64::to_bits);
            let bits3 = |v: [f64; 3]| v.map(f64::to_bits);
            assert_eq!(bits(lane_sums_fast(&p, &t, &f)), bits(lane_sums(&p, &t, f)));
            assert_eq!(
                bits(lane_sums_fast(&p32, &t32, &f)),
                bits(lane_sums(&p32, &t32, f))
            );
            assert_eq!(
                bits(weighted_lane_sums_fast(&p, &t, &w, &f)),
                bits(weighted_lane_sums(&p, &t, &w, f))
            );
            assert_eq!(
                bits(weighted_lane_sums_fast(&p32, &t32, &w32, &f)),
                bits(weighted_lane_sums(&p32, &t32, &w32, f))
            );
            for weights in [None, Some(&w[..])] {
                assert_eq!(
                    bits3(deviation_sums_fast(&p, &t, weights, 0.3, -1.2)),
                    bits3(deviation_sums_in(&p, &t, weights, 0.3, -1.2))
                );
            }
            let w32 = Some(&w32[..]);
            assert_eq!(
                bits3(deviation_sums_fast(&p32, &t32, w32, 0.3, -1.2)),
                bits3(deviation_sums_in(&p32, &t32, w32, 0.3, -1.2))
            );
        }
    }

    #[test]
    fn metrics_match_direct_formulas() {
        let p = [1.0, 2.0, 4.0, 3.5];
        let t = [1.5, 2.0, 3.0, 4.0];
        let mse: f64 = p
            .iter()
            .zip(&t)
            .map(|(a, b)| (a - b) * (a - b))
            .sum::<f64>()
            / 4.0;
        let mae: f64 = p.iter().zip(&t).map(|(a, b)| (a - b).abs()).sum::<f64>() / 4.0;
        let mean_t = t.iter().sum::<f64>() / 4.0;
        let var_t: f64 = t.iter().map(|v| (v - mean_t) * (v - mean_t)).sum();
        let f = |m| evaluate(&p, &t, m, false).0;
        assert!((f(Metric::Mse) - mse).abs() < 1e-12);
        assert!((f(Metric::Rmse) - mse.sqrt()).abs() < 1e-12);
        assert!((f(Metric::Mae) - mae).abs() < 1e-12);
        assert!((f(Metric::R2) - mse * 4.0 / var_t).abs() < 1e-12);
        assert!((f(Metric::Nmse) - mse * 4.0 / var_t).abs() < 1e-12);
    }

    #[test]
    fn linear_scaling_recovers_an_affine_target_exactly() {
        let p: Vec<f64> = (0..50).map(|i| (i as f64 * 0.37).sin()).collect();
        let t: Vec<f64> = p.iter().map(|v| 3.0 * v - 2.0).collect();
        let (fitness, (a, b)) = evaluate(&p, &t, Metric::Mse, true);
        assert!((a - 3.0).abs() < 1e-12 && (b + 2.0).abs() < 1e-12);
        assert!(fitness < 1e-28, "{fitness}");
        assert!(evaluate(&p, &t, Metric::Mse, false).0 > 1.0);
        // Scaled MAE uses the scaled residuals.
        assert!(evaluate(&p, &t, Metric::Mae, true).0 < 1e-13);
    }

    #[test]
    fn near_perfect_fits_keep_their_digits() {
        // Residuals of 1e-9 on values of order 1e3: one-pass expanded sums would
        // return rounding noise here.
        let t: Vec<f64> = (0..1000)
            .map(|i| 1000.0 + (i as f64 * 0.01).sin())
            .collect();
        let p: Vec<f64> = t
            .iter()
            .enumerate()
            .map(|(i, v)| v + if i % 2 == 0 { 1e-9 } else { -1e-9 })
            .collect();
        let (mse, _) = evaluate(&p, &t, Metric::Mse, false);
        assert!((mse - 1e-18).abs() < 1e-21, "{mse:e}");
    }

    /// The target statistics are its mean and sum of squared deviations.
    #[test]
    fn target_statistics_are_mean_and_spread() {
        let t: Vec<f32> = (0..1003)
            .map(|i| (i as f32 * 0.013).cos() * 3.0 + 1.0)
            .collect();
        let wide: Vec<f64> = t.iter().map(|&v| v.into()).collect();
        let mean = wide.iter().sum::<f64>() / wide.len() as f64;
        let spread: f64 = wide.iter().map(|v| (v - mean) * (v - mean)).sum();
        let stats = TargetStats::new(&t);
        assert!((stats.mean - mean).abs() < 1e-12 * mean.abs());
        assert!((stats.spread - spread).abs() < 1e-12 * spread);
        assert_eq!(stats.rows, t.len());
    }

    /// The one-pass deviation sums and the scaled error agree with a direct
    /// two-pass computation, with an outlier as the pivot, and weights of
    /// one give the unweighted bits.
    #[test]
    fn scaled_error_matches_the_direct_sums() {
        let t: Vec<f64> = (0..1001)
            .map(|i| (i as f64 * 0.7).sin() * 4.0 + 2.0)
            .collect();
        let mut p: Vec<f64> = t
            .iter()
            .enumerate()
            .map(|(i, v)| 0.3 * v - 1.0 + (i as f64 * 1.3).cos())
            .collect();
        p[0] = 1e4;
        let n = t.len() as f64;
        let (mp, mt) = (p.iter().sum::<f64>() / n, t.iter().sum::<f64>() / n);
        let cov: f64 = p.iter().zip(&t).map(|(a, b)| (a - mp) * (b - mt)).sum();
        let var: f64 = p.iter().map(|a| (a - mp) * (a - mp)).sum();
        let slope = cov / var;
        let sse: f64 = p
            .iter()
            .zip(&t)
            .map(|(a, b)| slope * (a - mp) + mt - b)
            .map(|r| r * r)
            .sum();
        let (fitness, (a, b)) = evaluate(&p, &t, Metric::Mse, true);
        assert!(
            (a - slope).abs() < 1e-12 * slope.abs(),
            "{a} against {slope}"
        );
        assert!((b - (mt - slope * mp)).abs() < 1e-10);
        assert!(
            (fitness - sse / n).abs() < 1e-10 * sse / n,
            "{fitness} against {}",
            sse / n
        );
        let ones = vec![1.0; t.len()];
        let stats = TargetStats::weighted(&t, Some(&ones));
        let weighted = evaluate_with(&p, &t, Some(&ones), &stats, Metric::Mse, true);
        assert_eq!(weighted, evaluate(&p, &t, Metric::Mse, true));
    }

    #[test]
    fn non_finite_predictions_rank_last() {
        assert_eq!(
            evaluate(&[1.0, f64::NAN], &[1.0, 2.0], Metric::Mse, true).0,
            f64::INFINITY
        );
        assert_eq!(
            evaluate::<f64>(&[], &[], Metric::Mse, false).0,
            f64::INFINITY
        );
        // Constant predictions are scaled to the target mean.
        let (_, scaling) = evaluate(&[2.0, 2.0], &[1.0, 3.0], Metric::Mse, true);
        assert_eq!(scaling, (0.0, 2.0));
    }

    /// Totals are exact sums of fixed chunks: the chunks after the first
    /// (which holds the pivot) in another order score to the same bits, as
    /// rows split among ranks at chunk boundaries will.
    #[test]
    fn chunks_in_any_order_give_the_same_bits() {
        let n = 3 * SUM_CHUNK + 17;
        let p: Vec<f64> = (0..n)
            .map(|i| ((i * 7919) % 1000) as f64 * 1e-3 + 1e6)
            .collect();
        let t: Vec<f64> = (0..n)
            .map(|i| (i as f64 * 0.001).sin() * 3.0 + 1e6)
            .collect();
        let w: Vec<f64> = (0..n).map(|i| 1.0 + (i % 3) as f64).collect();
        let reorder = |v: &[f64]| -> Vec<f64> {
            let c: Vec<&[f64]> = v.chunks(SUM_CHUNK).collect();
            [c[0], c[2], c[1], c[3]].concat()
        };
        let (p2, t2, w2) = (reorder(&p), reorder(&t), reorder(&w));
        for metric in [Metric::Mse, Metric::Mae, Metric::R2] {
            for weights in [None, Some(())] {
                let (wa, wb) = match weights {
                    None => (None, None),
                    Some(()) => (Some(&w[..]), Some(&w2[..])),
                };
                let a = evaluate_with(&p, &t, wa, &TargetStats::weighted(&t, wa), metric, true);
                let b = evaluate_with(&p2, &t2, wb, &TargetStats::weighted(&t2, wb), metric, true);
                assert_eq!(a.0.to_bits(), b.0.to_bits(), "{metric:?}");
                assert_eq!(a.1.0.to_bits(), b.1.0.to_bits(), "{metric:?}");
            }
        }
    }
}
