//! `gpcal regress`: symbolic regression on a CSV. The work is
//! `gpcal_evolve::regression`'s; this file calls it with the settings the
//! flags give (`regress_args`) and prints and writes what it returns.

use std::time::Instant;

use anyhow::{Context, Result};
use gpcal_evolve::EngineError;
use gpcal_evolve::regression::{
    FitError, Problem, ProblemError, Regression, RegressionReport, RegressionSettings,
    hall_of_fame_csv,
};
use gpcal_vm::export::Language;

use super::Precision;
use super::regress_args::RegressArgs;
use crate::output::{Outputs, write_now};

pub fn run_regress(args: RegressArgs) -> Result<()> {
    if let Some(mode) = args.distributed {
        #[cfg(feature = "mpi")]
        return match mode {
            super::regress_args::Distributed::Islands => super::regress_islands::run(args),
            super::regress_args::Distributed::Data => super::regress_data::run(args),
        };
        #[cfg(not(feature = "mpi"))]
        let _ = mode;
        #[cfg(not(feature = "mpi"))]
        anyhow::bail!(
            "--distributed needs a gpcal built with the `mpi` feature (cargo build --release --features mpi)"
        );
    }
    if let Some(ranks) = super::launcher::launched_ranks().filter(|&n| n > 1) {
        anyhow::bail!(
            "started as {ranks} MPI ranks without --distributed: every rank would run the whole fit and write the same files (add --distributed islands, or run one process)"
        );
    }
    // The data is read in the evolution's precision: f32 halves the memory of a
    // large file and doubles the SIMD lanes; scores accumulate in f64 either way.
    match args.precision {
        Precision::F64 => regress_in::<f64>(args),
        Precision::F32 => regress_in::<f32>(args),
    }
}

/// What a run reads, checks and plans before any evolution (on every rank
/// of a distributed run alike).
pub(super) struct Prepared<T> {
    pub outputs: Outputs,
    pub settings: RegressionSettings,
    pub problem: Problem<T>,
    pub config: gpcal_evolve::Config,
}

/// The files a run reads and writes, checked before any is read.
pub(super) fn outputs_of(args: &RegressArgs) -> Result<Outputs> {
    let mut outputs = Outputs::new();
    outputs
        .input("--data", &args.data)
        .output_opt("--checkpoint", args.checkpoint.as_deref())?
        // Resuming from the checkpoint the run goes on writing is the usual case.
        .input_opt("--resume", args.resume.as_deref())
        .output_opt("--output", args.output.as_deref())?
        .output_opt("--report", args.report.as_deref())?
        .output_opt("--front", args.front.as_deref())?;
    Ok(outputs)
}

pub(super) fn prepare<T: gpcal_vm::Real + Into<f64>>(args: &RegressArgs) -> Result<Prepared<T>> {
    let outputs = outputs_of(args)?;
    let settings = args.settings()?;
    let table = gpcal_table::read_table::<T>(&args.data)?;
    let problem = Problem::from_table(table, &args.spec()).map_err(problem_error)?;
    note_left_out(args, &problem);
    let config = settings
        .config(problem.inputs.len())
        .map_err(super::flag_error)?;
    super::check_fits(
        &format!(
            "--population {} x --max-length {}",
            args.search.population, args.search.max_length
        ),
        config.population_bytes(),
    )?;
    Ok(Prepared {
        outputs,
        settings,
        problem,
        config,
    })
}

fn regress_in<T: gpcal_vm::Real + Into<f64>>(args: RegressArgs) -> Result<()> {
    let started = Instant::now();
    let prepared = prepare::<T>(&args)?;
    let resume = args.resume.as_deref().map(read_checkpoint).transpose()?;
    let every = args.checkpoint_every.max(1);
    let progress =
        super::progress::Progress::new(crate::output::quiet(), prepared.config.generations);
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
    let fit_started = Instant::now();
    let summary = gpcal_evolve::run_resumable(
        &prepared.config,
        &prepared.problem.train,
        &prepared.problem.train_target,
        resume,
        &mut observer,
    )
    .map_err(|e| fit_error(e.into(), args.resume.as_deref()))?;
    progress.finish();
    let result = Regression::from_run(&prepared.problem, summary, prepared.settings.choice())
        .map_err(|e| fit_error(e, None))?;
    conclude(
        &args,
        prepared,
        result,
        started,
        fit_started,
        Distribution::None,
    )
}

/// How a run was spread over processes, for its report.
pub(super) enum Distribution {
    None,
    #[cfg_attr(not(feature = "mpi"), allow(dead_code))]
    Islands(gpcal_evolve::regression::IslandsReport),
    #[cfg_attr(not(feature = "mpi"), allow(dead_code))]
    Data(gpcal_evolve::regression::DataParallelReport),
}

