//! Replays the table fuzz corpus through the fuzz target's check on stable.

use std::path::Path;

#[test]
fn csv_corpus() {
    let corpus = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fuzz/corpus/csv");
    gpcal_vm::checks::replay_corpus(&corpus, gpcal_table::checks::read_csv_bytes);
}
