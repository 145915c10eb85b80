//! The geometric Jacobian against central finite differences of fk.

use std::f64::consts::FRAC_PI_2;

use glam::{DAffine3, DMat3, DQuat, DVec3};
use gpcal_kinematics::{BUILTIN_NAMES, Geometry, Joint, JointKind, Robot, builtin};
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64Mcg;

/// Rotation vector of `r` (axis times angle).
fn rotation_vector(r: DMat3) -> DVec3 {
    let (axis, angle) = DQuat::from_mat3(&r).to_axis_angle();
    axis * angle
}

fn check(robot: &Robot, q: &[f64]) {
    let jacobian = robot.jacobian(q).unwrap();
    let h = 1e-6;
    let base = robot.fk(q).unwrap();
    for i in 0..robot.dof() {
        let mut plus = q.to_vec();
        let mut minus = q.to_vec();
        plus[i] += h;
        minus[i] -= h;
        let (tp, tm) = (robot.fk(&plus).unwrap(), robot.fk(&minus).unwrap());
        let linear = (tp.translation - tm.translation) / (2.0 * h);
        let angular = (rotation_vector(tp.matrix3 * base.matrix3.transpose())
            - rotation_vector(tm.matrix3 * base.matrix3.transpose()))
            / (2.0 * h);
        let column = jacobian.columns[i];
        for k in 0..3 {
            assert!(
                (column[k] - linear[k]).abs() < 1e-7,
                "{} joint {i} linear {k}: {} vs {}",
                robot.name,
                column[k],
                linear[k]
            );
            assert!(
                (column[3 + k] - angular[k]).abs() < 1e-7,
                "{} joint {i} angular {k}",
                robot.name
            );
        }
    }
}

fn random_q(robot: &Robot, rng: &mut Pcg64Mcg) -> Vec<f64> {
    robot
        .joints
        .iter()
        .map(|j| rng.random_range(j.limits.0..j.limits.1))
        .collect()
}

#[test]
fn builtin_jacobians_match_finite_differences() {
    let mut rng = Pcg64Mcg::seed_from_u64(4);
    for name in BUILTIN_NAMES {
        let mut robot = builtin(name).unwrap();
        robot.tool = DAffine3::from_translation(DVec3::new(0.01, -0.02, 0.1));
        robot.base =
            DAffine3::from_rotation_z(0.3) * DAffine3::from_translation(DVec3::new(0.5, 0.1, 0.2));
        for _ in 0..50 {
            let q = random_q(&robot, &mut rng);
            check(&robot, &q);
        }
    }
}

#[test]
fn every_geometry_and_prismatic_joints_match_finite_differences() {
    let joint = |kind, geometry, direction| Joint {
        name: "j".into(),
        kind,
        geometry,
        offset: 0.1,
        direction,
        limits: (-2.0, 2.0),
    };
    let robot = Robot {
        name: "mixed".into(),
        source: "test".into(),
        joints: vec![
            joint(
                JointKind::Revolute,
                Geometry::Dh {
                    d: 0.3,
                    a: 0.1,
                    alpha: FRAC_PI_2,
                },
                1.0,
            ),
            joint(
                JointKind::Revolute,
                Geometry::Hayati {
                    d: 0.0,
                    a: 0.4,
                    alpha: 0.0,
                    beta: 0.01,
                },
                -1.0,
            ),
            joint(
                JointKind::Prismatic,
                Geometry::ModifiedDh {
                    a: 0.05,
                    alpha: -FRAC_PI_2,
                    d: 0.2,
                },
                1.0,
            ),
            joint(
                JointKind::Revolute,
                Geometry::Origin {
                    origin: DAffine3::from_translation(DVec3::new(0.0, 0.1, 0.2))
                        * DAffine3::from_rotation_x(0.4),
                    axis: DVec3::new(0.0, 0.6, 0.8),
                },
                1.0,
            ),
            joint(
                JointKind::Revolute,
                Geometry::ModifiedDh {
                    a: 0.0,
                    alpha: FRAC_PI_2,
                    d: 0.1,
                },
                1.0,
            ),
            joint(
                JointKind::Prismatic,
                Geometry::Origin {
                    origin: DAffine3::from_rotation_y(0.2),
                    axis: DVec3::X,
                },
                -1.0,
            ),
        ],
        base: DAffine3::IDENTITY,
        tool: DAffine3::from_translation(DVec3::new(0.0, 0.0, 0.05)),
        masses: Default::default(),
    };
    let mut rng = Pcg64Mcg::seed_from_u64(5);
    for _ in 0..100 {
        let q = random_q(&robot, &mut rng);
        check(&robot, &q);
    }
}

#[test]
fn wrong_joint_counts_and_non_finite_values_are_errors() {
    let robot = builtin("ur5").unwrap();
    assert_eq!(
        robot.fk(&[0.0; 5]).unwrap_err().to_string(),
        "robot `UR5` has 6 joints, but 5 joint values were given"
    );
    assert!(robot.fk(&[0.0, 0.0, f64::NAN, 0.0, 0.0, 0.0]).is_err());
    assert_eq!(robot.fk_batch(&[0.0; 12]).unwrap().len(), 2);
    assert!(robot.fk_batch(&[0.0; 13]).is_err());
}
