//! The `gpcal` binary as a user runs it: one test binary (one link, one
//! optimised build), a module per family of commands.

mod bad_input;
mod calibrate;
mod common;
#[cfg(feature = "mpi")]
mod data_parallel;
mod eval_and_bench;
mod flags;
mod fleet;
mod islands;
mod kinematics;
mod output;
mod regress;
