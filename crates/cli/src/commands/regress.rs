//! `gpcal regress` and `gpcal predict`: symbolic regression on a CSV, and
//! applying the model. The work is `gpcal_evolve::regression`'s; this file
//! maps flags to its settings and prints what it returns.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, Result, bail};
use clap::Args;
use gpcal_evolve::model_file::ModelFile;
use gpcal_evolve::regression::{
    ConstantsChoice, FitError, Init, InitialWeights, Problem, ProblemError, ProblemSpec,
    Regression, RegressionReport, RegressionSettings, RowRange, RowSplit, fit,
};
use gpcal_evolve::{EngineError, PoleCheck, Replacement};
use gpcal_table::Cells;
use gpcal_table::write::csv_field;
use gpcal_vm::export::Language;

use super::Precision;
use super::gp_flags::{self, OnOff};
use super::with_threads;
use crate::output::{Outputs, stage_or_print, write_now};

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
    train_rows: Option<RowRange>,
    /// Test rows `A:B`.
    #[arg(long, conflicts_with = "test_fraction")]
    test_rows: Option<RowRange>,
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
    init: Init,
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
    #[arg(long, value_delimiter = ',', default_value = gp_flags::ALL_MUTATIONS)]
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
    #[arg(long, default_value = "auto")]
    constants: ConstantsChoice,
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
    export: Option<Language>,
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
    replacement: Replacement,
    /// Refuse programs with a pole between the training rows, where no data
    /// checked what protected division and log answer: `box`, a denominator
    /// or log argument whose range over the box the inputs span holds zero
    /// (Keijzer's interval arithmetic; strict); `sample`, one that changes
    /// sign or nears zero over the training rows and random points of their
    /// box (README: the best medians on the benchmark files); `off`.
    #[arg(long, value_enum, default_value = "sample")]
    pole_check: PoleCheck,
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

impl RegressArgs {
    fn spec(&self) -> ProblemSpec {
        ProblemSpec {
            target: self.target.clone(),
            inputs: self.inputs.clone(),
            split: RowSplit {
                train_rows: self.train_rows,
                test_rows: self.test_rows,
                test_fraction: self.test_fraction,
                seed: self.seed,
            },
            drop_invalid: self.drop_invalid,
        }
    }

    fn settings(&self) -> Result<RegressionSettings> {
        Ok(RegressionSettings {
            population: self.population,
            generations: self.generations,
            max_length: self.max_length,
            max_depth: self.max_depth,
            init: self.init,
            init_max_length: self.init_max_length,
            functions: gp_flags::functions(&self.functions)?,
            tournament: self.tournament,
            crossover_probability: self.crossover_probability,
            mutation_probability: self.mutation_probability,
            mutations: gp_flags::mutations(&self.mutations)?,
            linear_scaling: self.linear_scaling.on(),
            weighted_variables: self.weighted_variables.on(),
            initial_weights: self.initial_weights,
            constants: self.constants,
            seed: self.seed,
            time_limit: super::time_limit("--time-limit", self.time_limit)?,
            max_evaluations: self.max_evaluations,
            local_search_iterations: self.local_search_iterations,
            local_search_probability: self.local_search_probability,
            local_search_rows: self.local_search_rows,
            target_fitness: self.target_fitness,
            sample_rows: self.sample_rows,
            replacement: self.replacement,
            pole_check: self.pole_check,
        })
    }
}

