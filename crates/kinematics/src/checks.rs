//! The properties the robot-description fuzz targets check, as plain
//! functions: `fuzz/` calls them on arbitrary bytes and `tests/fuzz_corpus.rs`
//! replays the committed corpora through them. Each panics when its property fails.

use crate::robot::Robot;

/// Joint values to compare two descriptions of one robot at: zero, and a spread.
fn probes(robot: &Robot) -> Vec<Vec<f64>> {
    let middle: Vec<f64> = robot
        .joints
        .iter()
        .map(|j| 0.5 * (j.limits.0 + j.limits.1))
        .collect();
    let spread: Vec<f64> = robot
        .joints
        .iter()
        .enumerate()
        .map(|(i, j)| j.limits.0 + (j.limits.1 - j.limits.0) * (0.2 + 0.6 * (i % 3) as f64 / 2.0))
        .collect();
    vec![vec![0.0; robot.dof()], middle, spread]
}

/// Whether two robots put the tool at the same place for every probe
/// (`tolerance` relative to the size of the poses).
fn same_kinematics(a: &Robot, b: &Robot, tolerance: f64) -> bool {
    probes(a).iter().all(|q| {
        let (pa, pb) = (a.fk(q).expect("probe fits"), b.fk(q).expect("probe fits"));
        let scale = 1.0 + pa.translation.length();
        (pa.translation - pb.translation).length() <= tolerance * scale
            && pa.matrix3.abs_diff_eq(pb.matrix3, tolerance * scale)
    })
}

/// A loaded robot's forward kinematics is finite at every probe.
fn finite(robot: &Robot) {
    for q in probes(robot) {
        let pose = robot.fk(&q).expect("probe fits the robot");
        assert!(
            pose.translation.is_finite() && pose.matrix3.is_finite(),
            "{q:?}"
        );
    }
}

/// Arbitrary bytes as a TOML description: never panics; a description that
/// loads has finite kinematics and reads back from its own TOML unchanged.
pub fn robot_toml(bytes: &[u8]) {
    let text = String::from_utf8_lossy(bytes);
    let Ok(robot) = Robot::from_toml(&text, "fuzz.toml") else {
        return;
    };
    finite(&robot);
    let written = robot.to_toml();
    let back = Robot::from_toml(&written, "back.toml")
        .unwrap_or_else(|e| panic!("written TOML does not read back: {e}\n{written}"));
    // Frames are stored as roll, pitch, yaw, so they agree to rounding; every
    // other number reads back bit for bit.
    for (a, b) in robot.joints.iter().zip(&back.joints) {
        if !matches!(a.geometry, crate::link::Geometry::Origin { .. }) {
            assert_eq!(a, b, "{written}");
        }
    }
    assert!(same_kinematics(&robot, &back, 1e-12), "{written}");
}

/// Arbitrary bytes as URDF: never panics or hangs; a chain that loads has
/// finite kinematics and reads back from its own URDF to the same motion.
pub fn robot_urdf(bytes: &[u8]) {
    let text = String::from_utf8_lossy(bytes);
    let Ok(robot) = Robot::from_urdf(&text, "fuzz.urdf", None) else {
        return;
    };
    finite(&robot);
    let written = robot.to_urdf();
    let back = Robot::from_urdf(&written, "back.urdf", None)
        .unwrap_or_else(|e| panic!("written URDF does not read back: {e}\n{written}"));
    assert_eq!(back.dof(), robot.dof());
    assert!(same_kinematics(&robot, &back, 1e-9), "{written}");
}
