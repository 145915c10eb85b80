//! `gpcal apply`: Cartesian targets -> corrected joint commands, with a saved
//! calibration model (kinematics and evolved layer).

use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use clap::{Args, ValueEnum};
use glam::DAffine3;
use gpcal_calibrate::Measurement;
use gpcal_calibrate::model_file::CalibrationModel;
use gpcal_vm::csv::read_csv;
use rayon::prelude::*;

use super::pose_io::{Units, csv_line, parse_list};
use super::with_threads;
use crate::output::write_atomic;

/// The frame targets are given in.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum TargetFrame {
    /// The calibrated robot's base frame (where offline programs live).
    Robot,
    /// The measurement device's frame the model was calibrated in.
    Measurement,
}

#[derive(Args)]
pub struct ApplyArgs {
    /// A model written by `gpcal calibrate -o`.
    #[arg(long)]
    model: PathBuf,
    /// CSV of targets: x, y, z, roll, pitch, yaw (the first six columns), plus
    /// any extra inputs the model reads, by name (e.g. `temperature_c`).
    #[arg(long)]
    targets: PathBuf,
    #[arg(long, value_enum, default_value = "robot")]
    frame: TargetFrame,
    /// Joint vector to choose the configuration nearest to (default: zeros).
    #[arg(long, allow_hyphen_values = true)]
    seed: Option<String>,
    #[arg(long, default_value_t = 0)]
    threads: usize,
    #[command(flatten)]
    units: Units,
    /// Joint commands CSV to write.
    #[arg(short = 'o', long)]
    output: PathBuf,
}

pub fn run(args: ApplyArgs) -> Result<()> {
    let label = args.model.display().to_string();
    let text =
        std::fs::read_to_string(&args.model).with_context(|| format!("cannot read {label}"))?;
    let model = CalibrationModel::from_json(&text, &label)?;
    let robot = model.calibrated_robot(&label)?;
    let nominal = model.registered_nominal(&label)?;
    let pose_model = model.pose_model(&label)?;
    let data = read_csv::<f64>(&args.targets)?;
    if data.num_vars() < 6 {
        bail!(
            "{}: {} columns, but a target needs 6 (x, y, z, roll, pitch, yaw)",
            args.targets.display(),
            data.num_vars()
        );
    }
    let extra_columns: Vec<usize> = model
        .extra_inputs()
        .iter()
        .map(|name| {
            data.index_of(name).with_context(|| {
                format!(
                    "{}: the model reads column `{name}`, which the targets lack",
                    args.targets.display()
                )
            })
        })
        .collect::<Result<_>>()?;
    let seed: Vec<f64> = match &args.seed {
        Some(text) => parse_list(text, robot.dof(), "--seed")?
            .into_iter()
            .map(|v| args.units.angle_to_rad(v))
            .collect(),
        None => vec![0.0; robot.dof()],
    };
    let units = args.units;
    let to_measurement = match args.frame {
        TargetFrame::Robot => robot.base,
        TargetFrame::Measurement => DAffine3::IDENTITY,
    };
    let rows: Vec<Result<Vec<f64>, String>> = with_threads(args.threads, || {
        // The nominal model's closed form picks the configuration (and, where
        // it finds none, says why); the calibrated model and its layer refine
        // from there.
        let prepared: Vec<((DAffine3, Measurement), Option<String>)> = (0..data.rows())
            .into_par_iter()
            .map(|row| {
                let values: Vec<f64> = (0..6).map(|k| data.column(k)[row]).collect();
                let target = to_measurement * units.pose(&values);
                let (near, why) = match nominal.ik(&target, &seed) {
                    Ok(s) => (s.q.into_vec(), None),
                    Err(e) => (seed.clone(), Some(format!("nominal model: {e}"))),
                };
                let m = Measurement {
                    q: near,
                    position: target.translation,
                    orientation: Some(target.matrix3),
                    position_std: None,
                    extra: extra_columns.iter().map(|&k| data.column(k)[row]).collect(),
                };
                ((target, m), why)
            })
            .collect();
        let (jobs, why): (Vec<_>, Vec<_>) = prepared.into_iter().unzip();
        pose_model
            .commands(&jobs)
            .into_iter()
            .zip(why)
            .map(|(q, why)| {
                q.filter(|q| robot.within_limits(q)).ok_or_else(|| {
                    why.unwrap_or_else(|| "no joints within limits reach this target".to_string())
                })
            })
            .collect()
    })?;
    let mut out = format!(
        "row,{},{},error\n",
        units.pose_header(),
        units.joint_header(robot.dof())
    );
    let empty = vec![""; robot.dof()].join(",");
    let mut failures = 0;
    for (row, result) in rows.iter().enumerate() {
        let values: Vec<f64> = (0..6).map(|k| data.column(k)[row]).collect();
        match result {
            Ok(q) => {
                let q: Vec<f64> = q.iter().map(|&v| units.angle_from_rad(v)).collect();
                out.push_str(&format!(
                    "{},{},{},\n",
                    row + 1,
                    csv_line(&values),
                    csv_line(&q)
                ));
            }
            Err(e) => {
                failures += 1;
                out.push_str(&format!("{},{},{empty},{e}\n", row + 1, csv_line(&values)));
            }
        }
    }
    write_atomic(&args.output, out.as_bytes())?;
    eprintln!(
        "{} targets -> {} ({failures} without a solution, see the `error` column)",
        rows.len(),
        args.output.display()
    );
    Ok(())
}
