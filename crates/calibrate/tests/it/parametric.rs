//! Parametric calibration against simulated twins whose errors are known.

use gpcal_calibrate::evaluate::{Reality, RobotModel, accuracy};
use gpcal_calibrate::parametric::{ParametricOptions, calibrate};
use gpcal_calibrate::simulate::{SimulationOptions, Simulator, sample_joints, stream};
use gpcal_kinematics::builtin;

fn twin_sets(
    robot: &str,
    seed: u64,
) -> (
    Simulator,
    gpcal_calibrate::MeasurementSet,
    gpcal_calibrate::MeasurementSet,
) {
    let nominal = builtin(robot).unwrap();
    let options = SimulationOptions {
        seed,
        ..SimulationOptions::default()
    };
    let twin = Simulator::new(&nominal, &options);
    let joints = sample_joints(&nominal, 1100, &mut stream(seed, 100)).unwrap();
    let set = twin
        .measure(&joints, &vec![20.0; joints.len()], seed)
        .unwrap();
    let fit = set.select(&(0..100).collect::<Vec<_>>());
    let validation = set.select(&(100..1100).collect::<Vec<_>>());
    (twin, fit, validation)
}

#[test]
fn geometric_errors_are_removed_to_the_noise_level() {
    for robot in ["puma560", "irb120"] {
        let (twin, fit, validation) = twin_sets(robot, 3);
        let nominal = builtin(robot).unwrap();
        let registered = calibrate(
            &nominal,
            &fit,
            &ParametricOptions {
                geometry: false,
                ..Default::default()
            },
        )
        .unwrap();
        let calibrated = calibrate(&nominal, &fit, &ParametricOptions::default()).unwrap();
        let before = accuracy(
            &RobotModel {
                robot: &registered.robot,
            },
            &validation,
            &Reality::Simulated(&twin),
        );
        let after = accuracy(
            &RobotModel {
                robot: &calibrated.robot,
            },
            &validation,
            &Reality::Simulated(&twin),
        );
        // The nominal model is off by about half a millimetre; calibration leaves
        // the tracker noise (0.01 mm per axis, 0.017 mm in 3D).
        assert!(before.forward.rms > 0.3, "{robot}: {:?}", before.forward);
        assert!(
            after.compensation.rms <= 0.03,
            "{robot}: {:?}",
            after.compensation
        );
        assert!(after.forward.rms <= 0.03, "{robot}: {:?}", after.forward);
    }
}

/// The fit's parameters against the truth. Deviations of dependent parameters
/// are absorbed by others, so the truth to compare with is the same model
/// fitted to noise-free measurements of the twin (which it must reproduce
/// exactly, proving the model can represent the twin); the noisy fit must land
/// within 3 sigma of it, and independent parameters must equal the truth file's.
#[test]
fn recovered_parameters_lie_within_three_sigma_of_the_truth() {
    for robot in ["puma560", "irb120"] {
        let nominal = builtin(robot).unwrap();
        let (twin, fit, _) = twin_sets(robot, 5);
        let mut exact_twin_options = SimulationOptions {
            seed: 5,
            ..SimulationOptions::default()
        };
        exact_twin_options.noise.position_m = 0.0;
        let exact = Simulator::new(&nominal, &exact_twin_options);
        assert_eq!(exact.truth().geometric, twin.truth().geometric);
        let joints = sample_joints(&nominal, 400, &mut stream(9, 9)).unwrap();
        let clean = exact
            .measure(&joints, &vec![20.0; joints.len()], 9)
            .unwrap();
        let noisy = calibrate(&nominal, &fit, &ParametricOptions::default()).unwrap();
        // Same starting registration, so base and tool deviations share coordinates;
        // no prior, so the reference is the exact equivalent of the truth.
        let same_start = ParametricOptions {
            registration: Some(noisy.registration.clone()),
            prior_length_m: f64::INFINITY,
            prior_angle_rad: f64::INFINITY,
            ..Default::default()
        };
        let reference = calibrate(&nominal, &clean, &same_start).unwrap();
        assert!(
            reference.rms_position_m < 1e-9,
            "{robot}: {}",
            reference.rms_position_m
        );

        assert_eq!(noisy.fixed_names(), reference.fixed_names());
        let mut independent = 0;
        for (estimate, truth) in noisy.estimates.iter().zip(&reference.estimates) {
            if estimate.fixed {
                continue;
            }
            let gap = (estimate.delta - truth.delta).abs();
            assert!(
                gap <= 3.0 * estimate.sigma,
                "{robot} {}: {} vs {} (sigma {})",
                estimate.parameter,
                estimate.delta,
                truth.delta,
                estimate.sigma
            );
            if let Some(&file) = twin.truth().geometric.get(&estimate.parameter.to_string())
                && (file - truth.delta).abs() < 1e-9
            {
                independent += 1;
            }
        }
        // Most joint parameters are independent: the fit recovers the very numbers the truth file hides.
        assert!(
            independent >= 12,
            "{robot}: only {independent} independent parameters"
        );
    }
}

