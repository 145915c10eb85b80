//! Several markers in one measurement file: each pose names its marker, the
//! calibration places every marker on the flange, and the models, their
//! files and their scores follow each pose's marker.

use glam::{DAffine3, DVec3};
use gpcal_calibrate::comparison::{CompareOptions, Poses, Validation, compare};
use gpcal_calibrate::evaluate::{Reality, RobotModel, accuracy};
use gpcal_calibrate::gp_fit::GpSettings;
use gpcal_calibrate::measurement_csv::{parse_measurements, write_measurements};
use gpcal_calibrate::methods::{Method, fit};
use gpcal_calibrate::model_file::CalibrationModel;
use gpcal_calibrate::parametric::{ParametricOptions, calibrate};
use gpcal_calibrate::simulate::{SimulationOptions, Simulator, sample_joints, stream};
use gpcal_calibrate::units::Units;
use gpcal_calibrate::{CalibrateError, MeasurementSet};
use gpcal_kinematics::builtin;

const MARKERS: [(&str, [f64; 3]); 3] = [
    ("A", [0.0, 0.0, 0.1]),
    ("B", [0.08, 0.0, 0.06]),
    ("C", [0.0, 0.07, 0.04]),
];

/// A Puma 560 twin measured with three markers: fitting and validation sets.
fn twin() -> (Simulator, MeasurementSet, MeasurementSet) {
    let nominal = builtin("puma560").unwrap();
    let options = SimulationOptions {
        seed: 7,
        markers: MARKERS
            .iter()
            .map(|(n, p)| {
                (
                    n.to_string(),
                    DAffine3::from_translation(DVec3::from_array(*p)),
                )
            })
            .collect(),
        ..SimulationOptions::default()
    };
    let twin = Simulator::new(&nominal, &options);
    let joints = sample_joints(&nominal, 140, &mut stream(7, 100)).unwrap();
    let set = twin.measure(&joints, &vec![20.0; joints.len()], 7).unwrap();
    assert_eq!(set.len(), 3 * 140);
    assert_eq!(set.markers, ["A", "B", "C"]);
    let fit = set.select(&(0..3 * 80).collect::<Vec<_>>());
    let validation = set.select(&(3 * 80..3 * 140).collect::<Vec<_>>());
    (twin, fit, validation)
}

fn rms_mm(robot: &gpcal_kinematics::Robot, set: &MeasurementSet, twin: &Simulator) -> f64 {
    accuracy(&RobotModel { robot }, set, &Reality::Simulated(twin))
        .forward
        .rms
}

#[test]
fn every_marker_is_placed_and_every_pose_scored_at_its_own() {
    let (twin, fit, validation) = twin();
    let nominal = builtin("puma560").unwrap();
    let c = calibrate(&nominal, &fit, &ParametricOptions::default()).unwrap();
    assert_eq!(c.markers.len(), 3);
    assert_eq!(c.marker_names, ["A", "B", "C"]);
    // The marker plate is rigid: the placed markers are as far apart as the true ones.
    let truth = twin.truth();
    let q = &fit.measurements[0].q;
    let true_positions: Vec<DVec3> = (0..3)
        .map(|k| twin.reached_marker(q, 20.0, k).unwrap().translation)
        .collect();
    for (i, j) in [(0, 1), (0, 2), (1, 2)] {
        let found = (c.markers[i].translation - c.markers[j].translation).length();
        let real = (true_positions[i] - true_positions[j]).length();
        assert!(
            (found - real).abs() < 2e-5,
            "markers {i}-{j}: {found} vs {real}"
        );
    }
    assert_eq!(truth.markers.len(), 3);
    // Scored at each pose's own marker, the calibrated robot is at the noise level.
    let placed = validation.with_marker_offsets(&c.marker_offsets());
    let after = rms_mm(&c.robot, &placed, &twin);
    assert!(after < 0.03, "validation RMS {after} mm");
    // Scored as if every pose were of the first marker, it is not: the offsets matter.
    let ignored = rms_mm(&c.robot, &validation, &twin);
    assert!(ignored > 10.0 * after, "{ignored} vs {after}");

    // The same poses of marker A alone calibrate no better than all three together.
    let only_a: Vec<usize> = (0..fit.len())
        .filter(|&i| fit.measurements[i].marker == 0)
        .collect();
    let mut a = fit.select(&only_a);
    a.markers.clear();
    let alone = calibrate(&nominal, &a, &ParametricOptions::default()).unwrap();
    let a_rows: Vec<usize> = (0..validation.len())
        .filter(|&i| validation.measurements[i].marker == 0)
        .collect();
    let mut a_validation = validation.select(&a_rows);
    a_validation.markers.clear();
    let with_all = rms_mm(&c.robot, &placed.select(&a_rows), &twin);
    let with_a = rms_mm(&alone.robot, &a_validation, &twin);
    assert!(
        with_all <= 1.2 * with_a,
        "three markers {with_all} mm, marker A alone {with_a} mm"
    );
}

