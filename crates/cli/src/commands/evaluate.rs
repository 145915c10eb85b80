//! `gpcal evaluate`: score a saved calibration model on new measurements
//! (`CalibrationModel::evaluate` does the work).

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;
use gpcal_calibrate::comparison::EvaluationReport;
use gpcal_calibrate::model_file::CalibrationModel;

use super::calibrate::{load_measurements, load_twin};
use crate::output::Outputs;

#[derive(Args)]
pub struct EvaluateArgs {
    /// A model written by `gpcal calibrate -o`.
    #[arg(long)]
    model: PathBuf,
    /// Measurements to score it on (same measurement frame as the calibration).
    #[arg(long)]
    data: PathBuf,
    /// The simulated twin's truth file, for exact compensation accuracy.
    #[arg(long)]
    truth: Option<PathBuf>,
    /// The device's per-axis standard deviation (mm) for poses the file gives
    /// none: without a twin, compensation is estimated to first order and
    /// this noise is taken out of it.
    #[arg(long, allow_hyphen_values = true)]
    noise_mm: Option<f64>,
    #[arg(long)]
    report: Option<PathBuf>,
}

pub fn run(args: EvaluateArgs) -> Result<()> {
    let mut outputs = Outputs::new();
    outputs
        .input("--model", &args.model)
        .input("--data", &args.data)
        .input_opt("--truth", args.truth.as_deref())
        .output_opt("--report", args.report.as_deref())?;
    let label = args.model.display().to_string();
    let data = args.data.display().to_string();
    let text = super::read_text(&args.model)?;
    let model = CalibrationModel::from_json(&text, &label)?;
    let mut set = load_measurements(&args.data, &model.calibrated_robot(&label)?)?;
    if let Some(noise) = args.noise_mm {
        set = set
            .with_position_std(noise * 1e-3)
            .map_err(|e| anyhow::anyhow!("--noise-mm: {e}"))?;
    }
    let twin = args.truth.as_deref().map(load_twin).transpose()?;
    let evaluation = model.evaluate(&label, &set, &data, twin.as_ref())?;
    let scores = &evaluation.accuracy;
    let (f, c) = (&scores.forward, &scores.compensation);
    say!(
        "{} model on {} poses of {data}",
        model.method,
        evaluation.poses
    );
    say!("compensation: {}", evaluation.compensation_basis);
    say!(
        "forward      mean {:.4}  rms {:.4}  p95 {:.4}  max {:.4} mm",
        f.mean,
        f.rms,
        f.p95,
        f.max
    );
    say!(
        "compensation mean {:.4}  rms {:.4}  p95 {:.4}  max {:.4} mm",
        c.mean,
        c.rms,
        c.p95,
        c.max
    );
    if scores.singular > 0 || scores.unreachable > 0 {
        note!(
            "note: left out: {} pose(s) at a singularity, {} unreachable (of compensation)",
            scores.singular,
            scores.unreachable
        );
    }
    if let Some(path) = &args.report {
        let report = EvaluationReport::new(&evaluation, &label, &model.method, &data);
        outputs.stage(path, report.to_json());
    }
    outputs.commit()
}
