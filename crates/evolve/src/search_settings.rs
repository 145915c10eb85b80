//! The settings every GP search takes, whatever it fits: symbolic regression
//! (`regression::RegressionSettings`) and the calibration's evolved layers
//! both hold one, so each is spelt, defaulted and written into a [`Config`]
//! in one place.

use std::time::Duration;

use crate::config::Config;
use crate::local_search::LocalSearch;
use crate::operators::creator::Initialisation;
use crate::operators::mutation::Mutation;
use crate::primitives::Limits;

/// The floating-point type a search evaluates its programs in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum Precision {
    /// Twice the SIMD lanes of f64.
    F32,
    F64,
}

/// How generation 0 is built.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum Init {
    /// Lengths uniform from 1 to `init_max_length`, as Operon starts.
    Ptc2,
    /// Koza's ramped half-and-half, depths 2 to `max_depth`.
    Ramped,
}

impl Init {
    /// The engine's initialisation, PTC2 up to `max_length` nodes.
    pub fn initialisation(self, max_length: usize) -> Initialisation {
        match self {
            Init::Ptc2 => Initialisation::Ptc2 { max_length },
            Init::Ramped => Initialisation::RampedHalfAndHalf,
        }
    }
}

/// What a search is: its size, its programs' limits, how it starts and
/// varies, its seed and budget, and its local search.
#[derive(Clone, Debug, PartialEq)]
pub struct SearchSettings {
    pub population: usize,
    pub max_length: usize,
    pub max_depth: usize,
    pub tournament: usize,
    pub init: Init,
    /// Longest program of generation 0 with [`Init::Ptc2`].
    pub init_max_length: usize,
    /// The mutations a mutated child gets one of.
    pub mutations: Vec<Mutation>,
    /// New variables enter as weighted leaves `w * x` (Operon's).
    pub weighted_variables: bool,
    pub seed: u64,
    /// Wall-clock budget (makes results depend on machine speed).
    pub time_limit: Option<Duration>,
    /// Levenberg-Marquardt iterations on each new program's constants (0: off).
    pub local_search_iterations: usize,
    /// Chance that a new program gets the local search.
    pub local_search_probability: f64,
    /// Rows each local-search Jacobian is taken on: a fixed random sample of
    /// the training rows, when there are more (0: all). Trial steps are still
    /// accepted on all of them.
    pub local_search_rows: usize,
}

impl Default for SearchSettings {
    /// Symbolic regression's defaults (`gpcal regress`); a calibration layer
    /// changes what [`SearchSettings::calibration`] says.
    fn default() -> Self {
        SearchSettings {
            population: 1000,
            max_length: 50,
            max_depth: 12,
            tournament: 5,
            init: Init::Ptc2,
            init_max_length: 20,
            mutations: Mutation::ALL.to_vec(),
            weighted_variables: true,
            seed: 1,
            time_limit: None,
            local_search_iterations: 0,
            local_search_probability: 1.0,
            local_search_rows: 5_000,
        }
    }
}

impl SearchSettings {
    /// The calibration layers' defaults: longer programs, ramped
    /// half-and-half (what their figures were measured with), and local
    /// search on, which real data needs. Calibrations run dozens of searches
    /// on a few hundred rows, where the local search is nearly all the cost:
    /// its Jacobians on a sample of 256 rows leave the same accuracy (a
    /// population of 500 would halve the time again, but on the demo twin's
    /// 200 poses it left the hybrid 40 % and the paper's method 30 % less
    /// accurate).
    pub fn calibration() -> Self {
        SearchSettings {
            max_length: 60,
            init: Init::Ramped,
            local_search_iterations: 10,
            local_search_rows: 256,
            ..SearchSettings::default()
        }
    }

    /// Whether new programs get local search at all.
    pub fn local_search(&self) -> bool {
        self.local_search_iterations > 0 && self.local_search_probability > 0.0
    }

    /// Writes these into `config`: population, limits, tournament,
    /// generation 0, mutations, seed, time limit and local search.
    pub fn apply_to(&self, config: &mut Config) {
        config.limits = Limits {
            max_length: self.max_length,
            max_depth: self.max_depth,
        };
        config.population_size = self.population;
        config.tournament_size = self.tournament;
        config.initialisation = self.init.initialisation(self.init_max_length);
        config.mutations = self.mutations.clone();
        config.seed = self.seed;
        config.time_limit = self.time_limit;
        config.local_search = (self.local_search_iterations > 0).then_some(LocalSearch {
            iterations: self.local_search_iterations,
            probability: self.local_search_probability,
            jacobian_rows: (self.local_search_rows > 0).then_some(self.local_search_rows),
        });
    }
}
