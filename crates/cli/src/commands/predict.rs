//! `gpcal predict`: apply a model written by `gpcal regress -o` to a CSV.

use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use clap::Args;
use gpcal_evolve::model_file::ModelFile;
use gpcal_table::Cells;
use gpcal_table::write::csv_field;

use crate::output::{Outputs, stage_or_print};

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

pub fn run(args: PredictArgs) -> Result<()> {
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
