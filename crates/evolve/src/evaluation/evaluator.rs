//! Scoring a generation: every program on the run's rows (or this
//! generation's sample of them), programs with a pole refused, and the
//! run's evaluation counters.

use gpcal_vm::population::{PopulationScratch, evaluate_population_with};
use gpcal_vm::{Dataset, Program, Real, ValidProgram};
use rayon::prelude::*;

use super::fitness::{TargetStats, evaluate_sharded, evaluate_with};
use super::intervals::{Interval, column_ranges, free_of_poles};
use super::pole_verdicts::PoleVerdicts;
use super::sampled_poles::{PolePoints, picked_rows};
use super::staged_totals::score_batch;
use crate::algorithm::EngineError;
use crate::config::{Config, PoleCheck};
use crate::individual::Individual;
use crate::shards::Shard;
use crate::streams::individual_rng;

/// Bytes of predictions a data-parallel rank holds at once for scoring.
const PREDICTION_BUDGET_BYTES: usize = 64 << 20;

/// Most programs a data-parallel rank scores per collective sum: enough
/// that a generation's sums are a few dozen whatever the rows, few enough
/// that a batch's exact sums (71 words per total) stay a small message.
const SCORE_BATCH: usize = 32;

/// Scores populations, keeping worker memory and the run's counters between generations.
pub(crate) struct Evaluator<T> {
    scratch: PopulationScratch<T>,
    pub(crate) evaluations: u64,
    /// Sum of program length x rows.
    pub(crate) node_evals: u64,
    /// What the pole check compares against, from the run's whole data
    /// (built once; generations scored on sampled rows keep it).
    poles: Poles<T>,
    /// In a data-parallel run: the run's first row, on every rank (the
    /// deviations of a program's predictions are taken from its value there).
    first_row: Option<Dataset<T>>,
}

enum Poles<T> {
    Off,
    Box(Vec<Interval>),
    Sample(PoleVerdicts<T>),
}

impl<T: Real + Into<f64>> Evaluator<T> {
    /// An evaluator for a run on `data`, its pole check built from all of
    /// it: with a `shard`, from every rank's rows (collective).
    pub(crate) fn new(
        config: &Config,
        data: &Dataset<T>,
        target: &[T],
        shard: Option<&Shard>,
    ) -> Self {
        let Some(shard) = shard else {
            return Evaluator {
                scratch: PopulationScratch::new(),
                evaluations: 0,
                node_evals: 0,
                poles: match config.pole_check {
                    PoleCheck::Off => Poles::Off,
                    PoleCheck::Box => Poles::Box(column_ranges(data.columns())),
                    PoleCheck::Sample => Poles::Sample(PoleVerdicts::new(data)),
                },
                first_row: None,
            };
        };
        let ranges = || -> Vec<Interval> {
            let ranges = shard.column_ranges(data.columns());
            ranges
                .into_iter()
                .map(|(lo, hi)| Interval { lo, hi })
                .collect()
        };
        let poles = match config.pole_check {
            PoleCheck::Off => Poles::Off,
            PoleCheck::Box => Poles::Box(ranges()),
            PoleCheck::Sample => {
                let (rows, _) = shard.gather_rows(data, target, &picked_rows(shard.total_rows()));
                Poles::Sample(PoleVerdicts::at(PolePoints::from_rows(rows, &ranges())))
            }
        };
        let first = &[0][..shard.total_rows().min(1)];
        Evaluator {
            scratch: PopulationScratch::new(),
            evaluations: 0,
            node_evals: 0,
            poles,
            first_row: Some(shard.gather_rows(data, target, first).0),
        }
    }

    /// Every program scored on the rows (with a `shard`, on every rank's:
    /// collective), in order.
    pub(crate) fn score(
        &mut self,
        config: &Config,
        data: &Dataset<T>,
        target: &[T],
        programs: Vec<Program>,
        generation: u64,
        shard: Option<&Shard>,
    ) -> Result<Vec<Individual>, EngineError> {
        let total_rows = shard.map_or(data.rows(), Shard::total_rows);
        if let Some(k) = config.sample_rows.filter(|&k| k > 0 && k < total_rows) {
            // Every individual of a generation is scored on the same rows, so
            // the ranking is fair; the next generation draws new ones. Across
            // ranks the rows are drawn by global index and gathered, so every
            // rank scores the single process's sample itself.
            let mut rng = individual_rng(config.seed ^ 0x5a4d_504c_4552_4f57, generation, 0);
            let mut rows = rand::seq::index::sample(&mut rng, total_rows, k).into_vec();
            rows.sort_unstable();
            let (subset, subset_target) = match shard {
                Some(shard) => shard.gather_rows(data, target, &rows),
                None => (
                    data.select_rows(&rows),
                    rows.iter().map(|&r| target[r]).collect(),
                ),
            };
            let config = Config {
                sample_rows: None,
                ..config.clone()
            };
            return self.score(&config, &subset, &subset_target, programs, generation, None);
        }
        if let Some(shard) = shard {
            return self.score_sharded(config, data, target, programs, shard);
        }
        let valid: Vec<ValidProgram> = programs
            .into_par_iter()
            .map(|p| ValidProgram::new(p, data.num_vars()))
            .collect::<Result<_, _>>()?;
        let refused = self.refused(&valid);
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
        Ok(self.count(config, valid, scores, data.rows()))
    }

