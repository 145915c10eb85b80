//! `gpcal calibrate` and `gpcal evaluate`: fit calibration methods on
//! measurements and score them on held-out poses.

use std::path::{Path, PathBuf};

use anyhow::{Result, bail};
use clap::Args;
use glam::DVec3;
use gpcal_calibrate::MeasurementSet;
use gpcal_calibrate::evaluate::{Accuracy, Reality, Stats, accuracy};
use gpcal_calibrate::features::FeatureSpec;
use gpcal_calibrate::gp_fit::GpSettings;
use gpcal_calibrate::joint_errors;
use gpcal_calibrate::measurement_csv::read_measurements;
use gpcal_calibrate::methods::{Correction, Fitted, Method, fit_all};
use gpcal_calibrate::model_file::CalibrationModel;
use gpcal_calibrate::parametric::ParametricOptions;
use gpcal_calibrate::simulate::Simulator;
use gpcal_calibrate::split::holdout;
use gpcal_calibrate::truth::Truth;
use gpcal_kinematics::Robot;
use serde_json::json;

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
    let of = twin.nominal();
    if of.joints != nominal.joints || of.base != nominal.base || of.tool != nominal.tool {
        bail!(
            "{label} is a twin of `{}`, not of the robot given (`{}`): its compensation would mean nothing",
            of.name,
            nominal.name
        );
    }
    Ok(twin)
}

fn stats_json(s: &Stats) -> serde_json::Value {
    json!({"mean": s.mean, "rms": s.rms, "p95": s.p95, "max": s.max, "poses": s.count})
}

struct Scored {
    fitted: Fitted,
    train: Accuracy,
    validation: Accuracy,
    validation_errors_m: Vec<f64>,
    /// Wall time of scoring the fit and validation poses (s).
    scoring_s: f64,
}

