//! The experiment `gpcal calibrate` runs: fit every asked-for method on the
//! fitting poses, score each on them and on the validation poses (exactly
//! against a simulated twin, or by the first-order estimate on real data),
//! and pick the most accurate on validation.
//!
//! ```text
//! measurements ──Poses::new (holdout or a validation file)──▶ fit | validation
//! fit ──methods::fit_all──▶ Fitted ──evaluate::accuracy──▶ Scored ──▶ Comparison
//! ```

mod evaluation;
pub mod extrapolation;
mod report;

pub use evaluation::{Evaluation, EvaluationReport};
pub use report::{ComparisonReport, MethodReport, StatsReport};

use gpcal_kinematics::Robot;

use crate::error::CalibrateError;
pub use extrapolation::{Extrapolation, OutputReach, extrapolation};

use crate::evaluate::{Accuracy, Reality, accuracy, forward_residuals};
use crate::gp_fit::GpSettings;
use crate::measurement::MeasurementSet;
use crate::methods::{Fitted, Method, fit_all};
use crate::parametric::ParametricOptions;
use crate::simulate::Simulator;
use crate::split::holdout;

/// Where the validation poses come from.
#[derive(Clone, Debug)]
pub enum Validation {
    /// A seeded random `fraction` of the data, held out.
    Holdout { fraction: f64, seed: u64 },
    /// Poses of another file (same measurement frame), named `label`.
    Poses { set: MeasurementSet, label: String },
}

/// The fitting and validation poses, and how they were chosen.
#[derive(Clone, Debug)]
pub struct Poses {
    pub fit: MeasurementSet,
    pub validation: MeasurementSet,
    /// `holdout 0.3 of FILE, split seed 1` or `validation poses of FILE`.
    pub split: String,
}

impl Poses {
    /// `data` (named `label`) split for a comparison; the fitting poses must
    /// be enough to calibrate and the validation poses at least one.
    pub fn new(
        data: MeasurementSet,
        label: &str,
        validation: Validation,
    ) -> Result<Poses, CalibrateError> {
        let poses = match validation {
            Validation::Poses { set, label: other } => {
                // The corrections may read the data's extra columns: the
                // validation poses must have them too, in the same order.
                let set = set.with_extras(&data.extra_names).map_err(|e| {
                    CalibrateError::Options(format!("{other}: {e} ({label} has it)"))
                })?;
                Poses {
                    fit: data,
                    validation: set,
                    split: format!("validation poses of {other}"),
                }
            }
            Validation::Holdout { fraction, seed } => {
                if !(0.0..1.0).contains(&fraction) {
                    return Err(CalibrateError::setting(
                        "holdout",
                        format!("must be in [0, 1), got {fraction}"),
                    ));
                }
                let (fit_rows, validation_rows) = holdout(data.len(), fraction, seed);
                if validation_rows.is_empty() {
                    return Err(CalibrateError::setting(
                        "holdout",
                        format!(
                            "{fraction} of {} poses holds out none: give a larger fraction or validation poses",
                            data.len()
                        ),
                    ));
                }
                Poses {
                    fit: data.select(&fit_rows),
                    validation: data.select(&validation_rows),
                    split: format!("holdout {fraction} of {label}, split seed {seed}"),
                }
            }
        };
        if poses.validation.is_empty() {
            return Err(CalibrateError::Options(format!(
                "{}: no validation poses",
                poses.split
            )));
        }
        poses
            .fit
            .check_calibratable(&format!("{label} (fitting poses)"))
            .map_err(CalibrateError::Options)?;
        Ok(poses)
    }
}

/// What a comparison needs besides the poses.
#[derive(Clone, Debug, Default)]
pub struct CompareOptions {
    pub parametric: ParametricOptions,
    pub gp: GpSettings,
}

