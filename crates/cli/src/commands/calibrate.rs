//! `gpcal calibrate` and `gpcal evaluate`: fit calibration methods on
//! measurements and score them on held-out poses.

use std::path::{Path, PathBuf};

use anyhow::{Result, bail};
use clap::Args;
use glam::DVec3;
use gpcal_calibrate::comparison::{
    CompareOptions, Comparison, ComparisonReport, EvaluationReport, Poses, Validation, compare,
};
use gpcal_calibrate::features::FeatureSpec;
use gpcal_calibrate::gp_fit::GpSettings;
use gpcal_calibrate::joint_errors;
use gpcal_calibrate::measurement_csv::read_measurements;
use gpcal_calibrate::methods::{Correction, Method};
use gpcal_calibrate::model_file::CalibrationModel;
use gpcal_calibrate::parametric::ParametricOptions;
use gpcal_calibrate::simulate::Simulator;
use gpcal_calibrate::truth::Truth;
use gpcal_calibrate::{CalibrateError, MeasurementSet};
use gpcal_kinematics::Robot;

use super::pose_io::parse_list;
use super::robot::load_robot;
use super::with_threads;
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
    /// Worker threads (0: one per core). Results do not depend on it.
    #[arg(long, default_value_t = 0)]
    threads: usize,
    #[command(flatten)]
    gp: GpArgs,
    /// Save the model of the most accurate method (validation RMS) here.
    #[arg(short = 'o', long)]
    output: Option<PathBuf>,
    /// Save that model's calibrated robot here, for `gpcal fk/ik` and other tools:
    /// URDF when the name ends in `.urdf`, gpcal's TOML description otherwise.
    #[arg(long)]
    robot_out: Option<PathBuf>,
    /// Write a JSON report with every method's scores.
    #[arg(long)]
    report: Option<PathBuf>,
    /// Write SVG plots into this folder: error histograms and error per validation
    /// pose for every method, and each GP method's convergence per output.
    #[arg(long)]
    plots: Option<PathBuf>,
}

/// The GP engine's options for the evolved corrections.
#[derive(Args)]
pub struct GpArgs {
    /// GP population per output (joint or axis).
    #[arg(long, default_value_t = 1000)]
    population: usize,
    /// Generations of every search [default: 30; layers that read the
    /// geometric sensitivities (gp-inverse) run a second search of 45].
    #[arg(long)]
    generations: Option<usize>,
    /// Functions, comma-separated, for one search per layer:
    /// add,sub,mul,div,aq,neg,square,abs,sin,cos,tanh,exp,log,sqrt [default:
    /// add,sub,mul,sin,cos; layers that read the geometric sensitivities run
    /// a second search of add,sub,mul (their inputs hold the joints' sines
    /// and cosines), and held-out poses choose between the two].
    #[arg(long, value_delimiter = ',')]
    functions: Option<Vec<String>>,
    #[arg(long, default_value_t = 60)]
    max_length: usize,
    #[arg(long, default_value_t = 12)]
    max_depth: usize,
    #[arg(long, default_value_t = 5)]
    tournament: usize,
    /// Inputs the corrections may read: joints, trig (sin/cos of joints), torque
    /// (nominal gravity torques), deflection (Jacobian times torque: the tool
    /// displacement per unit joint compliance; forward layers only),
    /// sensitivity (per joint, the correction a unit error of each geometric
    /// parameter calls for; inverse layers over the nominal geometry only,
    /// i.e. gp-inverse), extra (the file's extra columns).
    #[arg(
        long,
        default_value = "joints,trig,torque,deflection,sensitivity,extra"
    )]
    gp_inputs: String,
    /// Seed of the evolution (the same seed gives the same models on any thread count).
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Wall-clock budget per evolved output and search, seconds (results then depend on machine speed).
    #[arg(long)]
    time_limit: Option<f64>,
    /// Levenberg-Marquardt iterations on each new program's constants (0: off,
    /// about 10x faster and clearly less accurate on real data).
    #[arg(long, default_value_t = 10)]
    local_search_iterations: usize,
    /// Chance that a new program gets the local search.
    #[arg(long, default_value_t = 1.0)]
    local_search_probability: f64,
    /// Share of the fitting poses kept aside to choose each correction from the
    /// Pareto front (and to drop corrections that do not generalise).
    #[arg(long, default_value_t = 0.15)]
    selection_fraction: f64,
    /// Inverse layers: fitting rounds in which each pose's joint targets move
    /// to the correction nearest the evolved programs that still reaches the
    /// measured position (1: the seed paper's fixed targets).
    #[arg(long, default_value_t = 1)]
    coupling_rounds: usize,
    /// New variables enter the programs as weighted leaves `w * x` (w = 1,
    /// one node), weights the local search then fits.
    #[arg(long, value_enum, default_value = "on")]
    weighted_variables: super::gp_flags::OnOff,
    /// How generation 0 is built: ramped (Koza's ramped half-and-half) or
    /// ptc2 (lengths uniform from 1 to --init-max-length).
    #[arg(long, value_enum, default_value = "ramped")]
    init: gpcal_evolve::regression::Init,
    /// Longest program of generation 0 with --init ptc2.
    #[arg(long, default_value_t = 20)]
    init_max_length: usize,
    /// The mutations a mutated child gets one of, drawn uniformly:
    /// subtree, point, hoist, insert, remove, constant.
    #[arg(long, value_delimiter = ',', default_value = super::gp_flags::ALL_MUTATIONS)]
    mutations: Vec<String>,
}

