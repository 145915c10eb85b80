#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| gpcal_table::checks::read_csv_bytes(data));
