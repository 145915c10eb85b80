//! Shared builders for the VM's behaviour tests.
#![allow(dead_code)]

use gpcal_vm::random::{RandomSpec, random_program};
use gpcal_vm::{Dataset, Op, Program, Real};
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64Mcg;

pub const ALL_FUNCTIONS: &[Op] = &Op::FUNCTIONS;
/// Operations whose VM result is exact IEEE arithmetic (no polynomial kernel).
pub const EXACT_FUNCTIONS: &[Op] = &[
    Op::Add,
    Op::Sub,
    Op::Mul,
    Op::Div,
    Op::Aq,
    Op::Neg,
    Op::Square,
    Op::Abs,
    Op::Sqrt,
];

pub fn program(seed: u64, num_vars: usize, functions: &[Op], max_length: usize) -> Program {
    let spec = RandomSpec {
        num_vars,
        functions,
        max_length,
        constant_range: (-5.0, 5.0),
        variable_probability: 0.6,
        weighted_probability: 0.25,
    };
    random_program(&mut Pcg64Mcg::seed_from_u64(seed), &spec)
}

/// Random data in `[-scale, scale]`, with some exact zeros and tiny values mixed in
/// to reach the protected branches.
pub fn dataset<T: Real>(seed: u64, num_vars: usize, rows: usize, scale: f64) -> Dataset<T> {
    let mut rng = Pcg64Mcg::seed_from_u64(seed ^ 0x5eed);
    let columns = (0..num_vars)
        .map(|_| {
            (0..rows)
                .map(|_| {
                    let v = match rng.random_range(0..10) {
                        0 => 0.0,
                        1 => rng.random_range(-1e-3..1e-3),
                        _ => scale * rng.random_range(-1.0..1.0),
                    };
                    T::from_f64(v)
                })
                .collect()
        })
        .collect();
    Dataset::from_unnamed_columns(columns).unwrap()
}

pub fn row<T: Real>(data: &Dataset<T>, r: usize) -> Vec<T> {
    (0..data.num_vars()).map(|k| data.column(k)[r]).collect()
}