/// One method's fit and scores.
pub struct Scored {
    pub fitted: Fitted,
    pub train: Accuracy,
    pub validation: Accuracy,
    /// Forward position error of every validation pose (m; infinite where
    /// the model predicts nothing), for plots.
    pub validation_errors_m: Vec<f64>,
    /// Measured minus predicted position of every validation pose (m, the
    /// device's axes; none where the model predicts nothing).
    pub validation_residuals_m: Vec<Option<glam::DVec3>>,
    /// Wall time of scoring the fit and validation poses (s).
    pub scoring_s: f64,
    /// The evolved layer's corrections away from the fitting poses.
    pub extrapolation: Option<Extrapolation>,
}

/// Every method's scores, in the order asked for.
pub struct Comparison {
    pub methods: Vec<Scored>,
    /// How compensation was judged ([`Reality::describe`]).
    pub compensation_basis: &'static str,
    /// Where the gravity terms' masses came from, or that there were none
    /// (then torque and deflection inputs and compliance terms are off).
    pub gravity: String,
}

/// Fit `methods` on `poses.fit` from `nominal`, and score each; `twin`
/// (when the data is simulated, and a twin of `nominal`) judges
/// compensation exactly.
pub fn compare(
    methods: &[Method],
    nominal: &Robot,
    poses: &Poses,
    options: &CompareOptions,
    twin: Option<&Simulator>,
) -> Result<Comparison, CalibrateError> {
    if let Some(twin) = twin {
        twin.check_twin_of(nominal)?;
    }
    let mut scored = Vec::with_capacity(methods.len());
    let mut first_order: Option<Robot> = None;
    for fitted in fit_all(
        methods,
        nominal,
        &poses.fit,
        &options.parametric,
        &options.gp,
    )? {
        // First-order compensation uses the registered nominal robot's Jacobian.
        let jacobian_robot =
            first_order.get_or_insert_with(|| fitted.calibration.registered.clone());
        let reality = match twin {
            Some(t) => Reality::Simulated(t),
            None => Reality::FirstOrder(jacobian_robot),
        };
        let scoring = std::time::Instant::now();
        let model = fitted.model();
        // Each pose's marker where this method placed it.
        let offsets = fitted.calibration.marker_offsets();
        let (fit_set, validation_set) = (
            poses.fit.with_marker_offsets(&offsets),
            poses.validation.with_marker_offsets(&offsets),
        );
        let train = accuracy(model.as_ref(), &fit_set, &reality);
        let validation = accuracy(model.as_ref(), &validation_set, &reality);
        let validation_residuals_m = forward_residuals(model.as_ref(), &validation_set);
        let validation_errors_m = validation_residuals_m
            .iter()
            .map(|r| r.map_or(f64::INFINITY, |r| r.length()))
            .collect();
        drop(model);
        let extrapolation = fitted
            .correction
            .as_ref()
            .map(|c| extrapolation(c, nominal, &poses.fit));
        scored.push(Scored {
            fitted,
            train,
            validation,
            validation_errors_m,
            validation_residuals_m,
            scoring_s: scoring.elapsed().as_secs_f64(),
            extrapolation,
        });
    }
    let compensation_basis = match twin {
        Some(t) => Reality::Simulated(t).describe(&poses.validation),
        None => Reality::FirstOrder(nominal).describe(&poses.validation),
    };
    let masses = crate::gravity::MassModel::for_robot(nominal);
    let gravity = if masses.any() {
        format!("on: masses from {}", masses.source)
    } else {
        format!(
            "off: the description of {} gives no link masses or payload",
            nominal.name
        )
    };
    Ok(Comparison {
        methods: scored,
        compensation_basis,
        gravity,
    })
}

impl Comparison {
    /// The method most accurate on the validation poses (forward RMS).
    pub fn best(&self) -> &Scored {
        self.methods
            .iter()
            .min_by(|a, b| {
                a.validation
                    .forward
                    .rms
                    .total_cmp(&b.validation.forward.rms)
            })
            .expect("a comparison has at least one method")
    }
}
