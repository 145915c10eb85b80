//! Replays every committed fuzz corpus file through the fuzz targets' checks,
//! so CI exercises them on the stable toolchain.

use std::path::Path;

use gpcal_vm::checks;

fn replay(target: &str, check: fn(&[u8])) {
    let corpus = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fuzz/corpus");
    gpcal_vm::checks::replay_corpus(&corpus.join(target), check);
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