    /// [`Evaluator::score`] of a data-parallel run: the programs one after
    /// another (every rank makes the same collective calls in the same
    /// order), each on this rank's rows, its totals over all ranks'.
    fn score_sharded(
        &mut self,
        config: &Config,
        data: &Dataset<T>,
        target: &[T],
        programs: Vec<Program>,
        shard: &Shard,
    ) -> Result<Vec<Individual>, EngineError> {
        let valid: Vec<ValidProgram> = programs
            .into_par_iter()
            .map(|p| ValidProgram::new(p, data.num_vars()))
            .collect::<Result<_, _>>()?;
        let refused = self.refused(&valid);
        let weights = data.weights();
        let stats = TargetStats::sharded(shard, target, weights);
        let first = self.first_row.as_ref().expect("a sharded evaluator");
        let rows = data.rows();
        // As many programs' predictions at once as the budget holds, up to a
        // batch: each stage of their scores is then one collective sum, not
        // one each.
        let fit = PREDICTION_BUDGET_BYTES / (rows.max(1) * std::mem::size_of::<T>());
        let block = fit.clamp(1, SCORE_BATCH);
        let mut predictions: Vec<Vec<T>> = Vec::new();
        let mut scores = Vec::with_capacity(valid.len());
        for (b, programs) in valid.chunks(block).enumerate() {
            predictions.resize_with(programs.len(), || vec![T::ZERO; rows]);
            let pivots: Vec<Option<f64>> = programs
                .par_iter()
                .zip(&mut predictions)
                .enumerate()
                .map_init(gpcal_vm::Scratch::new, |scratch, (i, (program, out))| {
                    let refused = refused.as_ref().is_some_and(|r| r[b * block + i]);
                    if refused || first.rows() == 0 {
                        return Ok(None);
                    }
                    program.evaluate_rows(data, 0..rows, out, scratch)?;
                    let mut at_first = [T::ZERO];
                    program.evaluate_rows(first, 0..1, &mut at_first, scratch)?;
                    Ok(Some(at_first[0].into()))
                })
                .collect::<Result<_, gpcal_vm::EvalError>>()?;
            scores.extend(score_batch(shard, programs.len(), |i, over| {
                match pivots[i] {
                    None => (f64::INFINITY, (1.0, 0.0)),
                    Some(pivot) => evaluate_sharded(
                        over,
                        &predictions[i],
                        target,
                        weights,
                        &stats,
                        config.metric,
                        config.linear_scaling,
                        pivot,
                    ),
                }
            }));
        }
        Ok(self.count(config, valid, scores, shard.total_rows()))
    }

    /// Per program, whether the pole check refuses it (`None`: no check).
    fn refused(&mut self, valid: &[ValidProgram]) -> Option<Vec<bool>> {
        match &mut self.poles {
            Poles::Off => None,
            Poles::Box(ranges) => Some(
                valid
                    .par_iter()
                    .map_init(Vec::new, |stack, p| {
                        !free_of_poles(p.program(), ranges, stack)
                    })
                    .collect(),
            ),
            Poles::Sample(verdicts) => Some(verdicts.refused(valid)),
        }
    }

    /// The scored individuals, the programs logged and counted over `rows` rows.
    fn count(
        &mut self,
        config: &Config,
        valid: Vec<ValidProgram>,
        scores: Vec<(f64, (f64, f64))>,
        rows: usize,
    ) -> Vec<Individual> {
        if let Some(log) = &config.program_log {
            log.record(valid.iter().map(|p| p.program().clone()));
        }
        // Saturating: a resumed checkpoint's counters are the file's word.
        self.evaluations = self.evaluations.saturating_add(valid.len() as u64);
        let nodes = valid.iter().map(|p| p.len() as u64).sum::<u64>() * rows as u64;
        self.node_evals = self.node_evals.saturating_add(nodes);
        valid
            .into_iter()
            .zip(scores)
            .map(|(p, (fitness, scaling))| Individual {
                program: p.into_program(),
                fitness,
                scaling,
            })
            .collect()
    }
}
