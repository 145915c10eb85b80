//! Symbolic regression as an application: a [`Problem`] from a table (inputs
//! and target by name, invalid rows, the train/test split), the run's
//! [`RegressionSettings`] and their `auto` policies, [`fit`], and what a run
//! leaves: the model file and the report. `gpcal regress` and the Python
//! package are thin callers of this module.
//!
//! ```
//! use gpcal_evolve::regression::{Problem, ProblemSpec, RegressionSettings, fit};
//!
//! let csv = "x,y\n".to_string()
//!     + &(0..40).map(|i| format!("{i},{}\n", i * i)).collect::<String>();
//! let table = gpcal_table::read_table_from::<f64, _>(csv.as_bytes(), "xy.csv".as_ref()).unwrap();
//! let spec = ProblemSpec { target: "y".into(), ..ProblemSpec::default() };
//! let problem = Problem::from_table(table, &spec).unwrap();
//! let mut settings = RegressionSettings { generations: 5, ..RegressionSettings::default() };
//! settings.search.population = 50;
//! let config = settings.config(problem.inputs.len()).unwrap();
//! let result = fit(&problem, &config, settings.selection, None, &mut |_| Ok(())).unwrap();
//! assert!(result.train_scores.r2 > 0.99);
//! ```

mod fit;
mod front;
mod problem;
mod prune;
mod report;
mod settings;
mod sharded;
mod split;

pub use fit::{FitError, Regression, fit};
pub use front::{
    DISPLAY_DIGITS, FrontEntry, ModelChoice, Selection, hall_of_fame_csv, scaled_formula,
};
pub use problem::{Problem, ProblemSpec};
pub use prune::PRUNE_TOLERANCE;
pub use report::{DataParallelReport, IslandsReport, RegressionReport, peak_memory_bytes};
pub use settings::{ConstantsChoice, Init, InitialWeights, RegressionSettings};
pub use sharded::{ProblemShard, fit_sharded, read_problem_shard};
pub use split::{RowRange, RowSplit, Split};

use crate::config::{Config, ConfigError};
use crate::model_file::{ModelFile, ModelScores, ModelSettings};

/// Why a table does not make a regression problem.
#[derive(Debug, thiserror::Error)]
pub enum ProblemError {
    #[error(transparent)]
    Table(#[from] gpcal_table::TableError),
    /// A setting (`inputs`, `train_rows`...) that does not fit the table.
    #[error(transparent)]
    Setting(#[from] ConfigError),
    /// The data cannot be fitted (a constant target, no inputs); the message names the file.
    #[error("{0}")]
    Data(String),
}

impl ProblemError {
    pub(crate) fn new(field: &'static str, message: String) -> ProblemError {
        ProblemError::Setting(ConfigError { field, message })
    }
}

impl Regression {
    /// The model file (`gpcal regress -o`) of this fit of `problem` under
    /// `settings`, which made `config`.
    pub fn model_file(
        &self,
        problem_target: &str,
        inputs: &[String],
        settings: &RegressionSettings,
        config: &Config,
    ) -> ModelFile {
        let names = |v: &mut dyn Iterator<Item = &'static str>| v.map(String::from).collect();
        let record = ModelSettings {
            constants: config.set.constants.to_string(),
            crossover_probability: settings.crossover_probability,
            functions: names(&mut settings.functions.iter().map(|op| op.name())),
            generations: settings.generations,
            init: match settings.search.init {
                Init::Ptc2 => "ptc2",
                Init::Ramped => "ramped",
            }
            .into(),
            init_max_length: settings.search.init_max_length,
            linear_scaling: config.linear_scaling,
            local_search_iterations: settings.search.local_search_iterations,
            local_search_rows: settings.search.local_search_rows,
            max_depth: settings.search.max_depth,
            max_length: settings.search.max_length,
            mutation_probability: settings.mutation_probability,
            mutations: names(&mut config.mutations.iter().map(|m| m.name())),
            pole_check: format!("{:?}", settings.pole_check).to_lowercase(),
            population: settings.search.population,
            random_weights: config.set.random_weights,
            seed: settings.search.seed,
            selection: self.selection.name().into(),
            pruned_nodes: self.pruned_nodes,
            tournament: settings.search.tournament,
            weighted_variables: config.set.weighted_variables,
        };
        let scores = ModelScores::new(self.train_scores, self.test_scores);
        ModelFile::new(problem_target, inputs, &self.model, record, scores)
    }
}
