#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| gpcal_evolve::checks::checkpoint_decode_and_resume(data));
