//! The properties the fuzz targets check, as plain functions.
//!
//! `fuzz/` calls these on arbitrary bytes; `tests/fuzz_corpus.rs` replays the
//! committed corpus through them on the stable toolchain, so CI covers them.
//! Each panics when its property fails (that is how a fuzzer sees a finding).

use crate::dataset::Dataset;
use crate::infix;
use crate::interpreter::{Scratch, SimdLevel};
use crate::real::Real;
use crate::reference::{Kernels, evaluate_row};
use crate::structure::depth;
use crate::validate::ValidProgram;

/// Run `check` on every file of a fuzz corpus folder (at least one must be
/// there): how each crate's `tests/fuzz_corpus.rs` replays its targets.
pub fn replay_corpus(dir: &std::path::Path, check: fn(&[u8])) {
    let entries = std::fs::read_dir(dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display()));
    let mut count = 0;
    for entry in entries {
        let path = entry.expect("a corpus entry").path();
        let bytes = std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        check(&bytes);
        count += 1;
    }
    assert!(count > 0, "no corpus files in {}", dir.display());
}

/// Variables the fuzz datasets have.
pub const FUZZ_VARS: usize = 3;
/// The reference evaluator recurses; deeper programs are checked by the VM alone.
const REFERENCE_DEPTH_LIMIT: usize = 2_000;

/// A fixed finite dataset with zeros, tiny, ordinary and huge values, and a partial last block.
pub fn fuzz_dataset<T: Real>() -> Dataset<T> {
    let pattern = [0.0, 1.0, -2.5, 1e-4, -7e-4, 3.0e3, -1.0e30, 0.5, 1e30, -0.0];
    let rows = 300;
    let columns = (0..FUZZ_VARS)
        .map(|k| {
            (0..rows)
                .map(|r| T::from_f64(pattern[(r * (k + 3) + k) % pattern.len()]))
                .collect()
        })
        .collect();
    Dataset::from_unnamed_columns(columns).expect("equal columns")
}

/// Decode, validate and evaluate arbitrary bytes: never panics; valid programs
/// give finite output on finite data, in both precisions.
pub fn decode_and_evaluate(bytes: &[u8]) {
    let Ok(program) = ValidProgram::decode(bytes, FUZZ_VARS) else {
        return;
    };
    // The encoder writes the oldest version that holds the program, so a
    // version-2 input without weighted leaves comes back as version 1: the
    // same program, and the same bytes whenever the input was canonical.
    let encoded = program.encode();
    if encoded[4..6] == bytes[4..6] {
        assert_eq!(encoded, bytes, "decode -> encode must reproduce the input");
    } else {
        let again = ValidProgram::decode(&encoded, FUZZ_VARS).expect("re-encoding decodes");
        assert_eq!(again.encode(), encoded, "re-encoding is canonical");
        assert_eq!(again.code(), program.code());
        let bits = |p: &ValidProgram| {
            p.constants()
                .iter()
                .map(|c| c.to_bits())
                .collect::<Vec<_>>()
        };
        assert_eq!(bits(&again), bits(&program));
    }
    evaluate_is_finite::<f64>(&program);
    evaluate_is_finite::<f32>(&program);
}

fn evaluate_is_finite<T: Real>(program: &ValidProgram) {
    let data = fuzz_dataset::<T>();
    let mut out = vec![T::ZERO; data.rows()];
    program
        .evaluate(&data, &mut out, &mut Scratch::new())
        .expect("validated for this dataset");
    if let Some(row) = out.iter().position(|v| !v.is_finite()) {
        panic!(
            "non-finite {:?} at row {row} for {:?}",
            out[row],
            program.program()
        );
    }
}

/// Parse arbitrary text: never panics.
pub fn parse_text(bytes: &[u8]) {
    let text = String::from_utf8_lossy(bytes);
    let names = ["a".to_string(), "b".to_string(), "c".to_string()];
    let _ = infix::parse(&text, &names);
}

/// For a decodable valid program: print -> parse -> print is the identity and
/// the parsed program computes the same bits.
pub fn print_parse_round_trip(bytes: &[u8]) {
    let Ok(program) = ValidProgram::decode(bytes, FUZZ_VARS) else {
        return;
    };
    let text = infix::print(program.program(), &[]);
    let parsed = infix::parse(&text, &[])
        .unwrap_or_else(|e| panic!("printed text does not parse: {e}\n{text}"));
    assert_eq!(infix::print(&parsed, &[]), text);
    let parsed = parsed
        .validate(FUZZ_VARS)
        .expect("parsed printer output is valid");
    let data = fuzz_dataset::<f64>();
    let (mut a, mut b) = (vec![0.0; data.rows()], vec![0.0; data.rows()]);
    let mut scratch = Scratch::new();
    program
        .evaluate(&data, &mut a, &mut scratch)
        .expect("valid");
    parsed.evaluate(&data, &mut b, &mut scratch).expect("valid");
    assert!(
        a.iter().zip(&b).all(|(x, y)| x.to_bits() == y.to_bits()),
        "{text}"
    );
}

/// For a decodable valid program: every SIMD level equals the recursive reference to the bit.
pub fn vm_matches_reference(bytes: &[u8]) {
    let Ok(program) = ValidProgram::decode(bytes, FUZZ_VARS) else {
        return;
    };
    if depth(program.code()) > REFERENCE_DEPTH_LIMIT {
        return;
    }
    compare_levels::<f64>(&program);
    compare_levels::<f32>(&program);
}

fn compare_levels<T: Real>(program: &ValidProgram) {
    let data = fuzz_dataset::<T>();
    let want: Vec<T> = (0..data.rows())
        .map(|r| {
            let row: Vec<T> = (0..FUZZ_VARS).map(|k| data.column(k)[r]).collect();
            evaluate_row(program.program(), &row, Kernels::Vm)
        })
        .collect();
    for level in SimdLevel::available() {
        let mut got = vec![T::ZERO; data.rows()];
        program
            .evaluate_blocks_at(
                level,
                &data,
                0..data.rows(),
                &mut Scratch::new(),
                |first, values| got[first..first + values.len()].copy_from_slice(values),
            )
            .expect("valid");
        for (r, (g, w)) in got.iter().zip(&want).enumerate() {
            assert_eq!(
                g.to_f64().to_bits(),
                w.to_f64().to_bits(),
                "{level:?} row {r}: {g:?} vs {w:?}"
            );
        }
    }
}
