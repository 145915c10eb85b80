//! Fitting a [`Problem`]: the engine's run, its Pareto front scored on the
//! training and test rows, and the member a [`Selection`] picks as the model.

use gpcal_vm::Real;

use super::Problem;
use super::front::{FrontEntry, Scorer, Selection, score_front_with, select};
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
/// `selection` picks becomes the model.
pub fn fit<T: Real + Into<f64>>(
    problem: &Problem<T>,
    config: &Config,
    selection: Selection,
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
    Regression::from_run(problem, summary, selection)
}

impl Regression {
    /// The regression a finished run of `problem` gives (one run's, or
    /// islands' [`crate::islands::merge`]d): its front scored on the
    /// training and test rows, and the member `selection` picks.
    pub fn from_run<T: Real + Into<f64>>(
        problem: &Problem<T>,
        summary: RunSummary,
        selection: Selection,
    ) -> Result<Regression, FitError> {
        let train = |m: &Model| m.score(&problem.train, &problem.train_target);
        let test = problem
            .test
            .as_ref()
            .map(|(data, target)| move |m: &Model| m.score(data, target));
        Self::scored_by(
            summary,
            selection,
            &train,
            test.as_ref().map(|f| f as &Scorer),
        )
    }

    /// [`Regression::from_run`] with the scores of a model on the training
    /// and test rows from `train` and `test`.
    pub(crate) fn scored_by(
        summary: RunSummary,
        selection: Selection,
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
        let front = score_front_with(&members, train, test)?;
        let chosen = select(&front, selection).expect("the front has a member");
        let model = front[chosen].model.clone();
        let train_scores = train(&model)?;
        let test_scores = test.map(|score| score(&model)).transpose()?;
        Ok(Regression {
            model,
            summary,
            train_scores,
            test_scores,
            front,
            chosen,
            selection,
        })
    }

    /// The model as one formula over `inputs` (scaling folded in), in full precision.
    pub fn formula(&self, inputs: &[String]) -> String {
        self.front[self.chosen].formula_text(inputs)
    }
}
