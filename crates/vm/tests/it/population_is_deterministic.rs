//! Parallel population evaluation gives the same bits for any thread count.

use crate::common;

use common::*;
use gpcal_vm::population::{PopulationScratch, evaluate_population, evaluate_population_with};
use gpcal_vm::{Dataset, Scratch, ValidProgram};

fn checksums(threads: usize, programs: &[ValidProgram], data: &Dataset<f32>) -> Vec<u64> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| {
        evaluate_population(programs, data, 0..data.rows(), |_, values| {
            values
                .iter()
                .fold(0u64, |h, v| h.rotate_left(5) ^ v.to_bits() as u64)
        })
        .unwrap()
    })
}

#[test]
fn same_results_on_one_two_and_four_threads() {
    let data: Dataset<f32> = dataset(9, 5, 3000, 3.0);
    let programs: Vec<ValidProgram> = (0..200)
        .map(|seed| program(seed, 5, ALL_FUNCTIONS, 64).validate(5).unwrap())
        .collect();
    let one = checksums(1, &programs, &data);
    assert_eq!(one, checksums(2, &programs, &data));
    assert_eq!(one, checksums(4, &programs, &data));
    // And the same as evaluating each program alone.
    let mut scratch = Scratch::new();
    for (program, want) in programs.iter().zip(&one) {
        let mut out = vec![0.0f32; data.rows()];
        program.evaluate(&data, &mut out, &mut scratch).unwrap();
        let got = out
            .iter()
            .fold(0u64, |h, v| h.rotate_left(5) ^ v.to_bits() as u64);
        assert_eq!(got, *want);
    }
}

#[test]
fn reused_scratch_gives_the_same_results_generation_after_generation() {
    let data: Dataset<f32> = dataset(10, 3, 700, 2.0);
    let mut scratch = PopulationScratch::new();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    for generation in 0..5u64 {
        let programs: Vec<ValidProgram> = (0..60)
            .map(|seed| {
                program(seed * 7 + generation, 3, ALL_FUNCTIONS, 40)
                    .validate(3)
                    .unwrap()
            })
            .collect();
        let with = pool.install(|| {
            evaluate_population_with(&mut scratch, &programs, &data, 0..700, |_, v| {
                v.iter().map(|x| x.to_bits() as u64).sum::<u64>()
            })
        });
        let fresh = evaluate_population(&programs, &data, 0..700, |_, v| {
            v.iter().map(|x| x.to_bits() as u64).sum::<u64>()
        });
        assert_eq!(with.unwrap(), fresh.unwrap());
    }
}
