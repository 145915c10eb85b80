//! Error measures between predictions and a target, with optional linear scaling.
//!
//! Fitness is always "lower is better"; R^2 is reported as `1 - R^2` for ranking.
//! Non-finite predictions (impossible for valid programs on finite data, but
//! cheap to guard) get the worst fitness, `f64::INFINITY`, never a NaN.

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

/// Running sums over blocks of predictions, so fitness needs no full output buffer.
#[derive(Clone, Copy, Debug, Default)]
pub struct Accumulator {
    n: f64,
    sum_p: f64,
    sum_t: f64,
    sum_pp: f64,
    sum_pt: f64,
    sum_tt: f64,
    sum_abs: f64,
    finite: bool,
    started: bool,
}

impl Accumulator {
    pub fn new() -> Self {
        Accumulator {
            finite: true,
            ..Default::default()
        }
    }

    /// Add a block of predictions and the matching targets.
    pub fn add<T: Copy + Into<f64>>(&mut self, predictions: &[T], targets: &[T]) {
        self.started = true;
        for (&p, &t) in predictions.iter().zip(targets) {
            let (p, t): (f64, f64) = (p.into(), t.into());
            self.finite &= p.is_finite();
            self.n += 1.0;
            self.sum_p += p;
            self.sum_t += t;
            self.sum_pp += p * p;
            self.sum_pt += p * t;
            self.sum_tt += t * t;
            self.sum_abs += (p - t).abs();
        }
    }

    /// `(slope, intercept)` of the least-squares fit `target ~ slope * prediction + intercept`
    /// (Keijzer's linear scaling); `(1, 0)` when the predictions are constant.
    pub fn scaling(&self) -> (f64, f64) {
        let var_p = self.sum_pp - self.sum_p * self.sum_p / self.n;
        if var_p.is_nan() || var_p <= 1e-12 * self.sum_pp.max(1e-300) {
            return (0.0, self.sum_t / self.n);
        }
        let slope = (self.sum_pt - self.sum_p * self.sum_t / self.n) / var_p;
        (slope, (self.sum_t - slope * self.sum_p) / self.n)
    }

    /// The fitness (lower is better), with or without linear scaling.
    pub fn fitness(&self, metric: Metric, linear_scaling: bool) -> f64 {
        if !self.finite || !self.started || self.n == 0.0 {
            return f64::INFINITY;
        }
        let (a, b) = if linear_scaling {
            self.scaling()
        } else {
            (1.0, 0.0)
        };
        // sum (a p + b - t)^2 expanded over the running sums.
        let n = self.n;
        let sse = a * a * self.sum_pp + 2.0 * a * b * self.sum_p + n * b * b
            - 2.0 * a * self.sum_pt
            - 2.0 * b * self.sum_t
            + self.sum_tt;
        let sse = sse.max(0.0);
        let var_t = (self.sum_tt - self.sum_t * self.sum_t / n).max(0.0);
        let value = match metric {
            Metric::Mse => sse / n,
            Metric::Rmse => (sse / n).sqrt(),
            // The sums hold unscaled absolute residuals; `evaluate` redoes MAE when scaling.
            Metric::Mae => self.sum_abs / n,
            Metric::Nmse => {
                if var_t > 0.0 {
                    sse / var_t
                } else {
                    sse / n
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
        if value.is_finite() {
            value
        } else {
            f64::INFINITY
        }
    }
}

/// Fitness of full predictions against targets, and the scaling `(slope, intercept)` used.
pub fn evaluate<T: Copy + Into<f64>>(
    predictions: &[T],
    targets: &[T],
    metric: Metric,
    linear_scaling: bool,
) -> (f64, (f64, f64)) {
    let mut acc = Accumulator::new();
    acc.add(predictions, targets);
    let scaling = if linear_scaling {
        acc.scaling()
    } else {
        (1.0, 0.0)
    };
    let value = if metric == Metric::Mae && linear_scaling && acc.finite && acc.n > 0.0 {
        let (a, b) = scaling;
        let sum: f64 = predictions
            .iter()
            .zip(targets)
            .map(|(&p, &t)| (a * p.into() + b - t.into()).abs())
            .sum();
        let mae = sum / acc.n;
        if mae.is_finite() { mae } else { f64::INFINITY }
    } else {
        acc.fitness(metric, linear_scaling)
    };
    (value, scaling)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn metrics_match_direct_formulas() {
        let p = [1.0, 2.0, 4.0, 3.5];
        let t = [1.5, 2.0, 3.0, 4.0];
        let mut acc = Accumulator::new();
        acc.add(&p[..2], &t[..2]);
        acc.add(&p[2..], &t[2..]);
        let mse: f64 = p
            .iter()
            .zip(&t)
            .map(|(a, b)| (a - b) * (a - b))
            .sum::<f64>()
            / 4.0;
        let mae: f64 = p.iter().zip(&t).map(|(a, b)| (a - b).abs()).sum::<f64>() / 4.0;
        let mean_t = t.iter().sum::<f64>() / 4.0;
        let var_t: f64 = t.iter().map(|v| (v - mean_t) * (v - mean_t)).sum();
        assert!((acc.fitness(Metric::Mse, false) - mse).abs() < 1e-12);
        assert!((acc.fitness(Metric::Rmse, false) - mse.sqrt()).abs() < 1e-12);
        assert!((acc.fitness(Metric::Mae, false) - mae).abs() < 1e-12);
        assert!((acc.fitness(Metric::R2, false) - mse * 4.0 / var_t).abs() < 1e-12);
    }

    #[test]
    fn linear_scaling_recovers_an_affine_target_exactly() {
        let p: Vec<f64> = (0..50).map(|i| (i as f64 * 0.37).sin()).collect();
        let t: Vec<f64> = p.iter().map(|v| 3.0 * v - 2.0).collect();
        let mut acc = Accumulator::new();
        acc.add(&p, &t);
        let (a, b) = acc.scaling();
        assert!((a - 3.0).abs() < 1e-9 && (b + 2.0).abs() < 1e-9);
        assert!(acc.fitness(Metric::Mse, true) < 1e-18);
        assert!(acc.fitness(Metric::Mse, false) > 1.0);
    }

    #[test]
    fn non_finite_predictions_rank_last() {
        let mut acc = Accumulator::new();
        acc.add(&[1.0, f64::NAN], &[1.0, 2.0]);
        assert_eq!(acc.fitness(Metric::Mse, true), f64::INFINITY);
        assert_eq!(
            Accumulator::new().fitness(Metric::Mse, false),
            f64::INFINITY
        );
    }
}
