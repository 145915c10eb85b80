//! `gpcal bench vm`: interpreter throughput, by the Operon protocol or on given programs.

use std::path::PathBuf;

use anyhow::{Result, bail};
use clap::{Args, Subcommand, ValueEnum};
use gpcal_vm::interpreter::default_simd_level;
use gpcal_vm::throughput::{measure, random_dataset, random_programs};
use gpcal_vm::{Dataset, Op, Real, ValidProgram, infix};
use serde::Serialize;

use super::{Precision, check_fits};
use crate::commands::eval::{dataset_for, read_programs};
use crate::output::Outputs;

#[derive(Subcommand)]
pub enum BenchCommand {
    /// Time the bytecode VM (GPops/s = sum of program length x rows / seconds).
    Vm(VmArgs),
    /// Time a whole `regress` run (same flags) against the VM alone on the
    /// programs that run evaluated, over the same rows.
    Run(Box<super::bench_run::RunArgs>),
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum FunctionSet {
    /// + - * /
    Arith,
    /// every VM function
    Full,
    /// + - * / sin cos tanh exp log sqrt abs: the functions pyoperon's parser shares
    Operon,
}

#[derive(Args)]
pub struct VmArgs {
    /// Time exactly these infix programs (one per line) instead of random ones; needs --data.
    #[arg(long, requires = "data")]
    programs: Option<PathBuf>,
    /// CSV dataset for --programs.
    #[arg(long, requires = "programs")]
    data: Option<PathBuf>,
    #[arg(long, default_value_t = 12_800)]
    rows: usize,
    #[arg(long, default_value_t = 10)]
    vars: usize,
    #[arg(long, default_value_t = 1_000)]
    count: usize,
    #[arg(long, default_value_t = 64)]
    max_length: usize,
    #[arg(long, value_enum, default_value = "arith")]
    set: FunctionSet,
    #[arg(long, value_enum, default_value = "f32")]
    precision: Precision,
    /// Timed passes; the fastest counts.
    #[arg(long, default_value_t = 7)]
    repeats: usize,
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Print one JSON object instead of a line of text.
    #[arg(long)]
    json: bool,
    /// Also write the timed programs as infix, one per line (to time them elsewhere).
    #[arg(long)]
    save_programs: Option<PathBuf>,
    /// Also write the timed dataset as CSV.
    #[arg(long)]
    save_data: Option<PathBuf>,
}

#[derive(Serialize)]
struct Report {
    gpops: f64,
    programs: usize,
    rows: usize,
    threads: usize,
    precision: &'static str,
    set: &'static str,
    seconds: f64,
    node_rows: u64,
    mean_length: f64,
    simd: &'static str,
}

const OPERON_SHARED: [Op; 11] = [
    Op::Add,
    Op::Sub,
    Op::Mul,
    Op::Div,
    Op::Sin,
    Op::Cos,
    Op::Tanh,
    Op::Exp,
    Op::Log,
    Op::Sqrt,
    Op::Abs,
];

pub fn run(command: BenchCommand) -> Result<()> {
    let args = match command {
        BenchCommand::Vm(args) => args,
        BenchCommand::Run(args) => return super::bench_run::run(*args),
    };
    let mut outputs = Outputs::new();
    outputs
        .input_opt("--programs", args.programs.as_deref())
        .input_opt("--data", args.data.as_deref())
        .output_opt("--save-programs", args.save_programs.as_deref())?
        .output_opt("--save-data", args.save_data.as_deref())?;
    if args.programs.is_none() {
        for (flag, value) in [
            ("--rows", args.rows),
            ("--vars", args.vars),
            ("--count", args.count),
            ("--max-length", args.max_length),
        ] {
            if value == 0 {
                bail!("{flag} must be at least 1");
            }
        }
        if args.max_length > gpcal_vm::MAX_LENGTH {
            bail!("--max-length must be at most {}", gpcal_vm::MAX_LENGTH);
        }
    }
    if !(1..=1000).contains(&args.repeats) {
        bail!("--repeats must be 1 to 1000, got {}", args.repeats);
    }
    let report = match args.precision {
        Precision::F32 => bench::<f32>(&args, &mut outputs)?,
        Precision::F64 => bench::<f64>(&args, &mut outputs)?,
    };
    outputs.commit()?;
    if args.json {
        say!("{}", serde_json::to_string(&report)?);
    } else {
        say!(
            "{:.2} GPops/s  ({} programs, mean length {:.1}, {} rows, {} thread(s), {}, {} set, {}, best pass {:.4} s)",
            report.gpops,
            report.programs,
            report.mean_length,
            report.rows,
            report.threads,
            report.precision,
            report.set,
            report.simd,
            report.seconds
        );
    }
    Ok(())
}

fn bench<T: Real>(args: &VmArgs, outputs: &mut Outputs) -> Result<Report> {
    let threads = rayon::current_num_threads();
    let (programs, data): (Vec<ValidProgram>, Dataset<T>) = match (&args.programs, &args.data) {
        (Some(programs), Some(data)) => {
            let table = gpcal_table::read_table(data)?;
            let (_, programs) = read_programs(programs, table.names())?;
            let data = dataset_for(table, &programs)?;
            (programs, data)
        }
        _ => {
            let functions: &[Op] = match args.set {
                FunctionSet::Arith => &Op::ARITHMETIC,
                FunctionSet::Full => &Op::FUNCTIONS,
                FunctionSet::Operon => &OPERON_SHARED,
            };
            let value = std::mem::size_of::<T>() as u128;
            check_fits(
                &format!("--rows {} x --vars {}", args.rows, args.vars),
                args.rows as u128 * (args.vars as u128 + threads as u128) * value,
            )?;
            check_fits(
                &format!("--count {} x --max-length {}", args.count, args.max_length),
                args.count as u128 * args.max_length as u128 * 16,
            )?;
            let programs =
                random_programs(args.count, args.vars, functions, args.max_length, args.seed);
            (
                programs,
                random_dataset(args.rows, args.vars, args.seed.wrapping_add(1)),
            )
        }
    };
    if let Some(path) = &args.save_programs {
        let mut text = String::new();
        for program in &programs {
            text.push_str(&infix::print(program.program(), data.names()));
            text.push('\n');
        }
        outputs.stage(path, text);
    }
    if let Some(path) = &args.save_data {
        outputs.stage(path, gpcal_table::write::dataset_csv(&data));
    }
    let throughput = measure(&programs, &data, args.repeats);
    let set = match (&args.programs, args.set) {
        (Some(_), _) => "given",
        (None, FunctionSet::Arith) => "arith",
        (None, FunctionSet::Full) => "full",
        (None, FunctionSet::Operon) => "operon",
    };
    Ok(Report {
        gpops: throughput.gpops(),
        programs: programs.len(),
        rows: data.rows(),
        threads,
        precision: T::NAME,
        set,
        seconds: throughput.seconds,
        node_rows: throughput.node_rows,
        mean_length: programs.iter().map(|p| p.len()).sum::<usize>() as f64 / programs.len() as f64,
        simd: default_simd_level().name(),
    })
}
