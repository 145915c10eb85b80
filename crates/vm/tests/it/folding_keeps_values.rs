//! Constant folding against the reference evaluator: on random programs the
//! folded program is valid, no longer, free of constant subtrees, and has the
//! original's f64 value on every row, bit for bit.

use crate::common;

use common::*;
use gpcal_vm::reference::{Kernels, evaluate_row};
use gpcal_vm::{Dataset, Op, structure};
use proptest::prelude::*;

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    #[test]
    fn folded_programs_keep_their_values(seed in any::<u64>()) {
        let num_vars = 3;
        let original = program(seed, num_vars, ALL_FUNCTIONS, 64);
        let folded = original.fold_constant_subtrees();
        prop_assert!(folded.validate(num_vars).is_ok());
        prop_assert!(folded.len() <= original.len());
        prop_assert_eq!(folded.constants.len(), folded.code.iter().filter(|i| matches!(i.op, Op::Const | Op::Weighted)).count());
        // No function node is left whose operands are all constants.
        let mut lengths = Vec::new();
        structure::subtree_lengths(&folded.code, &mut lengths);
        for (end, instr) in folded.code.iter().enumerate() {
            if instr.op.is_leaf() {
                continue;
            }
            let start = end + 1 - lengths[end] as usize;
            let reads_input = folded.code[start..end].iter().any(|i| matches!(i.op, Op::Var | Op::Weighted));
            prop_assert!(reads_input, "constant subtree left at {end}: {:?}", folded.code);
        }
        let data: Dataset<f64> = dataset(seed, num_vars, 50, 5.0);
        for r in 0..data.rows() {
            let x = row(&data, r);
            let want: f64 = evaluate_row(&original, &x, Kernels::Vm);
            let got: f64 = evaluate_row(&folded, &x, Kernels::Vm);
            prop_assert_eq!(got.to_bits(), want.to_bits(), "row {}", r);
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    /// Simplification for display: valid, never longer, and the same f64
    /// value on every row, bit for bit up to the sign of a zero (`-(a - b)`
    /// is `b - a`, but `-(0)` is `-0`; no VM operation answers differently
    /// for the two zeros).
    #[test]
    fn simplified_programs_keep_their_values(seed in any::<u64>()) {
        let num_vars = 3;
        let original = program(seed, num_vars, ALL_FUNCTIONS, 64);
        let simplified = original.simplify();
        prop_assert!(simplified.validate(num_vars).is_ok());
        prop_assert!(simplified.len() <= original.len());
        let data: Dataset<f64> = dataset(seed, num_vars, 50, 5.0);
        for r in 0..data.rows() {
            let x = row(&data, r);
            let want: f64 = evaluate_row(&original, &x, Kernels::Vm);
            let got: f64 = evaluate_row(&simplified, &x, Kernels::Vm);
            let same = got.to_bits() == want.to_bits() || (got == 0.0 && want == 0.0);
            prop_assert!(same, "row {}: {} vs {}", r, got, want);
        }
    }
}

/// A program whose `-(c / w)` simplification once flipped a protected
/// division's sign (it answers 1 near a zero denominator, whatever the sign).
#[test]
fn simplification_leaves_protected_division_signs_alone() {
    let num_vars = 3;
    let original = program(13_083_128_476_933_177_648, num_vars, ALL_FUNCTIONS, 64);
    let simplified = original.simplify();
    let data: Dataset<f64> = dataset(13_083_128_476_933_177_648, num_vars, 50, 5.0);
    for r in 0..data.rows() {
        let x = row(&data, r);
        let want: f64 = evaluate_row(&original, &x, Kernels::Vm);
        let got: f64 = evaluate_row(&simplified, &x, Kernels::Vm);
        assert!(
            got.to_bits() == want.to_bits() || (got == 0.0 && want == 0.0),
            "row {r}"
        );
    }
}
