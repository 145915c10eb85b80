//! Built-in robots with their nominal parameters and where each table comes from.

use std::f64::consts::{FRAC_PI_2, PI, TAU};

use glam::DAffine3;

use crate::link::Joint;
use crate::mass::{LinkMass, Masses};
use crate::robot::Robot;

/// Names accepted by [`builtin`].
pub const BUILTIN_NAMES: [&str; 7] = [
    "puma560", "ur5", "ur10", "irb120", "irb140", "kr5", "kr6r700",
];

/// A built-in robot by name (case-insensitive; `-` and `_` ignored).
pub fn builtin(name: &str) -> Option<Robot> {
    let key: String = name
        .chars()
        .filter(|c| *c != '-' && *c != '_')
        .collect::<String>()
        .to_lowercase();
    let deg = |v: f64| v.to_radians();
    // (d, a, alpha, offset, qmin, qmax) per joint, standard DH.
    let (label, source, table): (&str, &str, Vec<[f64; 6]>) = match key.as_str() {
        "puma560" => (
            "Puma 560",
            "Corke, Robotics Toolbox (mdl_puma560), standard DH; as in shared/reference/puma560_dh.csv",
            vec![
                [0.67183, 0.0, FRAC_PI_2, 0.0, deg(-160.0), deg(160.0)],
                [0.0, 0.4318, 0.0, 0.0, deg(-45.0), deg(225.0)],
                [0.15005, 0.0203, -FRAC_PI_2, 0.0, deg(-225.0), deg(45.0)],
                [0.4318, 0.0, FRAC_PI_2, 0.0, deg(-110.0), deg(170.0)],
                [0.0, 0.0, -FRAC_PI_2, 0.0, deg(-100.0), deg(100.0)],
                [0.0, 0.0, 0.0, 0.0, deg(-266.0), deg(266.0)],
            ],
        ),
        "ur5" => (
            "UR5",
            "Universal Robots DH parameters (UR5, CB-series), standard DH, as in shared/reference/ur5_dh.csv; limits +-360 deg from the UR datasheet (the toolbox table has +-180)",
            vec![
                [0.089459, 0.0, FRAC_PI_2, 0.0, -TAU, TAU],
                [0.0, -0.425, 0.0, 0.0, -TAU, TAU],
                [0.0, -0.39225, 0.0, 0.0, -TAU, TAU],
                [0.10915, 0.0, FRAC_PI_2, 0.0, -TAU, TAU],
                [0.09465, 0.0, -FRAC_PI_2, 0.0, -TAU, TAU],
                [0.0823, 0.0, 0.0, 0.0, -TAU, TAU],
            ],
        ),
        "ur10" => (
            "UR10",
            "Universal Robots DH parameters (UR10, CB-series), standard DH, as in shared/reference/ur10_dh.csv; limits +-360 deg from the UR datasheet (the toolbox table has +-180)",
            vec![
                [0.1273, 0.0, FRAC_PI_2, 0.0, -TAU, TAU],
                [0.0, -0.612, 0.0, 0.0, -TAU, TAU],
                [0.0, -0.5723, 0.0, 0.0, -TAU, TAU],
                [0.163941, 0.0, FRAC_PI_2, 0.0, -TAU, TAU],
                [0.1157, 0.0, -FRAC_PI_2, 0.0, -TAU, TAU],
                [0.0922, 0.0, 0.0, 0.0, -TAU, TAU],
            ],
        ),
        "irb120" => (
            "ABB IRB 120",
            "ABB IRB 120 product specification dimensions (290, 270, 70, 302, 72 mm) and axis ranges, standard DH",
            vec![
                [0.29, 0.0, -FRAC_PI_2, 0.0, deg(-165.0), deg(165.0)],
                [0.0, 0.27, 0.0, -FRAC_PI_2, deg(-110.0), deg(110.0)],
                [0.0, 0.07, -FRAC_PI_2, 0.0, deg(-110.0), deg(70.0)],
                [0.302, 0.0, FRAC_PI_2, 0.0, deg(-160.0), deg(160.0)],
                [0.0, 0.0, -FRAC_PI_2, 0.0, deg(-120.0), deg(120.0)],
                [0.072, 0.0, 0.0, 0.0, deg(-400.0), deg(400.0)],
            ],
        ),
        "irb140" => (
            "ABB IRB 140",
            "Corke, Robotics Toolbox (mdl_irb140), standard DH; as in shared/reference/irb140_dh.csv",
            vec![
                [0.352, 0.07, -FRAC_PI_2, 0.0, -PI, PI],
                [0.0, 0.36, 0.0, 0.0, deg(-100.0), deg(100.0)],
                [0.0, 0.0, -FRAC_PI_2, 0.0, deg(-220.0), deg(60.0)],
                [0.38, 0.0, FRAC_PI_2, 0.0, deg(-200.0), deg(200.0)],
                [0.0, 0.0, -FRAC_PI_2, 0.0, deg(-120.0), deg(120.0)],
                [0.065, 0.0, 0.0, 0.0, deg(-400.0), deg(400.0)],
            ],
        ),
        "kr5" => (
            "KUKA KR5",
            "Corke, Robotics Toolbox (mdl_KR5), standard DH; as in shared/reference/kr5_dh.csv",
            vec![
                [0.4, 0.18, -FRAC_PI_2, 0.0, deg(-155.0), deg(155.0)],
                [0.0, 0.6, 0.0, 0.0, deg(-180.0), deg(65.0)],
                [0.0, 0.12, FRAC_PI_2, 0.0, deg(-15.0), deg(158.0)],
                [-0.62, 0.0, -FRAC_PI_2, 0.0, deg(-350.0), deg(350.0)],
                [0.0, 0.0, FRAC_PI_2, 0.0, deg(-130.0), deg(130.0)],
                [-0.115, 0.0, PI, 0.0, deg(-350.0), deg(350.0)],
            ],
        ),
        "kr6r700" => (
            "KUKA KR6 R700 sixx",
            "KUKA KR AGILUS sixx specification dimensions (400, 25, 315, 35, 365, 80 mm) and axis ranges, standard DH",
            vec![
                [0.4, 0.025, -FRAC_PI_2, 0.0, deg(-170.0), deg(170.0)],
                [0.0, 0.315, 0.0, 0.0, deg(-190.0), deg(45.0)],
                [0.0, 0.035, -FRAC_PI_2, 0.0, deg(-120.0), deg(156.0)],
                [0.365, 0.0, FRAC_PI_2, 0.0, deg(-185.0), deg(185.0)],
                [0.0, 0.0, -FRAC_PI_2, 0.0, deg(-120.0), deg(120.0)],
                [0.08, 0.0, 0.0, 0.0, deg(-350.0), deg(350.0)],
            ],
        ),
        _ => return None,
    };
    let joints = table
        .iter()
        .enumerate()
        .map(|(i, &[d, a, alpha, offset, lo, hi])| {
            Joint::revolute_dh(&format!("j{}", i + 1), d, a, alpha, offset, (lo, hi))
        })
        .collect();
    let mut robot = Robot {
        name: label.to_string(),
        source: source.to_string(),
        joints,
        base: DAffine3::IDENTITY,
        tool: DAffine3::IDENTITY,
        masses: Masses::default(),
    };
    let (links, from) = link_masses(&key, &robot);
    robot.masses.links = Some(links);
    robot.source = format!("{}; masses: {from}", robot.source);
    Some(robot)
}

