//! Fitting evolved corrections with the GP engine: one program per output
//! (joint or axis), all outputs in parallel, reproducible for any thread count.

use std::time::Duration;

use gpcal_evolve::engine::Config;
use gpcal_evolve::model::Model;
use gpcal_evolve::primitives::{Limits, PrimitiveSet};
use gpcal_evolve::run_targets;
use gpcal_vm::{Dataset, Op};

use crate::error::CalibrateError;
use crate::features::FeatureSpec;

/// The engine's settings for corrections.
#[derive(Clone, Debug)]
pub struct GpSettings {
    pub population: usize,
    pub generations: usize,
    pub functions: Vec<Op>,
    pub max_length: usize,
    pub max_depth: usize,
    pub tournament: usize,
    pub seed: u64,
    /// Wall-clock budget per output (makes results depend on machine speed).
    pub time_limit: Option<Duration>,
    pub inputs: FeatureSpec,
}

impl Default for GpSettings {
    fn default() -> Self {
        GpSettings {
            population: 500,
            generations: 30,
            functions: vec![Op::Add, Op::Sub, Op::Mul, Op::Sin, Op::Cos],
            max_length: 40,
            max_depth: 10,
            tournament: 5,
            seed: 1,
            time_limit: None,
            inputs: FeatureSpec::default(),
        }
    }
}

/// One evolved output.
#[derive(Clone, Debug)]
pub struct EvolvedProgram {
    /// What it predicts (`q1`, `dx`, ...).
    pub output: String,
    pub model: Model,
    /// The program in infix, variables named by the features.
    pub infix: String,
    /// Best training fitness (MSE after linear scaling) per generation.
    pub convergence: Vec<f64>,
}

impl EvolvedProgram {
    pub fn length(&self) -> usize {
        self.model.program.len()
    }
}

/// Evolves one program per target over the feature `columns` (named `names`).
pub fn fit_outputs(
    settings: &GpSettings,
    names: &[String],
    columns: Vec<Vec<f64>>,
    outputs: &[&str],
    targets: &[Vec<f64>],
) -> Result<Vec<EvolvedProgram>, CalibrateError> {
    let engine = |e: gpcal_evolve::engine::EngineError| CalibrateError::Options(format!("GP: {e}"));
    let data = Dataset::from_columns(names.to_vec(), columns)
        .map_err(|e| CalibrateError::Options(format!("GP inputs: {e}")))?;
    let mut config = Config::new(
        PrimitiveSet::new(&settings.functions, names.len()),
        Limits {
            max_length: settings.max_length,
            max_depth: settings.max_depth,
        },
    );
    config.population_size = settings.population;
    config.generations = settings.generations;
    config.tournament_size = settings.tournament;
    config.seed = settings.seed;
    config.time_limit = settings.time_limit;
    let runs = run_targets(&config, &data, targets).map_err(engine)?;
    Ok(runs
        .into_iter()
        .zip(outputs)
        .map(|(run, output)| EvolvedProgram {
            output: output.to_string(),
            infix: gpcal_vm::infix::print(&run.best.program, names),
            model: Model {
                program: run.best.program,
                scaling: run.best.scaling,
            },
            convergence: run.history.iter().map(|g| g.best_fitness).collect(),
        })
        .collect())
}

/// Evaluates the programs on one feature row (a tiny dataset of one row).
pub fn predict_row(programs: &[EvolvedProgram], names: &[String], row: &[f64]) -> Vec<f64> {
    let columns: Vec<Vec<f64>> = row.iter().map(|v| vec![*v]).collect();
    let Ok(data) = Dataset::from_columns(names.to_vec(), columns) else {
        return vec![0.0; programs.len()];
    };
    programs
        .iter()
        .map(|p| p.model.predict(&data).map_or(0.0, |v| v[0]))
        .collect()
}
