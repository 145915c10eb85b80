//! The flags every GP search takes, shared by `regress` and `calibrate`
//! (each sets its own defaults where they differ: see
//! `gpcal_evolve::SearchSettings`).

use anyhow::Result;
use clap::Args;
use gpcal_evolve::{Init, SearchSettings};

use super::gp_flags::{self, OnOff};

#[derive(Args)]
pub struct SearchArgs {
    /// Programs in a population (per output, for calibration layers).
    #[arg(long, default_value_t = 1000)]
    pub population: usize,
    /// Longest program, in nodes.
    #[arg(long, default_value_t = 50)]
    pub max_length: usize,
    #[arg(long, default_value_t = 12)]
    pub max_depth: usize,
    #[arg(long, default_value_t = 5)]
    pub tournament: usize,
    /// How generation 0 is built: ptc2 (lengths uniform from 1 to
    /// --init-max-length, as Operon starts) or ramped (Koza's ramped
    /// half-and-half, depths 2 to --max-depth).
    #[arg(long, value_enum, default_value = "ptc2")]
    pub init: Init,
    /// Longest program of generation 0 with --init ptc2.
    #[arg(long, default_value_t = 20)]
    pub init_max_length: usize,
    /// The mutations a mutated child gets one of, drawn uniformly:
    /// subtree, point, hoist, insert, remove, constant.
    #[arg(long, value_delimiter = ',', default_value = gp_flags::ALL_MUTATIONS)]
    pub mutations: Vec<String>,
    /// New variables enter as weighted leaves `w * x` (one node, as
    /// Operon's), which local search scales and mutation moves.
    #[arg(long, value_enum, default_value = "on")]
    pub weighted_variables: OnOff,
    /// Seed of the evolution (the same seed gives the same result on any thread count).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Wall-clock budget in seconds, checked between generations (per
    /// output and search for calibration layers); results then depend on
    /// the machine's speed.
    #[arg(long)]
    pub time_limit: Option<f64>,
    /// Levenberg-Marquardt iterations on the constants of each new program
    /// (one trial step each, accepted or not, as in Ceres' TinySolver; exact
    /// Jacobians from the VM; 0 turns local search off).
    #[arg(long, default_value_t = 0)]
    pub local_search_iterations: usize,
    /// Probability that a new program gets local search.
    #[arg(long, default_value_t = 1.0)]
    pub local_search_probability: f64,
    /// Rows each local-search Jacobian is taken on: a fixed random sample of
    /// the training rows, when there are more (0 = all). Trial steps are
    /// still accepted on all training rows. The normal equations cost rows x
    /// constants^2, and a sample estimates them as well as all (the same
    /// accuracy for a fraction of the cost).
    #[arg(long, default_value_t = 5_000)]
    pub local_search_rows: usize,
}

impl SearchArgs {
    pub fn settings(&self) -> Result<SearchSettings> {
        Ok(SearchSettings {
            population: self.population,
            max_length: self.max_length,
            max_depth: self.max_depth,
            tournament: self.tournament,
            init: self.init,
            init_max_length: self.init_max_length,
            mutations: gp_flags::mutations(&self.mutations)?,
            weighted_variables: self.weighted_variables.on(),
            seed: self.seed,
            time_limit: super::time_limit("--time-limit", self.time_limit)?,
            local_search_iterations: self.local_search_iterations,
            local_search_probability: self.local_search_probability,
            local_search_rows: self.local_search_rows,
        })
    }
}