/// The model the finished run gives, printed, and every output written.
pub(super) fn conclude<T: gpcal_vm::Real + Into<f64>>(
    args: &RegressArgs,
    prepared: Prepared<T>,
    result: Regression,
    started: Instant,
    fit_started: Instant,
    distribution: Distribution,
) -> Result<()> {
    let Prepared {
        mut outputs,
        settings,
        problem,
        config,
    } = prepared;
    let fit_seconds = fit_started.elapsed().as_secs_f64();
    let wall = started.elapsed().as_secs_f64();
    print_result(&result, &problem.inputs, args.export)?;
    if let Some(path) = &args.output {
        let file = result.model_file(&args.target, &problem.inputs, &settings, &config);
        outputs.stage(path, file.to_json());
    }
    if let Some(path) = &args.front {
        let csv = hall_of_fame_csv(&result.front, result.chosen, &problem.inputs);
        outputs.stage(path, csv);
    }
    if let Some(path) = &args.report {
        let mut report = RegressionReport::new(
            &result,
            &problem.inputs,
            wall,
            fit_seconds,
            rayon::current_num_threads(),
            args.search.seed,
            problem.column_bytes,
        );
        match distribution {
            Distribution::None => {}
            Distribution::Islands(traded) => report.islands = Some(traded),
            Distribution::Data(shared) => report.data_parallel = Some(shared),
        }
        outputs.stage(path, report.to_json());
    }
    outputs.commit()
}

/// A problem error, a setting said with its flag.
pub(super) fn problem_error(e: ProblemError) -> anyhow::Error {
    match e {
        ProblemError::Setting(e) => super::flag_error(e),
        other => other.into(),
    }
}

/// An engine error; a checkpoint's said with its file.
pub(super) fn fit_error(e: FitError, resume: Option<&std::path::Path>) -> anyhow::Error {
    match (&e, resume) {
        (FitError::Engine(EngineError::Resume(_)), Some(path)) => {
            anyhow::anyhow!("{}: {e}", path.display())
        }
        _ => e.into(),
    }
}

pub(super) fn read_checkpoint(path: &std::path::Path) -> Result<gpcal_evolve::RunState> {
    let bytes = gpcal_table::files::read_bytes(path, 1 << 34)
        .with_context(|| format!("cannot read {}", path.display()))?;
    if gpcal_evolve::persistence::islands_file::is_islands(&bytes) {
        let islands = gpcal_evolve::persistence::islands_file::decode(&bytes)
            .map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
        anyhow::bail!(
            "{}: a checkpoint of {} islands: resume it with mpirun -n {} gpcal regress --distributed islands",
            path.display(),
            islands.len(),
            islands.len()
        );
    }
    gpcal_evolve::checkpoint::decode(&bytes).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))
}

/// Notes on what the problem left out: text columns, rows with invalid cells.
pub(super) fn note_left_out<T>(args: &RegressArgs, problem: &Problem<T>) {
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
        // Always shown: the fit saw fewer rows than the file holds.
        warn!(
            "warning: dropped {} row(s) with an empty, NaN, infinite or out-of-range cell (lines {}{})",
            dropped.len(),
            lines.join(", "),
            if dropped.len() > 5 { ", ..." } else { "" }
        );
    }
}

/// The model, its scores, the front and (with `--export`) its source.
fn print_result(result: &Regression, inputs: &[String], export: Option<Language>) -> Result<()> {
    let model = &result.model;
    let chosen = &result.front[result.chosen];
    say!("model: {}", chosen.formula_display(inputs));
    let pruned = match result.pruned_nodes {
        0 => String::new(),
        n => format!(" ({n} nodes that changed nothing pruned)"),
    };
    say!(
        "length {}{pruned}, chosen by `{}` from the front; {} generations, {} evaluations",
        model.program.len(),
        result.selection.name(),
        result.summary.generations,
        result.summary.evaluations
    );
    let train = result.train_scores;
    say!("train: R2 {:.6}  RMSE {:.6e}", train.r2, train.rmse);
    if let Some(s) = result.test_scores {
        say!("test:  R2 {:.6}  RMSE {:.6e}", s.r2, s.rmse);
    }
    let has_test = result.front.iter().any(|e| e.mse_test.is_some());
    say!(
        "pareto front ({} digits shown; --front writes every digit):",
        gpcal_evolve::regression::DISPLAY_DIGITS
    );
    say!(
        "     length  {:>12}  {}{:>8}  formula",
        "MSE train",
        if has_test {
            format!("{:>12}  ", "MSE test")
        } else {
            String::new()
        },
        "score"
    );
    for (i, entry) in result.front.iter().enumerate() {
        let test = match entry.mse_test {
            Some(m) if has_test => format!("{m:>12.6e}  "),
            _ if has_test => format!("{:>12}  ", "-"),
            _ => String::new(),
        };
        say!(
            "  {} {:>6}  {:>12.6e}  {test}{:>8.4}  {}",
            if i == result.chosen { "*" } else { " " },
            entry.length,
            entry.mse_train,
            entry.score,
            entry.formula_display(inputs)
        );
    }
    if let Some(language) = export {
        say!("export ({language:?}, inputs {}):", inputs.join(", "));
        crate::output::print(&gpcal_vm::export::helpers(language))?;
        say!(
            "{}",
            gpcal_vm::export::function(&model.program, inputs, language, "model", model.scaling)
        );
    }
    Ok(())
}
