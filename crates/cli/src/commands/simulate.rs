//! `gpcal simulate`: measurements of a deliberately imperfect twin of a robot.

use std::path::PathBuf;

use super::pose_io::{UnitFlags, parse_list};
use super::robot::load_robot;
use crate::output::Outputs;
use anyhow::{Context, Result, bail};
use clap::Args;
use gpcal_calibrate::measurement_csv::write_measurements;
use gpcal_calibrate::pose_table::read_poses;
use gpcal_calibrate::simulate::{
    ErrorKinds, Simulator, SpecError, TwinSpec, sample_joints, stream, temperature_profile,
};
use gpcal_calibrate::truth::Truth;

#[derive(Args)]
pub struct SimulateArgs {
    /// Nominal robot: built-in name or description file (not needed with --truth).
    #[arg(long, required_unless_present = "truth")]
    robot: Option<String>,
    /// Measure an existing twin (a file from --save-truth) instead of drawing a new one.
    #[arg(long, conflicts_with_all = ["robot", "errors"])]
    truth: Option<PathBuf>,
    /// Error sources: any of geometric, compliance, gear, thermal, backlash (or all, none).
    #[arg(long, default_value = "geometric")]
    errors: Option<String>,
    /// Number of random poses (within limits, tool above the base plane, away from singularities).
    #[arg(long, default_value_t = 100, conflicts_with = "targets")]
    poses: usize,
    /// Poses to command instead of random ones: CSV of x, y, z, roll, pitch, yaw in the
    /// robot base frame (by name, in the units the names end in; --mm/--degrees
    /// for names without one), reached by nominal IK.
    #[arg(long)]
    targets: Option<PathBuf>,
    /// Measurement noise, standard deviation per axis (mm).
    #[arg(long, default_value_t = 0.01)]
    noise_mm: f64,
    /// Orientation noise, standard deviation per axis (degrees), with --orientation.
    #[arg(long, default_value_t = 0.001)]
    noise_deg: f64,
    /// Also measure orientation (the tracker's 6D probe).
    #[arg(long)]
    orientation: bool,
    /// Spread of length errors (mm, one standard deviation).
    #[arg(long, default_value_t = 0.2)]
    length_sigma_mm: f64,
    /// Spread of angle errors (degrees, one standard deviation).
    #[arg(long, default_value_t = 0.02)]
    angle_sigma_deg: f64,
    /// Joint deflection under the largest gravity torque (mrad): sets the stiffnesses.
    #[arg(long, default_value_t = 0.2)]
    compliance_mrad: f64,
    /// Each joint's stiffness off that by a random factor up to this
    /// (log-uniform per joint; 1: every joint deflects alike).
    #[arg(long, default_value_t = 1.0)]
    compliance_spread: f64,
    /// Largest gear harmonic amplitude (degrees).
    #[arg(long, default_value_t = 0.0057)]
    gear_deg: f64,
    /// Gear harmonics of random orders from 1 to N (two per joint) instead
    /// of the first and second.
    #[arg(long, value_name = "N")]
    gear_max_order: Option<u32>,
    /// Largest backlash, a joint's whole gear play (degrees; each joint's is
    /// drawn from half that to all of it). Gravity holds a loaded joint
    /// against one flank; an unloaded one stands mid-play.
    #[arg(long, default_value_t = 1.0 / 60.0)]
    backlash_deg: f64,
    /// Payload at the tool point (kg), loading the compliant joints.
    #[arg(long, default_value_t = 0.0)]
    payload_kg: f64,
    /// Nominal marker position on the flange: "x,y,z" in mm.
    #[arg(
        long,
        default_value = "0,0,100",
        allow_hyphen_values = true,
        conflicts_with = "marker"
    )]
    marker_mm: String,
    /// Several markers instead, each "NAME=x,y,z" (mm on the flange; give
    /// the flag once per marker): every pose is measured with each, and the
    /// file names which in its `marker` column. Markers apart on the flange
    /// let a calibration place the flange itself, not only one point on it.
    #[arg(long, allow_hyphen_values = true)]
    marker: Vec<String>,
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Write the hidden errors (TOML) here.
    #[arg(long)]
    save_truth: Option<PathBuf>,
    #[command(flatten)]
    units: UnitFlags,
    /// Measurement CSV to write.
    #[arg(short = 'o', long)]
    output: PathBuf,
}

/// Bytes of memory per simulated pose, generously (joints, pose, CSV text).
const BYTES_PER_POSE: u128 = 1024;

