//! `gpcal bench run`: a whole regression run's node throughput beside the
//! interpreter's on the same programs and rows (`gpcal_evolve::throughput`).
//! It takes `gpcal regress`'s flags and writes nothing.

use anyhow::{Result, bail};
use clap::Args;
use gpcal_evolve::regression::Problem;
use gpcal_evolve::throughput::measure_run;
use serde::Serialize;

use super::Precision;
use super::regress_args::RegressArgs;

#[derive(Args)]
pub struct RunArgs {
    #[command(flatten)]
    regress: RegressArgs,
    /// Timed runs and interpreter passes; the fastest of each counts.
    #[arg(long, default_value_t = 3)]
    repeats: usize,
    /// Print one JSON object instead of a line of text.
    #[arg(long)]
    json: bool,
}

#[derive(Serialize)]
struct Report {
    run_gpops: f64,
    vm_gpops: f64,
    /// The run's throughput over the interpreter's.
    share: f64,
    run_seconds: f64,
    vm_seconds: f64,
    programs: usize,
    node_evals: u64,
    node_evals_local_search: u64,
    rows: usize,
    threads: usize,
    precision: &'static str,
}

pub fn run(args: RunArgs) -> Result<()> {
    let r = &args.regress;
    let writes = [
        ("--output", r.output.is_some()),
        ("--report", r.report.is_some()),
        ("--front", r.front.is_some()),
        ("--checkpoint", r.checkpoint.is_some()),
        ("--resume", r.resume.is_some()),
    ];
    if let Some((flag, _)) = writes.iter().find(|(_, given)| *given) {
        bail!("{flag}: `bench run` writes nothing and resumes nothing; drop it");
    }
    if !(1..=100).contains(&args.repeats) {
        bail!("--repeats must be 1 to 100, got {}", args.repeats);
    }
    let report = match r.precision {
        Precision::F32 => measure::<f32>(&args)?,
        Precision::F64 => measure::<f64>(&args)?,
    };
    if args.json {
        say!("{}", serde_json::to_string(&report)?);
    } else {
        say!(
            "run {:.2} GPops/s, interpreter on the same programs {:.2} GPops/s: {:.0} % ({} programs, {} rows, {} thread(s), {}, run {:.3} s, interpreter {:.3} s)",
            report.run_gpops,
            report.vm_gpops,
            report.share * 100.0,
            report.programs,
            report.rows,
            report.threads,
            report.precision,
            report.run_seconds,
            report.vm_seconds
        );
        if report.node_evals_local_search > 0 {
            say!(
                "note: the run's local search evaluated {} more node-rows, not in either figure; its time is in the run's",
                report.node_evals_local_search
            );
        }
    }
    Ok(())
}

fn measure<T: gpcal_vm::Real + Into<f64>>(args: &RunArgs) -> Result<Report> {
    let r = &args.regress;
    let settings = r.settings()?;
    let table = gpcal_table::read_table::<T>(&r.data)?;
    let problem = Problem::from_table(table, &r.spec()).map_err(super::regress::problem_error)?;
    let config = settings
        .config(problem.inputs.len())
        .map_err(super::flag_error)?;
    let measured = measure_run(&config, &problem.train, &problem.train_target, args.repeats)
        .map_err(|e| match e {
            gpcal_evolve::EngineError::Config(e) => super::flag_error(e),
            other => other.into(),
        })?;
    Ok(Report {
        run_gpops: measured.run_gpops(),
        vm_gpops: measured.vm_gpops(),
        share: measured.share(),
        run_seconds: measured.run_seconds,
        vm_seconds: measured.vm_seconds,
        programs: measured.programs,
        node_evals: measured.node_evals,
        node_evals_local_search: measured.node_evals_local_search,
        rows: problem.train.rows(),
        threads: rayon::current_num_threads(),
        precision: T::NAME,
    })
}