/// With a 6D probe the tool's rotation becomes identifiable and the model
/// predicts orientation too.
#[test]
fn measured_orientation_is_used_and_predicted() {
    let nominal = builtin("kr6r700").unwrap();
    let options = SimulationOptions {
        orientation: true,
        seed: 11,
        ..SimulationOptions::default()
    };
    let twin = Simulator::new(&nominal, &options);
    let joints = sample_joints(&nominal, 600, &mut stream(11, 1)).unwrap();
    let set = twin
        .measure(&joints, &vec![20.0; joints.len()], 11)
        .unwrap();
    assert!(set.has_orientation());
    let fit = set.select(&(0..100).collect::<Vec<_>>());
    let validation = set.select(&(100..600).collect::<Vec<_>>());
    let calibrated = calibrate(&nominal, &fit, &ParametricOptions::default()).unwrap();
    let tool_rotation = calibrated
        .estimates
        .iter()
        .filter(|e| e.parameter.to_string().starts_with("tool.r"))
        .count();
    assert_eq!(tool_rotation, 3);
    let scores = accuracy(
        &RobotModel {
            robot: &calibrated.robot,
        },
        &validation,
        &Reality::Simulated(&twin),
    );
    assert!(scores.forward.rms <= 0.03, "{:?}", scores.forward);
    // Orientation noise is 0.001 degrees per axis.
    let orientation = scores.orientation_deg.unwrap();
    assert!(orientation.rms < 0.005, "{orientation:?}");
}

/// Device uncertainties that vary a hundredfold between poses, under a
/// misfit no geometry explains (compliance and gear errors): the fit weighs
/// each pose by both, so the best-measured few do not decide it. Scored by
/// the mean forward error on other poses of the same twin, it is as good as
/// the fit that ignores the uncertainties.
#[test]
fn per_pose_uncertainties_do_not_let_a_few_poses_decide_the_fit() {
    use glam::DVec3;
    let nominal = builtin("puma560").unwrap();
    let mut options = SimulationOptions {
        seed: 5,
        ..SimulationOptions::default()
    };
    options.errors.compliance = true;
    options.errors.gear = true;
    options.gear_amplitude_rad = 5e-4;
    let twin = Simulator::new(&nominal, &options);
    let joints = sample_joints(&nominal, 700, &mut stream(5, 100)).unwrap();
    let set = twin.measure(&joints, &vec![20.0; joints.len()], 5).unwrap();
    let mut fit = set.select(&(0..200).collect::<Vec<_>>());
    let validation = set.select(&(200..700).collect::<Vec<_>>());
    let mean_error = |fit: &gpcal_calibrate::MeasurementSet| {
        let calibrated = calibrate(&nominal, fit, &ParametricOptions::default()).unwrap();
        let errors = gpcal_calibrate::evaluate::forward_errors(&calibrated.robot, &validation);
        errors.iter().sum::<f64>() / errors.len() as f64
    };
    for m in &mut fit.measurements {
        m.position_std = None;
    }
    let plain = mean_error(&fit);
    // Tracker-like uncertainties: 0.5 to 50 microns, unrelated to the misfit.
    for (i, m) in fit.measurements.iter_mut().enumerate() {
        let spread = 10f64.powf(((i * 37) % 100) as f64 / 50.0);
        m.position_std = Some(DVec3::splat(0.5e-6 * spread));
    }
    let weighted = mean_error(&fit);
    assert!(plain > 20e-6, "the twin needs a misfit: {plain}");
    assert!(
        weighted <= 1.02 * plain,
        "{:.4} mm against {:.4} mm",
        weighted * 1e3,
        plain * 1e3
    );
}
