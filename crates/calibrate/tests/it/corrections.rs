//! Evolved corrections against simulated twins whose errors are known.

use gpcal_calibrate::MeasurementSet;
use gpcal_calibrate::evaluate::{Reality, accuracy, forward_errors};
use gpcal_calibrate::gp_fit::GpSettings;
use gpcal_calibrate::methods::{Method, fit};
use gpcal_calibrate::model_file::CalibrationModel;
use gpcal_calibrate::parametric::ParametricOptions;
use gpcal_calibrate::simulate::{
    ErrorKinds, SimulationOptions, Simulator, sample_joints, stream, temperature_profile,
};
use gpcal_kinematics::{Robot, builtin};

fn twin(errors: &str, seed: u64) -> (Simulator, MeasurementSet, MeasurementSet) {
    twin_of("puma560", errors, seed, 200, 400)
}

/// The nominal `robot` and its twin with `errors`, drawn from `seed`.
fn simulator(robot: &str, errors: &str, seed: u64) -> (Robot, Simulator) {
    let nominal = builtin(robot).unwrap();
    let options = SimulationOptions {
        errors: ErrorKinds::parse(errors).unwrap(),
        seed,
        ..SimulationOptions::default()
    };
    let twin = Simulator::new(&nominal, &options);
    (nominal, twin)
}

/// A simulated twin of `robot` and `fit + validate` of its measured poses.
fn twin_of(
    robot: &str,
    errors: &str,
    seed: u64,
    fit: usize,
    validate: usize,
) -> (Simulator, MeasurementSet, MeasurementSet) {
    let (nominal, twin) = simulator(robot, errors, seed);
    let total = fit + validate;
    let joints = sample_joints(&nominal, total, &mut stream(seed, 100)).unwrap();
    let thermal = ErrorKinds::parse(errors).unwrap().thermal;
    let temperatures = temperature_profile(total, thermal, 20.0, seed);
    let set = twin.measure(&joints, &temperatures, seed).unwrap();
    let fit_set = set.select(&(0..fit).collect::<Vec<_>>());
    let validation = set.select(&(fit..total).collect::<Vec<_>>());
    (twin, fit_set, validation)
}

fn settings() -> GpSettings {
    GpSettings::sized(300, 20)
}

/// A small search, for tests of files and reproducibility rather than of accuracy.
fn quick_settings() -> GpSettings {
    GpSettings::sized(40, 3)
}

/// Compensation RMS (mm) of `method` fitted to `fit_set`, on `validation`.
fn compensation_of(
    method: Method,
    nominal: &Robot,
    (twin, fit_set, validation): &(Simulator, MeasurementSet, MeasurementSet),
    gp: &GpSettings,
) -> f64 {
    let fitted = fit(method, nominal, fit_set, &ParametricOptions::default(), gp).unwrap();
    accuracy(
        fitted.model().as_ref(),
        validation,
        &Reality::Simulated(twin),
    )
    .compensation
    .rms
}

fn compensation_rms(method: Method, errors: &str) -> (f64, f64) {
    let data = twin(errors, 3);
    let nominal = builtin("puma560").unwrap();
    let baseline = if method == Method::GpInverse {
        Method::Nominal
    } else {
        Method::Parametric
    };
    let score = |m: Method| compensation_of(m, &nominal, &data, &settings());
    (score(baseline), score(method))
}

/// Gear transmission errors are per-joint harmonics: the paper's per-joint
/// inverse corrections remove most of them.
#[test]
fn gp_inverse_removes_most_gear_error() {
    let (nominal, gp) = compensation_rms(Method::GpInverse, "gear");
    assert!(
        gp < 0.5 * nominal,
        "nominal {nominal} mm, gp-inverse {gp} mm"
    );
}

