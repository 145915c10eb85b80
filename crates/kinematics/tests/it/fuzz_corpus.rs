//! Replays the robot-description fuzz corpora through the fuzz targets' checks on stable.

use std::path::Path;

fn replay(target: &str, check: fn(&[u8])) {
    let corpus = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fuzz/corpus");
    gpcal_vm::checks::replay_corpus(&corpus.join(target), check);
}

#[test]
fn robot_toml_corpus() {
    replay("robot_toml", gpcal_kinematics::checks::robot_toml);
}

#[test]
fn robot_urdf_corpus() {
    replay("robot_urdf", gpcal_kinematics::checks::robot_urdf);
}
