//! A fitted model: a program, its linear scaling, and the scores it earned.

use gpcal_vm::{Dataset, EvalError, Program, ProgramError, Real, Scratch, ValidProgram};

use crate::evaluation::row_totals::{RowTotals, Whole};
use crate::shards::Shard;

/// `slope * program(inputs) + intercept`.
#[derive(Clone, Debug, PartialEq)]
pub struct Model {
    pub program: Program,
    pub scaling: (f64, f64),
}

/// R^2 and RMSE of predictions.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Scores {
    pub r2: f64,
    pub rmse: f64,
}

impl Scores {
    /// From the sums of squared errors and of squared deviations over `n`
    /// rows (or rows of that total weight).
    fn from_sums(sse: f64, sst: f64, n: f64) -> Scores {
        Scores {
            r2: if sst > 0.0 { 1.0 - sse / sst } else { f64::NAN },
            rmse: (sse / n.max(1.0)).sqrt(),
        }
    }
}

impl Model {
    /// Predictions for every row of `data` (whose columns are the model's inputs, in order).
    pub fn predict<T: Real + Into<f64>>(&self, data: &Dataset<T>) -> Result<Vec<f64>, ModelError> {
        let program = ValidProgram::new(self.program.clone(), data.num_vars())?;
        let mut raw = vec![T::ZERO; data.rows()];
        program.evaluate(data, &mut raw, &mut Scratch::new())?;
        let (a, b) = self.scaling;
        Ok(raw.into_iter().map(|v| a * v.into() + b).collect())
    }
}

impl Model {
    /// R^2 and RMSE on `data` against `targets`, evaluated chunk by chunk:
    /// memory stays one chunk whatever the row count (a fit on ten million
    /// rows scores without a prediction column), and the totals are the
    /// fitness's exact sums of fixed chunks, the same however rows are split.
    pub fn score<T: Real + Into<f64>>(
        &self,
        data: &Dataset<T>,
        targets: &[T],
    ) -> Result<Scores, ModelError> {
        self.score_over(&Whole, data, targets)
    }

    /// [`Model::score`] over every rank's rows of a data-parallel run
    /// (`data` and `targets` this rank's `shard`): the single process's
    /// scores on all the rows, to the bit. Collective.
    pub fn score_sharded<T: Real + Into<f64>>(
        &self,
        data: &Dataset<T>,
        targets: &[T],
        shard: &Shard,
    ) -> Result<Scores, ModelError> {
        self.score_over(shard, data, targets)
    }

    fn score_over<T: Real + Into<f64>>(
        &self,
        over: &impl RowTotals,
        data: &Dataset<T>,
        targets: &[T],
    ) -> Result<Scores, ModelError> {
        use crate::evaluation::fitness::SUM_CHUNK;
        let program = ValidProgram::new(self.program.clone(), data.num_vars())?;
        let n = targets.len().min(data.rows());
        // Weighted rows count by their weight (scikit-learn's weighted R^2).
        let weights = data.weights();
        let weight = |r: usize| weights.map_or(1.0, |w| w[r].into());
        let [total, weighted_sum] = over.total(n, |rows| {
            rows.fold([0.0, 0.0], |[w, s], r| {
                [w + weight(r), s + weight(r) * targets[r].into()]
            })
        });
        let rows = over.total_rows(n);
        let total = if weights.is_some() {
            total
        } else {
            rows as f64
        };
        let mean = weighted_sum
            / if weights.is_some() {
                total
            } else {
                rows.max(1) as f64
            };
        let (a, b) = self.scaling;
        let mut out = vec![T::ZERO; SUM_CHUNK.min(n)];
        let mut scratch = Scratch::new();
        let mut failure = None;
        let [sse, sst] = over.total(n, |rows| {
            let out = &mut out[..rows.len()];
            if let Err(e) = program.evaluate_rows(data, rows.clone(), out, &mut scratch) {
                failure = Some(e);
                return [f64::NAN; 2];
            }
            let (mut sse, mut sst) = (0.0, 0.0);
            for (row, &p) in rows.zip(out.iter()) {
                let (p, t) = (a * p.into() + b, targets[row].into());
                let w = weight(row);
                sse += w * ((p - t) * (p - t));
                sst += w * ((t - mean) * (t - mean));
            }
            [sse, sst]
        });
        if let Some(e) = failure {
            return Err(e.into());
        }
        Ok(Scores::from_sums(sse, sst, total))
    }
}

#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    #[error("the model's program does not fit the data: {0}")]
    Program(#[from] ProgramError),
    #[error("{0}")]
    Evaluation(#[from] EvalError),
}

/// R^2 (1 - SSE/SST) and RMSE of `predictions` against `targets`.
pub fn scores(predictions: &[f64], targets: &[f64]) -> Scores {
    let n = targets.len().max(1) as f64;
    let mean = targets.iter().sum::<f64>() / n;
    let sse: f64 = predictions
        .iter()
        .zip(targets)
        .map(|(p, t)| (p - t) * (p - t))
        .sum();
    let sst: f64 = targets.iter().map(|t| (t - mean) * (t - mean)).sum();
    Scores::from_sums(sse, sst, targets.len() as f64)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn block_scores_equal_scores_of_the_full_prediction() {
        // More rows than one scoring block, in f32 data with f64 accumulation.
        let rows = 150_000;
        let x: Vec<f32> = (0..rows).map(|i| (i as f32 * 0.001).sin()).collect();
        let y: Vec<f32> = x.iter().map(|v| 2.0 * v * v + 0.1).collect();
        let data = Dataset::from_unnamed_columns(vec![x]).unwrap();
        let model = Model {
            program: gpcal_vm::infix::parse("x0 * x0", &["x0".to_string()]).unwrap(),
            scaling: (1.9, 0.12),
        };
        let streamed = model.score(&data, &y).unwrap();
        let targets: Vec<f64> = y.iter().map(|&v| v.into()).collect();
        let whole = scores(&model.predict(&data).unwrap(), &targets);
        assert!(
            (streamed.r2 - whole.r2).abs() < 1e-9,
            "{streamed:?} vs {whole:?}"
        );
        assert!((streamed.rmse - whole.rmse).abs() < 1e-9 * whole.rmse.max(1.0));
    }

    /// The totals are exact sums of fixed chunks: the chunks in another
    /// order score to the same bits.
    #[test]
    fn chunks_in_any_order_score_the_same_bits() {
        use crate::evaluation::fitness::SUM_CHUNK;
        let rows = 3 * SUM_CHUNK;
        let x: Vec<f64> = (0..rows).map(|i| (i as f64 * 0.37).sin() * 1e3).collect();
        let y: Vec<f64> = x
            .iter()
            .map(|v| 2.0 * v * v + 0.1 + (v * 7.0).cos())
            .collect();
        let reorder = |v: &[f64]| -> Vec<f64> {
            let c: Vec<&[f64]> = v.chunks(SUM_CHUNK).collect();
            [c[2], c[0], c[1]].concat()
        };
        let model = Model {
            program: gpcal_vm::infix::parse("x0 * x0", &["x0".to_string()]).unwrap(),
            scaling: (1.9, 0.12),
        };
        let a = model
            .score(&Dataset::from_unnamed_columns(vec![x.clone()]).unwrap(), &y)
            .unwrap();
        let b = model
            .score(
                &Dataset::from_unnamed_columns(vec![reorder(&x)]).unwrap(),
                &reorder(&y),
            )
            .unwrap();
        assert_eq!(a.r2.to_bits(), b.r2.to_bits());
        assert_eq!(a.rmse.to_bits(), b.rmse.to_bits());
    }
}
