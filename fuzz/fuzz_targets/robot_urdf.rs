#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| gpcal_kinematics::checks::robot_urdf(data));
