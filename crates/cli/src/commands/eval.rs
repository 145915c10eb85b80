//! `gpcal eval`: infix programs, one per line, evaluated over a CSV.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use clap::Args;
use gpcal_table::write::header_line;
use gpcal_table::{Cells, Table};
use gpcal_vm::{Dataset, Op, Real, Scratch, ValidProgram, infix};

use super::Precision;
use crate::output::{Outputs, stage_or_print};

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
    let mut outputs = Outputs::new();
    outputs
        .input("--programs", &args.programs)
        .input("--data", &args.data)
        .output_opt("--output", args.output.as_deref())?;
    let csv = match args.precision {
        Precision::F32 => evaluate::<f32>(&args)?,
        Precision::F64 => evaluate::<f64>(&args)?,
    };
    stage_or_print(&mut outputs, args.output.as_deref(), csv)?;
    outputs.commit()
}

fn evaluate<T: Real + std::fmt::Display>(args: &EvalArgs) -> Result<String> {
    let table: Table<T> = gpcal_table::read_table(&args.data)?;
    let (texts, programs) = read_programs(&args.programs, table.names())?;
    let data = dataset_for(table, &programs)?;
    let mut columns = Vec::with_capacity(programs.len());
    let mut scratch = Scratch::new();
    for program in &programs {
        let mut out = vec![T::ZERO; data.rows()];
        program.evaluate(&data, &mut out, &mut scratch)?;
        columns.push(out);
    }
    let mut csv = String::with_capacity(data.rows() * programs.len() * 12);
    csv.push_str(&header_line(&texts));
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
    Ok(csv)
}

/// The table as the programs' dataset (its columns moved, not copied): every
/// column they read must be finite numbers; a column none reads (an `id`, a
/// comment) may hold anything and is passed as zeros.
pub fn dataset_for<T: Real>(mut table: Table<T>, programs: &[ValidProgram]) -> Result<Dataset<T>> {
    let mut read = vec![false; table.names().len()];
    for program in programs {
        for instr in program.code() {
            if matches!(instr.op, Op::Var | Op::Weighted) {
                read[instr.arg as usize] = true;
            }
        }
    }
    let used: Vec<usize> = (0..read.len()).filter(|&k| read[k]).collect();
    table.check_all(&used, Cells::Finite)?;
    let mut columns = Vec::with_capacity(read.len());
    for k in 0..read.len() {
        // Columns are moved out; only those that cannot be numbers become zeros.
        columns.push(match table.take_column(k, Cells::Finite) {
            Ok(column) => column,
            Err(_) => vec![T::ZERO; table.rows()],
        });
    }
    Ok(Dataset::from_columns(table.names().to_vec(), columns)?)
}

/// Parse and validate every program line; errors name the file, line and column.
pub fn read_programs(path: &Path, names: &[String]) -> Result<(Vec<String>, Vec<ValidProgram>)> {
    let text = super::read_text(path)?;
    // Any line end (\n, \r\n, a lone \r) and no byte-order mark.
    let text = text
        .strip_prefix('\u{feff}')
        .unwrap_or(&text)
        .replace("\r\n", "\n")
        .replace('\r', "\n");
    let mut texts = Vec::new();
    let mut programs = Vec::new();
    for (index, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let where_ = || format!("{}, line {}", path.display(), index + 1);
        let program = infix::parse(line, names).with_context(where_)?;
        let program = program.validate(names.len()).with_context(where_)?;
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
