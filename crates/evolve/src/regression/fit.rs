//! Fitting a [`Problem`]: the engine's run, the best model scored on the
//! training and test rows, and the Pareto front in the inputs' names.

use gpcal_vm::{Real, infix};

use super::Problem;
use crate::algorithm::{EngineError, RunState, RunSummary, run_resumable};
use crate::config::Config;
use crate::model::{Model, ModelError, Scores};

/// A finished regression.
#[derive(Clone, Debug)]
pub struct Regression {
    pub model: Model,
    pub summary: RunSummary,
    pub train_scores: Scores,
    pub test_scores: Option<Scores>,
}

/// One member of the run's accuracy-against-length front.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct FrontEntry {
    pub length: usize,
    pub mse_train: f64,
    pub model: String,
}

#[derive(Debug, thiserror::Error)]
pub enum FitError {
    #[error(transparent)]
    Engine(#[from] EngineError),
    #[error(transparent)]
    Model(#[from] ModelError),
}

/// Evolve a model for `problem` under `config` (from
/// [`super::RegressionSettings::config`] or built by hand), from `resume`
/// when given, showing `observer` every generation's state.
pub fn fit<T: Real + Into<f64>>(
    problem: &Problem<T>,
    config: &Config,
    resume: Option<RunState>,
    observer: &mut dyn FnMut(&RunState) -> Result<(), String>,
) -> Result<Regression, FitError> {
    let summary = run_resumable(
        config,
        &problem.train,
        &problem.train_target,
        resume,
        observer,
    )?;
    let model = Model {
        program: summary.best.program.clone(),
        scaling: summary.best.scaling,
    };
    let train_scores = model.score(&problem.train, &problem.train_target)?;
    let test_scores = problem
        .test
        .as_ref()
        .map(|(data, target)| model.score(data, target))
        .transpose()?;
    Ok(Regression {
        model,
        summary,
        train_scores,
        test_scores,
    })
}

impl Regression {
    /// The best model as infix over `inputs`.
    pub fn infix(&self, inputs: &[String]) -> String {
        infix::print(&self.model.program, inputs)
    }

    /// The front from shortest to longest, programs in `inputs`' names.
    pub fn front(&self, inputs: &[String]) -> Vec<FrontEntry> {
        self.summary
            .front
            .members()
            .iter()
            .map(|m| FrontEntry {
                length: m.program.len(),
                mse_train: m.fitness,
                model: infix::print(&m.program, inputs),
            })
            .collect()
    }
}
