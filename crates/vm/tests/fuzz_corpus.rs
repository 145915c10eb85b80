//! Replays every committed fuzz corpus file through the fuzz targets' checks,
//! so CI exercises them on the stable toolchain.

use std::fs;
use std::path::Path;

use gpcal_vm::checks;

fn replay(target: &str, check: fn(&[u8])) {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../fuzz/corpus")
        .join(target);
    let mut count = 0;
    for entry in fs::read_dir(&dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display())) {
        let path = entry.unwrap().path();
        check(&fs::read(&path).unwrap());
        count += 1;
    }
    assert!(count > 0, "no corpus files in {}", dir.display());
}

#[test]
fn decode_evaluate_corpus() {
    replay("decode_evaluate", checks::decode_and_evaluate);
}

#[test]
fn parse_corpus() {
    replay("parse", checks::parse_text);
}

#[test]
fn print_parse_corpus() {
    replay("print_parse", checks::print_parse_round_trip);
}

#[test]
fn vm_reference_corpus() {
    replay("vm_reference", checks::vm_matches_reference);
}
