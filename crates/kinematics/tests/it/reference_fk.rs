//! Forward kinematics against an independent toolbox's results
//! (`fixtures/*_fk.csv`, copied from shared/reference): every row to 1e-9.

use std::path::Path;

use glam::{DAffine3, DMat3, DVec3};
use gpcal_kinematics::{Joint, Robot, builtin};

const ROBOTS: [(&str, &str); 5] = [
    ("puma560", "puma560"),
    ("ur10", "ur10"),
    ("ur5", "ur5"),
    ("irb140", "irb140"),
    ("kr5", "kr5"),
];

fn rows(file: &str) -> Vec<Vec<f64>> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures")
        .join(file);
    let text = std::fs::read_to_string(&path).unwrap();
    text.lines()
        .skip(1)
        .map(|l| l.split(',').map(|v| v.trim().parse().unwrap()).collect())
        .collect()
}

/// The robot exactly as the fixture's DH table gives it.
fn robot_from_table(stem: &str) -> Robot {
    let joints = rows(&format!("{stem}_dh.csv"))
        .iter()
        .map(|r| Joint::revolute_dh(&format!("j{}", r[0]), r[1], r[2], r[3], r[4], (r[5], r[6])))
        .collect();
    Robot {
        name: stem.into(),
        source: "fixture".into(),
        joints,
        base: DAffine3::IDENTITY,
        tool: DAffine3::IDENTITY,
        masses: Default::default(),
    }
}

fn check_rows(robot: &Robot, stem: &str) {
    let fk = rows(&format!("{stem}_fk.csv"));
    assert_eq!(fk.len(), 200);
    for (i, r) in fk.iter().enumerate() {
        let pose = robot.fk(&r[..6]).unwrap();
        let want_p = DVec3::new(r[6], r[7], r[8]);
        let want_r = DMat3::from_cols(
            DVec3::new(r[9], r[12], r[15]),
            DVec3::new(r[10], r[13], r[16]),
            DVec3::new(r[11], r[14], r[17]),
        );
        let dp = (pose.translation - want_p).length();
        assert!(dp < 1e-9, "{stem} row {i}: position off by {dp:e} m");
        // Angle of the residual rotation R_want^T R_got, from its skew part
        // (acos of the trace loses half the digits near zero).
        let residual = want_r.transpose() * pose.matrix3;
        let skew = DVec3::new(
            residual.y_axis.z - residual.z_axis.y,
            residual.z_axis.x - residual.x_axis.z,
            residual.x_axis.y - residual.y_axis.x,
        );
        let trace = residual.x_axis.x + residual.y_axis.y + residual.z_axis.z;
        assert!(
            trace > 1.0,
            "{stem} row {i}: orientation off by more than 90 degrees"
        );
        let angle = (skew.length() / 2.0).asin();
        assert!(
            angle < 1e-9,
            "{stem} row {i}: orientation off by {angle:e} rad"
        );
    }
}

#[test]
fn fixture_tables_reproduce_every_reference_pose() {
    for (stem, _) in ROBOTS {
        check_rows(&robot_from_table(stem), stem);
    }
}

#[test]
fn builtin_robots_reproduce_every_reference_pose() {
    for (stem, name) in ROBOTS {
        let robot = builtin(name).unwrap();
        check_rows(&robot, stem);
        // And they carry the toolbox's limits, except UR arms, whose joints turn
        // +-360 degrees (the toolbox table simplifies to +-180).
        let table = robot_from_table(stem);
        for (a, b) in robot.joints.iter().zip(&table.joints) {
            if name.starts_with("ur") {
                assert_eq!(a.limits, (-std::f64::consts::TAU, std::f64::consts::TAU));
                continue;
            }
            assert!(
                (a.limits.0 - b.limits.0).abs() < 1e-9 && (a.limits.1 - b.limits.1).abs() < 1e-9,
                "{name} {}",
                a.name
            );
        }
    }
}
