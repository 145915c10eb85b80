//! `gpcal ik`: joint vectors for tool poses.

use std::path::PathBuf;

use anyhow::{Result, bail};
use clap::Args;
use glam::DAffine3;
use gpcal_calibrate::pose_table::read_poses;
use gpcal_calibrate::units::Units;
use gpcal_kinematics::Robot;
use gpcal_kinematics::ik::IkError;
use gpcal_table::write::{csv_field, header_line, number_line};

use super::pose_io::{UnitFlags, parse_list, parse_pose};
use super::robot::load_robot;
use crate::output::{Outputs, stage_or_print};

#[derive(Args)]
pub struct IkArgs {
    /// Built-in robot name or description file.
    #[arg(long)]
    robot: String,
    /// One pose: "x,y,z,roll,pitch,yaw" (fixed-axis roll-pitch-yaw, in --degrees/--mm units).
    #[arg(
        long,
        conflicts_with = "data",
        required_unless_present = "data",
        allow_hyphen_values = true
    )]
    pose: Option<String>,
    /// CSV with one pose per row: columns x, y, z, roll, pitch, yaw by name,
    /// each in the unit its name ends in (`x_mm`, `yaw_deg`; --degrees/--mm for
    /// names without one); the first six columns when none is named so.
    #[arg(long)]
    data: Option<PathBuf>,
    /// Every closed-form solution, with its configuration, instead of the one nearest --near.
    #[arg(long)]
    all: bool,
    /// Joint vector the chosen solution should be nearest to (default: all zeros).
    #[arg(long, allow_hyphen_values = true)]
    near: Option<String>,
    #[command(flatten)]
    units: UnitFlags,
    /// Output CSV (standard output when omitted).
    #[arg(short = 'o', long)]
    output: Option<PathBuf>,
}

pub fn run(args: IkArgs) -> Result<()> {
    let mut outputs = Outputs::new();
    outputs
        .input("--robot", args.robot.as_ref())
        .input_opt("--data", args.data.as_deref())
        .output_opt("--output", args.output.as_deref())?;
    let robot = load_robot(&args.robot)?;
    let kinds = robot.joint_kinds();
    let units = args.units.units();
    let poses = match (&args.pose, &args.data) {
        (Some(text), _) => vec![units.pose(&parse_pose(text, "--pose")?)],
        (None, Some(path)) => read_poses(&gpcal_table::read_table(path)?, units)?,
        (None, None) => unreachable!("clap requires --pose or --data"),
    };
    let seed: Vec<f64> = match &args.near {
        Some(text) => units.joints_to_si(&parse_list(text, robot.dof(), "--near")?, &kinds),
        None => vec![0.0; robot.dof()],
    };
    let (out, failures) = solutions_csv(&robot, &poses, &seed, args.all, units);
    if args.pose.is_some()
        && let Some((_, e)) = failures.first()
    {
        bail!("--pose: no solution: {e}");
    }
    if failures.len() == poses.len() {
        bail!(
            "no pose of {} has a solution (the first: {})",
            args.data
                .as_ref()
                .map_or("--data".into(), |p| p.display().to_string()),
            failures[0].1
        );
    }
    stage_or_print(&mut outputs, args.output.as_deref(), out)?;
    outputs.commit()?;
    if !failures.is_empty() {
        warn!(
            "warning: {} of {} pose(s) had no solution (see the `error` column)",
            failures.len(),
            poses.len()
        );
    }
    Ok(())
}

/// The solutions of every pose as CSV (a line per solution, or the reason
/// there is none), and the poses without one.
fn solutions_csv(
    robot: &Robot,
    poses: &[DAffine3],
    seed: &[f64],
    all: bool,
    units: Units,
) -> (String, Vec<(usize, IkError)>) {
    let kinds = robot.joint_kinds();
    let mut header = vec!["row".to_string()];
    header.extend(units.pose_header());
    header.extend(units.joint_header(&kinds));
    header.extend(["configuration".to_string(), "error".to_string()]);
    let mut out = header_line(&header) + "\n";
    let empty = vec![""; robot.dof()].join(",");
    let mut failures = Vec::new();
    // Solved in parallel (--threads), written in the poses' order.
    use rayon::prelude::*;
    let solved: Vec<_> = poses
        .par_iter()
        .map(|target| {
            if all {
                robot.ik_all(target)
            } else {
                robot.ik(target, seed).map(|s| vec![s])
            }
        })
        .collect();
    for (row, (target, solutions)) in poses.iter().zip(solved).enumerate() {
        let pose_cells = number_line(&units.pose_values(target));
        match solutions {
            Ok(solutions) => {
                for s in solutions {
                    let q = units.joints_from_si(&s.q, &kinds);
                    let label =
                        s.configuration.label() + if s.singular { " (singular)" } else { "" };
                    out.push_str(&format!(
                        "{},{pose_cells},{},{},\n",
                        row + 1,
                        number_line(&q),
                        csv_field(&label)
                    ));
                }
            }
            Err(e) => {
                out.push_str(&format!(
                    "{},{pose_cells},{empty},,{}\n",
                    row + 1,
                    csv_field(&e.to_string())
                ));
                failures.push((row, e));
            }
        }
    }
    (out, failures)
}
