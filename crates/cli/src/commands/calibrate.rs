//! `gpcal calibrate`: fit calibration methods on measurements and score
//! them on held-out poses (`gpcal_calibrate::comparison` does the work).

use std::path::{Path, PathBuf};

use anyhow::Result;
use clap::Args;
use gpcal_calibrate::comparison::{CompareOptions, ComparisonReport, Poses, Validation, compare};
use gpcal_calibrate::measurement_csv::read_measurements;
use gpcal_calibrate::methods::Method;
use gpcal_calibrate::model_file::CalibrationModel;
use gpcal_calibrate::parametric::ParametricOptions;
use gpcal_calibrate::simulate::Simulator;
use gpcal_calibrate::truth::Truth;
use gpcal_calibrate::{CalibrateError, MeasurementSet};
use gpcal_kinematics::Robot;

use super::pose_io::{parse_list, parse_marker_mm};
use super::robot::load_robot;
use crate::output::Outputs;

#[derive(Args)]
pub struct CalibrateArgs {
    /// Nominal robot: built-in name or description file.
    #[arg(long)]
    robot: String,
    /// Measurement CSV (gpcal format; see `gpcal import` for others).
    #[arg(long)]
    data: PathBuf,
    /// Methods to fit and compare: nominal, parametric, gp-inverse, gp-forward,
    /// hybrid (parametric then evolved IK corrections), hybrid-forward, or all.
    #[arg(long, default_value = "all")]
    method: String,
    /// Validation poses from another file (same measurement frame).
    #[arg(long, conflicts_with = "holdout")]
    validate: Option<PathBuf>,
    /// Fraction of --data held out for validation (when --validate is not given).
    #[arg(long, default_value_t = 0.3)]
    holdout: f64,
    /// Seed of the holdout split.
    #[arg(long, default_value_t = 1)]
    split_seed: u64,
    /// The simulated twin's truth file: compensation is then checked exactly by
    /// running the twin, instead of the first-order estimate.
    #[arg(long)]
    truth: Option<PathBuf>,
    /// First guess of the marker position on the flange: "x,y,z" in mm.
    #[arg(long, default_value = "0,0,0", allow_hyphen_values = true)]
    marker_mm: String,
    /// Ignore measured orientations.
    #[arg(long)]
    no_orientation: bool,
    /// Payload the tool carried while measured (kg), for the gravity terms;
    /// replaces the robot description's `[payload]`. Needs --payload-com-mm.
    #[arg(long, requires = "payload_com_mm", allow_hyphen_values = true)]
    payload_kg: Option<f64>,
    /// The payload's centre of mass in the tool frame: "x,y,z" in mm.
    #[arg(long, allow_hyphen_values = true, requires = "payload_kg")]
    payload_com_mm: Option<String>,
    #[command(flatten)]
    gp: super::gp_args::GpArgs,
    /// Save the model of the most accurate method (validation RMS) here.
    #[arg(short = 'o', long)]
    output: Option<PathBuf>,
    /// Save that model's calibrated robot here, for `gpcal fk/ik` and other
    /// tools: in its own frame, with the description's base and tool (where
    /// the device and the marker are stays in the model, -o); URDF when the
    /// name ends in `.urdf`, gpcal's TOML description otherwise.
    #[arg(long)]
    robot_out: Option<PathBuf>,
    /// Write a JSON report with every method's scores.
    #[arg(long)]
    report: Option<PathBuf>,
    /// Write SVG plots into this folder, and `index.html` showing them with the
    /// results table: the error distribution of every method (before and
    /// after), the error of each pose and against each joint, the saved
    /// method's residual per axis, the identified parameters with their
    /// standard errors, and each GP method's convergence per output.
    #[arg(long)]
    plots: Option<PathBuf>,
}

pub(super) fn load_measurements(path: &Path, robot: &Robot) -> Result<MeasurementSet> {
    Ok(read_measurements(path, Some(robot))?)
}

/// The simulated twin of a truth file (the library checks it is a twin of
/// the robot it judges).
pub(super) fn load_twin(path: &Path) -> Result<Simulator> {
    let text = super::read_text(path)?;
    let label = path.display().to_string();
    Ok(Simulator::from_truth(
        Truth::from_toml(&text, &label)?,
        &label,
    )?)
}