/// Geometric errors call for the inverse Jacobian applied to the parameter
/// errors: with each joint's geometric sensitivities as inputs a weighted sum
/// expresses it, and the paper's method removes far more than from the joint
/// angles alone.
#[test]
fn sensitivities_let_gp_inverse_express_geometric_error() {
    let data = twin("geometric", 3);
    let nominal = builtin("puma560").unwrap();
    let with = settings();
    assert!(with.inputs.sensitivity, "on by default");
    let without = GpSettings {
        inputs: gpcal_calibrate::features::FeatureSpec {
            sensitivity: false,
            ..with.inputs
        },
        ..settings()
    };
    let raw = compensation_of(Method::Nominal, &nominal, &data, &with);
    let (a, b) = (
        compensation_of(Method::GpInverse, &nominal, &data, &with),
        compensation_of(Method::GpInverse, &nominal, &data, &without),
    );
    // Measured: 0.567 mm nominal, 0.080 with, 0.265 without (0.128 with
    // only the search with `sin cos`, 0.195 with sensitivities of the flange
    // instead of the marker).
    assert!(
        a < 0.45 * b && a < 0.2 * raw,
        "nominal {raw} mm; gp-inverse with sensitivities {a} mm, without {b} mm"
    );
}

/// Thermal growth scales the reach with temperature: a forward layer reading
/// the temperature column removes most of what parametric calibration leaves.
#[test]
fn hybrid_forward_removes_thermal_error_parametric_leaves() {
    let (parametric, hybrid) = compensation_rms(Method::HybridForward, "thermal");
    assert!(
        hybrid < 0.8 * parametric,
        "parametric {parametric} mm, hybrid-forward {hybrid} mm"
    );
}

/// On every error kind at once the hybrid beats parametric calibration alone.
#[test]
fn hybrid_beats_parametric_on_every_error_kind() {
    let (parametric, hybrid) =
        compensation_rms(Method::Hybrid, "geometric,compliance,gear,thermal");
    assert!(
        hybrid < 0.9 * parametric,
        "parametric {parametric} mm, hybrid {hybrid} mm"
    );
}

/// With geometric errors alone there is nothing for the layer to model: the
/// significance test keeps noise out, so over three GP seeds the hybrid's
/// median stays within a third of the measurement noise (0.017 mm RMS per
/// pose) of parametric calibration. One seed is not enough: a two-sigma test
/// on 29 held-out poses lets a noise fit through now and then (GP seed 1:
/// a `q3` correction of noise, 0.012 mm against parametric's 0.003; a
/// stricter test over the front's forty members refused real corrections
/// and cost the demo twin 20 %: docs/experiments.md).
#[test]
fn hybrid_adds_no_noise_when_geometry_explains_everything() {
    let data = twin("geometric", 3);
    let nominal = builtin("puma560").unwrap();
    let parametric = compensation_of(Method::Parametric, &nominal, &data, &settings());
    let mut hybrid: Vec<f64> = (1..=3)
        .map(|seed| {
            let mut gp = settings();
            gp.search.seed = seed;
            compensation_of(Method::Hybrid, &nominal, &data, &gp)
        })
        .collect();
    hybrid.sort_by(f64::total_cmp);
    assert!(
        hybrid[1] <= parametric + 0.006,
        "parametric {parametric} mm, hybrid {hybrid:?} mm (GP seeds 1-3)"
    );
}

/// The hybrid identifies its geometry beside the joint error model only where
/// held-out poses show joint errors. On an arm with geometric errors alone the
/// model would fit the tracker's noise and bend the geometry with it (the
/// hybrid's compensation was 3-4x parametric's there, both far below the
/// noise); with compliance it is kept.
#[test]
fn the_joint_error_model_is_kept_only_where_held_out_poses_show_joint_errors() {
    let nominal = builtin("irb120").unwrap();
    for (errors, seed) in [
        ("geometric", 21),
        ("geometric", 22),
        ("geometric,compliance", 21),
    ] {
        let data = twin_of("irb120", errors, seed, 250, 400);
        let hybrid = fit(
            Method::Hybrid,
            &nominal,
            &data.1,
            &ParametricOptions::default(),
            &quick_settings(),
        )
        .unwrap();
        let check = hybrid
            .joint_error_choice
            .expect("250 poses are enough to check");
        let joint_errors = errors.contains("compliance");
        assert_eq!(check.kept, joint_errors, "{errors} seed {seed}: {check:?}");
        assert_eq!(
            hybrid.calibration.joint_error_coefficients.is_some(),
            joint_errors
        );
        if joint_errors {
            assert!(check.with_rms_m < 0.5 * check.without_rms_m, "{check:?}");
        } else {
            let score = |m: Method| compensation_of(m, &nominal, &data, &settings());
            let (parametric, hybrid) = (score(Method::Parametric), score(Method::Hybrid));
            // Within a tenth of the tracker's noise (0.01 mm): the layer's
            // significance test lets little through.
            assert!(
                hybrid <= parametric + 0.001,
                "{errors} seed {seed}: parametric {parametric} mm, hybrid {hybrid} mm"
            );
        }
    }
}

