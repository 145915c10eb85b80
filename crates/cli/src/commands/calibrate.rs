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
    /// Calibrate every cell of this fleet file instead, each exactly as its
    /// own `calibrate` would (same files, same bytes): a TOML file of
    /// `[defaults]` and one `[[cell]]` table per robot, keys named as these
    /// options, paths relative to the file (docs/formats.md). Nothing is
    /// written unless every cell succeeds.
    // Every other option of the command (the shared search flags by their
    // group): a cell's options live in the fleet file.
    #[arg(long, conflicts_with_all = [
        "robot", "data", "method", "validate", "holdout", "split_seed", "truth",
        "marker_mm", "no_orientation", "payload_kg", "payload_com_mm", "output",
        "robot_out", "report", "plots", "generations", "functions", "gp_inputs",
        "selection_fraction", "coupling_rounds", "precision", "SearchArgs",
    ])]
    fleet: Option<PathBuf>,
    /// Nominal robot: built-in name or description file.
    #[arg(long, required_unless_present = "fleet")]
    robot: Option<String>,
    /// Measurement CSV (gpcal format; see `gpcal import` for others).
    #[arg(long, required_unless_present = "fleet")]
    data: Option<PathBuf>,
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
    /// The methods `--method` names.
    pub(super) fn methods(&self) -> Result<Vec<Method>> {
        Ok(Method::parse_list(&self.method)?)
    }

    /// `--robot` (clap asks for it wherever `--fleet` is not given).
    fn robot(&self) -> Result<&str> {
        self.robot
            .as_deref()
            .ok_or_else(|| anyhow::anyhow!("--robot: required"))
    }

    /// `--data` (as `robot`).
    fn data(&self) -> Result<&Path> {
        self.data
            .as_deref()
            .ok_or_else(|| anyhow::anyhow!("--data: required"))
    }

    /// The files the run reads, into `outputs`.
    pub(super) fn plan_inputs(&self, outputs: &mut Outputs) -> Result<()> {
        outputs
            .input("--robot", self.robot()?.as_ref())
            .input("--data", self.data()?)
            .input_opt("--validate", self.validate.as_deref())
            .input_opt("--truth", self.truth.as_deref());
        Ok(())
    }

    /// The files the run writes, into `outputs` (after every input is in).
    pub(super) fn plan_outputs(&self, outputs: &mut Outputs, methods: &[Method]) -> Result<()> {
        outputs
            .output_opt("--output", self.output.as_deref())?
            .output_opt("--robot-out", self.robot_out.as_deref())?
            .output_opt("--report", self.report.as_deref())?;
        if let Some(dir) = &self.plots {
            let names: Vec<&str> = methods.iter().map(|m| m.name()).collect();
            for file in crate::plots::planned_files(dir, &names) {
                outputs.output("--plots", &file)?;
            }
        }
        Ok(())
    }

    /// The robot to calibrate, with the payload the flags give.
    fn nominal(&self) -> Result<Robot> {
        let mut robot = load_robot(self.robot()?)?;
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
        let path = self.data()?;
        let data = load_measurements(path, nominal)?;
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
        Poses::new(data, &path.display().to_string(), validation).map_err(calibrate_error)
    }
}

pub fn run_calibrate(args: CalibrateArgs) -> Result<()> {
    if let Some(fleet) = &args.fleet {
        return super::fleet::run_fleet(fleet);
    }
    let methods = args.methods()?;
    let mut outputs = Outputs::new();
    args.plan_inputs(&mut outputs)?;
    args.plan_outputs(&mut outputs, &methods)?;
    let saved = calibrate_into(&args, &methods, &mut outputs, true)?;
    outputs.commit()?;
    if let Some((path, method)) = saved {
        note!("saved the {method} model -> {}", path.display());
    }
    Ok(())
}

/// One calibration: fits, prints its tables and stages its files in
/// `outputs` (planned already); the path and method of the saved model.
/// `progress`: show the fit's progress (unless `--quiet`).
pub(super) fn calibrate_into(
    args: &CalibrateArgs,
    methods: &[Method],
    outputs: &mut Outputs,
    progress: bool,
) -> Result<Option<(PathBuf, &'static str)>> {
    let nominal = args.nominal()?;
    let mut options = args.options()?;
    let poses = args.poses(&nominal)?;
    let twin = args.truth.as_deref().map(load_twin).transpose()?;
    let quiet = crate::output::quiet() || !progress;
    options.gp.progress = super::calibrate_progress::sink(quiet);
    let comparison = compare(methods, &nominal, &poses, &options, twin.as_ref());
    super::calibrate_progress::finish(quiet);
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
        let text = super::calibrate_outputs::robot_text(&cell.robot, args.robot()?, path)?;
        outputs.stage(path, text);
    }
    if let Some(dir) = &args.plots {
        super::calibrate_outputs::write_plots(outputs, dir, &comparison, &nominal, &poses)?;
    }
    if let Some(path) = &args.report {
        let data = args.data()?.display().to_string();
        let report = ComparisonReport::new(&comparison, &nominal.name, &data, &poses);
        outputs.stage(path, report.to_json());
    }
    Ok(args
        .output
        .clone()
        .map(|path| (path, best.fitted.method.name())))
}
