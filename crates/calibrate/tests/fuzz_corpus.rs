//! Replays the calibration file fuzz corpora through the fuzz targets' checks on stable.

use std::fs;
use std::path::Path;

use gpcal_calibrate::checks;

fn replay(target: &str, check: fn(&[u8])) {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../fuzz/corpus")
        .join(target);
    let mut count = 0;
    for entry in fs::read_dir(&dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display())) {
        check(&fs::read(entry.unwrap().path()).unwrap());
        count += 1;
    }
    assert!(count > 0, "no corpus files in {}", dir.display());
}

#[test]
fn measurement_csv_corpus() {
    replay("measurement_csv", checks::measurement_csv);
}

#[test]
fn ipa_corpus() {
    replay("ipa", checks::ipa);
}

#[test]
fn truth_corpus() {
    replay("truth", checks::truth);
}

#[test]
fn calibration_model_corpus() {
    replay("calibration_model", checks::calibration_model);
}
