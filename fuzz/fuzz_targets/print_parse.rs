#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| gpcal_vm::checks::print_parse_round_trip(data));
