//! Every calibration file gpcal writes reads back to the same values:
//! measurement sets in any units (extra columns with any names), truth files
//! of any simulated twin.

use std::path::Path;

use glam::DVec3;
use gpcal_calibrate::measurement_csv::{parse_measurements, write_measurements};
use gpcal_calibrate::simulate::{ErrorKinds, SimulationOptions, Simulator};
use gpcal_calibrate::truth::Truth;
use gpcal_calibrate::units::Units;
use gpcal_calibrate::{Measurement, MeasurementSet};
use gpcal_kinematics::{JointKind, rotation_from_rpy};
use proptest::prelude::*;

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * a.abs().max(1.0)
}

fn set(
    dof: usize,
    rows: &[Vec<f64>],
    orientation: bool,
    std: bool,
    extra_names: Vec<String>,
) -> MeasurementSet {
    MeasurementSet {
        measurements: rows
            .iter()
            .map(|v| Measurement {
                q: v[..dof].to_vec(),
                position: DVec3::new(v[7], v[8], v[9]),
                orientation: orientation.then(|| rotation_from_rpy([v[10], v[11], v[12]])),
                position_std: std.then(|| DVec3::new(v[13].abs() * 0.1 + 1e-6, 1e-5, 2e-5)),
                extra: (0..extra_names.len()).map(|k| v[14 + k]).collect(),
                marker: 0,
                marker_offset: glam::DAffine3::IDENTITY,
            })
            .collect(),
        extra_names,
        unreadable: Vec::new(),
        markers: Vec::new(),
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    #[test]
    fn measurement_files_read_back_in_any_units(
        dof in 1usize..7,
        rows in proptest::collection::vec(proptest::collection::vec(-3.0..3.0f64, 17), 1..8),
        orientation in any::<bool>(),
        std in any::<bool>(),
        prismatic in any::<bool>(),
        degrees in any::<bool>(),
        mm in any::<bool>(),
        extras in proptest::collection::vec("[a-z ,\"]{1,6}", 0..3),
    ) {
        // Extra columns may be called anything but a quantity gpcal reads.
        let mut names: Vec<String> = Vec::new();
        for (i, e) in extras.iter().enumerate() {
            let name = format!("extra {e} {i}");
            names.push(name);
        }
        let original = set(dof, &rows, orientation, std, names);
        let mut kinds = vec![JointKind::Revolute; dof];
        if prismatic {
            kinds[dof - 1] = JointKind::Prismatic;
        }
        let text = write_measurements(&original, &kinds, Units { degrees, mm });
        let back = parse_measurements(&text, Path::new("m.csv"), None)
            .map_err(|e| TestCaseError::fail(format!("{e}\n{text}")))?;
        prop_assert_eq!(&back.extra_names, &original.extra_names);
        prop_assert_eq!(back.len(), original.len());
        for (a, b) in original.measurements.iter().zip(&back.measurements) {
            prop_assert!(a.q.iter().zip(&b.q).all(|(x, y)| close(*x, *y)), "{}", text);
            prop_assert!((0..3).all(|k| close(a.position[k], b.position[k])), "{}", text);
            prop_assert_eq!(a.orientation.is_some(), b.orientation.is_some());
            if let (Some(r), Some(s)) = (a.orientation, b.orientation) {
                prop_assert!(r.abs_diff_eq(s, 1e-12), "{}", text);
            }
            if let (Some(r), Some(s)) = (a.position_std, b.position_std) {
                prop_assert!((0..3).all(|k| close(r[k], s[k])), "{}", text);
            }
            prop_assert_eq!(&a.extra, &b.extra);
        }
    }
}

#[test]
fn truth_files_of_any_twin_read_back_unchanged() {
    for (robot, errors, seed) in [
        ("puma560", "all", 1),
        ("ur10", "geometric,gear", 2),
        ("kr5", "compliance,thermal", 3),
        ("irb120", "none", 4),
    ] {
        let nominal = gpcal_kinematics::builtin(robot).unwrap();
        let options = SimulationOptions {
            errors: ErrorKinds::parse(errors).unwrap(),
            seed,
            payload_kg: 2.5,
            orientation: seed % 2 == 0,
            ..SimulationOptions::default()
        };
        let truth = Simulator::new(&nominal, &options).truth().clone();
        let text = truth.to_toml();
        let back = Truth::from_toml(&text, "t.toml").unwrap();
        assert_eq!(back, truth, "{robot}");
        assert_eq!(back.to_toml(), text);
    }
}