/// A twin of `robot` measured on one half of its workspace (base joint
/// below zero: `fit` poses) and validated on the other (`validate` poses).
fn half_workspace_twin(
    robot: &str,
    errors: &str,
    seed: u64,
    fit: usize,
    validate: usize,
) -> (Simulator, MeasurementSet, MeasurementSet) {
    let (nominal, twin) = simulator(robot, errors, seed);
    let joints = sample_joints(&nominal, 4 * (fit + validate), &mut stream(seed, 100)).unwrap();
    let (mut near, mut far): (Vec<Vec<f64>>, Vec<Vec<f64>>) =
        joints.into_iter().partition(|q| q[0] < 0.0);
    near.truncate(fit);
    far.truncate(validate);
    assert_eq!((near.len(), far.len()), (fit, validate));
    let measure = |joints: &[Vec<f64>]| {
        let temperatures = vec![20.0; joints.len()];
        twin.measure(joints, &temperatures, seed).unwrap()
    };
    let (fit_set, validation) = (measure(&near), measure(&far));
    (twin, fit_set, validation)
}

/// A calibration is used away from where it was measured: fitted on one half
/// of the workspace, the hybrid is no worse than parametric calibration on
/// the other half (its corrections are clamped to what the fitting poses
/// needed, and the joint error model it stands on is physical).
#[test]
fn away_from_its_poses_the_hybrid_is_no_worse_than_parametric() {
    for robot in ["puma560", "irb120"] {
        let data = half_workspace_twin(robot, "geometric,compliance,gear", 31, 250, 400);
        let nominal = builtin(robot).unwrap();
        let score = |m: Method| compensation_of(m, &nominal, &data, &settings());
        let (parametric, hybrid) = (score(Method::Parametric), score(Method::Hybrid));
        assert!(
            hybrid <= parametric,
            "{robot}: parametric {parametric} mm, hybrid {hybrid} mm on the half not measured"
        );
    }
}

/// The target: a simulated IRB 120 with geometric, compliance and
/// gear errors and 0.01 mm noise, 200 calibration and 1,000 validation
/// poses, default settings: the hybrid's compensation RMS is at most 0.05 mm
/// and at most half of what parametric calibration leaves. One arm here (the
/// paper's method takes the Puma 560 below); `benches/twin_population.sh`
/// scores both methods on a population of twins of every built-in arm.
#[test]
fn hybrid_reaches_three_times_the_noise_on_simulated_arms() {
    let robot = "irb120";
    let data = twin_of(robot, "geometric,compliance,gear", 11, 200, 1000);
    let nominal = builtin(robot).unwrap();
    let score = |m: Method| compensation_of(m, &nominal, &data, &GpSettings::default());
    let (parametric, hybrid) = (score(Method::Parametric), score(Method::Hybrid));
    assert!(
        hybrid <= 0.05 && hybrid <= 0.5 * parametric,
        "{robot}: parametric {parametric} mm, hybrid {hybrid} mm"
    );
}

/// The target for the paper's method alone, on a twin like the
/// hybrid's above but of the Puma 560: at least 90 % of the nominal error
/// removed.
#[test]
fn gp_inverse_removes_most_of_the_nominal_error_on_simulated_arms() {
    let robot = "puma560";
    let data = twin_of(robot, "geometric,compliance,gear", 11, 200, 1000);
    let nominal = builtin(robot).unwrap();
    let score = |m: Method| compensation_of(m, &nominal, &data, &GpSettings::default());
    let (raw, gp) = (score(Method::Nominal), score(Method::GpInverse));
    assert!(
        gp <= 0.1 * raw,
        "{robot}: nominal {raw} mm, gp-inverse {gp} mm"
    );
}

