//! Replays the calibration file fuzz corpora through the fuzz targets' checks on stable.

use std::path::Path;

use gpcal_calibrate::checks;

fn replay(target: &str, check: fn(&[u8])) {
    let corpus = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fuzz/corpus");
    gpcal_vm::checks::replay_corpus(&corpus.join(target), check);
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
