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
    Scores {
        r2: if sst > 0.0 { 1.0 - sse / sst } else { f64::NAN },
        rmse: (sse / n).sqrt(),
    }
}
