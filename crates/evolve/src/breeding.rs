//! One child from the population: tournament selection, subtree crossover
//! and one mutation, from the child's own random stream.

use gpcal_vm::Program;
use rand::RngExt;

use crate::config::Config;
use crate::individual::Individual;
use crate::operators::crossover;
use crate::operators::selection::{Rank, tournament};
use crate::streams::individual_rng;

/// One child, from its own random stream.
pub(crate) fn breed(
    config: &Config,
    population: &[Individual],
    ranks: &[Rank],
    generation: u64,
    index: u64,
) -> Program {
    let mut rng = individual_rng(config.seed, generation, index);
    let mother = &population[tournament(&mut rng, ranks, config.tournament_size)].program;
    let mut child = if rng.random_bool(config.crossover_probability.clamp(0.0, 1.0)) {
        let father = &population[tournament(&mut rng, ranks, config.tournament_size)].program;
        crossover::subtree(&mut rng, mother, father, &config.limits)
    } else {
        mother.clone()
    };
    let kinds = &config.mutations;
    if rng.random_bool(config.mutation_probability.clamp(0.0, 1.0)) && !kinds.is_empty() {
        // A u32 draw: the same stream as the fixed six-way draw before the set.
        let kind = kinds[rng.random_range(0..kinds.len() as u32) as usize];
        child = kind.apply(&mut rng, &child, &config.set, &config.limits);
    }
    child
}
