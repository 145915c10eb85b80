//! Shared set-up for gpcal's criterion benchmarks (`cargo bench -p gpcal-benches`).
//!
//! Benchmarks are named after what they measure and print the figures the
//! README quotes; peer comparisons (pyoperon, gplearn) live in `peers/`.

use gpcal_vm::throughput::{random_dataset, random_programs};
use gpcal_vm::{Dataset, Op, Real, ValidProgram};

/// Operon's throughput protocol: 1,000 random programs of length up to 64,
/// 12,800 rows x 10 variables.
pub fn operon_protocol<T: Real>(functions: &[Op]) -> (Vec<ValidProgram>, Dataset<T>) {
    (
        random_programs(1_000, 10, functions, 64, 1),
        random_dataset(12_800, 10, 2),
    )
}

/// Sum of program length x rows: the GPops numerator.
pub fn node_rows<T: Real>(programs: &[ValidProgram], data: &Dataset<T>) -> u64 {
    programs.iter().map(|p| p.len() as u64).sum::<u64>() * data.rows() as u64
}