/// A saved model predicts and commands exactly what the fitted one does, and
/// the same seed gives the same programs on one thread and on two.
#[test]
fn model_files_round_trip_and_runs_are_reproducible() {
    let (_, fit_set, validation) = twin("geometric,gear", 4);
    let nominal = builtin("puma560").unwrap();
    for method in [Method::GpInverse, Method::Hybrid, Method::HybridForward] {
        let run = |threads: usize| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(|| {
                    fit(
                        method,
                        &nominal,
                        &fit_set,
                        &ParametricOptions::default(),
                        &quick_settings(),
                    )
                    .unwrap()
                })
        };
        let (one, two) = (run(1), run(2));
        let programs = |f: &gpcal_calibrate::methods::Fitted| -> Vec<String> {
            f.correction
                .as_ref()
                .unwrap()
                .programs()
                .iter()
                .map(|p| p.infix.clone())
                .collect()
        };
        assert_eq!(programs(&one), programs(&two), "{}", method.name());

        let record = CalibrationModel::new(&one, &nominal, fit_set.len(), None);
        let back = CalibrationModel::from_json(&record.to_json(), "model.json").unwrap();
        assert_eq!(back, record);
        let loaded = back.pose_model("model.json").unwrap();
        let fitted = one.model();
        let (a, b) = (
            forward_errors(fitted.as_ref(), &validation),
            forward_errors(loaded.as_ref(), &validation),
        );
        for (x, y) in a.iter().zip(&b) {
            // Infinite where the model finds no pose (the same ones, loaded or not).
            assert!(
                x == y || (x - y).abs() < 1e-12,
                "{}: {x} vs {y}",
                method.name()
            );
        }
        // The batched commands (one VM pass per program, as `gpcal apply`
        // runs them) are exactly the one-target-at-a-time ones.
        let jobs: Vec<_> = validation
            .measurements
            .iter()
            .filter_map(|m| Some((loaded.predict(m)?, m.clone())))
            .collect();
        let batched = loaded.commands(&jobs);
        assert_eq!(batched.len(), jobs.len());
        for ((target, m), q) in jobs.iter().zip(&batched) {
            assert_eq!(q, &loaded.command(target, m), "{}", method.name());
        }
    }
}

#[test]
fn damaged_model_files_name_the_problem() {
    let (_, fit_set, _) = twin("gear", 5);
    let nominal = builtin("puma560").unwrap();
    let fitted = fit(
        Method::GpInverse,
        &nominal,
        &fit_set,
        &ParametricOptions::default(),
        &quick_settings(),
    )
    .unwrap();
    let good = CalibrationModel::new(&fitted, &nominal, fit_set.len(), None);
    let error = |edit: &dyn Fn(&mut CalibrationModel)| {
        let mut model = good.clone();
        edit(&mut model);
        match CalibrationModel::from_json(&model.to_json(), "m.json") {
            Ok(m) => m
                .pose_model("m.json")
                .err()
                .map(|e| e.to_string())
                .unwrap_or_default(),
            Err(e) => e.to_string(),
        }
    };
    assert!(
        error(&|m| m.correction.as_mut().unwrap().programs[0].bytecode_hex = "zz".into())
            .contains("not hex")
    );
    assert!(
        error(&|m| m.correction.as_mut().unwrap().programs[0]
            .bytecode_hex
            .truncate(10))
        .contains("program 1")
    );
    assert!(
        error(&|m| {
            m.correction.as_mut().unwrap().programs.pop();
        })
        .contains("needs 6 programs")
    );
    assert!(
        error(&|m| m.correction.as_mut().unwrap().form = "sideways".into())
            .contains("unknown correction form")
    );
    assert!(error(&|m| m.version = 7).contains("`version` is 7"));
    assert!(
        CalibrationModel::from_json("{", "m.json")
            .unwrap_err()
            .to_string()
            .contains("not JSON")
    );
}
