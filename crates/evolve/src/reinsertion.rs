//! How children enter the population beside their parents: keep-best
//! (Operon's reinserter of that name) and steady-state. Generational
//! replacement needs no step of its own (see [`crate::algorithm`]).

use rand::RngExt;

use crate::config::Config;
use crate::individual::{Individual, ranking, worse};
use crate::streams::individual_rng;

/// Keep-best replacement: the best `parents.len()` of parents and children by
/// fitness, length and index, in their order.
pub(crate) fn keep_best(parents: Vec<Individual>, children: Vec<Individual>) -> Vec<Individual> {
    let n = parents.len();
    let mut all = parents;
    all.extend(children);
    let order = ranking(&all);
    let mut keep = vec![false; all.len()];
    for &i in &order[..n] {
        keep[i] = true;
    }
    let mut kept = keep.into_iter();
    all.retain(|_| kept.next().unwrap_or(false));
    all
}

/// Steady-state replacement: each child, in index order, replaces the loser of
/// a tournament among the population if it is better.
pub(crate) fn steady_state_insert(
    config: &Config,
    mut population: Vec<Individual>,
    children: Vec<Individual>,
    generation: u64,
) -> Vec<Individual> {
    let n = population.len();
    let salt = config.seed ^ 0x5354_4541_4459_5354;
    for (i, child) in children.into_iter().enumerate() {
        let mut rng = individual_rng(salt, generation, i as u64);
        let mut loser = rng.random_range(0..n);
        for _ in 1..config.tournament_size.max(1) {
            let other = rng.random_range(0..n);
            if worse(&population[other], &population[loser]) {
                loser = other;
            }
        }
        if worse(&population[loser], &child) {
            population[loser] = child;
        }
    }
    population
}
