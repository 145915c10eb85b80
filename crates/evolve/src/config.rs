//! The settings of one run ([`Config`]), their named presets and their
//! validation, and the choices they make (pole check, replacement).

use thiserror::Error;

use crate::evaluation::Metric;
use crate::evaluation::program_log::ProgramLog;
use crate::local_search::LocalSearch;
use crate::operators::creator::Initialisation;
use crate::operators::mutation::Mutation;
use crate::primitives::{Limits, PrimitiveSet};

/// Settings of one run.
#[derive(Clone, Debug)]
pub struct Config {
    pub set: PrimitiveSet,
    pub limits: Limits,
    pub population_size: usize,
    pub generations: usize,
    pub tournament_size: usize,
    /// The best `elitism` individuals pass unchanged into the next generation.
    pub elitism: usize,
    pub crossover_probability: f64,
    /// Probability that a child is mutated (by one of `mutations`).
    pub mutation_probability: f64,
    /// The mutations a mutated child is given one of, drawn uniformly (in
    /// [`Mutation::ALL`]'s order, so the set, not how it was listed, decides
    /// the run); empty: none.
    pub mutations: Vec<Mutation>,
    pub metric: Metric,
    pub linear_scaling: bool,
    pub seed: u64,
    /// Stop once the best fitness is at or below this.
    pub target_fitness: Option<f64>,
    /// Stop before a generation that would take the evaluation count past this.
    pub max_evaluations: Option<u64>,
    /// Stop after this much wall-clock time (checked between generations). The
    /// only setting that makes a run depend on the machine's speed.
    pub time_limit: Option<std::time::Duration>,
    /// Raised from outside the run (Ctrl-C in an interactive caller): the
    /// run ends after the current generation, with its best so far. Clones
    /// of a config share it, so one signal stops every run made from them.
    pub stop: StopSignal,
    /// Levenberg-Marquardt on the constants of new individuals (Lamarckian).
    pub local_search: Option<LocalSearch>,
    /// Score each generation on this many rows drawn afresh (seeded by the
    /// generation), instead of every row: large data at a fraction of the cost.
    pub sample_rows: Option<usize>,
    pub replacement: Replacement,
    /// How generation 0 is built.
    pub initialisation: Initialisation,
    /// Give the worst fitness to programs with a pole inside the box the
    /// data spans: protected division answers there with values no row checked.
    pub pole_check: PoleCheck,
    /// Record every evaluated program here (benchmarks: the interpreter's
    /// time on a run's own programs); `None` in runs that only evolve.
    pub program_log: Option<ProgramLog>,
}

impl Config {
    /// Defaults in the spirit of Koza's and Operon's: population 1000, 20
    /// generations, tournament 5, crossover 0.9, mutation 0.25, elitism 1, MSE
    /// with linear scaling.
    pub fn new(set: PrimitiveSet, limits: Limits) -> Self {
        Config {
            set,
            limits,
            population_size: 1000,
            generations: 20,
            tournament_size: 5,
            elitism: 1,
            crossover_probability: 0.9,
            mutation_probability: 0.25,
            mutations: Mutation::ALL.to_vec(),
            metric: Metric::Mse,
            linear_scaling: true,
            seed: 1,
            target_fitness: None,
            max_evaluations: None,
            time_limit: None,
            stop: StopSignal::default(),
            local_search: None,
            sample_rows: None,
            replacement: Replacement::Generational,
            initialisation: Initialisation::RampedHalfAndHalf,
            pole_check: PoleCheck::Off,
            program_log: None,
        }
    }
}

impl Config {
    /// The profile `gpcal regress` runs (and [`crate::regression`]'s
    /// defaults): lengths to 50 and depths to 12, generation 0 by PTC2 up to
    /// 20 nodes, keep-best replacement, programs with a sampled pole refused.
    /// These gave the best medians on the symbolic-regression benchmarks.
    pub fn regression(set: PrimitiveSet) -> Self {
        Config {
            replacement: Replacement::KeepBest,
            pole_check: PoleCheck::Sample,
            initialisation: Initialisation::Ptc2 { max_length: 20 },
            ..Config::new(
                set,
                Limits {
                    max_length: 50,
                    max_depth: 12,
                },
            )
        }
    }

    /// The profile the calibration layers run: [`Config::new`]'s
    /// generational loop from ramped half-and-half without a pole check.
    /// Their inputs are bounded joint features and their programs are chosen
    /// on held-out poses, which is what the calibration figures were measured with.
    pub fn calibration(set: PrimitiveSet, limits: Limits) -> Self {
        Config::new(set, limits)
    }
}

/// Most Levenberg-Marquardt iterations per program: they converge in tens,
/// and each iteration costs a pass over the rows for every new individual,
/// so more only stalls the run.
pub const MAX_LOCAL_SEARCH_ITERATIONS: usize = 10_000;

