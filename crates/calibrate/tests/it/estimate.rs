//! On data without a twin, compensation is estimated to first order with
//! the measurement noise taken out; on the simulated twins of every built-in
//! robot that estimate agrees with the exact figure (the twin run at the
//! commands) within 20 %.

use gpcal_calibrate::gp_fit::GpSettings;
use gpcal_calibrate::methods::{Method, fit};
use gpcal_calibrate::model_file::CalibrationModel;
use gpcal_calibrate::parametric::ParametricOptions;
use gpcal_calibrate::simulate::{ErrorKinds, SimulationOptions, Simulator, sample_joints, stream};
use gpcal_kinematics::{BUILTIN_NAMES, builtin};

fn check(name: &str, method: Method, gp: &GpSettings) {
    let nominal = builtin(name).unwrap();
    let options = SimulationOptions {
        errors: ErrorKinds::parse("geometric,gear,compliance").unwrap(),
        seed: 11,
        ..Default::default()
    };
    let twin = Simulator::new(&nominal, &options);
    let measure = |count: usize, k: u64| {
        let joints = sample_joints(&nominal, count, &mut stream(11, k)).unwrap();
        twin.measure(&joints, &vec![20.0; count], k).unwrap()
    };
    let (fitting, held_out) = (measure(150, 1), measure(200, 2));
    let fitted = fit(
        method,
        &nominal,
        &fitting,
        &ParametricOptions::default(),
        gp,
    )
    .unwrap();
    let model = CalibrationModel::new(&fitted, &nominal, fitting.len(), None);
    let exact = model
        .evaluate("m.json", &held_out, "held-out", Some(&twin))
        .unwrap();
    let estimate = model
        .evaluate("m.json", &held_out, "held-out", None)
        .unwrap();
    assert!(estimate.compensation_basis.contains("noise"));
    let (e, x) = (
        &estimate.accuracy.compensation,
        &exact.accuracy.compensation,
    );
    for (what, got, want) in [("mean", e.mean, x.mean), ("rms", e.rms, x.rms)] {
        assert!(
            (got - want).abs() <= 0.2 * want,
            "{name} {}: estimated {what} {got:.5} mm, exact {want:.5} mm",
            method.name()
        );
    }
}

#[test]
fn the_estimate_agrees_with_the_exact_figure_on_every_builtin() {
    for name in BUILTIN_NAMES {
        check(name, Method::Parametric, &GpSettings::default());
    }
    // Where the model's own error is as small as the tracker's noise.
    let gp = GpSettings::sized(300, 15);
    check("puma560", Method::Hybrid, &gp);
}
