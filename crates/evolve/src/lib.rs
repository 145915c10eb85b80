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
//! Status: initialisation (grow, full, ramped half-and-half, PTC2; generation
//! 0 by ramped half-and-half or by PTC2 with uniform lengths), variation
//! operators (subtree crossover; subtree, point, hoist, insert, remove and
//! constant mutation), fitness (MSE, RMSE, MAE, NMSE, R^2, linear scaling), tournament
//! selection with parsimony, a generational loop with elitism and budgets that
//! is reproducible for any thread count, a Pareto front of accuracy against
//! length, weighted leaves (`w * x`, one node) for the local search to scale,
//! Levenberg-Marquardt local search on constants (exact VM Jacobians, on all
//! rows or a fixed sample of them),
//! generational, steady-state and keep-best replacement, pole checks (interval
//! arithmetic over the data's box, or sampling rows and box points), sampled rows, checkpoints with
//! exact resume (refused when the run's settings or data differ), and multi-target runs in parallel (over one dataset, or one
//! per target when each output reads its own inputs).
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
pub mod local_search;
pub mod model;
pub mod multi;
pub mod operators;
pub mod persistence;
pub mod primitives;
pub mod regression;
mod reinsertion;
pub mod streams;

pub use algorithm::{EngineError, GenerationStats, RunState, RunSummary, run, run_resumable};
pub use config::{Config, ConfigError, MAX_LOCAL_SEARCH_ITERATIONS, PoleCheck, Replacement};
pub use evaluation::{Metric, fitness, intervals, sampled_poles};
pub use front::ParetoFront;
pub use individual::Individual;
pub use model::{Model, Scores, scores};
pub use multi::{run_targets, run_targets_each};
pub use operators::creator::Initialisation;
pub use operators::mutation::Mutation;
pub use operators::{creator, crossover, mutation, selection};
pub use persistence::{checkpoint, model_file, run_settings};
pub use primitives::{Constants, Limits, PrimitiveSet};
