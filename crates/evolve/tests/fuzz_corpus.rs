//! Replays the operator fuzz corpus through the fuzz target's check on stable.

use std::fs;
use std::path::Path;

#[test]
fn operators_corpus() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fuzz/corpus/operators");
    let mut count = 0;
    for entry in fs::read_dir(&dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display())) {
        gpcal_evolve::checks::operators_keep_validity(&fs::read(entry.unwrap().path()).unwrap());
        count += 1;
    }
    assert!(count > 0, "no corpus files in {}", dir.display());
}
