//! Planned poses identify the geometry better than random ones of the same count.

use gpcal_calibrate::evaluate::{Reality, RobotModel, accuracy};
use gpcal_calibrate::parametric::{ParametricOptions, calibrate};
use gpcal_calibrate::planning::plan_poses;
use gpcal_calibrate::simulate::{SimulationOptions, Simulator, sample_joints, stream};
use gpcal_kinematics::builtin;
use rand::seq::index::sample;

#[test]
fn planned_poses_condition_and_calibrate_better_than_random_ones() {
    let nominal = builtin("puma560").unwrap();
    let twin = Simulator::new(&nominal, &SimulationOptions::default());
    let pool = sample_joints(&nominal, 400, &mut stream(7, 100)).unwrap();
    let check = sample_joints(&nominal, 400, &mut stream(8, 100)).unwrap();
    let validation = twin.measure(&check, &vec![20.0; check.len()], 8).unwrap();
    let count = 20;
    let plan = plan_poses(&nominal, &pool, count, false, 1).unwrap();
    assert_eq!(plan.chosen.len(), count);
    let mut distinct = plan.chosen.clone();
    distinct.sort();
    distinct.dedup();
    assert_eq!(distinct.len(), count, "each candidate once");
    assert!(
        plan.condition_number < plan.random_condition_number,
        "planned {} random {}",
        plan.condition_number,
        plan.random_condition_number
    );
    // The D-optimal choice is the O1-optimal one too.
    assert!(
        plan.observability_o1 > plan.random_observability_o1,
        "{plan:?}"
    );
    // Calibrated on the twin's measurements of those poses, scored on others.
    let rms = |poses: &[usize], seed: u64| {
        let joints: Vec<Vec<f64>> = poses.iter().map(|&i| pool[i].clone()).collect();
        let set = twin
            .measure(&joints, &vec![20.0; joints.len()], seed)
            .unwrap();
        let fit = calibrate(&nominal, &set, &ParametricOptions::default()).unwrap();
        let reality = Reality::Simulated(&twin);
        accuracy(&RobotModel { robot: &fit.robot }, &validation, &reality)
            .forward
            .rms
    };
    let planned = rms(&plan.chosen, 9);
    let mut rng = stream(10, 0);
    let random: Vec<f64> = (0..3)
        .map(|k| rms(&sample(&mut rng, pool.len(), count).into_vec(), 11 + k))
        .collect();
    let mean = random.iter().sum::<f64>() / random.len() as f64;
    eprintln!(
        "{count} poses: condition {:.0} planned, {:.0} random; validation RMS {planned:.4} mm planned, {random:.4?} random",
        plan.condition_number, plan.random_condition_number
    );
    assert!(planned < mean, "planned {planned} mm, random {random:?} mm");
}

#[test]
fn too_few_poses_for_the_parameters_is_refused_by_name() {
    let nominal = builtin("puma560").unwrap();
    let pool = sample_joints(&nominal, 50, &mut stream(1, 100)).unwrap();
    match plan_poses(&nominal, &pool, 5, false, 1) {
        Err(gpcal_calibrate::CalibrateError::Setting(e)) => assert_eq!(e.field, "count"),
        other => panic!("{other:?}"),
    }
    assert!(plan_poses(&nominal, &pool, 60, false, 1).is_err());
    let mut outside = pool.clone();
    outside[3][1] = 10.0;
    let error = plan_poses(&nominal, &outside, 20, false, 1)
        .unwrap_err()
        .to_string();
    assert!(error.contains("candidate 4 is outside"), "{error}");
}

/// A 6D probe gives six equations a pose: fewer poses identify the geometry
/// and the tool's rotation, and the plan still beats random poses.
#[test]
fn orientation_rows_plan_for_a_6d_probe() {
    let nominal = builtin("irb140").unwrap();
    let pool = sample_joints(&nominal, 300, &mut stream(3, 100)).unwrap();
    // Positions alone cannot identify the parameters from 8 poses ...
    assert!(plan_poses(&nominal, &pool, 8, false, 1).is_err());
    // ... position and orientation can.
    let plan = plan_poses(&nominal, &pool, 8, true, 1).unwrap();
    assert_eq!(plan.chosen.len(), 8);
    assert!(plan.condition_number.is_finite());
    assert!(
        plan.condition_number < plan.random_condition_number,
        "{plan:?}"
    );
    assert!(
        plan.observability_o1 > plan.random_observability_o1,
        "{plan:?}"
    );
}
