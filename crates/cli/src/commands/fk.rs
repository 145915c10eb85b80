//! `gpcal fk`: tool poses for joint vectors.

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;
use gpcal_calibrate::pose_table::read_joints;
use gpcal_table::write::{header_line, number_line};

use super::pose_io::{UnitFlags, parse_list};
use super::robot::load_robot;
use crate::output::{Outputs, stage_or_print};

#[derive(Args)]
pub struct FkArgs {
    /// Built-in robot name or description file.
    #[arg(long)]
    robot: String,
    /// One joint vector: "q1,...,qn" (in --degrees/--mm units).
    #[arg(
        long,
        conflicts_with = "data",
        required_unless_present = "data",
        allow_hyphen_values = true
    )]
    joints: Option<String>,
    /// CSV with one joint vector per row: columns `q1 .. qN` by name, each in
    /// the unit its name ends in (`_rad`, `_deg`, `_m`, `_mm`; --degrees/--mm
    /// for names without one); the first N columns when none is named so.
    #[arg(long)]
    data: Option<PathBuf>,
    #[command(flatten)]
    units: UnitFlags,
    /// Output CSV (standard output when omitted).
    #[arg(short = 'o', long)]
    output: Option<PathBuf>,
}

pub fn run(args: FkArgs) -> Result<()> {
    let mut outputs = Outputs::new();
    outputs
        .input("--robot", args.robot.as_ref())
        .input_opt("--data", args.data.as_deref())
        .output_opt("--output", args.output.as_deref())?;
    let robot = load_robot(&args.robot)?;
    let kinds = robot.joint_kinds();
    let units = args.units.units();
    let joints: Vec<Vec<f64>> = match (&args.joints, &args.data) {
        (Some(text), _) => {
            vec![units.joints_to_si(&parse_list(text, robot.dof(), "--joints")?, &kinds)]
        }
        (None, Some(path)) => read_joints(&gpcal_table::read_table(path)?, &kinds, units)?,
        (None, None) => unreachable!("clap requires --joints or --data"),
    };
    let mut header = units.joint_header(&kinds);
    header.extend(units.pose_header());
    let mut out = header_line(&header) + "\n";
    // Rows in parallel (--threads), written in their order.
    use rayon::prelude::*;
    let lines: Vec<String> = joints
        .par_iter()
        .map(|q| -> Result<String> {
            let pose = robot.fk(q)?;
            let mut values = units.joints_from_si(q, &kinds);
            values.extend(units.pose_values(&pose));
            Ok(number_line(&values) + "\n")
        })
        .collect::<Result<_>>()?;
    out.extend(lines);
    stage_or_print(&mut outputs, args.output.as_deref(), out)?;
    outputs.commit()
}
