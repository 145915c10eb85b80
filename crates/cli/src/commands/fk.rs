//! `gpcal fk`: tool poses for joint vectors.

use std::path::PathBuf;

use anyhow::{Result, bail};
use clap::Args;
use gpcal_vm::csv::read_csv;

use super::pose_io::{Units, csv_line, parse_list};
use super::robot::load_robot;
use crate::output::write_or_print;

#[derive(Args)]
pub struct FkArgs {
    /// Built-in robot name or description file.
    #[arg(long)]
    robot: String,
    /// One joint vector: "q1,...,qn".
    #[arg(
        long,
        conflicts_with = "data",
        required_unless_present = "data",
        allow_hyphen_values = true
    )]
    joints: Option<String>,
    /// CSV with one joint vector per row (the first `dof` columns).
    #[arg(long)]
    data: Option<PathBuf>,
    #[command(flatten)]
    units: Units,
    /// Output CSV (standard output when omitted).
    #[arg(short = 'o', long)]
    output: Option<PathBuf>,
}

pub fn run(args: FkArgs) -> Result<()> {
    let robot = load_robot(&args.robot)?;
    let units = args.units;
    let joint_rows: Vec<Vec<f64>> = match (&args.joints, &args.data) {
        (Some(text), _) => vec![parse_list(text, robot.dof(), "--joints")?],
        (None, Some(path)) => {
            let data = read_csv::<f64>(path)?;
            if data.num_vars() < robot.dof() {
                bail!(
                    "{}: {} columns, but `{}` has {} joints",
                    path.display(),
                    data.num_vars(),
                    robot.name,
                    robot.dof()
                );
            }
            (0..data.rows())
                .map(|r| (0..robot.dof()).map(|k| data.column(k)[r]).collect())
                .collect()
        }
        (None, None) => bail!("give --joints or --data"),
    };
    let mut out = format!(
        "{},{}\n",
        units.joint_header(robot.dof()),
        units.pose_header()
    );
    for q in &joint_rows {
        let q_rad: Vec<f64> = q.iter().map(|&v| units.angle_to_rad(v)).collect();
        let pose = robot.fk(&q_rad)?;
        out.push_str(&format!(
            "{},{}\n",
            csv_line(q),
            csv_line(&units.pose_values(&pose))
        ));
    }
    write_or_print(args.output.as_deref(), out.as_bytes())
}
