//! A scored program and the one order runs rank them by.

use std::cmp::Ordering;

use gpcal_vm::Program;

/// A scored program.
#[derive(Clone, Debug, PartialEq)]
pub struct Individual {
    pub program: Program,
    /// Lower is better (see [`Metric`](crate::Metric)).
    pub fitness: f64,
    /// Linear scaling `(slope, intercept)` applied to the program's output.
    pub scaling: (f64, f64),
}

/// Whether `a` ranks below `b`: higher fitness, then longer.
pub(crate) fn worse(a: &Individual, b: &Individual) -> bool {
    match a.fitness.partial_cmp(&b.fitness) {
        Some(Ordering::Greater) => true,
        Some(Ordering::Less) => false,
        _ => a.program.len() > b.program.len(),
    }
}

/// Indices from best to worst: fitness, then length, then index (a total, stable order).
pub(crate) fn ranking(population: &[Individual]) -> Vec<usize> {
    let mut order: Vec<usize> = (0..population.len()).collect();
    order.sort_by(|&a, &b| {
        let (x, y) = (&population[a], &population[b]);
        x.fitness
            .partial_cmp(&y.fitness)
            .unwrap_or(Ordering::Equal)
            .then(x.program.len().cmp(&y.program.len()))
            .then(a.cmp(&b))
    });
    order
}