#[test]
fn the_marker_column_round_trips_and_models_keep_their_markers() {
    let (twin, fit, validation) = twin();
    let nominal = builtin("puma560").unwrap();
    // The file names each pose's marker, and reads back the same.
    let text = write_measurements(&fit, &nominal.joint_kinds(), Units::default());
    assert!(text.lines().next().unwrap().ends_with(",marker"));
    let back = parse_measurements(&text, "m.csv".as_ref(), Some(&nominal)).unwrap();
    assert_eq!(back.markers, fit.markers);
    assert!(
        back.measurements
            .iter()
            .zip(&fit.measurements)
            .all(|(a, b)| a.marker == b.marker)
    );

    let fitted = fit_parametric(&nominal, &fit);
    let model = CalibrationModel::new(&fitted, &nominal, fit.len(), None);
    let loaded = CalibrationModel::from_json(&model.to_json(), "m.json").unwrap();
    assert_eq!(loaded.registration.markers.len(), 3);
    let scored = loaded
        .evaluate("m.json", &validation, "v.csv", Some(&twin))
        .unwrap();
    assert!(
        scored.accuracy.forward.rms < 0.03,
        "{:?}",
        scored.accuracy.forward
    );
    assert!(
        scored.accuracy.compensation.rms < 0.05,
        "{:?}",
        scored.accuracy.compensation
    );

    // Data that does not name the model's markers is refused, naming why.
    let mut unnamed = validation.clone();
    unnamed.markers.clear();
    let e = loaded
        .evaluate("m.json", &unnamed, "v.csv", None)
        .unwrap_err()
        .to_string();
    assert!(e.contains("needs a `marker` column"), "{e}");
    let mut renamed = validation.clone();
    renamed.markers[1] = "Z".into();
    let e = loaded
        .evaluate("m.json", &renamed, "v.csv", None)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("marker `Z` is not one the model was calibrated with (A, B, C)"),
        "{e}"
    );
}

fn fit_parametric(
    nominal: &gpcal_kinematics::Robot,
    set: &MeasurementSet,
) -> gpcal_calibrate::methods::Fitted {
    fit(
        Method::Parametric,
        nominal,
        set,
        &ParametricOptions::default(),
        &GpSettings::sized(20, 1),
    )
    .unwrap()
}

