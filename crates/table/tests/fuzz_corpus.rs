//! Replays the table fuzz corpus through the fuzz target's check on stable.

use std::fs;
use std::path::Path;

#[test]
fn csv_corpus() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fuzz/corpus/csv");
    let mut count = 0;
    for entry in fs::read_dir(&dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display())) {
        gpcal_table::checks::read_csv_bytes(&fs::read(entry.unwrap().path()).unwrap());
        count += 1;
    }
    assert!(count > 0, "no corpus files in {}", dir.display());
}
