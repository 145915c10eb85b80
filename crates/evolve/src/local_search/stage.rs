//! The run's local-search stage: which new programs get their constants
//! fitted, on which rows, and the count of node evaluations it spends.

use gpcal_vm::{Dataset, Program, Real, ValidProgram};
use rand::RngExt;
use rayon::prelude::*;

use super::{SearchScratch, optimise_constants_in};
use crate::algorithm::EngineError;
use crate::config::Config;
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
    pub(crate) fn new(config: &Config, data: &'a Dataset<T>, target: &[T]) -> Self {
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
        let target: Vec<f64> = target.iter().map(|&t| t.into()).collect();
        let sample = search
            .jacobian_rows
            .filter(|&k| k > 0 && k < data.rows())
            .map(|k| {
                // One sample for the whole run, from the seed alone, so any
                // thread count and a resumed run see the same rows.
                let mut rng = individual_rng(config.seed ^ 0x4a41_4353_414d_504c, 0, 0);
                let mut rows = rand::seq::index::sample(&mut rng, data.rows(), k).into_vec();
                rows.sort_unstable();
                let sample_target = rows.iter().map(|&r| target[r]).collect();
                (data.select_rows(&rows), sample_target)
            });
        Search {
            data: Some((data, target)),
            sample,
            node_evals: 0,
        }
    }

    /// Optimises each program after the first `skip` (the elites, already
    /// optimised) with the configured probability, from its own random stream.
    pub(crate) fn improve(
        &mut self,
        config: &Config,
        programs: Vec<Program>,
        generation: u64,
        skip: usize,
    ) -> Result<Vec<Program>, EngineError> {
        let (Some((data, target)), Some(search)) = (&self.data, config.local_search) else {
            return Ok(programs);
        };
        let sample = self.sample.as_ref().map(|(d, t)| (d, &t[..]));
        // A stream apart from breeding's, so turning the search on leaves breeding's draws alone.
        let salt = config.seed ^ 0x4c4d_5f53_4541_5243;
        let results: Vec<(Program, u64)> = programs
            .into_par_iter()
            .enumerate()
            .map_init(SearchScratch::default, |scratch, (i, program)| {
                let chosen = i >= skip
                    && individual_rng(salt, generation, i as u64)
                        .random_bool(search.probability.clamp(0.0, 1.0));
                if !chosen {
                    return Ok((program, 0));
                }
                let valid = ValidProgram::new(program, data.num_vars())?;
                let found = optimise_constants_in(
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
            .collect::<Result<_, EngineError>>()?;
        // Saturating: a resumed checkpoint's counters are the file's word.
        self.node_evals = self
            .node_evals
            .saturating_add(results.iter().map(|(_, n)| n).sum::<u64>());
        Ok(results.into_iter().map(|(p, _)| p).collect())
    }
}
