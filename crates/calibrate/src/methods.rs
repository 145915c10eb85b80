//! The calibration methods `gpcal calibrate` compares, fitted on the same poses.

use std::time::Instant;

use gpcal_kinematics::Robot;

use crate::error::CalibrateError;
use crate::features::{FeatureSpec, PoseInputs};
use crate::gp_fit::{EvolvedProgram, GpSettings, predict_columns};
use crate::gp_forward::ForwardCorrection;
use crate::gp_inverse::InverseCorrection;
use crate::joint_error_choice::{self, JointErrorChoice};
use crate::measurement::MeasurementSet;
use crate::parametric::{ParametricCalibration, ParametricOptions, calibrate};
use crate::pose_model::PoseModel;
use crate::progress::FitProgress;

/// A way of building a model of the real robot from measurements.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Method {
    /// The nominal chain, only registered (base and marker fitted).
    Nominal,
    /// Nominal plus identified geometric deviations.
    Parametric,
    /// The seed paper's inverse static calibration: evolved per-joint
    /// corrections of the registered nominal model's IK.
    GpInverse,
    /// Evolved position corrections of the registered nominal model's FK.
    GpForward,
    /// Parametric calibration, then evolved IK corrections of what it leaves.
    Hybrid,
    /// Parametric calibration, then evolved FK corrections of what it leaves.
    HybridForward,
}

impl Method {
    pub const ALL: [Method; 6] = [
        Method::Nominal,
        Method::Parametric,
        Method::GpInverse,
        Method::GpForward,
        Method::Hybrid,
        Method::HybridForward,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Method::Nominal => "nominal",
            Method::Parametric => "parametric",
            Method::GpInverse => "gp-inverse",
            Method::GpForward => "gp-forward",
            Method::Hybrid => "hybrid",
            Method::HybridForward => "hybrid-forward",
        }
    }

    /// Whether the method evolves programs.
    pub fn uses_gp(self) -> bool {
        !matches!(self, Method::Nominal | Method::Parametric)
    }

    /// Parses a comma-separated list of method names, or `all`.
    pub fn parse_list(text: &str) -> Result<Vec<Method>, CalibrateError> {
        let mut known: Vec<&str> = Method::ALL.iter().map(|m| m.name()).collect();
        known.push("all");
        let mut out = Vec::new();
        for word in
            gpcal_table::lists::choices(text, &known, "method").map_err(CalibrateError::Options)?
        {
            let found = Method::ALL
                .iter()
                .filter(|m| word == "all" || m.name() == word);
            for &m in found {
                if !out.contains(&m) {
                    out.push(m);
                }
            }
        }
        if out.is_empty() {
            return Err(CalibrateError::Options("no method given".into()));
        }
        Ok(out)
    }
}

/// The evolved layer of a GP method.
#[derive(Clone, Debug)]
pub enum Correction {
    Inverse(InverseCorrection),
    Forward(ForwardCorrection),
}

impl Correction {
    pub fn programs(&self) -> &[EvolvedProgram] {
        match self {
            Correction::Inverse(c) => &c.programs,
            Correction::Forward(c) => &c.programs,
        }
    }

    pub fn names(&self) -> &[String] {
        match self {
            Correction::Inverse(c) => &c.names,
            Correction::Forward(c) => &c.names,
        }
    }

    /// Every output's (clamped) correction at `rows` of joints and extra
    /// inputs (outer index: output).
    pub fn values(&self, rows: &[PoseInputs]) -> Vec<Vec<f64>> {
        let (features, names, programs) = match self {
            Correction::Inverse(c) => (&c.features, &c.names, &c.programs),
            Correction::Forward(c) => (&c.features, &c.names, &c.programs),
        };
        predict_columns(programs, names, &features.columns(rows))
    }

    pub fn form(&self) -> &'static str {
        match self {
            Correction::Inverse(_) => "inverse",
            Correction::Forward(_) => "forward",
        }
    }
}

/// A fitted method: its kinematic base (registration, and parametric deltas
/// when it has them) and its evolved layer, if any.
#[derive(Clone, Debug)]
pub struct Fitted {
    pub method: Method,
    pub calibration: ParametricCalibration,
    /// The hybrid's held-out comparison of its base with and without the
    /// joint error model (`None` for other methods, and where too few poses
    /// let it run: the model is then kept).
    pub joint_error_choice: Option<JointErrorChoice>,
    pub correction: Option<Correction>,
    /// Wall time of the fit (s): `base_s + layer_s`.
    pub fit_s: f64,
    /// Of which the kinematic base (registration, parametric identification).
    pub base_s: f64,
    /// Of which the evolved layer (targets, evolution, selection, refit).
    pub layer_s: f64,
}

impl Fitted {
    /// The whole model, as evaluation sees it.
    pub fn model(&self) -> Box<dyn PoseModel + '_> {
        match &self.correction {
            Some(Correction::Inverse(c)) => Box::new(c),
            Some(Correction::Forward(c)) => Box::new(c),
            None => Box::new(&self.calibration.robot),
        }
    }
}