/// A library error, a setting said with its flag.
pub(super) fn calibrate_error(e: CalibrateError) -> anyhow::Error {
    match e {
        CalibrateError::Setting(e) => super::flag_error(e),
        other => other.into(),
    }
}

impl CalibrateArgs {
    /// Every file the run reads and writes, planned before any work.
    fn outputs(&self, methods: &[Method]) -> Result<Outputs> {
        let mut outputs = Outputs::new();
        outputs
            .input("--robot", self.robot.as_ref())
            .input("--data", &self.data)
            .input_opt("--validate", self.validate.as_deref())
            .input_opt("--truth", self.truth.as_deref())
            .output_opt("--output", self.output.as_deref())?
            .output_opt("--robot-out", self.robot_out.as_deref())?
            .output_opt("--report", self.report.as_deref())?;
        if let Some(dir) = &self.plots {
            let names: Vec<&str> = methods.iter().map(|m| m.name()).collect();
            for file in crate::plots::planned_files(dir, &names) {
                outputs.output("--plots", &file)?;
            }
        }
        Ok(outputs)
    }

    /// The robot to calibrate, with the payload the flags give.
    fn nominal(&self) -> Result<Robot> {
        let mut robot = load_robot(&self.robot)?;
        if let (Some(mass_kg), Some(com)) = (self.payload_kg, &self.payload_com_mm) {
            let com = parse_list(com, 3, "--payload-com-mm")?;
            robot.masses.payload = Some(gpcal_kinematics::Payload {
                mass_kg,
                com_m: [com[0] * 1e-3, com[1] * 1e-3, com[2] * 1e-3],
            });
            robot
                .masses
                .check(robot.dof())
                .map_err(|m| anyhow::anyhow!("--payload-kg/--payload-com-mm: {m}"))?;
        }
        Ok(robot)
    }

    fn options(&self) -> Result<CompareOptions> {
        let marker = parse_marker_mm(&self.marker_mm, "--marker-mm")?;
        Ok(CompareOptions {
            parametric: ParametricOptions {
                use_orientation: !self.no_orientation,
                tool_guess: marker,
                ..ParametricOptions::default()
            },
            gp: self.gp.settings()?,
        })
    }

    /// The fitting and validation poses.
    fn poses(&self, nominal: &Robot) -> Result<Poses> {
        let data = load_measurements(&self.data, nominal)?;
        let validation = match &self.validate {
            Some(path) => Validation::Poses {
                set: load_measurements(path, nominal)?,
                label: path.display().to_string(),
            },
            None => Validation::Holdout {
                fraction: self.holdout,
                seed: self.split_seed,
            },
        };
        Poses::new(data, &self.data.display().to_string(), validation).map_err(calibrate_error)
    }
}

pub fn run_calibrate(args: CalibrateArgs) -> Result<()> {
    let methods = Method::parse_list(&args.method)?;
    let mut outputs = args.outputs(&methods)?;
    let nominal = args.nominal()?;
    let mut options = args.options()?;
    let poses = args.poses(&nominal)?;
    let twin = args.truth.as_deref().map(load_twin).transpose()?;
    options.gp.progress = super::calibrate_progress::sink(crate::output::quiet());
    let comparison = compare(&methods, &nominal, &poses, &options, twin.as_ref());
    super::calibrate_progress::finish(crate::output::quiet());
    let comparison = comparison?;
    let cell = super::comparison_table::print_all(&comparison, &nominal, &poses)?;
    let best = comparison.best();
    if let Some(path) = &args.output {
        let model = CalibrationModel::new(
            &best.fitted,
            &nominal,
            poses.fit.len(),
            Some(&best.validation),
        );
        outputs.stage(path, model.to_json());
    }
    if let Some(path) = &args.robot_out {
        let text = super::calibrate_outputs::robot_text(&cell.robot, &args.robot, path)?;
        outputs.stage(path, text);
    }
    if let Some(dir) = &args.plots {
        super::calibrate_outputs::write_plots(&mut outputs, dir, &comparison, &nominal, &poses)?;
    }
    if let Some(path) = &args.report {
        let data = args.data.display().to_string();
        let report = ComparisonReport::new(&comparison, &nominal.name, &data, &poses);
        outputs.stage(path, report.to_json());
    }
    outputs.commit()?;
    if let Some(path) = &args.output {
        note!(
            "saved the {} model -> {}",
            best.fitted.method.name(),
            path.display()
        );
    }
    Ok(())
}
