//! `gpcal import`: measurement files of other systems into gpcal's CSV format.

use std::path::PathBuf;

use anyhow::Result;
use clap::{Args, Subcommand};
use gpcal_calibrate::ipa::read_ipa;
use gpcal_calibrate::measurement_csv::write_measurements;

use super::pose_io::UnitFlags;
use crate::output::Outputs;

#[derive(Subcommand)]
pub enum ImportCommand {
    /// IPA UR10 laser-tracker series (`;`-separated, decimal commas, mm): joints,
    /// marker positions in the tracker frame, standard deviations, temperature.
    Ipa(IpaArgs),
}

#[derive(Args)]
pub struct IpaArgs {
    /// An IPA `measurements_*.csv` file.
    file: PathBuf,
    #[command(flatten)]
    units: UnitFlags,
    /// Measurement CSV to write.
    #[arg(short = 'o', long)]
    output: PathBuf,
}

pub fn run(command: ImportCommand) -> Result<()> {
    match command {
        ImportCommand::Ipa(args) => {
            let mut outputs = Outputs::new();
            outputs
                .input("the IPA file", &args.file)
                .output("--output", &args.output)?;
            let import = read_ipa(&args.file)?;
            for skipped in &import.skipped {
                note!(
                    "skipped {}, line {}: no value in column `{}`",
                    args.file.display(),
                    skipped.line,
                    skipped.column
                );
            }
            outputs.stage(
                &args.output,
                write_measurements(&import.set, &[], args.units.units()),
            );
            outputs.commit()?;
            note!(
                "imported {} poses ({} skipped) -> {}",
                import.set.len(),
                import.skipped.len(),
                args.output.display()
            );
            Ok(())
        }
    }
}