/// A time limit of `seconds`: positive, finite and within what a clock can
/// count (the run adds it to its start instant, which would overflow).
pub fn time_limit(seconds: f64) -> Result<std::time::Duration, String> {
    // Huge values in exponent form, not three hundred digits.
    let shown = if seconds.abs() >= 1e9 {
        format!("{seconds:e}")
    } else {
        format!("{seconds}")
    };
    if !(seconds.is_finite() && seconds > 0.0) {
        return Err(format!("must be a number of seconds above 0, got {shown}"));
    }
    let limit = std::time::Duration::try_from_secs_f64(seconds)
        .ok()
        .filter(|d| !d.is_zero() && std::time::Instant::now().checked_add(*d).is_some());
    limit.ok_or_else(|| format!("{shown} s is beyond what a clock can count"))
}

/// A request to end a run early, shared by every clone (see [`Config::stop`]).
#[derive(Clone, Debug, Default)]
pub struct StopSignal(std::sync::Arc<std::sync::atomic::AtomicBool>);

impl StopSignal {
    /// Ask the runs sharing this signal to end after their current generation.
    pub fn raise(&self) {
        self.0.store(true, std::sync::atomic::Ordering::Relaxed);
    }

    pub fn raised(&self) -> bool {
        self.0.load(std::sync::atomic::Ordering::Relaxed)
    }
}

/// A setting that cannot make a run: which (by its parameter name, as the
/// command line and the Python package spell it, `max_length`) and why.
#[derive(Clone, Debug, PartialEq, Eq, Error)]
#[error("{field}: {message}")]
pub struct ConfigError {
    pub field: &'static str,
    pub message: String,
}

impl Config {
    /// Memory the population takes at most (bytes): parents and children at
    /// their longest, with their constants and scores. For refusing a run that
    /// cannot fit before it starts.
    pub fn population_bytes(&self) -> u128 {
        let program = self.limits.max_length as u128 * (6 + 8) + 128;
        2 * self.population_size as u128 * program
    }

    /// Whether the settings make a run that can do what they say; else what is wrong.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let fail = |field: &'static str, message: String| Err(ConfigError { field, message });
        let n = self.population_size;
        if n == 0 {
            return fail("population", "must be at least 1".into());
        }
        if !(1..=n).contains(&self.tournament_size) {
            return fail(
                "tournament",
                format!(
                    "must be 1 to the population size {n}, got {}",
                    self.tournament_size
                ),
            );
        }
        for (field, p) in [
            ("crossover_probability", self.crossover_probability),
            ("mutation_probability", self.mutation_probability),
        ] {
            if !(0.0..=1.0).contains(&p) {
                return fail(field, format!("must be in [0, 1], got {p}"));
            }
        }
        if let Some(search) = &self.local_search
            && search.iterations > MAX_LOCAL_SEARCH_ITERATIONS
        {
            return fail(
                "local_search_iterations",
                format!(
                    "must be at most {MAX_LOCAL_SEARCH_ITERATIONS}, got {}",
                    search.iterations
                ),
            );
        }
        if let Some(search) = &self.local_search
            && !(0.0..=1.0).contains(&search.probability)
        {
            return fail(
                "local_search_probability",
                format!("must be in [0, 1], got {}", search.probability),
            );
        }
        if !(1..=gpcal_vm::MAX_LENGTH).contains(&self.limits.max_length) {
            return fail(
                "max_length",
                format!("must be 1 to {}", gpcal_vm::MAX_LENGTH),
            );
        }
        // A program's stack is never deeper than its tree, so this bound is what
        // lets every program the operators make pass the VM's validation.
        if !(1..=gpcal_vm::MAX_STACK_DEPTH).contains(&self.limits.max_depth) {
            return fail(
                "max_depth",
                format!(
                    "must be 1 to {} (the VM's stack)",
                    gpcal_vm::MAX_STACK_DEPTH
                ),
            );
        }
        if let Some(budget) = self.max_evaluations
            && budget < n as u64
        {
            return fail(
                "max_evaluations",
                format!(
                    "{budget} is below the population size {n}: generation 0 alone evaluates every individual"
                ),
            );
        }
        if self.initialisation == (Initialisation::Ptc2 { max_length: 0 }) {
            return fail("init_max_length", "must be at least 1".into());
        }
        if self.sample_rows == Some(0) {
            return fail("sample_rows", "must be at least 1".into());
        }
        if self.target_fitness.is_some_and(f64::is_nan) {
            return fail("target_fitness", "is NaN".into());
        }
        Ok(())
    }
}

/// Which programs are refused for a pole between the training rows (where
/// protected division and log answer with constants no row checked).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum PoleCheck {
    Off,
    /// A denominator or log argument whose interval over the box the data
    /// spans holds zero (Keijzer's interval arithmetic; strict: intervals
    /// over-estimate, so some programs without a pole are refused too).
    Box,
    /// A denominator or log argument that changes sign between, or comes
    /// within the protection threshold of zero at, the training rows and
    /// random points of their box ([`crate::sampled_poles`]; a sign change
    /// is a proven zero).
    Sample,
}

/// How children enter the population.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum Replacement {
    /// Children replace the whole population (but the elites).
    Generational,
    /// Each child replaces the loser of a tournament among the current
    /// population, if it is better: a batch of `population_size` children per
    /// "generation", bred in parallel from the same parents and inserted one
    /// after another in index order (so the result does not depend on threads).
    SteadyState,
    /// Parents and children compete: the best `population_size` of both
    /// survive (a (mu + lambda) strategy; Operon's `keep-best` reinserter).
    KeepBest,
}
