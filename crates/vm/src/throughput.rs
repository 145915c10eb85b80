//! The throughput protocol (Operon's): random programs over random data,
//! GPops/s = sum(program length x rows) / seconds, best of several repeats
//! (timed by [`crate::timing`]).

use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64Mcg;

use crate::dataset::Dataset;
use crate::op::Op;
use crate::random::{RandomSpec, random_program};
use crate::real::Real;
pub use crate::timing::{Throughput, measure};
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
