//! # gpcal-evolve: genetic programming on flat postfix bytecode
//!
//! Genomes are the VM's [`Program`](gpcal_vm::Program)s: a postfix array plus a
//! constant pool. Every operator works on the flat arrays, using the VM's
//! subtree extents ([`gpcal_vm::structure`]): a subtree is a contiguous slice,
//! so crossover and mutation are slice splices, never pointer surgery.
//!
//! ```text
//! PrimitiveSet + Limits ──creator──▶ initial programs
//! parents ──crossover / mutation──▶ children (always valid, within Limits)
//! ```
//!
//! Start reading at [`regression`] (symbolic regression as an application:
//! a problem from a table, settings, [`regression::fit`]) or at the loop in
//! `algorithm.rs` ([`run`], [`run_resumable`]); `docs/architecture.md` maps
//! every file. Runs are reproducible for any thread count: every random draw
//! comes from a stream named by (seed, generation, index) ([`streams`]).
//!
//! ```
//! use gpcal_evolve::{Limits, PrimitiveSet, creator, crossover};
//! use gpcal_vm::Op;
//! use rand::SeedableRng;
//!
//! let set = PrimitiveSet::new(&[Op::Add, Op::Mul, Op::Sin], 2);
//! let limits = Limits { max_length: 30, max_depth: 8 };
//! let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(1);
//! let a = creator::ptc2(&mut rng, &set, &limits, 15);
//! let b = creator::ptc2(&mut rng, &set, &limits, 9);
//! let child = crossover::subtree(&mut rng, &a, &b, &limits);
//! assert!(child.validate(2).is_ok() && child.len() <= 30);
//! ```

mod algorithm;
mod breeding;
pub mod checks;
pub mod config;
pub mod evaluation;
pub mod front;
mod individual;
pub mod islands;
pub mod local_search;
pub mod model;
pub mod multi;
pub mod operators;
pub mod persistence;
pub mod primitives;
pub mod regression;
mod reinsertion;
pub mod search_settings;
pub mod shards;
pub mod streams;
pub mod throughput;

pub use algorithm::{
    EngineError, GenerationStats, RunState, RunSummary, run, run_resumable, run_sharded,
};
pub use config::{
    Config, ConfigError, MAX_LOCAL_SEARCH_ITERATIONS, PoleCheck, Replacement, StopSignal,
    time_limit,
};
pub use evaluation::{Metric, fitness, intervals, sampled_poles};
pub use front::ParetoFront;
pub use individual::Individual;
pub use model::{Model, Scores, scores};
pub use multi::{run_targets, run_targets_each, run_targets_observed};
pub use operators::creator::Initialisation;
pub use operators::mutation::Mutation;
pub use operators::{creator, crossover, mutation, selection};
pub use persistence::{checkpoint, model_file, run_settings};
pub use primitives::{Constants, Limits, PrimitiveSet};
pub use search_settings::{Init, Precision, SearchSettings};
