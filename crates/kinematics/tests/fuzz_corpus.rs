//! Replays the robot-description fuzz corpora through the fuzz targets' checks on stable.

use std::fs;
use std::path::Path;

fn replay(target: &str, check: fn(&[u8])) {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../fuzz/corpus")
        .join(target);
    let mut count = 0;
    for entry in fs::read_dir(&dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display())) {
        check(&fs::read(entry.unwrap().path()).unwrap());
        count += 1;
    }
    assert!(count > 0, "no corpus files in {}", dir.display());
}

#[test]
fn robot_toml_corpus() {
    replay("robot_toml", gpcal_kinematics::checks::robot_toml);
}

#[test]
fn robot_urdf_corpus() {
    replay("robot_urdf", gpcal_kinematics::checks::robot_urdf);
}
