#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| gpcal_calibrate::checks::calibration_model(data));
