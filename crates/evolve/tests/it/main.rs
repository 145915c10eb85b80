//! gpcal-evolve's integration tests, one binary (each file a module: one link, one run).

mod checkpoint;
mod engine;
mod fuzz_corpus;
mod operators_keep_programs_valid;
mod regression_front;
mod row_weights;
mod sharded;
mod sharded_regression;