/// Fits `method` to `set`.
pub fn fit(
    method: Method,
    nominal: &Robot,
    set: &MeasurementSet,
    options: &ParametricOptions,
    gp: &GpSettings,
) -> Result<Fitted, CalibrateError> {
    let mut fitted = fit_all(&[method], nominal, set, options, gp)?;
    Ok(fitted.remove(0))
}

/// Fits each of `methods` to `set`. The kinematic bases (registered nominal,
/// parametric) are computed once and shared by the methods built on them;
/// each method's `fit_s` counts its base's time as well as its own.
pub fn fit_all(
    methods: &[Method],
    nominal: &Robot,
    set: &MeasurementSet,
    options: &ParametricOptions,
    gp: &GpSettings,
) -> Result<Vec<Fitted>, CalibrateError> {
    // Index 0: registration only; 1: with geometry; 2: the hybrids' base
    // (geometry identified with the joint error model, where held-out poses
    // show joint errors). Each with its fit time.
    let mut bases: [Option<(ParametricCalibration, f64)>; 3] = [None, None, None];
    let mut choice: Option<Option<JointErrorChoice>> = None;
    let mut out = Vec::with_capacity(methods.len());
    for (index, &method) in methods.iter().enumerate() {
        if let Some(sink) = &gp.progress {
            sink.report(&FitProgress::Method {
                method: method.name(),
                index,
                of: methods.len(),
            });
        }
        let geometric = matches!(
            method,
            Method::Parametric | Method::Hybrid | Method::HybridForward
        );
        // The inverse hybrid's layer models joint errors, so its geometry is
        // identified alongside a joint error model (and not bent to absorb
        // them); a forward layer would have to rebuild those in Cartesian
        // space, so the forward hybrid keeps the plain geometric fit.
        let joint_errors = method == Method::Hybrid;
        let base_of = |geometry: bool, joint_errors: bool| {
            let start = Instant::now();
            let options = ParametricOptions {
                geometry,
                joint_errors,
                ..options.clone()
            };
            calibrate(nominal, set, &options).map(|c| (c, start.elapsed().as_secs_f64()))
        };
        let slot = usize::from(geometric) + usize::from(joint_errors);
        if bases[slot].is_none() {
            bases[slot] = Some(if joint_errors {
                if bases[1].is_none() {
                    bases[1] = Some(base_of(true, false)?);
                }
                // The joint error model only where held-out poses show joint
                // errors: elsewhere it fits noise and bends the geometry with it.
                let (plain, plain_s) = bases[1].as_ref().expect("filled above");
                let start = Instant::now();
                let chosen = joint_error_choice::choose(nominal, set, options, plain);
                let check_s = plain_s + start.elapsed().as_secs_f64();
                choice = Some(chosen);
                if chosen.is_none_or(|c| c.kept) {
                    let (calibration, s) = base_of(true, true)?;
                    (calibration, s + check_s)
                } else {
                    (plain.clone(), check_s)
                }
            } else {
                base_of(geometric, false)?
            });
        }
        let (calibration, base_s) = bases[slot].as_ref().expect("filled above");
        let start = Instant::now();
        let base = &calibration.robot;
        // The layers model the first marker; each pose's own marker is where
        // this base placed it.
        let placed = set.with_marker_offsets(&calibration.marker_offsets());
        let set = &placed;
        let correction = match method {
            Method::Nominal | Method::Parametric => None,
            // The paper's method: evolved programs alone.
            Method::GpInverse => Some(Correction::Inverse(InverseCorrection::fit(
                base, nominal, set, gp, false,
            )?)),
            // Sensitivities stand in for the geometry a nominal base gets
            // wrong; over a calibrated one they are only more inputs to
            // overfit, and they would move the targets off the joint error
            // model's start (together they made the simulated hybrids about
            // twice as inaccurate: docs/experiments.md).
            Method::Hybrid => {
                let gp = GpSettings {
                    inputs: FeatureSpec {
                        sensitivity: false,
                        ..gp.inputs
                    },
                    ..gp.clone()
                };
                // The joint error model goes into the layer where its base
                // was identified beside one (held-out poses showed joint errors).
                let joint_model = calibration.joint_error_coefficients.is_some();
                Some(Correction::Inverse(InverseCorrection::fit(
                    base,
                    nominal,
                    set,
                    &gp,
                    joint_model,
                )?))
            }
            Method::GpForward | Method::HybridForward => Some(Correction::Forward(
                ForwardCorrection::fit(base, nominal, set, gp)?,
            )),
        };
        let layer_s = start.elapsed().as_secs_f64();
        out.push(Fitted {
            method,
            calibration: calibration.clone(),
            joint_error_choice: if joint_errors { choice.flatten() } else { None },
            correction,
            fit_s: base_s + layer_s,
            base_s: *base_s,
            layer_s,
        });
    }
    Ok(out)
}
