//! Scoring a generation: every program on the run's rows (or this
//! generation's sample of them), programs with a pole refused, and the
//! run's evaluation counters.

use gpcal_vm::population::{PopulationScratch, evaluate_population_with};
use gpcal_vm::{Dataset, Program, Real, ValidProgram};
use rayon::prelude::*;

use super::fitness::{TargetStats, evaluate_with};
use super::intervals::{Interval, column_ranges, free_of_poles};
use super::pole_verdicts::PoleVerdicts;
use crate::algorithm::EngineError;
use crate::config::{Config, PoleCheck};
use crate::individual::Individual;
use crate::streams::individual_rng;

/// Scores populations, keeping worker memory and the run's counters between generations.
pub(crate) struct Evaluator<T> {
    scratch: PopulationScratch<T>,
    pub(crate) evaluations: u64,
    /// Sum of program length x rows.
    pub(crate) node_evals: u64,
    /// What the pole check compares against, from the run's whole data
    /// (built once; generations scored on sampled rows keep it).
    poles: Poles<T>,
}

enum Poles<T> {
    Off,
    Box(Vec<Interval>),
    Sample(PoleVerdicts<T>),
}

impl<T: Real + Into<f64>> Evaluator<T> {
    /// An evaluator for a run on `data`, its pole check built from all of it.
    pub(crate) fn new(config: &Config, data: &Dataset<T>) -> Self {
        Evaluator {
            scratch: PopulationScratch::new(),
            evaluations: 0,
            node_evals: 0,
            poles: match config.pole_check {
                PoleCheck::Off => Poles::Off,
                PoleCheck::Box => Poles::Box(column_ranges(data.columns())),
                PoleCheck::Sample => Poles::Sample(PoleVerdicts::new(data)),
            },
        }
    }

    pub(crate) fn score(
        &mut self,
        config: &Config,
        data: &Dataset<T>,
        target: &[T],
        programs: Vec<Program>,
        generation: u64,
    ) -> Result<Vec<Individual>, EngineError> {
        if let Some(k) = config.sample_rows.filter(|&k| k > 0 && k < data.rows()) {
            // Every individual of a generation is scored on the same rows, so
            // the ranking is fair; the next generation draws new ones.
            let mut rng = individual_rng(config.seed ^ 0x5a4d_504c_4552_4f57, generation, 0);
            let mut rows = rand::seq::index::sample(&mut rng, data.rows(), k).into_vec();
            rows.sort_unstable();
            let subset = data.select_rows(&rows);
            let subset_target: Vec<T> = rows.iter().map(|&r| target[r]).collect();
            let config = Config {
                sample_rows: None,
                ..config.clone()
            };
            return self.score(&config, &subset, &subset_target, programs, generation);
        }
        let valid: Vec<ValidProgram> = programs
            .into_par_iter()
            .map(|p| ValidProgram::new(p, data.num_vars()))
            .collect::<Result<_, _>>()?;
        let refused: Option<Vec<bool>> = match &mut self.poles {
            Poles::Off => None,
            Poles::Box(ranges) => Some(
                valid
                    .par_iter()
                    .map_init(Vec::new, |stack, p| {
                        !free_of_poles(p.program(), ranges, stack)
                    })
                    .collect(),
            ),
            Poles::Sample(verdicts) => Some(verdicts.refused(&valid)),
        };
        let weights = data.weights();
        let stats = TargetStats::weighted(target, weights);
        let scores = evaluate_population_with(
            &mut self.scratch,
            &valid,
            data,
            0..data.rows(),
            |i, predictions| {
                if refused.as_ref().is_some_and(|r| r[i]) {
                    return (f64::INFINITY, (1.0, 0.0));
                }
                evaluate_with(
                    predictions,
                    target,
                    weights,
                    &stats,
                    config.metric,
                    config.linear_scaling,
                )
            },
        )?;
        if let Some(log) = &config.program_log {
            log.record(valid.iter().map(|p| p.program().clone()));
        }
        // Saturating: a resumed checkpoint's counters are the file's word.
        self.evaluations = self.evaluations.saturating_add(valid.len() as u64);
        let nodes = valid.iter().map(|p| p.len() as u64).sum::<u64>() * data.rows() as u64;
        self.node_evals = self.node_evals.saturating_add(nodes);
        Ok(valid
            .into_iter()
            .zip(scores)
            .map(|(p, (fitness, scaling))| Individual {
                program: p.into_program(),
                fitness,
                scaling,
            })
            .collect())
    }
}
