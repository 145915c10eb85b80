//! Inverse kinematics properties on thousands of random joint vectors per robot.

use std::f64::consts::{PI, TAU};

use glam::{DAffine3, DVec3};
use gpcal_kinematics::ik::numeric;
use gpcal_kinematics::{AnalyticClass, BUILTIN_NAMES, Geometry, IkError, Robot, builtin};
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64Mcg;

fn pose_gap(a: &DAffine3, b: &DAffine3) -> (f64, f64) {
    let dp = (a.translation - b.translation).length();
    let dr = (a.matrix3 - b.matrix3)
        .to_cols_array()
        .iter()
        .fold(0.0f64, |m, v| m.max(v.abs()));
    (dp, dr)
}

fn angle_gap(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(TAU);
    d.min(TAU - d)
}

fn random_q(robot: &Robot, rng: &mut Pcg64Mcg) -> Vec<f64> {
    robot
        .joints
        .iter()
        .map(|j| rng.random_range(j.limits.0..j.limits.1))
        .collect()
}

fn with_base_and_tool(mut robot: Robot) -> Robot {
    robot.base =
        DAffine3::from_translation(DVec3::new(0.3, -0.2, 0.1)) * DAffine3::from_rotation_z(0.4);
    robot.tool =
        DAffine3::from_translation(DVec3::new(0.0, 0.02, 0.12)) * DAffine3::from_rotation_x(0.1);
    robot
}

#[test]
fn builtins_fit_their_closed_form_class() {
    for name in BUILTIN_NAMES {
        let want = if name.starts_with("ur") {
            AnalyticClass::Ur
        } else {
            AnalyticClass::SphericalWrist
        };
        assert_eq!(
            builtin(name).unwrap().analytic_class(),
            Some(want),
            "{name}"
        );
    }
}

#[test]
fn every_analytic_solution_is_real_and_the_set_contains_q() {
    let mut rng = Pcg64Mcg::seed_from_u64(11);
    for name in BUILTIN_NAMES {
        for robot in [
            builtin(name).unwrap(),
            with_base_and_tool(builtin(name).unwrap()),
        ] {
            let mut checked = 0;
            for _ in 0..2000 {
                let q = random_q(&robot, &mut rng);
                let target = robot.fk(&q).unwrap();
                let solutions = robot
                    .ik_all(&target)
                    .unwrap_or_else(|e| panic!("{name} {q:?}: {e}"));
                assert!(solutions.len() <= 8);
                for s in &solutions {
                    assert!(robot.within_limits(&s.q), "{name}: solution outside limits");
                    let (dp, dr) = pose_gap(&robot.fk(&s.q).unwrap(), &target);
                    assert!(
                        dp < 1e-9 && dr < 1e-9,
                        "{name} {:?}: fk(ik) off by {dp:e} m, {dr:e}",
                        s.configuration
                    );
                }
                // Away from the wrist singularity the set must contain q itself.
                let theta5 = robot.joints[4].motion(q[4]);
                if theta5.sin().abs() > 1e-3 {
                    let found = solutions
                        .iter()
                        .any(|s| s.q.iter().zip(&q).all(|(a, b)| angle_gap(*a, *b) < 1e-7));
                    assert!(
                        found,
                        "{name}: q = {q:?} not among {} solutions",
                        solutions.len()
                    );
                    checked += 1;
                }
            }
            assert!(
                checked > 1500,
                "{name}: only {checked} non-singular samples"
            );
        }
    }
}

#[test]
fn ik_nearest_seed_returns_the_seed_configuration() {
    let mut rng = Pcg64Mcg::seed_from_u64(12);
    for name in BUILTIN_NAMES {
        let robot = builtin(name).unwrap();
        for _ in 0..200 {
            let q = random_q(&robot, &mut rng);
            if robot.joints[4].motion(q[4]).sin().abs() < 1e-3 {
                continue;
            }
            let solution = robot.ik(&robot.fk(&q).unwrap(), &q).unwrap();
            for (a, b) in solution.q.iter().zip(&q) {
                assert!((a - b).abs() < 1e-7, "{name}: {:?} vs {q:?}", solution.q);
            }
        }
    }
}

/// A calibrated robot is no longer exactly analytic: numeric IK, seeded from
/// the nominal closed-form solutions, still reaches every pose to 1e-10 m,
/// near-singular ones included.
#[test]
fn perturbed_models_solve_numerically_from_nominal_seeds() {
    let mut rng = Pcg64Mcg::seed_from_u64(13);
    for name in BUILTIN_NAMES {
        let nominal = builtin(name).unwrap();
        let mut perturbed = nominal.clone();
        for joint in &mut perturbed.joints {
            if let Geometry::Dh { d, a, alpha } = &mut joint.geometry {
                *d += rng.random_range(-1e-3..1e-3);
                *a += rng.random_range(-1e-3..1e-3);
                *alpha += rng.random_range(-1e-3..1e-3);
            }
            joint.offset += rng.random_range(-1e-3..1e-3);
        }
        assert_eq!(
            perturbed.analytic_class(),
            None,
            "{name}: perturbation should break the closed form"
        );
        for _ in 0..200 {
            let q = random_q(&perturbed, &mut rng);
            let target = perturbed.fk(&q).unwrap();
            let solved = numeric::solve_from_nominal(
                &nominal,
                &perturbed,
                &target,
                &q,
                &numeric::Options::default(),
            )
            .unwrap_or_else(|e| panic!("{name} at {q:?}: {e}"));
            let (dp, dr) = pose_gap(&perturbed.fk(&solved).unwrap(), &target);
            assert!(dp < 1e-10 && dr < 1e-9, "{name}: {dp:e} m, {dr:e}");
        }
    }
}

#[test]
fn unreachable_targets_report_their_distance() {
    let robot = builtin("puma560").unwrap();
    let far = DAffine3::from_translation(DVec3::new(5.0, 0.0, 0.7));
    match robot.ik_all(&far) {
        Err(IkError::Unreachable { distance_m }) => {
            // The Puma reaches under 1 m from its shoulder: the gap is at least 4 m.
            assert!(distance_m > 3.9 && distance_m < 5.0, "{distance_m}");
        }
        other => panic!("expected Unreachable, got {other:?}"),
    }
    // Reachable in space but only past a joint limit: the error says which joint and how far.
    let mut narrow = builtin("puma560").unwrap();
    let q = [0.5, 1.0, -1.0, 0.3, 0.8, 0.2];
    let target = narrow.fk(&q).unwrap();
    narrow.joints[0].limits = (-0.2, 0.2);
    match narrow.ik_all(&target) {
        Err(IkError::OutsideLimits {
            joint,
            excess,
            distance_m,
        }) => {
            assert_eq!(joint, 1);
            assert!(excess > 0.0);
            assert!(distance_m > 0.0 && distance_m < 1.0, "{distance_m}");
        }
        other => panic!("expected OutsideLimits, got {other:?}"),
    }
    let ur = builtin("ur10").unwrap();
    assert!(matches!(
        ur.ik_all(&DAffine3::from_translation(DVec3::new(0.0, 3.0, 0.0))),
        Err(IkError::Unreachable { .. })
    ));
    let _ = PI;
}
