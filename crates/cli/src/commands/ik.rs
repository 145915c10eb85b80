//! `gpcal ik`: joint vectors for tool poses.

use std::path::PathBuf;

use anyhow::{Result, bail};
use clap::Args;
use gpcal_vm::csv::read_csv;

use super::pose_io::{Units, csv_line, parse_list};
use super::robot::load_robot;
use crate::output::write_or_print;

#[derive(Args)]
pub struct IkArgs {
    /// Built-in robot name or description file.
    #[arg(long)]
    robot: String,
    /// One pose: "x,y,z,roll,pitch,yaw" (fixed-axis roll-pitch-yaw).
    #[arg(
        long,
        conflicts_with = "data",
        required_unless_present = "data",
        allow_hyphen_values = true
    )]
    pose: Option<String>,
    /// CSV with one pose per row: x, y, z, roll, pitch, yaw (the first six columns).
    #[arg(long)]
    data: Option<PathBuf>,
    /// Every closed-form solution, with its configuration, instead of the one nearest the seed.
    #[arg(long)]
    all: bool,
    /// Joint vector the chosen solution should be nearest to (default: all zeros).
    #[arg(long, allow_hyphen_values = true)]
    seed: Option<String>,
    #[command(flatten)]
    units: Units,
    /// Output CSV (standard output when omitted).
    #[arg(short = 'o', long)]
    output: Option<PathBuf>,
}

pub fn run(args: IkArgs) -> Result<()> {
    let robot = load_robot(&args.robot)?;
    let units = args.units;
    let poses: Vec<Vec<f64>> = match (&args.pose, &args.data) {
        (Some(text), _) => vec![parse_list(text, 6, "--pose")?],
        (None, Some(path)) => {
            let data = read_csv::<f64>(path)?;
            if data.num_vars() < 6 {
                bail!(
                    "{}: {} columns, but a pose needs 6 (x, y, z, roll, pitch, yaw)",
                    path.display(),
                    data.num_vars()
                );
            }
            (0..data.rows())
                .map(|r| (0..6).map(|k| data.column(k)[r]).collect())
                .collect()
        }
        (None, None) => bail!("give --pose or --data"),
    };
    let seed: Vec<f64> = match &args.seed {
        Some(text) => parse_list(text, robot.dof(), "--seed")?
            .into_iter()
            .map(|v| units.angle_to_rad(v))
            .collect(),
        None => vec![0.0; robot.dof()],
    };
    let mut out = format!(
        "row,{},{},configuration,error\n",
        units.pose_header(),
        units.joint_header(robot.dof())
    );
    let empty = vec![""; robot.dof()].join(",");
    let mut failures = 0;
    for (row, values) in poses.iter().enumerate() {
        let target = units.pose(values);
        let solutions = if args.all {
            robot.ik_all(&target)
        } else {
            robot.ik(&target, &seed).map(|s| vec![s])
        };
        match solutions {
            Ok(solutions) => {
                for s in solutions {
                    let q: Vec<f64> = s.q.iter().map(|&v| units.angle_from_rad(v)).collect();
                    let label =
                        s.configuration.label() + if s.singular { " (singular)" } else { "" };
                    out.push_str(&format!(
                        "{},{},{},{label},\n",
                        row + 1,
                        csv_line(values),
                        csv_line(&q)
                    ));
                }
            }
            Err(e) => {
                failures += 1;
                out.push_str(&format!(
                    "{},{},{empty},,{}\n",
                    row + 1,
                    csv_line(values),
                    e.to_string().replace(',', ";")
                ));
            }
        }
    }
    write_or_print(args.output.as_deref(), out.as_bytes())?;
    if failures > 0 {
        eprintln!(
            "warning: {failures} of {} pose(s) had no solution (see the `error` column)",
            poses.len()
        );
    }
    Ok(())
}
