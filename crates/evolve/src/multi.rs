//! Several targets fitted in one call, in parallel: one run per target, each
//! with its own seed derived from the call's, so every target's result is what
//! a single run with that seed gives, for any thread count. Targets share
//! one dataset, or each brings its own (inputs that differ per output).

use gpcal_vm::{Dataset, Real};
use rayon::prelude::*;

use crate::algorithm::{EngineError, RunSummary, run_resumable};
use crate::config::Config;
use crate::streams::target_seed;

/// Runs `config` once per target (all over the same inputs), in parallel.
/// Target `k` uses seed [`target_seed`]`(config.seed, k)`.
pub fn run_targets<T: Real + Into<f64>>(
    config: &Config,
    data: &Dataset<T>,
    targets: &[Vec<T>],
) -> Result<Vec<RunSummary>, EngineError> {
    run_targets_observed(config, &[data], targets, &|_, _| {})
}

/// [`run_targets`] with one dataset per target: target `k` is fitted over
/// `data[k]` with the same seed `run_targets` would give it.
pub fn run_targets_each<T: Real + Into<f64>>(
    config: &Config,
    data: &[Dataset<T>],
    targets: &[Vec<T>],
) -> Result<Vec<RunSummary>, EngineError> {
    assert_eq!(data.len(), targets.len(), "one dataset per target");
    let data: Vec<&Dataset<T>> = data.iter().collect();
    run_targets_observed(config, &data, targets, &|_, _| {})
}

/// The runs of [`run_targets`] (one dataset) or [`run_targets_each`] (one
/// per target), showing `observer` each target's index and generation as
/// its runs go (from several threads at once; it cannot change a result).
pub fn run_targets_observed<T: Real + Into<f64>>(
    config: &Config,
    data: &[&Dataset<T>],
    targets: &[Vec<T>],
    observer: &(dyn Fn(usize, usize) + Sync),
) -> Result<Vec<RunSummary>, EngineError> {
    targets
        .par_iter()
        .enumerate()
        .map(|(k, target)| {
            let config = Config {
                seed: target_seed(config.seed, k as u64),
                ..config.clone()
            };
            let data = data[k.min(data.len() - 1)];
            run_resumable(&config, data, target, None, &mut |state| {
                observer(k, state.generation);
                Ok(())
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::algorithm::run;
    use crate::primitives::{Limits, PrimitiveSet};
    use gpcal_vm::Op;

    #[test]
    fn each_target_gets_what_a_single_run_gives_on_any_thread_count() {
        let x: Vec<f64> = (0..64).map(|i| i as f64 / 32.0 - 1.0).collect();
        let data = Dataset::from_columns(vec!["x".into()], vec![x.clone()]).unwrap();
        let targets = vec![
            x.iter().map(|v| v * v + v).collect::<Vec<f64>>(),
            x.iter().map(|v| v.sin() * 2.0).collect(),
        ];
        let mut config = Config::new(
            PrimitiveSet::new(&[Op::Add, Op::Mul, Op::Sin], 1),
            Limits {
                max_length: 20,
                max_depth: 6,
            },
        );
        config.population_size = 60;
        config.generations = 4;
        let pool = |n| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .build()
                .unwrap()
        };
        let one = pool(1)
            .install(|| run_targets(&config, &data, &targets))
            .unwrap();
        let two = pool(2)
            .install(|| run_targets(&config, &data, &targets))
            .unwrap();
        for k in 0..2 {
            let single = run(
                &Config {
                    seed: target_seed(config.seed, k as u64),
                    ..config.clone()
                },
                &data,
                &targets[k],
            )
            .unwrap();
            assert_eq!(one[k].best, single.best);
            assert_eq!(two[k].best, single.best);
        }
        assert_ne!(one[0].best.program, one[1].best.program);
        let each = pool(2)
            .install(|| run_targets_each(&config, &[data.clone(), data.clone()], &targets))
            .unwrap();
        for k in 0..2 {
            assert_eq!(each[k].best, one[k].best);
        }
    }
}