pub fn run_calibrate(args: CalibrateArgs) -> Result<()> {
    let mut outputs = Outputs::new();
    outputs
        .input("--robot", args.robot.as_ref())
        .input("--data", &args.data)
        .input_opt("--validate", args.validate.as_deref())
        .input_opt("--truth", args.truth.as_deref())
        .output_opt("--output", args.output.as_deref())?
        .output_opt("--robot-out", args.robot_out.as_deref())?
        .output_opt("--report", args.report.as_deref())?;
    let methods = Method::parse_list(&args.method)?;
    if let Some(dir) = &args.plots {
        let names: Vec<&str> = methods.iter().map(|m| m.name()).collect();
        for file in super::plots::planned_files(dir, &names) {
            outputs.output("--plots", &file)?;
        }
    }
    let nominal = load_robot(&args.robot)?;
    if !(0.0..1.0).contains(&args.holdout) {
        bail!("--holdout must be in [0, 1), got {}", args.holdout);
    }
    let marker = parse_list(&args.marker_mm, 3, "--marker-mm")?;
    if let Some(v) = marker.iter().find(|v| v.abs() > 10_000.0) {
        bail!("--marker-mm: {v} mm is beyond 10 m from the flange");
    }
    let gp = args.gp.settings()?;
    let data = load_measurements(&args.data, &nominal)?;
    let (fit_set, validation_set, split) = match &args.validate {
        Some(path) => {
            // The corrections may read the data's extra columns: the validation
            // poses must have them too, in the same order.
            let validation = load_measurements(path, &nominal)?
                .with_extras(&data.extra_names)
                .map_err(|e| anyhow::anyhow!("{}: {e} (--data has it)", path.display()))?;
            (
                data,
                validation,
                format!("validation file {}", path.display()),
            )
        }
        None => {
            let (fit_rows, validation_rows) = holdout(data.len(), args.holdout, args.split_seed);
            (
                data.select(&fit_rows),
                data.select(&validation_rows),
                format!(
                    "holdout {} of {}, split seed {}",
                    args.holdout,
                    args.data.display(),
                    args.split_seed
                ),
            )
        }
    };
    if validation_set.is_empty() {
        bail!(
            "--holdout {} of {} poses holds out none: give a larger --holdout or --validate FILE",
            args.holdout,
            fit_set.len()
        );
    }
    fit_set
        .check_calibratable(&format!("{} (fitting poses)", args.data.display()))
        .map_err(anyhow::Error::msg)?;
    let twin = args
        .truth
        .as_deref()
        .map(|p| load_twin(p, &nominal))
        .transpose()?;
    let options = ParametricOptions {
        use_orientation: !args.no_orientation,
        tool_guess: DVec3::from_slice(&marker) * 1e-3,
        ..ParametricOptions::default()
    };

    let scored: Vec<Scored> = with_threads(args.threads, || -> Result<Vec<Scored>> {
        let mut out = Vec::new();
        let mut first_order: Option<Robot> = None;
        for fitted in fit_all(&methods, &nominal, &fit_set, &options, &gp)? {
            // First-order compensation uses the registered nominal robot's Jacobian.
            let jacobian_robot =
                first_order.get_or_insert_with(|| fitted.calibration.registered.clone());
            let reality = match &twin {
                Some(t) => Reality::Simulated(t),
                None => Reality::FirstOrder(jacobian_robot),
            };
            let scoring = std::time::Instant::now();
            let model = fitted.model();
            let train = accuracy(model.as_ref(), &fit_set, &reality);
            let validation = accuracy(model.as_ref(), &validation_set, &reality);
            let validation_errors_m =
                gpcal_calibrate::evaluate::forward_errors(model.as_ref(), &validation_set);
            drop(model);
            out.push(Scored {
                fitted,
                train,
                validation,
                validation_errors_m,
                scoring_s: scoring.elapsed().as_secs_f64(),
            });
        }
        Ok(out)
    })??;

    let basis = match &twin {
        Some(_) => Reality::Simulated(twin.as_ref().expect("twin")).describe(),
        None => "first-order estimate |J(q_cmd) (q_method - q_cmd)| in position",
    };
    say!(
        "{}: {} fitting poses, {} validation poses ({split})",
        nominal.name,
        fit_set.len(),
        validation_set.len()
    );
    say!("compensation: {basis}");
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
    for s in &scored {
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
    for s in scored
        .iter()
        .filter(|s| s.fitted.method == Method::Parametric)
    {
        let c = &s.fitted.calibration;
        say!(
            "parametric: fixed as unidentifiable: {}; condition number {:.3e}, O1 {:.4}, {} iterations",
            if c.fixed_names().is_empty() {
                "none".to_string()
            } else {
                c.fixed_names().join(", ")
            },
            c.identifiability.condition_number,
            c.identifiability.observability_o1,
            c.iterations
        );
    }
    for s in &scored {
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
    for s in &scored {
        if let Some(correction) = &s.fitted.correction {
            for p in correction.programs() {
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
    }
    if let Some(s) = scored.first()
        && s.validation.singular > 0
    {
        note!(
            "note: {} validation pose(s) at a singularity left out of every score (every method)",
            s.validation.singular
        );
    }
    for s in &scored {
        if let Some(Correction::Inverse(layer)) = &s.fitted.correction
            && layer.skipped > 0
        {
            note!(
                "note: {}: {} fitting pose(s) left out (base IK unreachable, in another configuration or near a singularity)",
                s.fitted.method.name(),
                layer.skipped
            );
        }
        if s.validation.unreachable > 0 {
            note!(
                "warning: {}: no joints within limits for {} validation target(s) (left out of compensation)",
                s.fitted.method.name(),
                s.validation.unreachable
            );
        }
        if s.validation.unpredicted > 0 {
            note!(
                "warning: {}: no forward prediction for {} validation pose(s) (left out of val)",
                s.fitted.method.name(),
                s.validation.unpredicted
            );
        }
    }

    let best = scored
        .iter()
        .min_by(|a, b| {
            a.validation
                .forward
                .rms
                .total_cmp(&b.validation.forward.rms)
        })
        .expect("at least one method");
    let mut saved = None;
    if let Some(path) = &args.output {
        let model = CalibrationModel::new(
            &best.fitted,
            &nominal,
            fit_set.len(),
            Some(&best.validation),
        );
        outputs.stage(path, model.to_json());
        saved = Some(format!(
            "saved the {} model -> {}",
            best.fitted.method.name(),
            path.display()
        ));
    }
    if let Some(path) = &args.robot_out {
        let robot = &best.fitted.calibration.robot;
        let is_urdf = path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("urdf"));
        let text = if is_urdf {
            robot.to_urdf()
        } else {
            robot.to_toml()
        };
        outputs.stage(path, text);
    }
    if let Some(dir) = &args.plots {
        let series: Vec<(&str, &[f64])> = scored
            .iter()
            .map(|s| (s.fitted.method.name(), s.validation_errors_m.as_slice()))
            .collect();
        super::plots::write_plots(&mut outputs, dir, &series)?;
        for s in &scored {
            if let Some(correction) = &s.fitted.correction {
                let curves: Vec<(&str, &[f64])> = correction
                    .programs()
                    .iter()
                    .map(|p| (p.output.as_str(), p.convergence.as_slice()))
                    .collect();
                let file = dir.join(format!("convergence_{}.svg", s.fitted.method.name()));
                super::plots::write_convergence(
                    &mut outputs,
                    &file,
                    s.fitted.method.name(),
                    &curves,
                )?;
            }
        }
    }
    if let Some(path) = &args.report {
        let methods_json: Vec<serde_json::Value> = scored
            .iter()
            .map(|s| {
                let c = &s.fitted.calibration;
                let v = &s.validation.forward;
                json!({
                    "method": s.fitted.method.name(),
                    "val_mean_mm": v.mean,
                    "val_rms_mm": v.rms,
                    "val_p95_mm": v.p95,
                    "val_max_mm": v.max,
                    "train_mean_mm": s.train.forward.mean,
                    "train_rms_mm": s.train.forward.rms,
                    "fit_s": s.fitted.fit_s,
                    "time_s": {
                        "base": s.fitted.base_s,
                        "layer": s.fitted.layer_s,
                        "scoring": s.scoring_s,
                    },
                    "compensation_mm": stats_json(&s.validation.compensation),
                    "unreachable": s.validation.unreachable,
                    "singular": s.validation.singular,
                    "unpredicted": s.validation.unpredicted,
                    "orientation_deg": s.validation.orientation_deg.as_ref().map(stats_json),
                    "fixed": c.fixed_names(),
                    "condition_number": c.identifiability.condition_number.is_finite().then_some(c.identifiability.condition_number),
                    "observability_o1": c.identifiability.observability_o1,
                    "iterations": c.iterations,
                    "programs": s.fitted.correction.as_ref().map(|k| json!({
                        "form": k.form(),
                        "inputs": k.names(),
                        "outputs": k.programs().iter().map(|p| json!({
                            "output": p.output, "infix": p.infix, "length": p.length(),
                            "slope": p.model.scaling.0, "intercept": p.model.scaling.1,
                            "convergence": p.convergence,
                        })).collect::<Vec<_>>(),
                    })),
                    "joint_errors_rad": c.joint_error_coefficients.as_ref().map(|k| {
                        joint_errors::terms(k).into_iter().map(|(joint, term, v)| json!({
                            "joint": joint, "term": term, "value": v,
                        })).collect::<Vec<_>>()
                    }),
                    "parameters": c.estimates.iter().map(|e| json!({
                        "name": e.parameter.to_string(), "nominal": e.nominal,
                        "delta": e.delta, "sigma": e.sigma, "fixed": e.fixed,
                    })).collect::<Vec<_>>(),
                })
            })
            .collect();
        let report = json!({
            "robot": nominal.name,
            "data": args.data.display().to_string(),
            "fit_poses": fit_set.len(),
            "validation_poses": validation_set.len(),
            "split": split,
            "compensation_basis": basis,
            "methods": methods_json,
        });
        let mut text = serde_json::to_string_pretty(&report)?;
        text.push('\n');
        outputs.stage(path, text);
    }
    outputs.commit()?;
    if let Some(saved) = saved {
        note!("{saved}");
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
    let text = super::read_text(&args.model)?;
    let model = CalibrationModel::from_json(&text, &label)?;
    let robot = model.calibrated_robot(&label)?;
    let set = load_measurements(&args.data, &robot)?
        .with_extras(model.extra_inputs())
        .map_err(|e| anyhow::anyhow!("{}: {e}", args.data.display()))?;
    let pose_model = model.pose_model(&label)?;
    let twin = match &args.truth {
        Some(path) => Some(load_twin(path, &model.nominal_robot(&label)?)?),
        None => None,
    };
    let registered = model.registered_nominal(&label)?;
    let reality = match &twin {
        Some(t) => Reality::Simulated(t),
        None => Reality::FirstOrder(&registered),
    };
    let scores = accuracy(pose_model.as_ref(), &set, &reality);
    let (f, c) = (&scores.forward, &scores.compensation);
    if f.count == 0 {
        bail!(
            "{label}: none of the {} poses of {} could be scored",
            set.len(),
            args.data.display()
        );
    }
    if c.count == 0 {
        bail!(
            "{label}: no pose of {} could be commanded ({} unreachable, {} at a singularity)",
            args.data.display(),
            scores.unreachable,
            scores.singular
        );
    }
    if ![f.mean, f.rms, f.max, c.mean, c.rms, c.max]
        .iter()
        .all(|v| v.is_finite())
    {
        bail!("{label}: the scores are not finite numbers (the model's values overflow)");
    }
    say!(
        "{} model on {} poses of {}",
        model.method,
        set.len(),
        args.data.display()
    );
    say!("compensation: {}", reality.describe());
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
        let report = json!({
            "model": label,
            "method": model.method,
            "data": args.data.display().to_string(),
            "poses": set.len(),
            "compensation_basis": reality.describe(),
            "val_mean_mm": f.mean, "val_rms_mm": f.rms, "val_p95_mm": f.p95, "val_max_mm": f.max,
            "compensation_mm": stats_json(c),
            "unreachable": scores.unreachable,
            "singular": scores.singular,
        });
        let mut text = serde_json::to_string_pretty(&report)?;
        text.push('\n');
        outputs.stage(path, text);
    }
    outputs.commit()
}
