//! `gpcal`: the command-line front end. It parses flags, reads and writes
//! files, and calls the library crates; it holds no algorithms of its own.

#[macro_use]
mod output;
mod commands;
mod plots;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

#[derive(Parser)]
#[command(
    name = "gpcal",
    version,
    about = "Robot calibration with genetic programming, on a fast bytecode GP engine"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
    /// Worker threads for every command's parallel work, reading files
    /// included (0: one per core). Results do not depend on it.
    #[arg(long, global = true, default_value_t = 0)]
    threads: usize,
    /// No progress and no notes on standard error; errors and warnings are
    /// still shown.
    #[arg(long, global = true)]
    quiet: bool,
}

#[derive(Subcommand)]
enum Command {
    /// Evaluate infix programs over a CSV dataset.
    Eval(commands::eval::EvalArgs),
    /// Symbolic regression: evolve a formula predicting one CSV column from others.
    Regress(Box<commands::regress_args::RegressArgs>),
    /// Apply a model written by `gpcal regress -o` to a CSV.
    Predict(commands::predict::PredictArgs),
    /// Measure throughput.
    #[command(subcommand)]
    Bench(commands::bench::BenchCommand),
    /// Built-in robots and robot description files.
    #[command(subcommand)]
    Robot(commands::robot::RobotCommand),
    /// Forward kinematics: tool poses for joint vectors.
    Fk(commands::fk::FkArgs),
    /// Inverse kinematics: joint vectors for tool poses.
    Ik(commands::ik::IkArgs),
    /// Measurements of a simulated imperfect twin of a robot (the calibration test bench).
    Simulate(commands::simulate::SimulateArgs),
    /// Choose which poses to measure: those that identify the geometry best.
    Plan(commands::plan::PlanArgs),
    /// Convert other systems' measurement files into gpcal's CSV format.
    #[command(subcommand)]
    Import(commands::import::ImportCommand),
    /// Calibrate a robot from measurements and compare methods on held-out poses.
    Calibrate(Box<commands::calibrate::CalibrateArgs>),
    /// Score a saved calibration model on new measurements.
    Evaluate(commands::evaluate::EvaluateArgs),
    /// Register a saved model anew in another setup (device or robot moved, marker remounted).
    Reregister(commands::reregister::ReregisterArgs),
    /// Turn Cartesian targets into corrected joint commands with a saved model.
    Apply(commands::apply::ApplyArgs),
    /// Write a model's evolved correction layer as standalone C, Rust or Python, or as SymPy formulas.
    Export(commands::export::ExportArgs),
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => return clap_exit(&e),
    };
    output::set_quiet(cli.quiet);
    // The whole command runs on one pool, so --threads bounds all of it.
    let command = cli.command;
    let result = commands::with_threads(cli.threads, move || run(command)).and_then(|r| r);
    match result {
        Ok(()) => ExitCode::SUCCESS,
        // Another MPI rank already said what went wrong for the whole job.
        Err(error) if error.is::<output::ReportedElsewhere>() => ExitCode::FAILURE,
        Err(error) => {
            warn!("error: {}", output::one_line(&error));
            ExitCode::FAILURE
        }
    }
}

fn run(command: Command) -> anyhow::Result<()> {
    match command {
        Command::Eval(args) => commands::eval::run(args),
        Command::Regress(args) => commands::regress::run_regress(*args),
        Command::Predict(args) => commands::predict::run(args),
        Command::Bench(command) => commands::bench::run(command),
        Command::Robot(command) => commands::robot::run(command),
        Command::Fk(args) => commands::fk::run(args),
        Command::Ik(args) => commands::ik::run(args),
        Command::Simulate(args) => commands::simulate::run(args),
        Command::Plan(args) => commands::plan::run(args),
        Command::Import(command) => commands::import::run(command),
        Command::Calibrate(args) => commands::calibrate::run_calibrate(*args),
        Command::Evaluate(args) => commands::evaluate::run(args),
        Command::Reregister(args) => commands::reregister::run(args),
        Command::Apply(args) => commands::apply::run(args),
        Command::Export(args) => commands::export::run(args),
    }
}

/// Help, version and usage errors, written as everything else is: a closed
/// pipe ends quietly, a full disk is an error.
fn clap_exit(e: &clap::Error) -> ExitCode {
    let text = e.render().to_string();
    if e.use_stderr() {
        use std::io::Write as _;
        let _ = write!(std::io::stderr(), "{text}");
        return ExitCode::from(2);
    }
    match output::print(&text) {
        Ok(()) => ExitCode::SUCCESS,
        Err(error) => {
            warn!("error: {}", output::one_line(&error));
            ExitCode::FAILURE
        }
    }
}