pub fn run(args: SimulateArgs) -> Result<()> {
    let mut outputs = Outputs::new();
    outputs
        .input_opt("--robot", args.robot.as_deref().map(std::path::Path::new))
        .input_opt("--truth", args.truth.as_deref())
        .input_opt("--targets", args.targets.as_deref())
        .output("--output", &args.output)?
        .output_opt("--save-truth", args.save_truth.as_deref())?;
    if args.targets.is_none() {
        if args.poses == 0 {
            bail!("--poses must be at least 1");
        }
        super::check_fits(
            &format!("--poses {}", args.poses),
            args.poses as u128 * BYTES_PER_POSE,
        )?;
    }
    let twin = twin(&args)?;
    twin.truth()
        .check_sizes()
        .map_err(|e| anyhow::anyhow!("the twin drawn from these settings: {e}"))?;
    let nominal = twin.nominal();
    let joints = match &args.targets {
        Some(path) => joints_for_targets(nominal, path, args.units.units())?,
        None => sample_joints(nominal, args.poses, &mut stream(args.seed, 100))?,
    };
    let thermal = twin.truth().thermal;
    let temperatures = temperature_profile(
        joints.len(),
        thermal.is_some(),
        thermal.map_or(20.0, |t| t.reference_c),
        args.seed,
    );
    let set = twin.measure(&joints, &temperatures, args.seed)?;
    let kinds = nominal.joint_kinds();
    outputs.stage(
        &args.output,
        write_measurements(&set, &kinds, args.units.units()),
    );
    if let Some(path) = &args.save_truth {
        outputs.stage(path, twin.truth().to_toml());
    }
    outputs.commit()?;
    note!(
        "simulated {} poses of a twin of {} -> {}",
        set.len(),
        nominal.name,
        args.output.display()
    );
    Ok(())
}

/// Commanded joints for Cartesian targets: nominal IK nearest the previous pose.
fn joints_for_targets(
    robot: &gpcal_kinematics::Robot,
    path: &std::path::Path,
    units: gpcal_calibrate::units::Units,
) -> Result<Vec<Vec<f64>>> {
    let table = gpcal_table::read_table::<f64>(path)?;
    let targets = read_poses(&table, units)?;
    let mut near = vec![0.0; robot.dof()];
    let mut out = Vec::with_capacity(targets.len());
    for (row, target) in targets.iter().enumerate() {
        let solution = robot.ik(target, &near).with_context(|| {
            format!(
                "{}, line {}: target not reachable",
                path.display(),
                table.line_of(row)
            )
        })?;
        near = solution.q.into_vec();
        out.push(near.clone());
    }
    Ok(out)
}

/// `--marker NAME=x,y,z` flags as (name, mm on the flange); the library
/// checks the names and the count.
fn named_markers(flags: &[String]) -> Result<Vec<(String, [f64; 3])>> {
    flags
        .iter()
        .map(|flag| {
            let Some((name, xyz)) = flag.split_once('=') else {
                bail!("--marker {flag}: give NAME=x,y,z (mm)");
            };
            Ok((
                name.trim().to_string(),
                mm(xyz, &format!("--marker {}", name.trim()))?,
            ))
        })
        .collect()
}

/// "x,y,z" as three numbers (mm; the library bounds them).
fn mm(text: &str, flag: &str) -> Result<[f64; 3]> {
    let v = parse_list(text, 3, flag)?;
    Ok([v[0], v[1], v[2]])
}

/// The twin spec the flags describe (checked by the library against the robot).
fn spec(args: &SimulateArgs) -> Result<TwinSpec> {
    Ok(TwinSpec {
        errors: ErrorKinds::parse(args.errors.as_deref().unwrap_or("geometric"))?,
        noise_mm: args.noise_mm,
        noise_deg: args.noise_deg,
        orientation: args.orientation,
        length_sigma_mm: args.length_sigma_mm,
        angle_sigma_deg: args.angle_sigma_deg,
        compliance_mrad: args.compliance_mrad,
        compliance_spread: args.compliance_spread,
        gear_deg: args.gear_deg,
        gear_max_order: args.gear_max_order,
        backlash_deg: args.backlash_deg,
        payload_kg: args.payload_kg,
        marker_mm: mm(&args.marker_mm, "--marker-mm")?,
        markers: named_markers(&args.marker)?,
        seed: args.seed,
    })
}

/// A spec field's error under its flag's name (`noise_mm` is `--noise-mm`),
/// naming the robot the flag was checked against (`--robot`'s argument).
fn flag_error(e: SpecError, robot: &str) -> anyhow::Error {
    let flag = match e.field {
        "markers" => "marker".to_string(),
        field => field.replace('_', "-"),
    };
    match e.field {
        "errors" => anyhow::anyhow!("--{flag}: {} (--robot {robot})", e.message),
        _ => anyhow::anyhow!("--{flag}: {}", e.message),
    }
}

/// The twin: from a truth file, or drawn from the flags.
fn twin(args: &SimulateArgs) -> Result<Simulator> {
    Ok(match &args.truth {
        Some(path) => {
            let text = super::read_text(path)?;
            let label = path.display().to_string();
            Simulator::from_truth(Truth::from_toml(&text, &label)?, &label)?
        }
        None => {
            let spec_text = args.robot.as_deref().unwrap_or_default();
            let robot = load_robot(spec_text)?;
            let options = spec(args)?
                .options(&robot)
                .map_err(|e| flag_error(e, spec_text))?;
            Simulator::new(&robot, &options)
        }
    })
}