pub fn run_regress(args: RegressArgs) -> Result<()> {
    // The data is read in the evolution's precision: f32 halves the memory of a
    // large file and doubles the SIMD lanes; scores accumulate in f64 either way.
    match args.precision {
        Precision::F64 => regress_in::<f64>(args),
        Precision::F32 => regress_in::<f32>(args),
    }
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
    let settings = args.settings()?;
    let table = gpcal_table::read_table::<T>(&args.data)?;
    let problem = Problem::from_table(table, &args.spec()).map_err(problem_error)?;
    note_left_out(&args, &problem);
    let config = settings
        .config(problem.inputs.len())
        .map_err(super::flag_error)?;
    super::check_fits(
        &format!(
            "--population {} x --max-length {}",
            args.population, args.max_length
        ),
        config.population_bytes(),
    )?;
    let threads = super::thread_count(args.threads)?;
    let resume = args.resume.as_deref().map(read_checkpoint).transpose()?;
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
    let result = with_threads(threads, || fit(&problem, &config, resume, &mut observer))?
        .map_err(|e| fit_error(e, args.resume.as_deref()))?;
    progress.finish();
    let wall = started.elapsed().as_secs_f64();
    print_result(&result, &problem.inputs, args.export)?;
    if let Some(path) = &args.output {
        let file = result.model_file(&args.target, &problem.inputs, &settings, &config);
        outputs.stage(path, file.to_json());
    }
    if let Some(path) = &args.report {
        let report = RegressionReport::new(
            &result,
            &problem.inputs,
            wall,
            threads,
            args.seed,
            problem.column_bytes,
        );
        outputs.stage(path, report.to_json());
    }
    outputs.commit()
}

/// A problem error, a setting said with its flag.
fn problem_error(e: ProblemError) -> anyhow::Error {
    match e {
        ProblemError::Setting(e) => super::flag_error(e),
        other => other.into(),
    }
}

/// An engine error; a checkpoint's said with its file.
fn fit_error(e: FitError, resume: Option<&std::path::Path>) -> anyhow::Error {
    match (&e, resume) {
        (FitError::Engine(EngineError::Resume(_)), Some(path)) => {
            anyhow::anyhow!("{}: {e}", path.display())
        }
        _ => e.into(),
    }
}

fn read_checkpoint(path: &std::path::Path) -> Result<gpcal_evolve::RunState> {
    let bytes = gpcal_table::files::read_bytes(path, 1 << 34)
        .with_context(|| format!("cannot read {}", path.display()))?;
    gpcal_evolve::checkpoint::decode(&bytes).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))
}

/// Notes on what the problem left out: text columns, rows with invalid cells.
fn note_left_out<T>(args: &RegressArgs, problem: &Problem<T>) {
    if !problem.text_columns.is_empty() {
        note!(
            "note: {}: left out of the inputs, not numbers: {}",
            args.data.display(),
            problem.text_columns.join(", ")
        );
    }
    let dropped = &problem.dropped_lines;
    if !dropped.is_empty() {
        let lines: Vec<String> = dropped.iter().take(5).map(|l| l.to_string()).collect();
        note!(
            "dropped {} row(s) with an empty, NaN, infinite or out-of-range cell (lines {}{})",
            dropped.len(),
            lines.join(", "),
            if dropped.len() > 5 { ", ..." } else { "" }
        );
    }
}

/// The model, its scores, the front and (with `--export`) its source.
fn print_result(result: &Regression, inputs: &[String], export: Option<Language>) -> Result<()> {
    let model = &result.model;
    say!(
        "model: {} * ({}) + {}",
        model.scaling.0,
        result.infix(inputs),
        model.scaling.1
    );
    say!(
        "length {}, {} generations, {} evaluations",
        model.program.len(),
        result.summary.generations,
        result.summary.evaluations
    );
    let train = result.train_scores;
    say!("train: R2 {:.6}  RMSE {:.6e}", train.r2, train.rmse);
    if let Some(s) = result.test_scores {
        say!("test:  R2 {:.6}  RMSE {:.6e}", s.r2, s.rmse);
    }
    say!("pareto front (length, train MSE, model):");
    for entry in result.front(inputs) {
        say!(
            "  {:>4}  {:.6e}  {}",
            entry.length,
            entry.mse_train,
            entry.model
        );
    }
    if let Some(language) = export {
        say!("export ({language:?}, inputs {}):", inputs.join(", "));
        crate::output::print(gpcal_vm::export::helpers(language))?;
        say!(
            "{}",
            gpcal_vm::export::function(&model.program, inputs, language, "model", model.scaling)
        );
    }
    Ok(())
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
