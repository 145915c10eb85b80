//! `gpcal regress` and `gpcal predict`: symbolic regression on a CSV, and applying the model.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, Result, bail};
use clap::{Args, ValueEnum};
use gpcal_evolve::local_search::LocalSearch;
use gpcal_evolve::model_file::ModelFile;
use gpcal_evolve::{Config, Limits, Metric, Model, PrimitiveSet};
use gpcal_vm::{Op, infix};
use rand::SeedableRng;
use rand::seq::SliceRandom;
use serde::Serialize;

use super::Precision;
use super::constants_arg;
use super::with_threads;
use crate::output::{Outputs, stage_or_print, write_now};
use gpcal_table::Cells;
use gpcal_table::write::csv_field;

/// Languages `--export` writes the best model in.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum ExportLanguage {
    /// A SymPy expression (`sympy.sympify` reads it).
    Sympy,
    /// A C function with the VM's protected operations as helpers.
    C,
    /// A Rust function likewise.
    Rust,
}

impl ExportLanguage {
    pub fn language(self) -> gpcal_vm::export::Language {
        match self {
            ExportLanguage::Sympy => gpcal_vm::export::Language::Sympy,
            ExportLanguage::C => gpcal_vm::export::Language::C,
            ExportLanguage::Rust => gpcal_vm::export::Language::Rust,
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum ReplacementArg {
    Generational,
    SteadyState,
    KeepBest,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum InitArg {
    Ptc2,
    Ramped,
}

/// The engine's initialisation for `--init` and `--init-max-length`.
pub fn initialisation(init: InitArg, max_length: usize) -> Result<gpcal_evolve::Initialisation> {
    if max_length == 0 {
        bail!("--init-max-length must be at least 1");
    }
    Ok(match init {
        InitArg::Ptc2 => gpcal_evolve::Initialisation::Ptc2 { max_length },
        InitArg::Ramped => gpcal_evolve::Initialisation::RampedHalfAndHalf,
    })
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum OnOff {
    On,
    Off,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum InitialWeights {
    /// `one` with local search, `random` without.
    Auto,
    One,
    Random,
}

impl InitialWeights {
    /// Whether new weighted leaves draw a random weight. With local search
    /// the weights are fitted anyway, and a start at 1 leaves its few
    /// iterations for the fit rather than for undoing a small random weight
    /// (README: Poly-10 0.809 -> 0.905 with 10 iterations); without it, a
    /// random start is the only way an input's scale moves far.
    fn random(self, local_search: bool) -> bool {
        match self {
            InitialWeights::Auto => !local_search,
            InitialWeights::One => false,
            InitialWeights::Random => true,
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum PoleCheckArg {
    Off,
    Box,
    Sample,
}

#[derive(Args)]
pub struct RegressArgs {
    /// CSV with a header of column names.
    #[arg(long)]
    data: PathBuf,
    /// Column to predict.
    #[arg(long)]
    target: String,
    /// Input columns, comma-separated (default: every column but the target).
    #[arg(long, value_delimiter = ',')]
    inputs: Option<Vec<String>>,
    /// Training rows `A:B` (0-based, end exclusive; default: all rows not in the test set).
    #[arg(long)]
    train_rows: Option<String>,
    /// Test rows `A:B`.
    #[arg(long, conflicts_with = "test_fraction")]
    test_rows: Option<String>,
    /// Hold out this fraction of the rows, drawn at random with --seed.
    #[arg(long)]
    test_fraction: Option<f64>,
    #[arg(long, default_value_t = 1000)]
    population: usize,
    #[arg(long, default_value_t = 20)]
    generations: usize,
    #[arg(long, default_value_t = 50)]
    max_length: usize,
    #[arg(long, default_value_t = 12)]
    max_depth: usize,
    /// How generation 0 is built: ptc2 (lengths uniform from 1 to
    /// --init-max-length, as Operon starts) or ramped (Koza's ramped
    /// half-and-half, depths 2 to --max-depth).
    #[arg(long, value_enum, default_value = "ptc2")]
    init: InitArg,
    /// Longest program of generation 0 with --init ptc2.
    #[arg(long, default_value_t = 20)]
    init_max_length: usize,
    /// Function set, comma-separated names: add,sub,mul,div,aq,neg,square,abs,sin,cos,tanh,exp,log,sqrt.
    #[arg(long, value_delimiter = ',', default_value = "add,sub,mul,div")]
    functions: Vec<String>,
    #[arg(long, default_value_t = 5)]
    tournament: usize,
    /// Probability that a child is bred by subtree crossover (otherwise it
    /// starts as a copy of its first parent).
    #[arg(long, default_value_t = 0.9)]
    crossover_probability: f64,
    /// Probability that a child is then mutated (by one of --mutations).
    #[arg(long, default_value_t = 0.25)]
    mutation_probability: f64,
    /// The mutations a mutated child gets one of, drawn uniformly:
    /// subtree, point, hoist, insert, remove, constant.
    #[arg(long, value_delimiter = ',', default_value = ALL_MUTATIONS)]
    mutations: Vec<String>,
    #[arg(long, value_enum, default_value = "on")]
    linear_scaling: OnOff,
    /// New variables enter as weighted leaves `w * x` (one node, as
    /// Operon's), which local search scales and mutation moves.
    #[arg(long, value_enum, default_value = "on")]
    weighted_variables: OnOff,
    /// Weight of a new weighted leaf: `random`, drawn like a constant (see
    /// --constants; README: better medians without local search), `one`
    /// (better with it), or `auto`: `one` when --local-search-iterations is
    /// above 0, else `random`.
    #[arg(long, value_enum, default_value = "auto")]
    initial_weights: InitialWeights,
    /// Distribution of random constants and random weights: `normal:MEAN,SD`
    /// (Operon's is normal:0,1), `uniform:LOW,HIGH` (Koza's range), or `auto`:
    /// normal:0,1 without local search, uniform:-1,1 with it (README: the
    /// better medians on the benchmark files for each).
    #[arg(long, default_value = "auto", value_parser = constants_arg::parse_constants)]
    constants: constants_arg::ConstantsArg,
    /// Worker threads (0 = one per core).
    #[arg(long, default_value_t = 0)]
    threads: usize,
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Stop after this many seconds (checked between generations; makes the run machine-dependent).
    #[arg(long)]
    time_limit: Option<f64>,
    /// Stop before exceeding this many program evaluations.
    #[arg(long)]
    max_evaluations: Option<u64>,
    /// Levenberg-Marquardt iterations on the constants of each new individual
    /// (one trial step each, accepted or not, as in Ceres' TinySolver; exact
    /// Jacobians from the VM; 0 turns local search off).
    #[arg(long, default_value_t = 0)]
    local_search_iterations: usize,
    /// Probability that a new individual gets local search.
    #[arg(long, default_value_t = 1.0)]
    local_search_probability: f64,
    /// Rows each local-search Jacobian is taken on: a fixed random sample of
    /// the training rows, when there are more (0 = all). Trial steps are
    /// still accepted on all training rows. The normal equations cost rows x
    /// constants^2, and a few thousand rows estimate them as well as all
    /// (README: the same accuracy, 1.5-1.8x faster on 10,000 rows, 4.5x on 100,000).
    #[arg(long, default_value_t = 5_000)]
    local_search_rows: usize,
    /// Also print the best model as source code (inputs in the order of --inputs).
    #[arg(long, value_enum)]
    export: Option<ExportLanguage>,
    /// Stop once the training fitness (MSE after scaling) reaches this.
    #[arg(long)]
    target_fitness: Option<f64>,
    /// Save the run's whole state here every --checkpoint-every generations
    /// (written atomically), to continue it later with --resume.
    #[arg(long)]
    checkpoint: Option<PathBuf>,
    #[arg(long, default_value_t = 5)]
    checkpoint_every: usize,
    /// Floating-point type the evolution evaluates in (f32: twice the SIMD lanes;
    /// final scores are always computed in f64).
    #[arg(long, value_enum, default_value = "f64")]
    precision: Precision,
    /// Drop rows with NaN or infinite cells in the target or an input (and say
    /// how many), instead of refusing the file.
    #[arg(long)]
    drop_invalid: bool,
    /// Score each generation on this many training rows, drawn afresh each
    /// generation (the final scores use every row).
    #[arg(long)]
    sample_rows: Option<usize>,
    /// Generational (children replace the population but the elite),
    /// steady-state (each child replaces a tournament's loser when better) or
    /// keep-best (the best of parents and children survive).
    #[arg(long, value_enum, default_value = "keep-best")]
    replacement: ReplacementArg,
    /// Refuse programs with a pole between the training rows, where no data
    /// checked what protected division and log answer: `box`, a denominator
    /// or log argument whose range over the box the inputs span holds zero
    /// (Keijzer's interval arithmetic; strict); `sample`, one that changes
    /// sign or nears zero over the training rows and random points of their
    /// box (README: the best medians on the benchmark files); `off`.
    #[arg(long, value_enum, default_value = "sample")]
    pole_check: PoleCheckArg,
    /// Continue a run from a checkpoint (same data and settings); it ends exactly
    /// where the uninterrupted run would.
    #[arg(long)]
    resume: Option<PathBuf>,
    /// Progress: a line per generation on a terminal that rewrites itself,
    /// plain lines otherwise; `--quiet` turns it off.
    #[arg(long)]
    quiet: bool,
    /// Write the model (JSON) here.
    #[arg(short = 'o', long)]
    output: Option<PathBuf>,
    /// Write a run report (JSON) here.
    #[arg(long)]
    report: Option<PathBuf>,
}

#[derive(Serialize)]
struct Report {
    wall_s: f64,
    generations: usize,
    evaluations: u64,
    node_evals: u64,
    node_evals_local_search: u64,
    gpops: f64,
    r2_train: f64,
    r2_test: Option<f64>,
    rmse_train: f64,
    rmse_test: Option<f64>,
    model: String,
    model_length: usize,
    threads: usize,
    seed: u64,
    /// Peak resident memory of the whole run (Linux; absent elsewhere).
    peak_memory_bytes: Option<u64>,
    /// Bytes of the columns the fit uses (inputs and target, every row) in the
    /// evolution's precision: the yardstick for `peak_memory_bytes`.
    column_bytes: u64,
    /// Accuracy (training MSE after scaling) against length over the run.
    front: Vec<FrontEntry>,
}

/// The process's peak resident set (`VmHWM` in `/proc/self/status`).
fn peak_memory_bytes() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024)
}

#[derive(Serialize)]
struct FrontEntry {
    length: usize,
    mse_train: f64,
    model: String,
}

fn parse_range(text: &str, rows: usize, flag: &str) -> Result<std::ops::Range<usize>> {
    let (a, b) = text
        .split_once(':')
        .with_context(|| format!("{flag} takes A:B, got `{text}`"))?;
    let a: usize = a
        .trim()
        .parse()
        .with_context(|| format!("{flag}: `{a}` is not a row number"))?;
    let b: usize = b
        .trim()
        .parse()
        .with_context(|| format!("{flag}: `{b}` is not a row number"))?;
    if a >= b || b > rows {
        bail!("{flag} {a}:{b} is not a non-empty range inside the {rows} data rows");
    }
    Ok(a..b)
}

pub fn functions(names: &[String]) -> Result<Vec<Op>> {
    names
        .iter()
        .map(|n| {
            Op::from_name(n.trim())
                .filter(|op| !op.is_leaf())
                .with_context(|| {
                    let known: Vec<&str> = Op::FUNCTIONS.iter().map(|o| o.name()).collect();
                    format!(
                        "--functions: unknown function `{n}` (known: {})",
                        known.join(",")
                    )
                })
        })
        .collect()
}

/// `--mutations`'s default (regress and calibrate): every mutation.
pub const ALL_MUTATIONS: &str = "subtree,point,hoist,insert,remove,constant";

/// `--mutations` as the engine's set (an unknown name is an error naming it).
pub fn mutations(names: &[String]) -> Result<Vec<gpcal_evolve::Mutation>> {
    use gpcal_evolve::Mutation;
    Mutation::parse_set(names.iter().map(|n| n.trim())).map_err(|unknown| {
        let known: Vec<&str> = Mutation::ALL.iter().map(|m| m.name()).collect();
        anyhow::anyhow!(
            "--mutations: unknown mutation `{unknown}` (known: {})",
            known.join(",")
        )
    })
}

pub fn run_regress(args: RegressArgs) -> Result<()> {
    // The data is read in the evolution's precision: f32 halves the memory of a
    // large file and doubles the SIMD lanes; scores accumulate in f64 either way.
    match args.precision {
        Precision::F64 => regress_in::<f64>(args),
        Precision::F32 => regress_in::<f32>(args),
    }
}

/// The rows each part of the fit uses, in order.
struct Split {
    train: Vec<usize>,
    test: Vec<usize>,
}

impl Split {
    fn new(args: &RegressArgs, rows: usize) -> Result<Split> {
        Ok(
            match (&args.train_rows, &args.test_rows, args.test_fraction) {
                (_, Some(t), _) => {
                    let test = parse_range(t, rows, "--test-rows")?;
                    let train: Vec<usize> = match &args.train_rows {
                        Some(r) => {
                            let train = parse_range(r, rows, "--train-rows")?;
                            if train.start < test.end && test.start < train.end {
                                bail!(
                                    "--train-rows {r} and --test-rows {t} overlap: a test on training rows says nothing"
                                );
                            }
                            train.collect()
                        }
                        None => (0..rows).filter(|r| !test.contains(r)).collect(),
                    };
                    Split {
                        train,
                        test: test.collect(),
                    }
                }
                (train, None, Some(f)) => {
                    if !(0.0..1.0).contains(&f) {
                        bail!("--test-fraction must be in [0, 1), got {f}");
                    }
                    let mut order: Vec<usize> = match train {
                        Some(r) => parse_range(r, rows, "--train-rows")?.collect(),
                        None => (0..rows).collect(),
                    };
                    order.shuffle(&mut rand_pcg::Pcg64Mcg::seed_from_u64(args.seed ^ 0x7e57));
                    let n_test = (order.len() as f64 * f).round() as usize;
                    if f > 0.0 && n_test == 0 {
                        bail!(
                            "--test-fraction {f} of {} rows holds out no row; give a larger fraction",
                            order.len()
                        );
                    }
                    let test = order.split_off(order.len() - n_test);
                    Split { train: order, test }
                }
                (Some(r), None, None) => Split {
                    train: parse_range(r, rows, "--train-rows")?.collect(),
                    test: Vec::new(),
                },
                (None, None, None) => Split {
                    train: (0..rows).collect(),
                    test: Vec::new(),
                },
            },
        )
    }

    /// Whether training uses every row in file order (the data then moves, uncopied).
    fn is_identity(&self, rows: usize) -> bool {
        self.test.is_empty()
            && self.train.len() == rows
            && self.train.iter().enumerate().all(|(i, &r)| i == r)
    }
}

/// A column's train and test parts; the whole column is freed before the next
/// one is split, so the peak is the data plus one column.
fn split_column<T: Copy>(column: Vec<T>, split: &Split, identity: bool) -> (Vec<T>, Vec<T>) {
    if identity {
        return (column, Vec::new());
    }
    let pick = |rows: &[usize]| rows.iter().map(|&r| column[r]).collect::<Vec<T>>();
    (pick(&split.train), pick(&split.test))
}

fn regress_in<T: gpcal_vm::Real + Into<f64>>(args: RegressArgs) -> Result<()> {
    let started = Instant::now();
    let mut outputs = Outputs::new();
    outputs
        .input("--data", &args.data)
        .output_opt("--checkpoint", args.checkpoint.as_deref())?
        // Resuming from the checkpoint the run goes on writing is the usual case.
        .input_opt("--resume", args.resume.as_deref())
        .output_opt("--output", args.output.as_deref())?
        .output_opt("--report", args.report.as_deref())?;
    let mut table = gpcal_table::read_table::<T>(&args.data)?;
    let where_ = args.data.display();
    let target_index = table.find(&args.target)?;
    let inputs: Vec<String> = match &args.inputs {
        Some(list) => list.iter().map(|s| s.trim().to_string()).collect(),
        None => {
            // Every numeric column but the target; text columns (ids, notes) are left out.
            let (numeric, text): (Vec<usize>, Vec<usize>) = (0..table.names().len())
                .filter(|&k| k != target_index)
                .partition(|&k| table.is_numeric(k));
            if !text.is_empty() {
                let names: Vec<&str> = text.iter().map(|&k| table.names()[k].as_str()).collect();
                note!(
                    "note: {where_}: left out of the inputs, not numbers: {}",
                    names.join(", ")
                );
            }
            numeric.iter().map(|&k| table.names()[k].clone()).collect()
        }
    };
    let mut input_indices = Vec::with_capacity(inputs.len());
    let mut seen = std::collections::HashSet::with_capacity(inputs.len());
    for name in &inputs {
        if !seen.insert(name.as_str()) {
            bail!("--inputs names `{name}` twice");
        }
        if *name == args.target {
            bail!("--inputs includes the target `{name}`");
        }
        input_indices.push(table.find(name)?);
    }
    if inputs.is_empty() {
        bail!("{where_}: no input columns besides the target");
    }
    let used: Vec<usize> = input_indices
        .iter()
        .copied()
        .chain([target_index])
        .collect();
    let cells = if args.drop_invalid {
        Cells::AllowInvalid
    } else {
        Cells::Finite
    };
    table.check_all(&used, cells)?;
    // Rows the fit keeps: all, or with --drop-invalid those finite in every used column.
    let keep: Vec<bool> = table.finite_rows(&used);
    let dropped: Vec<usize> = (0..table.rows()).filter(|&r| !keep[r]).collect();
    if !dropped.is_empty() {
        let lines: Vec<String> = dropped
            .iter()
            .take(5)
            .map(|&r| table.line_of(r).to_string())
            .collect();
        note!(
            "dropped {} row(s) with an empty, NaN, infinite or out-of-range cell (lines {}{})",
            dropped.len(),
            lines.join(", "),
            if dropped.len() > 5 { ", ..." } else { "" }
        );
        if dropped.len() == table.rows() {
            bail!("{where_}: every row has an empty, NaN, infinite or out-of-range cell");
        }
    }
    let local_search = args.local_search_iterations > 0 && args.local_search_probability > 0.0;
    let set = PrimitiveSet {
        weighted_variables: args.weighted_variables == OnOff::On,
        random_weights: args.initial_weights.random(local_search),
        constants: args.constants.resolve(local_search),
        ..PrimitiveSet::new(&functions(&args.functions)?, inputs.len())
    };
    if !(2..=gpcal_vm::MAX_LENGTH).contains(&args.max_length) || args.max_depth < 2 {
        bail!(
            "--max-length must be 2..{} and --max-depth at least 2",
            gpcal_vm::MAX_LENGTH
        );
    }

    let rows = keep.iter().filter(|&&k| k).count();
    let column_bytes = (rows * (inputs.len() + 1) * std::mem::size_of::<T>()) as u64;
    let split = Split::new(&args, rows)?;
    if split.train.is_empty() {
        bail!("no training rows");
    }
    // Move the used columns out of the table and split each in turn.
    let identity = split.is_identity(rows) && dropped.is_empty();
    let names = table.names().to_vec();
    let mut take = |k: usize| -> Result<(Vec<T>, Vec<T>)> {
        let mut column = table.take_column(k, cells)?;
        if !dropped.is_empty() {
            let mut flags = keep.iter();
            column.retain(|_| *flags.next().unwrap_or(&false));
        }
        Ok(split_column(column, &split, identity))
    };
    let (train_y, test_y) = take(target_index)?;
    let mut train_columns = Vec::with_capacity(input_indices.len());
    let mut test_columns = Vec::with_capacity(input_indices.len());
    for &k in &input_indices {
        let (train, test) = take(k)?;
        train_columns.push(train);
        test_columns.push(test);
    }
    drop(table);
    let input_names: Vec<String> = input_indices.iter().map(|&k| names[k].clone()).collect();
    let train_data = gpcal_vm::Dataset::from_columns(input_names.clone(), train_columns)?;
    let test_data = (!split.test.is_empty())
        .then(|| gpcal_vm::Dataset::from_columns(input_names, test_columns))
        .transpose()?;
    drop(split);
    if train_y.iter().all(|v| *v == train_y[0]) {
        bail!(
            "{where_}: the target `{}` is constant on the training rows; there is nothing to fit",
            args.target
        );
    }

    let mut config = Config::new(
        set,
        Limits {
            max_length: args.max_length,
            max_depth: args.max_depth,
        },
    );
    config.population_size = args.population;
    config.generations = args.generations;
    config.tournament_size = args.tournament;
    config.crossover_probability = args.crossover_probability;
    config.mutation_probability = args.mutation_probability;
    config.mutations = mutations(&args.mutations)?;
    config.linear_scaling = args.linear_scaling == OnOff::On;
    config.metric = Metric::Mse;
    config.seed = args.seed;
    config.max_evaluations = args.max_evaluations;
    config.target_fitness = args.target_fitness;
    config.sample_rows = args.sample_rows;
    config.initialisation = initialisation(args.init, args.init_max_length)?;
    config.pole_check = match args.pole_check {
        PoleCheckArg::Off => gpcal_evolve::PoleCheck::Off,
        PoleCheckArg::Box => gpcal_evolve::PoleCheck::Box,
        PoleCheckArg::Sample => gpcal_evolve::PoleCheck::Sample,
    };
    config.replacement = match args.replacement {
        ReplacementArg::Generational => gpcal_evolve::Replacement::Generational,
        ReplacementArg::SteadyState => gpcal_evolve::Replacement::SteadyState,
        ReplacementArg::KeepBest => gpcal_evolve::Replacement::KeepBest,
    };
    config.local_search = (args.local_search_iterations > 0).then_some(LocalSearch {
        iterations: args.local_search_iterations,
        probability: args.local_search_probability,
        jacobian_rows: (args.local_search_rows > 0).then_some(args.local_search_rows),
    });
    config.time_limit = super::time_limit("--time-limit", args.time_limit)?;
    if !(0.0..=1.0).contains(&args.local_search_probability) {
        bail!(
            "--local-search-probability must be in [0, 1], got {}",
            args.local_search_probability
        );
    }
    config.validate().map_err(super::flag_error)?;
    super::check_fits(
        &format!(
            "--population {} x --max-length {}",
            args.population, args.max_length
        ),
        config.population_bytes(),
    )?;
    let threads = super::thread_count(args.threads)?;
    let resume = match &args.resume {
        Some(path) => {
            let bytes = gpcal_table::files::read_bytes(path, 1 << 34)
                .with_context(|| format!("cannot read {}", path.display()))?;
            Some(
                gpcal_evolve::checkpoint::decode(&bytes)
                    .map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?,
            )
        }
        None => None,
    };
    let every = args.checkpoint_every.max(1);
    let progress = super::progress::Progress::new(args.quiet, config.generations);
    let mut observer = |state: &gpcal_evolve::RunState| -> Result<(), String> {
        progress.show(state);
        if let Some(path) = &args.checkpoint
            && state.generation.is_multiple_of(every)
        {
            write_now(path, &gpcal_evolve::checkpoint::encode(state))
                .map_err(|e| format!("{e:#}"))?;
        }
        Ok(())
    };
    let summary = with_threads(threads, || {
        gpcal_evolve::run_resumable(&config, &train_data, &train_y, resume, &mut observer)
    })?
    .map_err(|e| match (&e, &args.resume) {
        (gpcal_evolve::EngineError::Resume(_), Some(path)) => {
            anyhow::anyhow!("{}: {e}", path.display())
        }
        _ => e.into(),
    })?;
    progress.finish();

    let model = Model {
        program: summary.best.program.clone(),
        scaling: summary.best.scaling,
    };
    let train_scores = model.score(&train_data, &train_y)?;
    let test_scores = test_data
        .as_ref()
        .map(|d| model.score(d, &test_y))
        .transpose()?;
    let text = infix::print(&model.program, &inputs);
    let wall = started.elapsed().as_secs_f64();
    say!(
        "model: {} * ({text}) + {}",
        model.scaling.0,
        model.scaling.1
    );
    say!(
        "length {}, {} generations, {} evaluations",
        model.program.len(),
        summary.generations,
        summary.evaluations
    );
    say!(
        "train: R2 {:.6}  RMSE {:.6e}",
        train_scores.r2,
        train_scores.rmse
    );
    if let Some(s) = test_scores {
        say!("test:  R2 {:.6}  RMSE {:.6e}", s.r2, s.rmse);
    }
    let front: Vec<FrontEntry> = summary
        .front
        .members()
        .iter()
        .map(|m| FrontEntry {
            length: m.program.len(),
            mse_train: m.fitness,
            model: infix::print(&m.program, &inputs),
        })
        .collect();
    say!("pareto front (length, train MSE, model):");
    for entry in &front {
        say!(
            "  {:>4}  {:.6e}  {}",
            entry.length,
            entry.mse_train,
            entry.model
        );
    }
    if let Some(export) = args.export {
        let language = export.language();
        say!("export ({export:?}, inputs {}):", inputs.join(", "));
        crate::output::print(gpcal_vm::export::helpers(language))?;
        say!(
            "{}",
            gpcal_vm::export::function(&model.program, &inputs, language, "model", model.scaling)
        );
    }

    if let Some(path) = &args.output {
        let file = ModelFile::new(
            &args.target,
            &inputs,
            &model,
            serde_json::json!({
                "population": args.population, "generations": args.generations, "max_length": args.max_length,
                "max_depth": args.max_depth, "local_search_iterations": args.local_search_iterations, "local_search_rows": args.local_search_rows, "functions": args.functions, "tournament": args.tournament,
                "crossover_probability": args.crossover_probability, "mutation_probability": args.mutation_probability,
                "mutations": config.mutations.iter().map(|m| m.name()).collect::<Vec<_>>(),
                "linear_scaling": config.linear_scaling, "seed": args.seed,
                "weighted_variables": config.set.weighted_variables, "random_weights": config.set.random_weights, "constants": constants_arg::describe(config.set.constants), "pole_check": format!("{:?}", args.pole_check).to_lowercase(),
                "init": format!("{:?}", args.init).to_lowercase(), "init_max_length": args.init_max_length,
            }),
            serde_json::json!({
                "r2_train": train_scores.r2, "rmse_train": train_scores.rmse,
                "r2_test": test_scores.map(|s| s.r2), "rmse_test": test_scores.map(|s| s.rmse),
            }),
        );
        outputs.stage(path, file.to_json());
    }
    if let Some(path) = &args.report {
        let report = Report {
            wall_s: wall,
            generations: summary.generations,
            evaluations: summary.evaluations,
            node_evals: summary.node_evals,
            node_evals_local_search: summary.node_evals_local_search,
            gpops: summary.node_evals as f64 / wall / 1e9,
            r2_train: train_scores.r2,
            r2_test: test_scores.map(|s| s.r2),
            rmse_train: train_scores.rmse,
            rmse_test: test_scores.map(|s| s.rmse),
            model: text,
            model_length: model.program.len(),
            threads,
            seed: args.seed,
            peak_memory_bytes: peak_memory_bytes(),
            column_bytes,
            front,
        };
        outputs.stage(path, serde_json::to_string_pretty(&report)? + "\n");
    }
    outputs.commit()
}

#[derive(Args)]
pub struct PredictArgs {
    /// Model file written by `gpcal regress -o`.
    #[arg(long)]
    model: PathBuf,
    /// CSV holding the model's input columns.
    #[arg(long)]
    data: PathBuf,
    /// Output CSV (standard output when omitted).
    #[arg(short = 'o', long)]
    output: Option<PathBuf>,
}

pub fn run_predict(args: PredictArgs) -> Result<()> {
    let mut outputs = Outputs::new();
    outputs
        .input("--model", &args.model)
        .input("--data", &args.data)
        .output_opt("--output", args.output.as_deref())?;
    let label = args.model.display().to_string();
    let text = super::read_text(&args.model)?;
    let (file, model) = ModelFile::load(&text, &label)?;
    let table = gpcal_table::read_table::<f64>(&args.data)?;
    let indices: Vec<usize> = file
        .inputs
        .iter()
        .map(|name| {
            table
                .find(name)
                .with_context(|| format!("{label} reads column `{name}`"))
        })
        .collect::<Result<_>>()?;
    let data = table
        .dataset(&indices, Cells::Finite)
        .with_context(|| format!("{label} reads these columns"))?;
    let predictions = model.predict(&data)?;
    if let Some(row) = predictions.iter().position(|p| !p.is_finite()) {
        bail!(
            "{}, line {}: {label}'s prediction is not finite (its scaling overflows)",
            args.data.display(),
            table.line_of(row)
        );
    }
    let mut out = csv_field(&format!("{}_predicted", file.target)) + "\n";
    for p in predictions {
        out.push_str(&format!("{p}\n"));
    }
    stage_or_print(&mut outputs, args.output.as_deref(), out)?;
    outputs.commit()
}
