//! gpcal-calibrate's integration tests, one binary (each file a module: one link, one run).

mod cell;
mod commands;
mod comparison;
mod corrections;
mod estimate;
mod export;
mod fuzz_corpus;
mod ipa_ur10;
mod markers;
mod parametric;
mod planning;
mod reregistration;
mod round_trip;
mod simulate;