#[test]
fn evolved_layers_follow_each_poses_marker() {
    let (twin, fit, validation) = twin();
    let nominal = builtin("puma560").unwrap();
    let poses = Poses::new(
        fit,
        "twin",
        Validation::Poses {
            set: validation,
            label: "v".into(),
        },
    )
    .unwrap();
    let options = CompareOptions {
        gp: GpSettings::sized(60, 3),
        ..CompareOptions::default()
    };
    let methods = [Method::Parametric, Method::Hybrid, Method::HybridForward];
    let comparison = compare(&methods, &nominal, &poses, &options, Some(&twin)).unwrap();
    let parametric = comparison.methods[0].validation.forward.rms;
    for s in &comparison.methods[1..] {
        let rms = s.validation.forward.rms;
        assert!(
            rms < 2.0 * parametric,
            "{}: {rms} against parametric {parametric}",
            s.fitted.method.name()
        );
        let comp = s.validation.compensation.rms;
        assert!(
            comp < 0.1,
            "{}: compensation {comp}",
            s.fitted.method.name()
        );
    }
}

#[test]
fn a_marker_too_few_poses_place_is_refused_by_name() {
    let (_, fit, _) = twin();
    let nominal = builtin("puma560").unwrap();
    // Marker C kept in two poses only.
    let mut seen_c = 0;
    let keep: Vec<usize> = (0..fit.len())
        .filter(|&i| {
            if fit.measurements[i].marker != 2 {
                return true;
            }
            seen_c += 1;
            seen_c <= 2
        })
        .collect();
    let e = calibrate(&nominal, &fit.select(&keep), &ParametricOptions::default()).unwrap_err();
    assert!(matches!(e, CalibrateError::Measurements(_)));
    assert!(
        e.to_string()
            .contains("marker `C` is measured in 2 pose(s)"),
        "{e}"
    );
}

#[test]
fn six_d_probes_are_placed_with_their_rotation() {
    // Two probe frames on the flange, one turned; the device measures orientation too.
    let nominal = builtin("puma560").unwrap();
    let turned = DAffine3 {
        matrix3: glam::DMat3::from_rotation_x(0.5) * glam::DMat3::from_rotation_z(-0.3),
        translation: DVec3::new(0.06, -0.02, 0.05),
    };
    let options = SimulationOptions {
        seed: 8,
        orientation: true,
        markers: vec![
            (
                "P".into(),
                DAffine3::from_translation(DVec3::new(0.0, 0.0, 0.1)),
            ),
            ("Q".into(), turned),
        ],
        ..SimulationOptions::default()
    };
    let twin = Simulator::new(&nominal, &options);
    let joints = sample_joints(&nominal, 90, &mut stream(8, 100)).unwrap();
    let set = twin.measure(&joints, &vec![20.0; joints.len()], 8).unwrap();
    assert!(set.has_orientation());
    let fit = set.select(&(0..120).collect::<Vec<_>>());
    let validation = set.select(&(120..180).collect::<Vec<_>>());
    let c = calibrate(&nominal, &fit, &ParametricOptions::default()).unwrap();
    let names: Vec<String> = c
        .estimates
        .iter()
        .map(|e| e.parameter.to_string())
        .collect();
    assert!(
        names.contains(&"tool2.rx".to_string()),
        "each probe's rotation is a parameter"
    );
    // The probes' relative frame as placed is the true one.
    let q = &fit.measurements[0].q;
    let (p, q_frame) = (
        twin.reached_marker(q, 20.0, 0).unwrap(),
        twin.reached_marker(q, 20.0, 1).unwrap(),
    );
    let true_relative = p.inverse() * q_frame;
    let placed = c.marker_offsets()[1];
    assert!(
        placed.matrix3.abs_diff_eq(true_relative.matrix3, 1e-4),
        "{placed:?} vs {true_relative:?}"
    );
    assert!((placed.translation - true_relative.translation).length() < 5e-5);
    let scored = accuracy(
        &RobotModel { robot: &c.robot },
        &validation.with_marker_offsets(&c.marker_offsets()),
        &Reality::Simulated(&twin),
    );
    assert!(scored.forward.rms < 0.03, "{:?}", scored.forward);
    let degrees = scored.orientation_deg.unwrap();
    assert!(degrees.rms < 0.005, "orientation RMS {} deg", degrees.rms);
}
