//! `gpcal regress`'s flags, and how they map to the library's problem and
//! settings (`gpcal_evolve::regression`).

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;
use gpcal_evolve::islands::IslandSettings;
use gpcal_evolve::regression::{
    ConstantsChoice, InitialWeights, ProblemSpec, RegressionSettings, RowRange, RowSplit, Selection,
};
use gpcal_evolve::{PoleCheck, Replacement};
use gpcal_vm::export::Language;

use super::Precision;
use super::gp_flags::{self, OnOff};

#[derive(Args)]
pub struct RegressArgs {
    /// CSV with a header of column names.
    #[arg(long)]
    pub data: PathBuf,
    /// Column to predict.
    #[arg(long)]
    pub target: String,
    /// Input columns, comma-separated (default: every column but the target).
    #[arg(long, value_delimiter = ',')]
    pub inputs: Option<Vec<String>>,
    /// Training rows `A:B` (0-based, end exclusive; default: all rows not in the test set).
    #[arg(long)]
    pub train_rows: Option<RowRange>,
    /// Test rows `A:B`.
    #[arg(long, conflicts_with = "holdout")]
    pub test_rows: Option<RowRange>,
    /// Hold out this fraction of the rows as the test set, drawn at random
    /// with --seed (the same flag as calibrate's).
    #[arg(long)]
    pub holdout: Option<f64>,
    #[command(flatten)]
    pub search: super::search_args::SearchArgs,
    #[arg(long, default_value_t = 20)]
    pub generations: usize,
    /// Function set, comma-separated names: add,sub,mul,div,aq,neg,square,abs,sin,cos,tanh,exp,log,sqrt.
    #[arg(long, value_delimiter = ',', default_value = "add,sub,mul,div")]
    pub functions: Vec<String>,
    /// Probability that a child is bred by subtree crossover (otherwise it
    /// starts as a copy of its first parent).
    #[arg(long, default_value_t = 0.9)]
    pub crossover_probability: f64,
    /// Probability that a child is then mutated (by one of --mutations).
    #[arg(long, default_value_t = 0.25)]
    pub mutation_probability: f64,
    #[arg(long, value_enum, default_value = "on")]
    pub linear_scaling: OnOff,
    /// Weight of a new weighted leaf: `random`, drawn like a constant (see
    /// --constants; the better medians on the symbolic-regression benchmark
    /// files without local search), `one` (the better with it), or `auto`:
    /// `one` when --local-search-iterations is above 0, else `random`.
    #[arg(long, value_enum, default_value = "auto")]
    pub initial_weights: InitialWeights,
    /// Distribution of random constants and random weights: `normal:MEAN,SD`
    /// (Operon's is normal:0,1), `uniform:LOW,HIGH` (Koza's range), or `auto`:
    /// normal:0,1 without local search, uniform:-1,1 with it (each the better
    /// medians on the symbolic-regression benchmark files).
    #[arg(long, default_value = "auto")]
    pub constants: ConstantsChoice,
    /// Stop before exceeding this many program evaluations.
    #[arg(long)]
    pub max_evaluations: Option<u64>,
    /// Also print the best model as source code (inputs in the order of --inputs).
    #[arg(long, value_enum)]
    pub export: Option<Language>,
    /// Stop once the training fitness (MSE after scaling) reaches this.
    #[arg(long)]
    pub target_fitness: Option<f64>,
    /// Save the run's whole state here every --checkpoint-every generations
    /// (written atomically), to continue it later with --resume.
    #[arg(long)]
    pub checkpoint: Option<PathBuf>,
    #[arg(long, default_value_t = 5)]
    pub checkpoint_every: usize,
    /// Floating-point type the evolution evaluates in (f32: twice the SIMD lanes;
    /// final scores are always computed in f64).
    #[arg(long, value_enum, default_value = "f64")]
    pub precision: Precision,
    /// Drop rows with NaN or infinite cells in the target or an input (and say
    /// how many), instead of refusing the file.
    #[arg(long)]
    pub drop_invalid: bool,
    /// Score each generation on this many training rows, drawn afresh each
    /// generation (the final scores use every row).
    #[arg(long)]
    pub sample_rows: Option<usize>,
    /// Generational (children replace the population but the elite),
    /// steady-state (each child replaces a tournament's loser when better) or
    /// keep-best (the best of parents and children survive).
    #[arg(long, value_enum, default_value = "keep-best")]
    pub replacement: Replacement,
    /// Refuse programs with a pole between the training rows, where no data
    /// checked what protected division and log answer: `box`, a denominator
    /// or log argument whose range over the box the inputs span holds zero
    /// (Keijzer's interval arithmetic; strict); `sample`, one that changes
    /// sign or nears zero over the training rows and random points of their
    /// box (the better medians on the benchmark files: strict where the data
    /// lies, without refusing what loose interval bounds only suspect); `off`.
    #[arg(long, value_enum, default_value = "sample")]
    pub pole_check: PoleCheck,
    /// Continue a run from a checkpoint (same data and settings); it ends exactly
    /// where the uninterrupted run would.
    #[arg(long)]
    pub resume: Option<PathBuf>,
    /// Write the model (JSON) here.
    #[arg(short = 'o', long)]
    pub output: Option<PathBuf>,
    /// Write a run report (JSON) here.
    #[arg(long)]
    pub report: Option<PathBuf>,
    /// Write the Pareto front (the hall of fame) here as CSV: length, training
    /// and test MSE, score, whether chosen, and each formula with its scaling
    /// folded in, in full precision.
    #[arg(long)]
    pub front: Option<PathBuf>,
    /// Which front member becomes the model: `best`, the highest score (the
    /// drop in log-MSE per added node) among members within 1.5x of the
    /// lowest training MSE (PySR's rule: the most accurate member is often a
    /// longer formula that only fits noise); `accuracy`, the lowest training
    /// MSE; `score`, the highest score.
    #[arg(long, default_value = "best")]
    pub select: Selection,
    /// Keep the chosen member as evolved. By default its subtrees that change
    /// nothing on the training rows (`3.5e-8 * x1`, a pair of terms that
    /// cancel) are pruned: together they may cost at most 1e-12 of training
    /// R^2 (the predictions move by a millionth of the target's spread), and
    /// the formula then says what the model computes.
    #[arg(long)]
    pub no_prune: bool,
    /// Share the run among MPI ranks (`mpirun -n P gpcal regress
    /// --distributed MODE ...`, a build with the `mpi` feature). `islands`:
    /// each rank evolves a population of its own (seeded from --seed and its
    /// rank) on all the rows, sending its best to the next rank on a ring
    /// every --migration-interval generations; the model is the best over
    /// the islands, the same for the same rank count; --checkpoint holds
    /// every island and resumes with as many ranks. `data`: one population,
    /// the rows shared among the ranks: each reads only its part of the file
    /// and evaluates every program on its rows, the totals added exactly
    /// across ranks, so the model is the one a single process makes, to the
    /// bit, for any rank count (for files too large or slow for one machine;
    /// a random --holdout is refused, --test-rows are a range). Rank 0
    /// prints and writes every output.
    #[arg(long, value_enum)]
    pub distributed: Option<Distributed>,
    /// Generations between migrations (islands; default 10): rare enough
    /// that islands explore apart, often enough that a good find spreads.
    #[arg(long, requires = "distributed")]
    pub migration_interval: Option<usize>,
    /// Programs each island sends at a migration, its best; they replace
    /// the receiving island's worst (islands; default 5).
    #[arg(long, requires = "distributed")]
    pub migrants: Option<usize>,
}

