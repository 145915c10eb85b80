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
/// target widened to f64 once for the whole run, or over the fixed row
/// sample [`LocalSearch::rows`](super::LocalSearch::rows) asks for.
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
        let sample = search.rows.filter(|&k| k > 0 && k < total_rows).map(|k| {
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
        // A stream apart from breeding's, so turning the search on leaves breeding's draws alone.
        let salt = config.seed ^ 0x4c4d_5f53_4541_5243;
        let chosen = |i: usize| {
            i >= skip
                && individual_rng(salt, generation, i as u64)
                    .random_bool(search.probability.clamp(0.0, 1.0))
        };
        let optimise = |over: &dyn Fn(&mut SearchScratch<T>, &ValidProgram) -> super::Optimised,
                        scratch: &mut SearchScratch<T>,
                        (i, program): (usize, Program)|
         -> Result<(Program, u64), EngineError> {
            if !chosen(i) {
                return Ok((program, 0));
            }
            let valid = ValidProgram::new(program, data.num_vars())?;
            let found = over(scratch, &valid);
            Ok((found.program, found.node_evals))
        };
        let (iterations, scaling) = (search.iterations, config.linear_scaling);
        let results: Vec<(Program, u64)> = match (&self.sample, shard) {
            // Every rank holds the same sample: the searches need no totals
            // across ranks and run in parallel like a single process's.
            (Some((rows, target)), _) => {
                let on_sample = |scratch: &mut SearchScratch<T>, valid: &ValidProgram| {
                    optimise_constants_over(
                        &Whole, scratch, valid, rows, target, iterations, scaling,
                    )
                };
                programs
                    .into_par_iter()
                    .enumerate()
                    .map_init(SearchScratch::default, |scratch, item| {
                        optimise(&on_sample, scratch, item)
                    })
                    .collect::<Result<_, EngineError>>()?
            }
            // One program after another: each search's totals are collective.
            (None, Some(shard)) => {
                let on_shards = |scratch: &mut SearchScratch<T>, valid: &ValidProgram| {
                    optimise_constants_over(
                        shard, scratch, valid, data, target, iterations, scaling,
                    )
                };
                let mut scratch = SearchScratch::default();
                programs
                    .into_iter()
                    .enumerate()
                    .map(|item| optimise(&on_shards, &mut scratch, item))
                    .collect::<Result<_, EngineError>>()?
            }
            (None, None) => {
                let on_all = |scratch: &mut SearchScratch<T>, valid: &ValidProgram| {
                    optimise_constants_over(
                        &Whole, scratch, valid, data, target, iterations, scaling,
                    )
                };
                programs
                    .into_par_iter()
                    .enumerate()
                    .map_init(SearchScratch::default, |scratch, item| {
                        optimise(&on_all, scratch, item)
                    })
                    .collect::<Result<_, EngineError>>()?
            }
        };
        // Saturating: a resumed checkpoint's counters are the file's word.
        self.node_evals = self
            .node_evals
            .saturating_add(results.iter().map(|(_, n)| n).sum::<u64>());
        Ok(results.into_iter().map(|(p, _)| p).collect())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::local_search::LocalSearch;
    use crate::primitives::{Limits, PrimitiveSet};
    use gpcal_vm::Op;
    use gpcal_vm::infix::parse;

    /// On a tenth of the rows (steps judged there too) the search still lands
    /// on the true constants of noiseless data, at a tenth of the passes.
    #[test]
    fn a_search_on_a_sample_finds_the_true_constants() {
        let names = vec!["x".to_string()];
        let x: Vec<f64> = (0..3000).map(|i| i as f64 / 500.0 - 3.0).collect();
        let y: Vec<f64> = x.iter().map(|v| (1.7 * v).sin() + 0.4 * v * v).collect();
        let data = Dataset::from_columns(names.clone(), vec![x]).unwrap();
        let start = parse("sin(1.2 * x) + 0.1 * square(x)", &names).unwrap();
        let mut config = Config::new(
            PrimitiveSet::new(&[Op::Add, Op::Mul, Op::Sin, Op::Square], 1),
            Limits {
                max_length: 20,
                max_depth: 8,
            },
        );
        let mut passes = Vec::new();
        for rows in [None, Some(300)] {
            for scaling in [false, true] {
                config.linear_scaling = scaling;
                config.local_search = Some(LocalSearch {
                    iterations: 50,
                    probability: 1.0,
                    rows,
                });
                let mut search = Search::new(&config, &data, &y, None);
                let found = search
                    .improve(&config, vec![start.clone()], 0, 0, None)
                    .unwrap();
                let constants = &found[0].constants;
                assert!((constants[0] - 1.7).abs() < 1e-8, "{rows:?}: {constants:?}");
                assert!((constants[1] - 0.4).abs() < 1e-8, "{rows:?}: {constants:?}");
                passes.push(search.node_evals);
            }
        }
        assert!(
            passes[2] * 5 < passes[0] && passes[3] * 5 < passes[1],
            "{passes:?}"
        );
    }
}
