//! gpcal-table's integration tests, one binary (each file a module: one link, one run).

mod fuzz_corpus;
mod round_trip;
