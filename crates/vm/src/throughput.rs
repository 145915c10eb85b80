//! The throughput protocol (Operon's): random programs over random data,
//! GPops/s = sum(program length x rows) / seconds, best of several repeats.

use std::time::Instant;

use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64Mcg;

use crate::dataset::Dataset;
use crate::op::Op;
use crate::population::{PopulationScratch, evaluate_population_with};
use crate::random::{RandomSpec, random_program};
use crate::real::Real;
use crate::validate::ValidProgram;

/// `count` random valid programs of length `1..=max_length` over `num_vars` variables.
pub fn random_programs(
    count: usize,
    num_vars: usize,
    functions: &[Op],
    max_length: usize,
    seed: u64,
) -> Vec<ValidProgram> {
    let spec = RandomSpec {
        num_vars,
        functions,
        max_length,
        constant_range: (-1.0, 1.0),
        variable_probability: 0.5,
        weighted_probability: 0.0,
    };
    let mut rng = Pcg64Mcg::seed_from_u64(seed);
    (0..count)
        .map(|_| {
            random_program(&mut rng, &spec)
                .validate(num_vars)
                .expect("the generator builds valid programs")
        })
        .collect()
}

/// `rows x num_vars` uniform values in `[-1, 1]`, columns `x0..`.
pub fn random_dataset<T: Real>(rows: usize, num_vars: usize, seed: u64) -> Dataset<T> {
    let mut rng = Pcg64Mcg::seed_from_u64(seed);
    let columns = (0..num_vars)
        .map(|_| {
            (0..rows)
                .map(|_| T::from_f64(rng.random_range(-1.0..1.0)))
                .collect()
        })
        .collect();
    Dataset::from_unnamed_columns(columns).expect("equal columns")
}

/// One timed measurement.
#[derive(Clone, Copy, Debug)]
pub struct Throughput {
    /// Sum of program length x rows in one pass over all programs.
    pub node_rows: u64,
    /// Fastest pass, seconds.
    pub seconds: f64,
}

impl Throughput {
    /// Billions of node evaluations per second.
    pub fn gpops(&self) -> f64 {
        self.node_rows as f64 / self.seconds / 1e9
    }
}

/// Evaluate every program over all rows `repeats` times on the current rayon
/// pool; keep the fastest pass.
pub fn measure<T: Real>(
    programs: &[ValidProgram],
    data: &Dataset<T>,
    repeats: usize,
) -> Throughput {
    let node_rows = programs.iter().map(|p| p.len() as u64).sum::<u64>() * data.rows() as u64;
    let mut best = f64::INFINITY;
    let mut checksum = 0.0;
    let mut scratch = PopulationScratch::new();
    for _ in 0..repeats.max(1) {
        let started = Instant::now();
        // The outputs are materialised (as Operon's Evaluate returns them); touching
        // two of them keeps the work observable without timing a reduction.
        let sums =
            evaluate_population_with(&mut scratch, programs, data, 0..data.rows(), |_, values| {
                values[0].to_f64() + values[values.len() - 1].to_f64()
            })
            .expect("programs were validated for this dataset");
        best = best.min(started.elapsed().as_secs_f64());
        checksum += sums.iter().sum::<f64>();
    }
    // Keep the work observable so it cannot be optimised away.
    std::hint::black_box(checksum);
    Throughput {
        node_rows,
        seconds: best,
    }
}