/// How a run is shared among MPI ranks.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Distributed {
    Islands,
    Data,
}

impl RegressArgs {
    /// The islands' trading: the flags given, the rest the defaults.
    #[cfg_attr(not(feature = "mpi"), allow(dead_code))]
    pub(super) fn island_settings(&self) -> IslandSettings {
        let defaults = IslandSettings::default();
        IslandSettings {
            interval: self.migration_interval.unwrap_or(defaults.interval),
            migrants: self.migrants.unwrap_or(defaults.migrants),
        }
    }

    /// Refused unless islands trade: migration flags elsewhere would be
    /// silently ignored.
    #[cfg_attr(not(feature = "mpi"), allow(dead_code))]
    pub(super) fn no_migration_flags(&self) -> Result<()> {
        for (flag, given) in [
            ("--migration-interval", self.migration_interval.is_some()),
            ("--migrants", self.migrants.is_some()),
        ] {
            if given {
                anyhow::bail!("{flag}: islands only trade with --distributed islands");
            }
        }
        Ok(())
    }

    pub(super) fn spec(&self) -> ProblemSpec {
        ProblemSpec {
            target: self.target.clone(),
            inputs: self.inputs.clone(),
            split: RowSplit {
                train_rows: self.train_rows,
                test_rows: self.test_rows,
                holdout: self.holdout,
                seed: self.search.seed,
            },
            drop_invalid: self.drop_invalid,
        }
    }

    pub(super) fn settings(&self) -> Result<RegressionSettings> {
        Ok(RegressionSettings {
            search: self.search.settings()?,
            generations: self.generations,
            functions: gp_flags::functions(&self.functions)?,
            crossover_probability: self.crossover_probability,
            mutation_probability: self.mutation_probability,
            linear_scaling: self.linear_scaling.on(),
            initial_weights: self.initial_weights,
            constants: self.constants,
            max_evaluations: self.max_evaluations,
            target_fitness: self.target_fitness,
            sample_rows: self.sample_rows,
            replacement: self.replacement,
            pole_check: self.pole_check,
            selection: self.select,
            prune: !self.no_prune,
        })
    }
}
