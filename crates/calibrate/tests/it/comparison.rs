//! The comparison protocol as a library call: poses split as asked, every
//! method scored, the best chosen on validation, the report typed.

use gpcal_calibrate::CalibrateError;
use gpcal_calibrate::comparison::{CompareOptions, ComparisonReport, Poses, Validation, compare};
use gpcal_calibrate::gp_fit::GpSettings;
use gpcal_calibrate::methods::Method;
use gpcal_calibrate::simulate::{SimulationOptions, Simulator, sample_joints, stream};
use gpcal_kinematics::builtin;

fn measured(poses: usize) -> (Simulator, gpcal_calibrate::MeasurementSet) {
    let nominal = builtin("puma560").unwrap();
    let options = SimulationOptions {
        seed: 5,
        ..SimulationOptions::default()
    };
    let twin = Simulator::new(&nominal, &options);
    let joints = sample_joints(&nominal, poses, &mut stream(5, 100)).unwrap();
    let set = twin.measure(&joints, &vec![20.0; poses], 5).unwrap();
    (twin, set)
}

#[test]
fn the_geometric_fit_wins_on_a_twin_with_geometric_errors() {
    let (twin, set) = measured(120);
    let nominal = builtin("puma560").unwrap();
    let holdout = Validation::Holdout {
        fraction: 0.25,
        seed: 3,
    };
    let poses = Poses::new(set, "twin", holdout).unwrap();
    assert_eq!((poses.fit.len(), poses.validation.len()), (90, 30));
    assert_eq!(poses.split, "holdout 0.25 of twin, split seed 3");
    let options = CompareOptions {
        gp: GpSettings::sized(20, 1),
        ..CompareOptions::default()
    };
    let methods = [Method::Nominal, Method::Parametric];
    let comparison = compare(&methods, &nominal, &poses, &options, Some(&twin)).unwrap();
    let rms: Vec<f64> = comparison
        .methods
        .iter()
        .map(|s| s.validation.forward.rms)
        .collect();
    assert!(rms[1] < rms[0] / 5.0, "{rms:?}");
    assert_eq!(comparison.best().fitted.method, Method::Parametric);
    assert_eq!(
        comparison.compensation_basis,
        "exact (simulated robot run at the commanded joints)"
    );

    let report = ComparisonReport::new(&comparison, "puma560", "twin", &poses);
    let json: serde_json::Value = serde_json::from_str(&report.to_json()).unwrap();
    assert_eq!(json["fit_poses"], 90);
    assert_eq!(json["methods"][1]["method"], "parametric");
    assert_eq!(json["methods"][1]["val_rms_mm"], rms[1]);
    // The keys are written sorted, as the untyped report wrote them.
    let keys: Vec<&String> = json["methods"][0].as_object().unwrap().keys().collect();
    let text = report.to_json();
    let positions: Vec<usize> = keys
        .iter()
        .map(|k| text.find(&format!("\"{k}\"")).unwrap())
        .collect();
    assert!(positions.windows(2).all(|w| w[0] < w[1]), "{keys:?}");
}

#[test]
fn splits_that_leave_nothing_to_validate_name_the_setting() {
    let (_, set) = measured(40);
    let error = |fraction| match Poses::new(
        set.clone(),
        "m.csv",
        Validation::Holdout { fraction, seed: 1 },
    ) {
        Err(CalibrateError::Setting(e)) => (e.field, e.message),
        other => panic!("{:?}", other.map(|p| p.split)),
    };
    assert_eq!(error(0.001).0, "holdout");
    assert!(error(0.001).1.contains("0.001 of 40 poses holds out none"));
    assert!(error(1.0).1.contains("must be in [0, 1)"));
}
