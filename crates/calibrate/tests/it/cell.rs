//! The robot cell: a calibration measured through a tracker marker keeps the
//! user's tool, and tool targets put the tool (not the marker) there.

use glam::{DAffine3, DMat3, DVec3, EulerRot};
use gpcal_calibrate::commands::{TargetFrame, TargetPoint};
use gpcal_calibrate::gp_fit::GpSettings;
use gpcal_calibrate::methods::{Method, fit};
use gpcal_calibrate::model_file::CalibrationModel;
use gpcal_calibrate::parametric::ParametricOptions;
use gpcal_calibrate::simulate::{ErrorKinds, SimulationOptions, Simulator, sample_joints, stream};
use gpcal_kinematics::builtin;

/// Mean position error (mm) of the twin's `judged` point from `targets`
/// (device frame) at `model`'s commands for them as `point` targets, over
/// the targets that get one; and how many do.
fn mean_error_mm(
    model: &CalibrationModel,
    twin: &Simulator,
    targets: &[DAffine3],
    (point, judged): (TargetPoint, TargetPoint),
    seeds: &[Vec<f64>],
) -> (f64, usize) {
    let commander = model.commander("m.json").unwrap();
    let temperature = [20.0];
    let (mut total, mut reached_count) = (0.0, 0);
    for (target, seed) in targets.iter().zip(seeds) {
        let answer = commander
            .commands(
                std::slice::from_ref(target),
                TargetFrame::Measurement,
                point,
                &[&temperature[..]][..model.extra_inputs().len()],
                seed,
            )
            .unwrap();
        let Ok(q) = &answer[0] else { continue };
        let reached = match judged {
            TargetPoint::Tool => twin.reached_tool(q, 20.0).unwrap(),
            TargetPoint::Marker => twin.reached(q, 20.0).unwrap(),
        };
        total += (reached.translation - target.translation).length();
        reached_count += 1;
    }
    (total / reached_count.max(1) as f64 * 1e3, reached_count)
}

#[test]
fn tool_targets_land_the_tool_within_the_hybrids_accuracy() {
    let mut nominal = builtin("puma560").unwrap();
    // A 150 mm tool on a rotated mount; the tracker's marker 100+ mm from its tip.
    nominal.tool = DAffine3 {
        matrix3: DMat3::from_euler(EulerRot::XYZ, 0.5, -0.4, 0.9),
        translation: DVec3::new(0.02, 0.04, 0.15),
    };
    let marker = DAffine3::from_translation(DVec3::new(0.06, -0.03, 0.03));
    let tip_to_marker = (nominal.tool.translation - marker.translation).length();
    assert!(tip_to_marker > 0.1, "{tip_to_marker}");
    let options = SimulationOptions {
        errors: ErrorKinds::parse("geometric,gear,compliance").unwrap(),
        marker,
        seed: 7,
        ..Default::default()
    };
    // One marker cannot tell an error of the last link's own geometry (where
    // the flange is) from its own offset on the flange: such errors move the
    // tool unseen, whatever the method. This twin's flange is where its
    // description says; the rest of its errors are drawn.
    let mut truth = Simulator::new(&nominal, &options).truth().clone();
    truth.geometric.retain(|name, _| !name.starts_with("j6."));
    let twin = Simulator::from_truth(truth, "the twin").unwrap();
    let joints = sample_joints(&nominal, 200, &mut stream(7, 1)).unwrap();
    let set = twin.measure(&joints, &vec![20.0; joints.len()], 7).unwrap();
    let parametric = ParametricOptions {
        tool_guess: marker.translation,
        ..Default::default()
    };
    let gp = GpSettings::sized(300, 15);
    let fitted = fit(Method::Hybrid, &nominal, &set, &parametric, &gp).unwrap();
    let json = CalibrationModel::new(&fitted, &nominal, set.len(), None).to_json();
    let model = CalibrationModel::from_json(&json, "m.json").unwrap();

    // The calibrated robot keeps the description's tool and base.
    let robot = model.calibrated_robot("m.json").unwrap();
    assert!(robot.tool.abs_diff_eq(nominal.tool, 1e-12));
    assert!(robot.base.abs_diff_eq(nominal.base, 1e-12));

    // Held-out poses the real arm reaches: its tool's and its marker's.
    let held_out = sample_joints(&nominal, 60, &mut stream(7, 2)).unwrap();
    let at = |reach: &dyn Fn(&[f64]) -> DAffine3| -> Vec<DAffine3> {
        held_out.iter().map(|q| reach(q)).collect()
    };
    let tool_targets = at(&|q| twin.reached_tool(q, 20.0).unwrap());
    let marker_targets = at(&|q| twin.reached(q, 20.0).unwrap());
    let (tool, n_tool) = mean_error_mm(
        &model,
        &twin,
        &tool_targets,
        (TargetPoint::Tool, TargetPoint::Tool),
        &held_out,
    );
    let (hybrid, n_marker) = mean_error_mm(
        &model,
        &twin,
        &marker_targets,
        (TargetPoint::Marker, TargetPoint::Marker),
        &held_out,
    );
    assert_eq!((n_tool, n_marker), (60, 60));
    // The uncalibrated robot at the joints that reach the tool targets.
    let uncalibrated = held_out
        .iter()
        .zip(&tool_targets)
        .map(|(q, target)| {
            let tcp = twin.true_geometry().base * nominal.fk(q).unwrap();
            (tcp.translation - target.translation).length()
        })
        .sum::<f64>()
        / held_out.len() as f64
        * 1e3;
    assert!(
        tool <= 1.5 * hybrid + 0.005,
        "tool {tool} mm against the hybrid's {hybrid} mm at the marker"
    );
    assert!(
        tool < 0.05 * uncalibrated,
        "tool {tool} mm, uncalibrated {uncalibrated} mm"
    );

    // Tool targets read as marker targets (what a marker-only model did)
    // leave the tool about as far off as the two points are apart.
    let (misread, answered) = mean_error_mm(
        &model,
        &twin,
        &tool_targets,
        (TargetPoint::Marker, TargetPoint::Tool),
        &held_out,
    );
    assert!(answered > 30, "{answered}");
    assert!(misread > 0.5 * tip_to_marker * 1e3, "{misread} mm");
}
