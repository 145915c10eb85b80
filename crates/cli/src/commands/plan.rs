//! `gpcal plan`: which poses to measure for a calibration
//! (`gpcal_calibrate::planning` chooses them).

use std::path::PathBuf;

use anyhow::{Result, bail};
use clap::Args;
use gpcal_calibrate::planning::plan_poses;
use gpcal_calibrate::pose_table::read_joints;
use gpcal_calibrate::simulate::{sample_joints, stream};
use gpcal_table::write::{header_line, number_line};

use super::pose_io::UnitFlags;
use super::robot::load_robot;
use crate::output::{Outputs, stage_or_print};

/// Most random candidates: the choice costs candidates x parameters^2 per pose.
const MAX_POOL: usize = 100_000;

#[derive(Args)]
pub struct PlanArgs {
    /// Built-in robot name or description file.
    #[arg(long)]
    robot: String,
    /// Poses to choose.
    #[arg(long)]
    count: usize,
    /// Candidate joint vectors (CSV, columns `q1 .. qN` by name and unit); by
    /// default --pool random poses within the joint limits, above the base
    /// and away from singularities.
    #[arg(long)]
    candidates: Option<PathBuf>,
    /// Random candidates to choose from when --candidates is not given.
    #[arg(long, default_value_t = 2000, conflicts_with = "candidates")]
    pool: usize,
    /// Plan for a device that also measures orientation (a 6D probe): six
    /// equations a pose, the tool's rotation identified too.
    #[arg(long)]
    orientation: bool,
    /// Seed of the random candidates and of the random poses the plan is compared with.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    #[command(flatten)]
    units: UnitFlags,
    /// Joint vectors CSV to write (standard output when omitted).
    #[arg(short = 'o', long)]
    output: Option<PathBuf>,
}

pub fn run(args: PlanArgs) -> Result<()> {
    let mut outputs = Outputs::new();
    outputs
        .input("--robot", args.robot.as_ref())
        .input_opt("--candidates", args.candidates.as_deref())
        .output_opt("--output", args.output.as_deref())?;
    let robot = load_robot(&args.robot)?;
    let kinds = robot.joint_kinds();
    let units = args.units.units();
    let candidates = match &args.candidates {
        Some(path) => read_joints(&gpcal_table::read_table(path)?, &kinds, units)?,
        None => {
            if !(1..=MAX_POOL).contains(&args.pool) {
                bail!("--pool must be 1 to {MAX_POOL}, got {}", args.pool);
            }
            sample_joints(&robot, args.pool, &mut stream(args.seed, 100))?
        }
    };
    let plan = plan_poses(&robot, &candidates, args.count, args.orientation, args.seed)
        .map_err(super::calibrate::calibrate_error)?;
    let mut out = header_line(&units.joint_header(&kinds)) + "\n";
    for &i in &plan.chosen {
        out.push_str(&number_line(&units.joints_from_si(&candidates[i], &kinds)));
        out.push('\n');
    }
    stage_or_print(&mut outputs, args.output.as_deref(), out)?;
    outputs.commit()?;
    note!(
        "planned {} of {} candidate poses: condition number {:.1}, observability O1 {:.3e} (random poses of the same count: {:.1}, {:.3e})",
        plan.chosen.len(),
        candidates.len(),
        plan.condition_number,
        plan.observability_o1,
        plan.random_condition_number,
        plan.random_observability_o1
    );
    Ok(())
}