impl GpArgs {
    fn settings(&self) -> Result<GpSettings> {
        let settings = self.unchecked_settings()?;
        let bytes = settings.validate().map_err(super::flag_error)?;
        super::check_fits(
            &format!(
                "--population {} x --max-length {}",
                self.population, self.max_length
            ),
            bytes,
        )?;
        Ok(settings)
    }

    fn unchecked_settings(&self) -> Result<GpSettings> {
        let time_limit = super::time_limit("--time-limit", self.time_limit)?;
        Ok(GpSettings {
            population: self.population,
            generations: self.generations,
            functions: match &self.functions {
                Some(names) => Some(super::gp_flags::functions(names)?),
                None => None,
            },
            max_length: self.max_length,
            max_depth: self.max_depth,
            tournament: self.tournament,
            seed: self.seed,
            time_limit,
            inputs: FeatureSpec::parse(&self.gp_inputs)?,
            local_search_iterations: self.local_search_iterations,
            local_search_probability: self.local_search_probability,
            selection_fraction: self.selection_fraction,
            coupling_rounds: self.coupling_rounds,
            weighted_variables: self.weighted_variables.on(),
            initialisation: self.init.initialisation(self.init_max_length),
            mutations: super::gp_flags::mutations(&self.mutations)?,
        })
    }
}

#[derive(Args)]
pub struct EvaluateArgs {
    /// A model written by `gpcal calibrate -o`.
    #[arg(long)]
    model: PathBuf,
    /// Measurements to score it on (same measurement frame as the calibration).
    #[arg(long)]
    data: PathBuf,
    /// The simulated twin's truth file, for exact compensation accuracy.
    #[arg(long)]
    truth: Option<PathBuf>,
    #[arg(long)]
    report: Option<PathBuf>,
}

fn load_measurements(path: &Path, robot: &Robot) -> Result<MeasurementSet> {
    Ok(read_measurements(path, Some(robot))?)
}

/// The simulated twin of a truth file, which must be a twin of `nominal`.
fn load_twin(path: &Path, nominal: &Robot) -> Result<Simulator> {
    let text = super::read_text(path)?;
    let label = path.display().to_string();
    let twin = Simulator::from_truth(Truth::from_toml(&text, &label)?, &label)?;
    twin.check_twin_of(nominal, &label)?;
    Ok(twin)
}

