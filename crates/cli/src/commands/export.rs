//! `gpcal export`: a calibration model's evolved layer as standalone source.

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;
use gpcal_calibrate::model_file::CalibrationModel;
use gpcal_vm::export::Language;

use crate::output::{Outputs, stage_or_print};

#[derive(Args)]
pub struct ExportArgs {
    /// A model written by `gpcal calibrate -o` (a GP method's).
    #[arg(long)]
    model: PathBuf,
    /// C, Rust and Python: the features and the programs, standalone; SymPy:
    /// one expression per output over the features (for symbolic work).
    #[arg(long, value_enum)]
    lang: Language,
    /// Source file to write (standard output when omitted).
    #[arg(short = 'o', long)]
    output: Option<PathBuf>,
}

pub fn run(args: ExportArgs) -> Result<()> {
    let mut outputs = Outputs::new();
    outputs
        .input("--model", &args.model)
        .output_opt("--output", args.output.as_deref())?;
    let label = args.model.display().to_string();
    let text = super::read_text(&args.model)?;
    let model = CalibrationModel::from_json(&text, &label)?;
    let source = gpcal_calibrate::export::export(&model, args.lang, &label)?;
    stage_or_print(&mut outputs, args.output.as_deref(), source)?;
    outputs.commit()
}
