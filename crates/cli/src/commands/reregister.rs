//! `gpcal reregister`: a saved calibration taken to another setup (the
//! tracker or the robot moved, the marker remounted), registered anew on
//! poses measured there (`reregistration::reregistered` does the work).

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;
use gpcal_calibrate::model_file::CalibrationModel;
use gpcal_calibrate::reregistration::{marker_moved, reregistered};

use super::calibrate::load_measurements;
use crate::output::Outputs;

#[derive(Args)]
pub struct ReregisterArgs {
    /// A model written by `gpcal calibrate -o`.
    #[arg(long)]
    model: PathBuf,
    /// Poses measured in the new setup (gpcal's CSV; a few dozen that turn
    /// every joint are plenty: only the device frame and markers are fitted).
    #[arg(long)]
    data: PathBuf,
    /// The model in the new setup (everything about the robot kept).
    #[arg(short, long)]
    output: PathBuf,
}

pub fn run(args: ReregisterArgs) -> Result<()> {
    let mut outputs = Outputs::new();
    outputs
        .input("--model", &args.model)
        .input("--data", &args.data)
        .output("--output", &args.output)?;
    let label = args.model.display().to_string();
    let model = CalibrationModel::from_json(&super::read_text(&args.model)?, &label)?;
    let set = load_measurements(&args.data, &model.calibrated_robot(&label)?)?;
    let moved = reregistered(&model, &set, &label)?;
    let frame = moved.cell(&label)?.measurement_from_robot.translation * 1e3;
    say!(
        "{} model registered on {} poses of {}: robot frame at [{:.3}, {:.3}, {:.3}] mm in the device's",
        model.method,
        set.len(),
        args.data.display(),
        frame.x,
        frame.y,
        frame.z
    );
    if let Some(shift) = marker_moved(&model, &moved, &label)? {
        warn!(
            "warning: the marker sits {:.1} mm from where the calibration had it: a point marker identifies the flange only as far as its own lever arm shows, so targets of this marker carry errors the calibration never saw (calibrate again with it)",
            shift * 1e3
        );
    }
    outputs.stage(&args.output, moved.to_json());
    outputs.commit()
}
