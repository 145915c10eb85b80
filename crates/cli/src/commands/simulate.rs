//! `gpcal simulate`: measurements of a deliberately imperfect twin of a robot.

use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use clap::Args;
use glam::{DAffine3, DVec3};
use gpcal_calibrate::measurement_csv::{CsvUnits, write_measurements};
use gpcal_calibrate::simulate::{
    ErrorKinds, SimulationOptions, Simulator, sample_joints, stream, temperature_profile,
};
use gpcal_calibrate::truth::Truth;
use gpcal_kinematics::JointKind;
use gpcal_vm::csv::read_csv;

use super::pose_io::{Units, parse_list};
use super::robot::load_robot;
use crate::output::write_atomic;

#[derive(Args)]
pub struct SimulateArgs {
    /// Nominal robot: built-in name or description file (not needed with --truth).
    #[arg(long, required_unless_present = "truth")]
    robot: Option<String>,
    /// Measure an existing twin (a file from --save-truth) instead of drawing a new one.
    #[arg(long, conflicts_with_all = ["robot", "errors"])]
    truth: Option<PathBuf>,
    /// Error sources: any of geometric, compliance, gear, thermal (or all, none).
    #[arg(long, default_value = "geometric")]
    errors: Option<String>,
    /// Number of random poses (within limits, tool above the base plane, away from singularities).
    #[arg(long, default_value_t = 100, conflicts_with = "targets")]
    poses: usize,
    /// Poses to command instead of random ones: CSV of x, y, z, roll, pitch, yaw in the
    /// robot base frame (first six columns, units per --mm/--degrees), reached by nominal IK.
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
    /// Largest gear harmonic amplitude (degrees).
    #[arg(long, default_value_t = 0.0057)]
    gear_deg: f64,
    /// Payload at the tool point (kg), loading the compliant joints.
    #[arg(long, default_value_t = 0.0)]
    payload_kg: f64,
    /// Nominal marker position on the flange: "x,y,z" in mm.
    #[arg(long, default_value = "0,0,100", allow_hyphen_values = true)]
    marker_mm: String,
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Write the hidden errors (TOML) here.
    #[arg(long)]
    save_truth: Option<PathBuf>,
    #[command(flatten)]
    units: Units,
    /// Measurement CSV to write.
    #[arg(short = 'o', long)]
    output: PathBuf,
}

pub fn run(args: SimulateArgs) -> Result<()> {
    for (name, value) in [
        ("--noise-mm", args.noise_mm),
        ("--noise-deg", args.noise_deg),
        ("--length-sigma-mm", args.length_sigma_mm),
        ("--angle-sigma-deg", args.angle_sigma_deg),
        ("--compliance-mrad", args.compliance_mrad),
        ("--gear-deg", args.gear_deg),
        ("--payload-kg", args.payload_kg),
    ] {
        if !(value.is_finite() && value >= 0.0) {
            bail!("{name} must be a finite number >= 0, got {value}");
        }
    }
    let twin = match &args.truth {
        Some(path) => {
            let text = std::fs::read_to_string(path)
                .with_context(|| format!("cannot read {}", path.display()))?;
            let label = path.display().to_string();
            Simulator::from_truth(Truth::from_toml(&text, &label)?, &label)?
        }
        None => {
            let robot = load_robot(args.robot.as_deref().unwrap_or_default())?;
            let marker = parse_list(&args.marker_mm, 3, "--marker-mm")?;
            let mut options = SimulationOptions {
                errors: ErrorKinds::parse(args.errors.as_deref().unwrap_or("geometric"))?,
                length_sigma_m: args.length_sigma_mm * 1e-3,
                angle_sigma_rad: args.angle_sigma_deg.to_radians(),
                compliance_rad: args.compliance_mrad * 1e-3,
                gear_amplitude_rad: args.gear_deg.to_radians(),
                orientation: args.orientation,
                nominal_tool: DAffine3::from_translation(DVec3::from_slice(&marker) * 1e-3),
                payload_kg: args.payload_kg,
                seed: args.seed,
                ..SimulationOptions::default()
            };
            options.noise.position_m = args.noise_mm * 1e-3;
            options.noise.orientation_rad = args.noise_deg.to_radians();
            Simulator::new(&robot, &options)
        }
    };
    let nominal = twin.nominal();
    let joints = match &args.targets {
        Some(path) => joints_for_targets(nominal, path, &args.units)?,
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
    let kinds: Vec<JointKind> = nominal.joints.iter().map(|j| j.kind).collect();
    let units = CsvUnits {
        degrees: args.units.degrees,
        mm: args.units.mm,
    };
    write_atomic(
        &args.output,
        write_measurements(&set, &kinds, units).as_bytes(),
    )?;
    if let Some(path) = &args.save_truth {
        write_atomic(path, twin.truth().to_toml().as_bytes())?;
    }
    eprintln!(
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
    units: &Units,
) -> Result<Vec<Vec<f64>>> {
    let data = read_csv::<f64>(path)?;
    if data.num_vars() < 6 {
        bail!(
            "{}: {} columns, but a target needs 6 (x, y, z, roll, pitch, yaw)",
            path.display(),
            data.num_vars()
        );
    }
    let mut near = vec![0.0; robot.dof()];
    let mut out = Vec::with_capacity(data.rows());
    for row in 0..data.rows() {
        let values: Vec<f64> = (0..6).map(|k| data.column(k)[row]).collect();
        let target = units.pose(&values);
        let solution = robot.ik(&target, &near).with_context(|| {
            format!("{}, line {}: target not reachable", path.display(), row + 2)
        })?;
        near = solution.q.into_vec();
        out.push(near.clone());
    }
    Ok(out)
}
