//! The run's local-search stage: which new programs get their constants
//! fitted, on which rows, and the count of node evaluations it spends.

use gpcal_vm::{Dataset, Program, Real, ValidProgram};
use rand::RngExt;
use rayon::prelude::*;

use super::{SearchScratch, optimise_constants_over};
use crate::algorithm::EngineError;
use crate::config::Config;
use crate::evaluation::row_totals::Whole;
use crate::shards::Shard;
use crate::streams::individual_rng;

/// Local search over the run's own data (in its precision: no copy), with the
/// target widened to f64 once for the whole run, and the fixed row sample
/// its Jacobians are taken on when `jacobian_rows` asks for one.
pub(crate) struct Search<'a, T> {
    data: Option<(&'a Dataset<T>, Vec<f64>)>,
    sample: Option<(Dataset<T>, Vec<f64>)>,
    pub(crate) node_evals: u64,
}

impl<'a, T: Real + Into<f64>> Search<'a, T> {
    /// With a `shard` (collective), the sample is drawn from every rank's
    /// rows by global index and gathered, so every rank holds the one the
    /// single process takes.
    pub(crate) fn new(
        config: &Config,
        data: &'a Dataset<T>,
        target: &[T],
        shard: Option<&Shard>,
    ) -> Self {
        let Some(search) = config
            .local_search
            .filter(|s| s.iterations > 0 && s.probability > 0.0)
        else {
            return Search {
                data: None,
                sample: None,
                node_evals: 0,
            };
        };
        let total_rows = shard.map_or(data.rows(), Shard::total_rows);
        let sample = search
            .jacobian_rows
            .filter(|&k| k > 0 && k < total_rows)
            .map(|k| {
                // One sample for the whole run, from the seed alone, so any
                // thread or rank count and a resumed run see the same rows.
                let mut rng = individual_rng(config.seed ^ 0x4a41_4353_414d_504c, 0, 0);
                let mut rows = rand::seq::index::sample(&mut rng, total_rows, k).into_vec();
                rows.sort_unstable();
                let (rows, sample_target) = match shard {
                    Some(shard) => shard.gather_rows(data, target, &rows),
                    None => (
                        data.select_rows(&rows),
                        rows.iter().map(|&r| target[r]).collect(),
                    ),
                };
                (rows, sample_target.iter().map(|&t| t.into()).collect())
            });
        let target: Vec<f64> = target.iter().map(|&t| t.into()).collect();
        Search {
            data: Some((data, target)),
            sample,
            node_evals: 0,
        }
    }

    /// Optimises each program after the first `skip` (the elites, already
    /// optimised) with the configured probability, from its own random
    /// stream; with a `shard`, on every rank's rows (collective).
    pub(crate) fn improve(
        &mut self,
        config: &Config,
        programs: Vec<Program>,
        generation: u64,
        skip: usize,
        shard: Option<&Shard>,
    ) -> Result<Vec<Program>, EngineError> {
        let (Some((data, target)), Some(search)) = (&self.data, config.local_search) else {
            return Ok(programs);
        };
        let sample = self.sample.as_ref().map(|(d, t)| (d, &t[..]));
        // A stream apart from breeding's, so turning the search on leaves breeding's draws alone.
        let salt = config.seed ^ 0x4c4d_5f53_4541_5243;
        let chosen = |i: usize| {
            i >= skip
                && individual_rng(salt, generation, i as u64)
                    .random_bool(search.probability.clamp(0.0, 1.0))
        };
        let results: Vec<(Program, u64)> = if let Some(shard) = shard {
            // One program after another: each search's totals are collective.
            let mut scratch = SearchScratch::default();
            let mut results = Vec::with_capacity(programs.len());
            for (i, program) in programs.into_iter().enumerate() {
                if !chosen(i) {
                    results.push((program, 0));
                    continue;
                }
                let valid = ValidProgram::new(program, data.num_vars())?;
                let found = optimise_constants_over(
                    shard,
                    &mut scratch,
                    &valid,
                    data,
                    target,
                    sample,
                    search.iterations,
                    config.linear_scaling,
                );
                results.push((found.program, found.node_evals));
            }
            results
        } else {
            programs
                .into_par_iter()
                .enumerate()
                .map_init(SearchScratch::default, |scratch, (i, program)| {
                    if !chosen(i) {
                        return Ok((program, 0));
                    }
                    let valid = ValidProgram::new(program, data.num_vars())?;
                    let found = optimise_constants_over(
                        &Whole,
                        scratch,
                        &valid,
                        data,
                        target,
                        sample,
                        search.iterations,
                        config.linear_scaling,
                    );
                    Ok((found.program, found.node_evals))
                })
                .collect::<Result<_, EngineError>>()?
        };
        // Saturating: a resumed checkpoint's counters are the file's word.
        self.node_evals = self
            .node_evals
            .saturating_add(results.iter().map(|(_, n)| n).sum::<u64>());
        Ok(results.into_iter().map(|(p, _)| p).collect())
    }
}
