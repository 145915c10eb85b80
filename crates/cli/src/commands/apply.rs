//! `gpcal apply`: Cartesian targets -> corrected joint commands, with a saved
//! calibration model (kinematics and evolved layer).

use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use clap::Args;
use gpcal_calibrate::commands::{TargetFrame, TargetPoint};
use gpcal_calibrate::model_file::CalibrationModel;
use gpcal_calibrate::pose_table::read_poses;
use gpcal_table::write::{csv_field, header_line, number_line};

use super::pose_io::{UnitFlags, parse_list};
use crate::output::Outputs;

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
    /// Frame of the targets: robot (the robot description's, as `gpcal fk`
    /// answers) or measurement (the device's the model was calibrated in).
    #[arg(long, value_enum, default_value = "robot")]
    frame: TargetFrame,
    /// What the targets are poses of: tool (the robot description's TCP,
    /// what programs are written for) or marker (the point the device measured).
    #[arg(long, value_enum, default_value = "tool")]
    point: TargetPoint,
    /// With `--point marker` and a model calibrated with several markers:
    /// which marker the targets are of (default: the first).
    #[arg(long)]
    marker: Option<String>,
    /// Joint vector to choose the configuration nearest to (default: zeros).
    #[arg(long, allow_hyphen_values = true)]
    near: Option<String>,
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
    let mut commander = CalibrationModel::from_json(&text, &label)?.commander(&label)?;
    if let Some(name) = &args.marker {
        if args.point != TargetPoint::Marker {
            bail!("--marker {name}: targets of a marker need --point marker");
        }
        commander
            .aim_marker(name)
            .map_err(|e| anyhow::anyhow!("--marker: {e}"))?;
    }
    let robot = commander.robot();
    let kinds = robot.joint_kinds();
    let units = args.units.units();
    let table = gpcal_table::read_table::<f64>(&args.targets)?;
    let targets = read_poses(&table, units)?;
    let extras: Vec<&[f64]> = commander
        .extra_inputs()
        .iter()
        .map(|name| {
            table
                .named(name)
                .with_context(|| format!("{label} reads column `{name}`"))
        })
        .collect::<Result<_>>()?;
    let seed: Vec<f64> = match &args.near {
        Some(text) => units.joints_to_si(&parse_list(text, robot.dof(), "--near")?, &kinds),
        None => vec![0.0; robot.dof()],
    };
    let rows = commander.commands(&targets, args.frame, args.point, &extras, &seed)?;
    let (out, failures) = commands_csv(robot, &targets, &rows, units);
    if failures == rows.len() {
        bail!(
            "no target of {} has a joint command (the first: {})",
            args.targets.display(),
            rows[0].as_ref().err().map_or("", |e| e.as_str())
        );
    }
    outputs.stage(&args.output, out);
    outputs.commit()?;
    let point = match args.point {
        TargetPoint::Tool => "tool",
        TargetPoint::Marker => "marker",
    };
    note!(
        "{} {point} targets -> {} ({failures} without a solution, see the `error` column)",
        rows.len(),
        args.output.display()
    );
    Ok(())
}

/// Every target with its joint command, or the reason it has none, as CSV;
/// and how many have none.
fn commands_csv(
    robot: &gpcal_kinematics::Robot,
    targets: &[glam::DAffine3],
    rows: &[Result<Vec<f64>, String>],
    units: gpcal_calibrate::units::Units,
) -> (String, usize) {
    let kinds = robot.joint_kinds();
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
    (out, failures)
}
