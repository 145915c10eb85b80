//! The simulated twin behaves like the physics it claims.

use glam::DAffine3;
use gpcal_calibrate::simulate::{ErrorKinds, SimulationOptions, Simulator, sample_joints, stream};
use gpcal_calibrate::singularity::conditioning;
use gpcal_calibrate::truth::Truth;
use gpcal_kinematics::builtin;

fn only(errors: &str) -> SimulationOptions {
    let mut options = SimulationOptions {
        errors: ErrorKinds::parse(errors).unwrap(),
        marker: DAffine3::IDENTITY,
        seed: 7,
        ..SimulationOptions::default()
    };
    options.noise.position_m = 0.0;
    options
}

#[test]
fn the_truth_file_rebuilds_the_same_twin() {
    let robot = builtin("irb140").unwrap();
    let twin = Simulator::new(
        &robot,
        &SimulationOptions {
            errors: ErrorKinds::ALL,
            seed: 3,
            ..Default::default()
        },
    );
    assert!(twin.truth().backlash.is_some() && twin.truth().compliance.is_some());
    let text = twin.truth().to_toml();
    let again =
        Simulator::from_truth(Truth::from_toml(&text, "t.toml").unwrap(), "t.toml").unwrap();
    for q in sample_joints(&robot, 50, &mut stream(1, 1)).unwrap() {
        let (a, b) = (
            twin.reached(&q, 25.0).unwrap(),
            again.reached(&q, 25.0).unwrap(),
        );
        assert!((a.translation - b.translation).length() < 1e-12);
    }
}

#[test]
fn an_outstretched_arm_sags_under_gravity() {
    let robot = builtin("puma560").unwrap();
    let twin = Simulator::new(&robot, &only("compliance"));
    // Upper arm and forearm horizontal, reaching out along x.
    let q = [0.0, 0.0, -std::f64::consts::FRAC_PI_2, 0.0, 0.0, 0.0];
    let rigid = twin.true_geometry().fk(&q).unwrap().translation;
    let sagged = twin.reached(&q, 20.0).unwrap().translation;
    let local = twin
        .true_geometry()
        .base
        .inverse()
        .transform_vector3(sagged - rigid);
    assert!(local.z < -1e-5, "tool should drop, moved {local}");
}

/// Gravity holds each loaded joint against one flank of its gears' play:
/// half the width, to the side the torque pushes, and never more; a joint
/// gravity never loads (the Puma's vertical first axis) keeps no offset.
#[test]
fn backlash_takes_up_the_play_on_the_side_gravity_pushes() {
    let robot = builtin("puma560").unwrap();
    let twin = Simulator::new(&robot, &only("backlash"));
    let backlash = twin.truth().backlash.clone().unwrap();
    assert_eq!(backlash.width_rad[0], 0.0);
    let largest = (1.0f64 / 60.0).to_radians();
    assert!(
        backlash.width_rad[1..3]
            .iter()
            .all(|w| (0.5 * largest..=largest).contains(w))
    );
    let mut sides = [[false; 2]; 6];
    for q in sample_joints(&robot, 200, &mut stream(5, 1)).unwrap() {
        let actual = twin.actual_joints(&q);
        let torques = backlash.masses.gravity_torques(twin.true_geometry(), &q);
        for i in 0..6 {
            let (offset, half) = (actual[i] - q[i], 0.5 * backlash.width_rad[i]);
            // `actual - q` rounds at q's scale.
            let rounding = 4.0 * f64::EPSILON * q[i].abs();
            assert!(
                offset.abs() <= half + rounding,
                "joint {}: {offset} beyond {half}",
                i + 1
            );
            if torques[i].abs() > 10.0 * backlash.transition_nm[i] && half > 0.0 {
                assert!((offset - half * torques[i].signum()).abs() < 1e-6 * half + rounding);
                sides[i][usize::from(offset > 0.0)] = true;
            }
        }
    }
    // The shoulder and elbow are loaded both ways across the workspace.
    assert_eq!(sides[1], [true, true]);
    assert_eq!(sides[2], [true, true]);
}

#[test]
fn links_grow_with_temperature() {
    let robot = builtin("ur10").unwrap();
    let twin = Simulator::new(&robot, &only("thermal"));
    let base = twin.true_geometry().base;
    let expansion = twin.truth().thermal.unwrap().expansion_per_k;
    for q in sample_joints(&robot, 20, &mut stream(2, 2)).unwrap() {
        let cold = base
            .inverse()
            .transform_point3(twin.reached(&q, 20.0).unwrap().translation);
        let warm = base
            .inverse()
            .transform_point3(twin.reached(&q, 30.0).unwrap().translation);
        // Every length scales, so the whole reach scales (the tool is the identity here).
        assert!((warm - cold * (1.0 + 10.0 * expansion)).length() < 1e-12);
    }
}

