//! The batched SIMD interpreter against the plain recursive evaluator.

use crate::common;

use common::*;
use gpcal_vm::reference::{Kernels, evaluate_row};
use gpcal_vm::{Dataset, Real, Scratch, SimdLevel};
use proptest::prelude::*;

/// Every SIMD level this CPU runs, each compared bit for bit with the reference.
fn check_bit_exact<T: Real>(seed: u64, rows: usize, functions: &[gpcal_vm::Op], kernels: Kernels) {
    check_bit_exact_at::<T>(seed, rows, 5.0, functions, kernels);
}

/// As [`check_bit_exact`] on data of magnitude up to `scale`.
fn check_bit_exact_at<T: Real>(
    seed: u64,
    rows: usize,
    scale: f64,
    functions: &[gpcal_vm::Op],
    kernels: Kernels,
) {
    let num_vars = 4;
    let program = program(seed, num_vars, functions, 64)
        .validate(num_vars)
        .unwrap();
    let data: Dataset<T> = dataset(seed, num_vars, rows, scale);
    let want: Vec<T> = (0..rows)
        .map(|r| evaluate_row(program.program(), &row(&data, r), kernels))
        .collect();
    for level in SimdLevel::available() {
        let mut got = vec![T::ZERO; rows];
        let mut scratch = Scratch::new();
        let mut start = 0;
        program
            .evaluate_blocks_at(level, &data, 0..rows, &mut scratch, |first, values| {
                assert_eq!(first, start);
                got[first..first + values.len()].copy_from_slice(values);
                start += values.len();
            })
            .unwrap();
        assert_eq!(start, rows);
        for r in 0..rows {
            assert!(got[r].is_finite(), "non-finite output at row {r}");
            assert_eq!(
                got[r].to_f64().to_bits(),
                want[r].to_f64().to_bits(),
                "level {level:?}, row {r}: {:?} vs {:?} for {:?}",
                got[r],
                want[r],
                program.program()
            );
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    #[test]
    fn f64_full_set_bit_exact(seed in any::<u64>(), rows in 1usize..700) {
        check_bit_exact::<f64>(seed, rows, ALL_FUNCTIONS, Kernels::Vm);
    }

    #[test]
    fn f32_full_set_bit_exact(seed in any::<u64>(), rows in 1usize..700) {
        check_bit_exact::<f32>(seed, rows, ALL_FUNCTIONS, Kernels::Vm);
    }

    /// Without polynomial kernels the VM is plain IEEE arithmetic: it must equal
    /// the std-based reference to the bit.
    #[test]
    fn exact_ops_equal_std_reference(seed in any::<u64>(), rows in 1usize..600) {
        check_bit_exact::<f64>(seed, rows, EXACT_FUNCTIONS, Kernels::Std);
        check_bit_exact::<f32>(seed, rows, EXACT_FUNCTIONS, Kernels::Std);
    }

    /// Where the data are large enough for some clamps to fire, the VM skips
    /// only those it proved idle (interval bounds from the column magnitudes):
    /// still the reference's bits at every scale.
    #[test]
    fn saturation_skipping_keeps_the_bits(seed in any::<u64>(), rows in 1usize..300) {
        for scale in [1e3, 1e30, 1e100, 1e300] {
            check_bit_exact_at::<f64>(seed, rows, scale, EXACT_FUNCTIONS, Kernels::Std);
            check_bit_exact_at::<f32>(seed, rows, scale.min(1e30), EXACT_FUNCTIONS, Kernels::Std);
            check_bit_exact_at::<f64>(seed, rows, scale.min(300.0), ALL_FUNCTIONS, Kernels::Vm);
            check_bit_exact_at::<f32>(seed, rows, scale.min(100.0), ALL_FUNCTIONS, Kernels::Vm);
        }
    }

    /// Closure: extreme but finite data never yields NaN or infinity.
    #[test]
    fn extreme_data_stays_finite(seed in any::<u64>()) {
        let num_vars = 3;
        let program = program(seed, num_vars, ALL_FUNCTIONS, 64).validate(num_vars).unwrap();
        for scale in [1e-300, 1e10, 1e300, f64::MAX] {
            let data: Dataset<f64> = dataset(seed, num_vars, 300, scale);
            let mut out = vec![0.0; data.rows()];
            program.evaluate(&data, &mut out, &mut Scratch::new()).unwrap();
            prop_assert!(out.iter().all(|v| v.is_finite()), "scale {scale}");
            let data32: Dataset<f32> = dataset(seed, num_vars, 300, scale.min(f32::MAX as f64));
            let mut out32 = vec![0.0f32; data32.rows()];
            program.evaluate(&data32, &mut out32, &mut Scratch::new()).unwrap();
            prop_assert!(out32.iter().all(|v| v.is_finite()), "f32 scale {scale}");
        }
    }
}

#[test]
fn row_ranges_and_scratch_reuse_agree_with_whole_runs() {
    let data: Dataset<f64> = dataset(3, 4, 1000, 2.0);
    let mut scratch = Scratch::new();
    for seed in 0..50 {
        let program = program(seed, 4, ALL_FUNCTIONS, 64).validate(4).unwrap();
        let mut whole = vec![0.0; 1000];
        program.evaluate(&data, &mut whole, &mut scratch).unwrap();
        let mut part = vec![0.0; 600];
        program
            .evaluate_rows(&data, 300..900, &mut part, &mut scratch)
            .unwrap();
        assert_eq!(part, whole[300..900]);
    }
}

#[test]
fn evaluation_errors_name_the_mismatch() {
    let program = program(1, 4, ALL_FUNCTIONS, 1).validate(4).unwrap();
    let narrow: Dataset<f64> = dataset(1, 1, 10, 1.0);
    let data: Dataset<f64> = dataset(1, 4, 10, 1.0);
    let mut scratch = Scratch::new();
    if program.highest_var().is_some_and(|v| v >= 1) {
        assert!(
            program
                .evaluate(&narrow, &mut [0.0; 10], &mut scratch)
                .is_err()
        );
    }
    assert!(
        program
            .evaluate(&data, &mut [0.0; 9], &mut scratch)
            .is_err()
    );
    assert!(
        program
            .evaluate_rows(&data, 5..11, &mut [0.0; 6], &mut scratch)
            .is_err()
    );
}
