//! `gpcal eval`: infix programs, one per line, evaluated over a CSV.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use clap::Args;
use gpcal_vm::csv::read_csv;
use gpcal_vm::{Dataset, Real, Scratch, ValidProgram, infix};

use super::Precision;
use crate::output::{csv_field, write_or_print};

#[derive(Args)]
pub struct EvalArgs {
    /// Text file with one infix program per line (blank lines and `#` comments are skipped).
    #[arg(long)]
    programs: PathBuf,
    /// CSV file with a header of variable names.
    #[arg(long)]
    data: PathBuf,
    #[arg(long, value_enum, default_value = "f64")]
    precision: Precision,
    /// Output CSV, one column per program (standard output when omitted).
    #[arg(short = 'o', long)]
    output: Option<PathBuf>,
}

pub fn run(args: EvalArgs) -> Result<()> {
    match args.precision {
        Precision::F32 => evaluate::<f32>(&args),
        Precision::F64 => evaluate::<f64>(&args),
    }
}

fn evaluate<T: Real + std::fmt::Display>(args: &EvalArgs) -> Result<()> {
    let data: Dataset<T> = read_csv(&args.data)?;
    let (texts, programs) = read_programs(&args.programs, &data)?;
    let mut columns = Vec::with_capacity(programs.len());
    let mut scratch = Scratch::new();
    for program in &programs {
        let mut out = vec![T::ZERO; data.rows()];
        program.evaluate(&data, &mut out, &mut scratch)?;
        columns.push(out);
    }
    let mut csv = String::with_capacity(data.rows() * programs.len() * 12);
    let header: Vec<String> = texts.iter().map(|t| csv_field(t)).collect();
    csv.push_str(&header.join(","));
    csv.push('\n');
    for row in 0..data.rows() {
        for (k, column) in columns.iter().enumerate() {
            if k > 0 {
                csv.push(',');
            }
            write!(csv, "{}", column[row]).expect("writing to a String");
        }
        csv.push('\n');
    }
    write_or_print(args.output.as_deref(), csv.as_bytes())
}

/// Parse and validate every program line; errors name the file, line and column.
pub fn read_programs<T: Real>(
    path: &Path,
    data: &Dataset<T>,
) -> Result<(Vec<String>, Vec<ValidProgram>)> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    let mut texts = Vec::new();
    let mut programs = Vec::new();
    for (index, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let where_ = || format!("{}, line {}", path.display(), index + 1);
        let program = infix::parse(line, data.names()).with_context(where_)?;
        let program = program.validate(data.num_vars()).with_context(where_)?;
        texts.push(line.to_string());
        programs.push(program);
    }
    if programs.is_empty() {
        bail!(
            "{}: no programs (one infix expression per line)",
            path.display()
        );
    }
    Ok((texts, programs))
}