#[test]
fn gear_errors_are_the_stated_harmonics() {
    let robot = builtin("kr5").unwrap();
    let twin = Simulator::new(&robot, &only("gear"));
    let q = [0.3, -0.5, 0.9, 1.2, -0.4, 2.0];
    let actual = twin.actual_joints(&q);
    for (i, (a, c)) in actual.iter().zip(q).enumerate() {
        let expected: f64 = twin
            .truth()
            .gear
            .iter()
            .filter(|h| h.joint == i + 1)
            .map(|h| h.amplitude_rad * (h.order * c + h.phase_rad).sin())
            .sum();
        assert!((a - c - expected).abs() < 1e-15);
        assert!(expected.abs() > 0.0);
    }
}

#[test]
fn tracker_noise_has_the_requested_spread() {
    let robot = builtin("irb120").unwrap();
    let mut options = only("geometric");
    options.noise.position_m = 1e-5;
    let twin = Simulator::new(&robot, &options);
    let joints = sample_joints(&robot, 3000, &mut stream(4, 4)).unwrap();
    let set = twin.measure(&joints, &vec![20.0; joints.len()], 4).unwrap();
    let squares: f64 = set
        .measurements
        .iter()
        .map(|m| (m.position - twin.reached(&m.q, 20.0).unwrap().translation).length_squared())
        .sum();
    let sigma = (squares / (3.0 * set.len() as f64)).sqrt();
    assert!((sigma - 1e-5).abs() < 0.05e-5, "{sigma}");
}

#[test]
fn sampled_poses_are_inside_limits_above_the_floor_and_well_conditioned() {
    for name in ["puma560", "ur5", "kr6r700"] {
        let robot = builtin(name).unwrap();
        for q in sample_joints(&robot, 200, &mut stream(5, 5)).unwrap() {
            assert!(robot.within_limits(&q));
            assert!(robot.fk(&q).unwrap().translation.z >= 0.05);
            assert!(conditioning(&robot, &q) >= 0.05);
        }
    }
}

#[test]
fn bad_truth_files_name_the_problem() {
    let robot = builtin("puma560").unwrap();
    let twin = Simulator::new(
        &robot,
        &SimulationOptions {
            errors: ErrorKinds::ALL,
            ..Default::default()
        },
    );
    let good = twin.truth().to_toml();
    let error = |text: &str| match Truth::from_toml(text, "t.toml") {
        Ok(truth) => Simulator::from_truth(truth, "t.toml")
            .unwrap_err()
            .to_string(),
        Err(e) => e.to_string(),
    };
    assert!(error(&good.replace("gpcal-truth", "other")).contains("expected `gpcal-truth`"));
    assert!(error(&good.replace("version = 1", "version = 9")).contains("version 9"));
    assert!(
        error(&good.replace("\"j2.a\"", "\"j9.a\"")).contains("unknown geometric parameter `j9.a`")
    );
    assert!(error("format = ").contains("t.toml"));
    let wide = error(&good.replace("width_rad = [", "width_rad = [-1.0, "));
    assert!(wide.contains("backlash"), "{wide}");
}

/// Twins for a population: stiffness off per joint within the spread, gear
/// harmonics of random orders up to the limit; without those settings the
/// twin is the one it always was.
#[test]
fn stiffness_spread_and_random_gear_orders_vary_the_twin() {
    let robot = builtin("puma560").unwrap();
    let plain = only("compliance,gear");
    let base = Simulator::new(&robot, &plain);
    let spread = Simulator::new(
        &robot,
        &SimulationOptions {
            compliance_spread: 4.0,
            gear_max_order: Some(7),
            ..plain.clone()
        },
    );
    let stiffness = |t: &Simulator| {
        t.truth()
            .compliance
            .as_ref()
            .unwrap()
            .stiffness_nm_per_rad
            .clone()
    };
    let ratios: Vec<f64> = stiffness(&spread)
        .iter()
        .zip(stiffness(&base))
        .filter(|(_, b)| *b < 1e11)
        .map(|(s, b)| b / s)
        .collect();
    assert!(
        ratios
            .iter()
            .all(|r| (0.25 - 1e-12..=4.0 + 1e-12).contains(r)),
        "{ratios:?}"
    );
    assert!(ratios.iter().any(|r| (r - 1.0).abs() > 0.1), "{ratios:?}");
    let orders: Vec<f64> = spread.truth().gear.iter().map(|h| h.order).collect();
    assert!(
        orders
            .iter()
            .all(|o| (1.0..=7.0).contains(o) && o.fract() == 0.0)
    );
    assert!(orders.iter().any(|&o| o > 2.0), "{orders:?}");
    // The rest of the twin (geometry, base, phases' stream) is the plain one's.
    assert_eq!(spread.truth().base, base.truth().base);
    let again = Simulator::new(&robot, &plain);
    assert_eq!(again.truth().to_toml(), base.truth().to_toml());
}
