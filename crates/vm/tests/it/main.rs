//! gpcal-vm's integration tests, one binary (each file a module: one link, one run).

mod common;
mod export_compiles;
mod folding_keeps_values;
mod fuzz_corpus;
mod infix_round_trip;
mod population_is_deterministic;
mod vm_matches_reference;