/// A library error, a setting said with its flag.
fn calibrate_error(e: CalibrateError) -> anyhow::Error {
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
            for file in super::plots::planned_files(dir, &names) {
                outputs.output("--plots", &file)?;
            }
        }
        Ok(outputs)
    }

    fn options(&self) -> Result<CompareOptions> {
        let marker = parse_list(&self.marker_mm, 3, "--marker-mm")?;
        if let Some(v) = marker.iter().find(|v| v.abs() > 10_000.0) {
            bail!("--marker-mm: {v} mm is beyond 10 m from the flange");
        }
        Ok(CompareOptions {
            parametric: ParametricOptions {
                use_orientation: !self.no_orientation,
                tool_guess: DVec3::from_slice(&marker) * 1e-3,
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
    let nominal = load_robot(&args.robot)?;
    let options = args.options()?;
    let poses = args.poses(&nominal)?;
    let twin = args
        .truth
        .as_deref()
        .map(|p| load_twin(p, &nominal))
        .transpose()?;
    let comparison = with_threads(args.threads, || {
        compare(&methods, &nominal, &poses, &options, twin.as_ref())
    })??;
    print_comparison(&comparison, &nominal, &poses)?;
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
        let robot = &best.fitted.calibration.robot;
        let is_urdf = path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("urdf"));
        outputs.stage(
            path,
            if is_urdf {
                robot.to_urdf()
            } else {
                robot.to_toml()
            },
        );
    }
    if let Some(dir) = &args.plots {
        write_plots(&mut outputs, dir, &comparison)?;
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

/// Error histograms and per-pose errors of every method, and each GP
/// method's convergence per output.
fn write_plots(outputs: &mut Outputs, dir: &Path, comparison: &Comparison) -> Result<()> {
    let series: Vec<(&str, &[f64])> = comparison
        .methods
        .iter()
        .map(|s| (s.fitted.method.name(), s.validation_errors_m.as_slice()))
        .collect();
    super::plots::write_plots(outputs, dir, &series)?;
    for s in &comparison.methods {
        if let Some(correction) = &s.fitted.correction {
            let curves: Vec<(&str, &[f64])> = correction
                .programs()
                .iter()
                .map(|p| (p.output.as_str(), p.convergence.as_slice()))
                .collect();
            let name = s.fitted.method.name();
            let file = dir.join(format!("convergence_{name}.svg"));
            super::plots::write_convergence(outputs, &file, name, &curves)?;
        }
    }
    Ok(())
}

/// The comparison table, then what each method identified and evolved.
fn print_comparison(comparison: &Comparison, nominal: &Robot, poses: &Poses) -> Result<()> {
    say!(
        "{}: {} fitting poses, {} validation poses ({})",
        nominal.name,
        poses.fit.len(),
        poses.validation.len(),
        poses.split
    );
    say!("compensation: {}", comparison.compensation_basis);
    say!(
        "{:<11} {:>9} {:>8} {:>8} {:>8} | {:>9} {:>8} {:>8} | {:>10} {:>7}",
        "method",
        "val mean",
        "rms",
        "p95",
        "max",
        "comp mean",
        "rms",
        "p95",
        "train mean",
        "fit s"
    );
    for s in &comparison.methods {
        let (v, c) = (&s.validation.forward, &s.validation.compensation);
        say!(
            "{:<11} {:>9.4} {:>8.4} {:>8.4} {:>8.4} | {:>9.4} {:>8.4} {:>8.4} | {:>10.4} {:>7.3}",
            s.fitted.method.name(),
            v.mean,
            v.rms,
            v.p95,
            v.max,
            c.mean,
            c.rms,
            c.p95,
            s.train.forward.mean,
            s.fitted.fit_s
        );
    }
    say!("(mm; validation = forward accuracy on held-out poses)");
    print_identified(comparison)?;
    print_left_out(comparison)
}

/// The parametric fit's conditioning, joint error terms and evolved programs.
fn print_identified(comparison: &Comparison) -> Result<()> {
    for s in &comparison.methods {
        let c = &s.fitted.calibration;
        if s.fitted.method != Method::Parametric {
            continue;
        }
        let fixed = c.fixed_names();
        say!(
            "parametric: fixed as unidentifiable: {}; condition number {:.3e}, O1 {:.4}, {} iterations",
            if fixed.is_empty() {
                "none".to_string()
            } else {
                fixed.join(", ")
            },
            c.identifiability.condition_number,
            c.identifiability.observability_o1,
            c.iterations
        );
    }
    for s in &comparison.methods {
        if let Some(coefficients) = &s.fitted.calibration.joint_error_coefficients {
            let largest: Vec<String> = joint_errors::terms(coefficients)
                .into_iter()
                .take(4)
                .map(|(joint, term, v)| format!("j{joint} {term} {:.3} mrad", v * 1e3))
                .collect();
            say!(
                "{}: geometry identified with a joint error model (largest terms: {})",
                s.fitted.method.name(),
                largest.join(", ")
            );
        }
    }
    for s in &comparison.methods {
        for p in s.fitted.correction.iter().flat_map(|c| c.programs()) {
            say!(
                "{} {} (length {}): {} * ({}) + {}",
                s.fitted.method.name(),
                p.output,
                p.length(),
                p.model.scaling.0,
                p.infix,
                p.model.scaling.1
            );
        }
    }
    Ok(())
}

/// Poses a score left out, and why.
fn print_left_out(comparison: &Comparison) -> Result<()> {
    if let Some(s) = comparison.methods.first()
        && s.validation.singular > 0
    {
        note!(
            "note: {} validation pose(s) at a singularity left out of every score (every method)",
            s.validation.singular
        );
    }
    for s in &comparison.methods {
        let name = s.fitted.method.name();
        if let Some(Correction::Inverse(layer)) = &s.fitted.correction
            && layer.skipped > 0
        {
            note!(
                "note: {name}: {} fitting pose(s) left out (base IK unreachable, in another configuration or near a singularity)",
                layer.skipped
            );
        }
        if s.validation.unreachable > 0 {
            note!(
                "warning: {name}: no joints within limits for {} validation target(s) (left out of compensation)",
                s.validation.unreachable
            );
        }
        if s.validation.unpredicted > 0 {
            note!(
                "warning: {name}: no forward prediction for {} validation pose(s) (left out of val)",
                s.validation.unpredicted
            );
        }
    }
    Ok(())
}

pub fn run_evaluate(args: EvaluateArgs) -> Result<()> {
    let mut outputs = Outputs::new();
    outputs
        .input("--model", &args.model)
        .input("--data", &args.data)
        .input_opt("--truth", args.truth.as_deref())
        .output_opt("--report", args.report.as_deref())?;
    let label = args.model.display().to_string();
    let data = args.data.display().to_string();
    let text = super::read_text(&args.model)?;
    let model = CalibrationModel::from_json(&text, &label)?;
    let set = load_measurements(&args.data, &model.calibrated_robot(&label)?)?;
    let twin = match &args.truth {
        Some(path) => Some(load_twin(path, &model.nominal_robot(&label)?)?),
        None => None,
    };
    let evaluation = model.evaluate(&label, &set, &data, twin.as_ref())?;
    let scores = &evaluation.accuracy;
    let (f, c) = (&scores.forward, &scores.compensation);
    say!(
        "{} model on {} poses of {data}",
        model.method,
        evaluation.poses
    );
    say!("compensation: {}", evaluation.compensation_basis);
    say!(
        "forward      mean {:.4}  rms {:.4}  p95 {:.4}  max {:.4} mm",
        f.mean,
        f.rms,
        f.p95,
        f.max
    );
    say!(
        "compensation mean {:.4}  rms {:.4}  p95 {:.4}  max {:.4} mm",
        c.mean,
        c.rms,
        c.p95,
        c.max
    );
    if scores.singular > 0 || scores.unreachable > 0 {
        note!(
            "note: left out: {} pose(s) at a singularity, {} unreachable (of compensation)",
            scores.singular,
            scores.unreachable
        );
    }
    if let Some(path) = &args.report {
        let report = EvaluationReport::new(&evaluation, &label, &model.method, &data);
        outputs.stage(path, report.to_json());
    }
    outputs.commit()
}
