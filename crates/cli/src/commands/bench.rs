//! `gpcal bench vm`: interpreter throughput, by the Operon protocol or on given programs.

use std::path::PathBuf;

use anyhow::Result;
use clap::{Args, Subcommand, ValueEnum};
use gpcal_vm::csv::read_csv;
use gpcal_vm::interpreter::default_simd_level;
use gpcal_vm::throughput::{measure, random_dataset, random_programs};
use gpcal_vm::{Dataset, Op, Real, ValidProgram, infix};
use serde::Serialize;

use super::{Precision, with_threads};
use crate::commands::eval::read_programs;
use crate::output::{dataset_csv, write_atomic};

#[derive(Subcommand)]
pub enum BenchCommand {
    /// Time the bytecode VM (GPops/s = sum of program length x rows / seconds).
    Vm(VmArgs),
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
    /// Worker threads (0 = one per core).
    #[arg(long, default_value_t = 0)]
    threads: usize,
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
    let BenchCommand::Vm(args) = command;
    let report = match args.precision {
        Precision::F32 => bench::<f32>(&args)?,
        Precision::F64 => bench::<f64>(&args)?,
    };
    if args.json {
        println!("{}", serde_json::to_string(&report)?);
    } else {
        println!(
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

fn bench<T: Real>(args: &VmArgs) -> Result<Report> {
    let (programs, data): (Vec<ValidProgram>, Dataset<T>) = match (&args.programs, &args.data) {
        (Some(programs), Some(data)) => {
            let data = read_csv(data)?;
            let (_, programs) = read_programs(programs, &data)?;
            (programs, data)
        }
        _ => {
            let functions: &[Op] = match args.set {
                FunctionSet::Arith => &Op::ARITHMETIC,
                FunctionSet::Full => &Op::FUNCTIONS,
                FunctionSet::Operon => &OPERON_SHARED,
            };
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
        write_atomic(path, text.as_bytes())?;
    }
    if let Some(path) = &args.save_data {
        write_atomic(path, dataset_csv(&data).as_bytes())?;
    }
    let threads = if args.threads == 0 {
        rayon::current_num_threads()
    } else {
        args.threads
    };
    let throughput = with_threads(threads, || measure(&programs, &data, args.repeats))?;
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
