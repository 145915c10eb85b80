//! Fitting a [`Problem`]: the engine's run, its Pareto front scored on the
//! training and test rows, and the member a [`Selection`] picks as the model.

use gpcal_vm::Real;

use super::Problem;
use super::front::{
    FrontEntry, ModelChoice, Scorer, Selection, scaled_formula, score_front_with, select,
};
use super::prune::{PRUNE_TOLERANCE, prune};
use crate::algorithm::{EngineError, RunState, RunSummary, run_resumable};
use crate::config::Config;
use crate::model::{Model, ModelError, Scores};

/// A finished regression.
#[derive(Clone, Debug)]
pub struct Regression {
    /// The chosen front member's model.
    pub model: Model,
    pub summary: RunSummary,
    pub train_scores: Scores,
    pub test_scores: Option<Scores>,
    /// Accuracy against length over the run, shortest first.
    pub front: Vec<FrontEntry>,
    /// Which member of `front` is `model`.
    pub chosen: usize,
    /// The rule that chose it.
    pub selection: Selection,
    /// Nodes pruning took from the chosen member (0: none, or pruning off).
    pub pruned_nodes: usize,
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
/// when given, showing `observer` every generation's state; the front member
/// `choice` picks (pruned, unless it says not to) becomes the model.
pub fn fit<T: Real + Into<f64>>(
    problem: &Problem<T>,
    config: &Config,
    choice: impl Into<ModelChoice>,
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
    Regression::from_run(problem, summary, choice)
}

impl Regression {
    /// The regression a finished run of `problem` gives (one run's, or
    /// islands' [`crate::islands::merge`]d): its front scored on the
    /// training and test rows, and the member `choice` picks.
    pub fn from_run<T: Real + Into<f64>>(
        problem: &Problem<T>,
        summary: RunSummary,
        choice: impl Into<ModelChoice>,
    ) -> Result<Regression, FitError> {
        let train = |m: &Model| m.score(&problem.train, &problem.train_target);
        let test = problem
            .test
            .as_ref()
            .map(|(data, target)| move |m: &Model| m.score(data, target));
        Self::scored_by(
            summary,
            choice.into(),
            &train,
            test.as_ref().map(|f| f as &Scorer),
        )
    }

    /// [`Regression::from_run`] with the scores of a model on the training
    /// and test rows from `train` and `test`.
    pub(crate) fn scored_by(
        summary: RunSummary,
        choice: ModelChoice,
        train: &Scorer,
        test: Option<&Scorer>,
    ) -> Result<Regression, FitError> {
        let as_model = |i: &crate::Individual| Model {
            program: i.program.clone(),
            scaling: i.scaling,
        };
        let mut members: Vec<Model> = summary.front.members().iter().map(as_model).collect();
        if members.is_empty() {
            // Nothing finite was ever seen; the run's best still stands as the model.
            members.push(as_model(&summary.best));
        }
        let mut front = score_front_with(&members, train, test)?;
        let chosen = select(&front, choice.selection).expect("the front has a member");
        let evolved = front[chosen].model.clone();
        let model = if choice.prune {
            prune(&evolved, train, PRUNE_TOLERANCE)?
        } else {
            evolved.clone()
        };
        let train_scores = train(&model)?;
        let test_scores = test.map(|score| score(&model)).transpose()?;
        let pruned_nodes = evolved.program.len() - model.program.len();
        if model != evolved {
            // The chosen entry becomes the pruned model (its score against
            // the next shorter member stays the evolved one's); a constant
            // zeroed changes it without shortening it.
            let entry = &mut front[chosen];
            entry.length = model.program.len();
            entry.mse_train = train_scores.rmse * train_scores.rmse;
            entry.mse_test = test_scores.map(|s| s.rmse * s.rmse);
            entry.formula = scaled_formula(&model);
            entry.model = model.clone();
        }
        Ok(Regression {
            model,
            summary,
            train_scores,
            test_scores,
            front,
            chosen,
            selection: choice.selection,
            pruned_nodes,
        })
    }

    /// The model as one formula over `inputs` (scaling folded in), in full precision.
    pub fn formula(&self, inputs: &[String]) -> String {
        self.front[self.chosen].formula_text(inputs)
    }
}
