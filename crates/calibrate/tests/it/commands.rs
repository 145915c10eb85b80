//! Joint commands from a saved model, as a library call.

use gpcal_calibrate::commands::{TargetFrame, TargetPoint};
use gpcal_calibrate::gp_fit::GpSettings;
use gpcal_calibrate::methods::{Method, fit};
use gpcal_calibrate::model_file::CalibrationModel;
use gpcal_calibrate::parametric::ParametricOptions;
use gpcal_calibrate::simulate::{SimulationOptions, Simulator, sample_joints, stream};
use gpcal_kinematics::builtin;

#[test]
fn commands_reach_the_calibrated_robots_own_poses() {
    let nominal = builtin("puma560").unwrap();
    let twin = Simulator::new(&nominal, &SimulationOptions::default());
    let joints = sample_joints(&nominal, 60, &mut stream(2, 100)).unwrap();
    let set = twin.measure(&joints, &vec![20.0; 60], 2).unwrap();
    let options = ParametricOptions::default();
    let fitted = fit(
        Method::Parametric,
        &nominal,
        &set,
        &options,
        &GpSettings::default(),
    )
    .unwrap();
    let saved = CalibrationModel::new(&fitted, &nominal, set.len(), None).to_json();
    let model = CalibrationModel::from_json(&saved, "m.json").unwrap();
    let commander = model.commander("m.json").unwrap();
    let robot = commander.robot().clone();
    assert!(commander.extra_inputs().is_empty());
    // Tool targets in the robot's frame are poses of the calibrated robot itself.
    let wanted: Vec<Vec<f64>> = set.measurements[..10].iter().map(|m| m.q.clone()).collect();
    let targets: Vec<_> = wanted.iter().map(|q| robot.fk(q).unwrap()).collect();
    for (k, q) in wanted.iter().enumerate() {
        let commands = commander
            .commands(
                &targets[k..k + 1],
                TargetFrame::Robot,
                TargetPoint::Tool,
                &[],
                q,
            )
            .unwrap();
        let command = commands[0].as_ref().unwrap();
        let reached = robot.fk(command).unwrap();
        let error = (reached.translation - targets[k].translation).length();
        assert!(error < 1e-6, "target {k}: {error} m off");
    }
    // Out of reach: a reason, not a command.
    let far = glam::DAffine3::from_translation(glam::DVec3::new(50.0, 0.0, 0.0));
    let answer = commander
        .commands(
            &[far],
            TargetFrame::Robot,
            TargetPoint::Tool,
            &[],
            &[0.0; 6],
        )
        .unwrap();
    assert!(answer[0].is_err());
    // The seed and extra inputs must fit the model.
    assert!(
        commander
            .commands(
                &[far],
                TargetFrame::Robot,
                TargetPoint::Tool,
                &[],
                &[0.0; 5]
            )
            .is_err()
    );
    let extra = [0.0];
    assert!(
        commander
            .commands(
                &[far],
                TargetFrame::Robot,
                TargetPoint::Tool,
                &[&extra[..]],
                &[0.0; 6]
            )
            .is_err()
    );
}
