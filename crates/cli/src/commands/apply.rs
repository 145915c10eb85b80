//! `gpcal apply`: Cartesian targets -> corrected joint commands, with a saved
//! calibration model (kinematics and evolved layer).

use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use clap::{Args, ValueEnum};
use glam::DAffine3;
use gpcal_calibrate::Measurement;
use gpcal_calibrate::model_file::CalibrationModel;
use gpcal_calibrate::pose_table::read_poses;
use gpcal_table::write::{csv_field, header_line, number_line};
use rayon::prelude::*;

use super::pose_io::{UnitFlags, parse_list};
use super::with_threads;
use crate::output::Outputs;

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
    /// CSV of targets: x, y, z, roll, pitch, yaw by name, each in the unit its
    /// name ends in (`x_mm`, `yaw_deg`; --mm/--degrees for names without one),
    /// plus any extra inputs the model reads (e.g. `temperature_c`).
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
    units: UnitFlags,
    /// Joint commands CSV to write.
    #[arg(short = 'o', long)]
    output: PathBuf,
}

pub fn run(args: ApplyArgs) -> Result<()> {
    let mut outputs = Outputs::new();
    outputs
        .input("--model", &args.model)
        .input("--targets", &args.targets)
        .output("--output", &args.output)?;
    let label = args.model.display().to_string();
    let text = super::read_text(&args.model)?;
    let model = CalibrationModel::from_json(&text, &label)?;
    let robot = model.calibrated_robot(&label)?;
    let kinds = robot.joint_kinds();
    let nominal = model.registered_nominal(&label)?;
    let pose_model = model.pose_model(&label)?;
    let units = args.units.units();
    let table = gpcal_table::read_table::<f64>(&args.targets)?;
    let targets = read_poses(&table, units)?;
    let extras: Vec<&[f64]> = model
        .extra_inputs()
        .iter()
        .map(|name| {
            table
                .named(name)
                .with_context(|| format!("{label} reads column `{name}`"))
        })
        .collect::<Result<_>>()?;
    let seed: Vec<f64> = match &args.seed {
        Some(text) => units.joints_to_si(&parse_list(text, robot.dof(), "--seed")?, &kinds),
        None => vec![0.0; robot.dof()],
    };
    let to_measurement = match args.frame {
        TargetFrame::Robot => robot.base,
        TargetFrame::Measurement => DAffine3::IDENTITY,
    };
    let rows: Vec<Result<Vec<f64>, String>> = with_threads(args.threads, || {
        // The nominal model's closed form picks the configuration (and, where
        // it finds none, says why); the calibrated model and its layer refine
        // from there.
        let prepared: Vec<((DAffine3, Measurement), Option<String>)> = (0..targets.len())
            .into_par_iter()
            .map(|row| {
                let target = to_measurement * targets[row];
                let (near, why) = match nominal.ik(&target, &seed) {
                    Ok(s) => (s.q.into_vec(), None),
                    Err(e) => (seed.clone(), Some(format!("nominal model: {e}"))),
                };
                let m = Measurement {
                    q: near,
                    position: target.translation,
                    orientation: Some(target.matrix3),
                    position_std: None,
                    extra: extras.iter().map(|column| column[row]).collect(),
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
    let mut header = vec!["row".to_string()];
    header.extend(units.pose_header());
    header.extend(units.joint_header(&kinds));
    header.push("error".to_string());
    let mut out = header_line(&header) + "\n";
    let empty = vec![""; robot.dof()].join(",");
    let mut failures = 0;
    for (row, result) in rows.iter().enumerate() {
        let pose_cells = number_line(&units.pose_values(&targets[row]));
        match result {
            Ok(q) => {
                out.push_str(&format!(
                    "{},{pose_cells},{},\n",
                    row + 1,
                    number_line(&units.joints_from_si(q, &kinds))
                ));
            }
            Err(e) => {
                failures += 1;
                out.push_str(&format!(
                    "{},{pose_cells},{empty},{}\n",
                    row + 1,
                    csv_field(e)
                ));
            }
        }
    }
    if failures == rows.len() {
        bail!(
            "no target of {} has a joint command (the first: {})",
            args.targets.display(),
            rows[0].as_ref().err().map_or("", |e| e.as_str())
        );
    }
    outputs.stage(&args.output, out);
    outputs.commit()?;
    note!(
        "{} targets -> {} ({failures} without a solution, see the `error` column)",
        rows.len(),
        args.output.display()
    );
    Ok(())
}
