//! The properties the calibration file fuzz targets check, as plain
//! functions: `fuzz/` calls them on arbitrary bytes and `tests/fuzz_corpus.rs`
//! replays the committed corpora through them. Each panics when its property fails.

use std::path::Path;

use crate::ipa::parse_ipa;
use crate::measurement::MeasurementSet;
use crate::measurement_csv::{parse_measurements, write_measurements};
use crate::model_file::CalibrationModel;
use crate::simulate::Simulator;
use crate::truth::Truth;
use crate::units::Units;

/// Every number of a measurement set is finite.
fn finite(set: &MeasurementSet) {
    for m in &set.measurements {
        assert!(m.q.iter().all(|v| v.is_finite()) && m.position.is_finite());
        assert!(m.orientation.is_none_or(|r| r.is_finite()));
        assert!(
            m.position_std
                .is_none_or(|s| s.is_finite() && s.min_element() > 0.0)
        );
        assert!(m.extra.iter().all(|v| v.is_finite()));
    }
}

/// `a` and `b` hold the same measurements (orientations to rounding).
fn same_set(a: &MeasurementSet, b: &MeasurementSet) {
    assert_eq!(a.extra_names, b.extra_names);
    assert_eq!(a.markers, b.markers);
    assert_eq!(a.len(), b.len());
    for (x, y) in a.measurements.iter().zip(&b.measurements) {
        assert_eq!(x.marker, y.marker);
        assert_eq!(x.q, y.q);
        assert_eq!(x.position, y.position);
        assert_eq!(x.position_std, y.position_std);
        assert_eq!(x.extra, y.extra);
        match (x.orientation, y.orientation) {
            (Some(r), Some(s)) => assert!(r.abs_diff_eq(s, 1e-12)),
            (None, None) => {}
            _ => panic!("orientation lost or gained"),
        }
    }
}

/// Arbitrary bytes as a measurement CSV: never panics; a set that reads is
/// finite and reads back from what gpcal writes of it, in SI, unchanged.
pub fn measurement_csv(bytes: &[u8]) {
    let text = String::from_utf8_lossy(bytes);
    let Ok(set) = parse_measurements(&text, Path::new("fuzz.csv"), None) else {
        return;
    };
    finite(&set);
    let written = write_measurements(&set, &[], Units::default());
    let back = parse_measurements(&written, Path::new("back.csv"), None)
        .unwrap_or_else(|e| panic!("written measurements do not read back: {e}\n{written}"));
    same_set(&set, &back);
}

/// Arbitrary bytes as an IPA series: never panics; what imports is finite and
/// reads back from gpcal's CSV of it.
pub fn ipa(bytes: &[u8]) {
    let text = String::from_utf8_lossy(bytes);
    let Ok(import) = parse_ipa(&text, Path::new("fuzz.csv")) else {
        return;
    };
    finite(&import.set);
    let written = write_measurements(&import.set, &[], Units::default());
    let back = parse_measurements(&written, Path::new("back.csv"), None)
        .unwrap_or_else(|e| panic!("imported measurements do not read back: {e}\n{written}"));
    same_set(&import.set, &back);
}

/// Arbitrary bytes as a truth file: never panics; a truth that reads writes
/// back to itself, and a twin built from it measures finite positions.
pub fn truth(bytes: &[u8]) {
    let text = String::from_utf8_lossy(bytes);
    let Ok(truth) = Truth::from_toml(&text, "fuzz.toml") else {
        return;
    };
    let written = truth.to_toml();
    let back = Truth::from_toml(&written, "back.toml")
        .unwrap_or_else(|e| panic!("written truth does not read back: {e}\n{written}"));
    assert_eq!(back, truth);
    let Ok(twin) = Simulator::from_truth(truth, "fuzz.toml") else {
        return;
    };
    let q = vec![0.0; twin.nominal().dof()];
    if let Ok(set) = twin.measure(&[q], &[20.0], 1) {
        finite(&set);
    }
}

/// Arbitrary bytes as a calibration model: never panics; a model that reads
/// writes back to itself and its pose model builds.
pub fn calibration_model(bytes: &[u8]) {
    let text = String::from_utf8_lossy(bytes);
    let Ok(model) = CalibrationModel::from_json(&text, "fuzz.json") else {
        return;
    };
    let written = model.to_json();
    let back = CalibrationModel::from_json(&written, "back.json")
        .unwrap_or_else(|e| panic!("written model does not read back: {e}\n{written}"));
    assert_eq!(back, model);
    model.pose_model("fuzz.json").expect("checked when read");
}