/// The built-ins' link masses: published dynamic parameters for the Puma 560
/// and the UR arms; for the others the datasheet total split over the links.
fn link_masses(key: &str, robot: &Robot) -> (Vec<LinkMass>, String) {
    let table = |masses: [f64; 6], coms: [[f64; 3]; 6]| -> Vec<LinkMass> {
        masses
            .iter()
            .zip(coms)
            .map(|(&mass_kg, com_m)| LinkMass { mass_kg, com_m })
            .collect()
    };
    match key {
        "puma560" => (
            table(
                [0.0, 17.4, 4.8, 0.82, 0.34, 0.09],
                [
                    [0.0, 0.0, 0.0],
                    [-0.3638, 0.006, 0.2275],
                    [-0.0203, -0.0141, 0.070],
                    [0.0, 0.019, 0.0],
                    [0.0, 0.0, 0.0],
                    [0.0, 0.0, 0.032],
                ],
            ),
            "Armstrong, Khatib, Burdick 1986 (as in Corke's mdl_puma560)".into(),
        ),
        "ur10" => (
            table(
                [7.1, 12.7, 4.27, 2.0, 2.0, 0.365],
                [
                    [0.021, 0.0, 0.027],
                    [0.38, 0.0, 0.158],
                    [0.24, 0.0, 0.068],
                    [0.0, 0.007, 0.018],
                    [0.0, 0.007, 0.018],
                    [0.0, 0.0, -0.026],
                ],
            ),
            "Universal Robots published dynamics (UR10, CB-series)".into(),
        ),
        "ur5" => (
            table(
                [3.7, 8.393, 2.275, 1.219, 1.219, 0.1879],
                [
                    [0.0, -0.02561, 0.00193],
                    [0.2125, 0.0, 0.11336],
                    [0.15, 0.0, 0.0265],
                    [0.0, -0.0018, 0.01634],
                    [0.0, 0.0018, 0.01634],
                    [0.0, 0.0, -0.001159],
                ],
            ),
            "Universal Robots published dynamics (UR5, CB-series)".into(),
        ),
        _ => {
            let total = match key {
                "irb120" => 25.0,
                "irb140" => 98.0,
                "kr5" => 127.0,
                "kr6r700" => 50.0,
                _ => 30.0,
            };
            (
                approximate(robot, total),
                format!("approximate: {total} kg datasheet total split over the links"),
            )
        }
    }
}

/// Total mass split 35/25/20/10/6/4 % over the first six links (evenly beyond),
/// each centre of mass halfway back along the link's common normal.
fn approximate(robot: &Robot, total_kg: f64) -> Vec<LinkMass> {
    const SHARE: [f64; 6] = [0.35, 0.25, 0.2, 0.1, 0.06, 0.04];
    let n = robot.joints.len();
    robot
        .joints
        .iter()
        .enumerate()
        .map(|(i, joint)| {
            let share = if n == 6 { SHARE[i] } else { 1.0 / n as f64 };
            let a = match joint.geometry {
                crate::link::Geometry::Dh { a, .. } | crate::link::Geometry::Hayati { a, .. } => a,
                _ => 0.0,
            };
            LinkMass {
                mass_kg: total_kg * share,
                com_m: [-0.5 * a, 0.0, 0.0],
            }
        })
        .collect()
}
