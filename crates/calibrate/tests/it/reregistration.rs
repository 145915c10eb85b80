//! A calibration taken to another setup: registered anew on poses measured
//! there, it predicts them as well as it predicted the setup it was fitted in.

use glam::{DAffine3, DQuat, DVec3};
use gpcal_calibrate::MeasurementSet;
use gpcal_calibrate::gp_fit::GpSettings;
use gpcal_calibrate::methods::{Method, fit};
use gpcal_calibrate::model_file::CalibrationModel;
use gpcal_calibrate::parametric::ParametricOptions;
use gpcal_calibrate::reregistration::reregistered;
use gpcal_calibrate::simulate::{ErrorKinds, SimulationOptions, Simulator, sample_joints, stream};
use gpcal_kinematics::builtin;

/// The twin with `errors`, its poses measured with `marker`, seen from a
/// device placed at `device` relative to the twin's own frame.
fn measured(errors: &str, marker: DVec3, device: DAffine3, joints: &[Vec<f64>]) -> MeasurementSet {
    let nominal = builtin("puma560").unwrap();
    let options = SimulationOptions {
        errors: ErrorKinds::parse(errors).unwrap(),
        marker: DAffine3::from_translation(marker),
        seed: 41,
        ..SimulationOptions::default()
    };
    let twin = Simulator::new(&nominal, &options);
    let mut set = twin.measure(joints, &vec![20.0; joints.len()], 41).unwrap();
    for m in &mut set.measurements {
        m.position = device.transform_point3(m.position);
    }
    set
}

fn forward_rms_mm(model: &CalibrationModel, set: &MeasurementSet) -> f64 {
    model
        .evaluate("model", set, "poses", None)
        .unwrap()
        .accuracy
        .forward
        .rms
}

/// The robot's errors stay with the model; the new device frame and the
/// marker (remounted: found again) are fitted, and the validation error in
/// the new setup matches the old. The marker goes back to where it was: a
/// point marker identifies the flange's pose only as far as its own lever arm
/// shows it (on a geometric twin, a flange tilted by 3 mrad and shifted by
/// 0.3 mm puts a marker 100 mm out in the same place), so a marker mounted
/// elsewhere sees errors the calibration could not, and needs a calibration.
#[test]
fn a_model_registered_in_a_new_setup_predicts_it_as_well_as_the_old() {
    let nominal = builtin("puma560").unwrap();
    let joints = sample_joints(&nominal, 800, &mut stream(41, 100)).unwrap();
    let old_marker = DVec3::new(0.0, 0.0, 0.1);
    let new_marker = old_marker + DVec3::new(2e-4, -1e-4, 3e-4);
    let moved = DAffine3::from_rotation_translation(
        DQuat::from_rotation_z(1.2) * DQuat::from_rotation_x(0.05),
        DVec3::new(0.8, -2.5, 0.3),
    );
    for (method, errors) in [
        (Method::Parametric, "geometric"),
        (Method::Hybrid, "geometric,compliance,gear"),
    ] {
        let old = measured(errors, old_marker, DAffine3::IDENTITY, &joints[..500]);
        let new = measured(errors, new_marker, moved, &joints[500..]);
        let (fit_set, old_validation) = (
            old.select(&(0..250).collect::<Vec<_>>()),
            old.select(&(250..500).collect::<Vec<_>>()),
        );
        let (registering, new_validation) = (
            new.select(&(0..100).collect::<Vec<_>>()),
            new.select(&(100..300).collect::<Vec<_>>()),
        );
        let fitted = fit(
            method,
            &nominal,
            &fit_set,
            &ParametricOptions::default(),
            &GpSettings::sized(300, 20),
        )
        .unwrap();
        let model = CalibrationModel::new(&fitted, &nominal, fit_set.len(), None);
        let there = reregistered(&model, &registering, "model").unwrap();
        let (before, after) = (
            forward_rms_mm(&model, &old_validation),
            forward_rms_mm(&there, &new_validation),
        );
        assert!(
            after <= 1.25 * before + 0.005,
            "{}: {before} mm where fitted, {after} mm in the new setup",
            method.name()
        );
        let cell = (there.cell("model").unwrap(), model.cell("model").unwrap());
        let expected = moved * cell.1.measurement_from_robot;
        let found = cell.0.measurement_from_robot;
        assert!(
            (found.translation - expected.translation).length() < 2e-4,
            "{found:?} vs {expected:?}"
        );
        assert!((cell.0.marker.translation - new_marker).length() < 2e-4);
        // Everything about the robot is the model's.
        assert_eq!(there.robot, model.robot);
        assert_eq!(there.correction, model.correction);
    }
}
