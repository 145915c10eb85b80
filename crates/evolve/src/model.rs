//! A fitted model: a program, its linear scaling, and the scores it earned.

use gpcal_vm::{Dataset, EvalError, Program, ProgramError, Real, Scratch, ValidProgram};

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
    /// R^2 and RMSE on `data` against `targets`, evaluated block by block: memory
    /// stays one block whatever the row count (a fit on ten million rows scores
    /// without a prediction column).
    pub fn score<T: Real + Into<f64>>(
        &self,
        data: &Dataset<T>,
        targets: &[T],
    ) -> Result<Scores, ModelError> {
        const CHUNK: usize = 1 << 16;
        let program = ValidProgram::new(self.program.clone(), data.num_vars())?;
        let n = targets.len().min(data.rows());
        // Weighted rows count by their weight (scikit-learn's weighted R^2).
        let weights = data.weights();
        let weight = |r: usize| weights.map_or(1.0, |w| w[r].into());
        let total = match weights {
            Some(w) => w[..n].iter().map(|&v| v.into()).sum::<f64>(),
            None => n as f64,
        };
        let mean = match weights {
            Some(_) => (0..n).map(|r| weight(r) * targets[r].into()).sum::<f64>() / total,
            None => targets[..n].iter().map(|&t| t.into()).sum::<f64>() / n.max(1) as f64,
        };
        let (a, b) = self.scaling;
        let (mut sse, mut sst) = (0.0, 0.0);
        let mut out = vec![T::ZERO; CHUNK.min(n)];
        let mut scratch = Scratch::new();
        for start in (0..n).step_by(CHUNK) {
            let end = (start + CHUNK).min(n);
            let out = &mut out[..end - start];
            program.evaluate_rows(data, start..end, out, &mut scratch)?;
            for (row, (&p, &t)) in (start..).zip(out.iter().zip(&targets[start..end])) {
                let (p, t) = (a * p.into() + b, t.into());
                let w = weight(row);
                sse += w * ((p - t) * (p - t));
                sst += w * ((t - mean) * (t - mean));
            }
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
}
