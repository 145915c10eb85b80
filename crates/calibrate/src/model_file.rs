//! MODEL.json for calibrations: versioned, self-contained (nominal and
//! calibrated robot descriptions inside), readable by `gpcal evaluate`.

use gpcal_kinematics::Robot;
use serde::{Deserialize, Serialize};

use crate::cell::Cell;
use crate::error::CalibrateError;
use crate::evaluate::Accuracy;
use crate::features::{FeatureSpec, Features, measured_chain};
use crate::gp_fit::EvolvedProgram;
use crate::gp_forward::ForwardCorrection;
use crate::gp_inverse::InverseCorrection;
use crate::methods::{Correction, Fitted};
use crate::pose_model::PoseModel;
use crate::truth::{Frame, NamedMarker};

pub const MODEL_FORMAT: &str = "gpcal-calibration";
/// Version 4: the registration names every marker when the device measured
/// several (version 3 files, one marker, are read as they are). Version 3:
/// `robot` keeps the description's base and tool, and the registration holds
/// where the device's frame and the marker are (version 2 folded them into
/// the robot's base and tool). Older files are refused: refit them.
pub const MODEL_VERSION: u32 = 4;
/// The oldest version this build reads.
const OLDEST_VERSION: u32 = 3;

/// Where the measurement device and its marker are (see [`Cell`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Registration {
    /// Device frame <- robot frame.
    pub measurement_from_robot: Frame,
    /// Flange <- marker (translation in m); the first when there are several.
    pub marker: Frame,
    /// Every marker by name when the device measured several (the first is
    /// `marker`).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub markers: Vec<NamedMarker>,
}

/// One parameter's identified deviation.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ParameterRecord {
    pub name: String,
    pub nominal: f64,
    pub delta: f64,
    pub sigma: f64,
    pub fixed: bool,
}

/// Scores of the model on its validation poses.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ValidationScores {
    pub poses: usize,
    pub mean_mm: f64,
    pub rms_mm: f64,
    pub p95_mm: f64,
    pub max_mm: f64,
}

/// One evolved program: `slope * program(inputs) + intercept`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ProgramRecord {
    /// What it predicts: `q1..qN` (rad, inverse form) or `dx, dy, dz` (m, forward form).
    pub output: String,
    pub infix: String,
    /// The program in gpcal's binary encoding (`GPVM`), hex.
    pub bytecode_hex: String,
    pub slope: f64,
    pub intercept: f64,
    pub length: usize,
    /// The output is clamped into `[lo, hi]` (what fitting saw, widened).
    pub clamp: [f64; 2],
}

/// The evolved layer between the kinematic model and the joint command.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CorrectionRecord {
    /// `inverse`: added to the model's IK output; `forward`: added to its FK position
    /// (robot base frame).
    pub form: String,
    /// Which inputs (`joints,trig,torque,extra`).
    pub feature_spec: String,
    /// The programs' variables, in order.
    pub inputs: Vec<String>,
    /// Extra measurement columns the inputs include, in order.
    pub extra_names: Vec<String>,
    pub programs: Vec<ProgramRecord>,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CalibrationModel {
    pub format: String,
    pub version: u32,
    pub method: String,
    pub units: String,
    /// The nominal robot description (TOML).
    pub nominal: String,
    /// The calibrated robot description (TOML) in its own frame, with the
    /// nominal description's base and tool.
    pub robot: String,
    pub registration: Registration,
    pub parameters: Vec<ParameterRecord>,
    /// Parameters fixed as unidentifiable from the poses.
    pub fixed: Vec<String>,
    /// `None` when infinite.
    pub condition_number: Option<f64>,
    pub observability_o1: f64,
    pub fit_poses: usize,
    pub validation: Option<ValidationScores>,
    /// The evolved corrections, for GP methods.
    #[serde(default)]
    pub correction: Option<CorrectionRecord>,
}

impl CalibrationModel {
    pub fn new(
        fitted: &Fitted,
        nominal: &Robot,
        fit_poses: usize,
        validation: Option<&Accuracy>,
    ) -> Self {
        let c = &fitted.calibration;
        let cell = Cell::from_measured(nominal, &c.robot).with_markers(&c.marker_names, &c.markers);
        CalibrationModel {
            format: MODEL_FORMAT.into(),
            version: MODEL_VERSION,
            method: fitted.method.name().into(),
            units: "m, rad".into(),
            nominal: nominal.to_toml(),
            robot: cell.robot.to_toml(),
            registration: Registration {
                measurement_from_robot: Frame::from_affine(&cell.measurement_from_robot),
                marker: Frame::from_affine(&cell.marker),
                markers: NamedMarker::all(&cell.markers),
            },
            parameters: c
                .estimates
                .iter()
                .map(|e| ParameterRecord {
                    name: e.parameter.to_string(),
                    nominal: e.nominal,
                    delta: e.delta,
                    sigma: e.sigma,
                    fixed: e.fixed,
                })
                .collect(),
            fixed: c.fixed_names(),
            condition_number: c
                .identifiability
                .condition_number
                .is_finite()
                .then_some(c.identifiability.condition_number),
            observability_o1: c.identifiability.observability_o1,
            fit_poses,
            correction: fitted.correction.as_ref().map(|c| {
                let (spec, extra) = match c {
                    Correction::Inverse(k) => (k.features.spec, &k.features.extra_names),
                    Correction::Forward(k) => (k.features.spec, &k.features.extra_names),
                };
                CorrectionRecord {
                    form: c.form().into(),
                    feature_spec: spec.describe(),
                    inputs: c.names().to_vec(),
                    extra_names: extra.clone(),
                    programs: c
                        .programs()
                        .iter()
                        .map(|p| ProgramRecord {
                            output: p.output.clone(),
                            infix: p.infix.clone(),
                            bytecode_hex: gpcal_vm::encoding::to_hex(&p.model.program.encode()),
                            slope: p.model.scaling.0,
                            intercept: p.model.scaling.1,
                            length: p.length(),
                            clamp: [p.bounds.0, p.bounds.1],
                        })
                        .collect(),
                }
            }),
            validation: validation.map(|a| ValidationScores {
                poses: a.forward.count,
                mean_mm: a.forward.mean,
                rms_mm: a.forward.rms,
                p95_mm: a.forward.p95,
                max_mm: a.forward.max,
            }),
        }
    }

    pub fn to_json(&self) -> String {
        // Plain data with finite numbers (infinities are `None`): cannot fail.
        let mut text = serde_json::to_string_pretty(self).expect("model serialises");
        text.push('\n');
        text
    }

    pub fn from_json(text: &str, path: &str) -> Result<CalibrationModel, CalibrateError> {
        let bad = |message: String| CalibrateError::BadFile {
            path: path.into(),
            message,
        };
        let value: serde_json::Value =
            serde_json::from_str(text).map_err(|e| bad(format!("not JSON: {e}")))?;
        let format = value.get("format").and_then(|f| f.as_str()).unwrap_or("");
        if format != MODEL_FORMAT {
            return Err(bad(format!(
                "format is `{format}`, expected `{MODEL_FORMAT}` (a model from `gpcal calibrate -o`)"
            )));
        }
        let version = value.get("version").and_then(|v| v.as_u64());
        if !version
            .is_some_and(|v| (u64::from(OLDEST_VERSION)..=u64::from(MODEL_VERSION)).contains(&v))
        {
            return Err(bad(format!(
                "`version` is {}; this gpcal reads versions {OLDEST_VERSION} to {MODEL_VERSION} (refit with `gpcal calibrate -o`)",
                value
                    .get("version")
                    .map_or("missing".to_string(), |v| v.to_string())
            )));
        }
        let model: CalibrationModel =
            serde_json::from_value(value).map_err(|e| bad(e.to_string()))?;
        model.check(path)?;
        Ok(model)
    }

    /// Whether the parts agree with each other and every number is usable:
    /// both robots load and have the same joints, the registration is finite
    /// and plausible, and the evolved layer builds.
    fn check(&self, path: &str) -> Result<(), CalibrateError> {
        let bad = |message: String| CalibrateError::BadFile {
            path: path.into(),
            message,
        };
        let nominal = self.nominal_robot(path)?;
        let robot = self.calibrated_robot(path)?;
        if nominal.joint_kinds() != robot.joint_kinds() {
            return Err(bad(format!(
                "the calibrated robot has {} joints ({:?}) but the nominal one {} ({:?}): the parts of the file disagree",
                robot.dof(),
                robot.joint_kinds(),
                nominal.dof(),
                nominal.joint_kinds()
            )));
        }
        let Registration {
            measurement_from_robot: placement,
            marker,
            markers,
        } = &self.registration;
        let numbers = [placement, marker]
            .into_iter()
            .chain(markers.iter().map(|m| &m.frame))
            .flat_map(|f| f.xyz.iter().chain(&f.rpy));
        if let Some(v) = numbers.clone().find(|v| !v.is_finite()) {
            return Err(bad(format!(
                "`registration` holds {v}, not a finite number"
            )));
        }
        if placement
            .xyz
            .iter()
            .any(|v| v.abs() > crate::measurement_csv::MAX_POSITION_M)
            || marker.xyz.iter().any(|v| v.abs() > 10.0)
            || markers
                .iter()
                .any(|m| m.frame.xyz.iter().any(|v| v.abs() > 10.0))
        {
            return Err(bad(
                "`registration` puts the robot or marker beyond any measurement's reach".into(),
            ));
        }
        if let Some(first) = markers.first() {
            let mut seen = std::collections::HashSet::new();
            if first.frame != *marker || markers.len() < 2 {
                return Err(bad(
                    "`registration.markers` must list two or more markers, the first at `marker`"
                        .into(),
                ));
            }
            if let Some(m) = markers
                .iter()
                .find(|m| m.name.trim().is_empty() || !seen.insert(&m.name))
            {
                return Err(bad(format!(
                    "`registration.markers`: the name `{}` is empty or given twice",
                    m.name
                )));
            }
        }
        for p in &self.parameters {
            if ![p.nominal, p.delta, p.sigma].iter().all(|v| v.is_finite()) {
                return Err(bad(format!("parameter `{}` is not finite", p.name)));
            }
        }
        self.pose_model(path)?;
        Ok(())
    }

    /// The nominal robot the calibration started from.
    pub fn nominal_robot(&self, path: &str) -> Result<Robot, CalibrateError> {
        Ok(Robot::from_toml(
            &self.nominal,
            &format!("{path} (nominal)"),
        )?)
    }

    /// The calibrated robot in its own frame, with the user's tool.
    pub fn calibrated_robot(&self, path: &str) -> Result<Robot, CalibrateError> {
        Ok(Robot::from_toml(&self.robot, &format!("{path} (robot)"))?)
    }

    /// The calibrated robot in its cell: with the device's frame and marker.
    pub fn cell(&self, path: &str) -> Result<Cell, CalibrateError> {
        Ok(Cell {
            robot: self.calibrated_robot(path)?,
            measurement_from_robot: self.registration.measurement_from_robot.to_affine(),
            marker: self.registration.marker.to_affine(),
            markers: self
                .registration
                .markers
                .iter()
                .map(|m| (m.name.clone(), m.frame.to_affine()))
                .collect(),
        })
    }

    /// The calibrated chain as the device sees it (based in its frame, the
    /// marker as tool): what the measurements and the evolved layer are of.
    pub fn measured_robot(&self, path: &str) -> Result<Robot, CalibrateError> {
        Ok(self.cell(path)?.measured_robot())
    }

    /// The inputs `record`'s programs read: the nominal chain with the
    /// calibrated robot's marker (the one place loading and export build them).
    pub fn correction_features(
        &self,
        record: &CorrectionRecord,
        path: &str,
    ) -> Result<Features, CalibrateError> {
        let nominal = Robot::from_toml(&self.nominal, &format!("{path} (nominal)"))?;
        let spec = FeatureSpec::parse(&record.feature_spec)?;
        let chain = measured_chain(&nominal, &self.measured_robot(path)?);
        Ok(Features::new(spec, &chain, &record.extra_names))
    }

    /// The whole model (kinematics and evolved layer) for evaluation.
    pub fn pose_model(&self, path: &str) -> Result<Box<dyn PoseModel>, CalibrateError> {
        Ok(match self.correction_layer(path)? {
            Some(Correction::Inverse(c)) => Box::new(c),
            Some(Correction::Forward(c)) => Box::new(c),
            None => Box::new(self.measured_robot(path)?),
        })
    }

    /// The evolved layer over the calibrated chain as the device sees it
    /// (`None` for models without one).
    pub fn correction_layer(&self, path: &str) -> Result<Option<Correction>, CalibrateError> {
        let robot = self.measured_robot(path)?;
        let Some(record) = &self.correction else {
            return Ok(None);
        };
        let bad = |message: String| CalibrateError::BadFile {
            path: path.into(),
            message,
        };
        let features = self.correction_features(record, path)?;
        let names = features.names();
        if names != record.inputs {
            return Err(bad(format!(
                "correction inputs {:?} do not match the feature layout {names:?}",
                record.inputs
            )));
        }
        let expected = match record.form.as_str() {
            "inverse" => robot.dof(),
            "forward" => 3,
            other => return Err(bad(format!("unknown correction form `{other}`"))),
        };
        if record.programs.len() != expected {
            return Err(bad(format!(
                "{} correction needs {expected} programs, found {}",
                record.form,
                record.programs.len()
            )));
        }
        let mut programs = Vec::new();
        for (k, p) in record.programs.iter().enumerate() {
            let program = gpcal_vm::encoding::program_from_hex(&p.bytecode_hex, names.len())
                .map_err(|e| {
                    bad(format!(
                        "program {} ({}): bytecode_hex: {e}",
                        k + 1,
                        p.output
                    ))
                })?;
            if !(p.slope.is_finite()
                && p.intercept.is_finite()
                && p.clamp.iter().all(|c| c.is_finite())
                && p.clamp[0] <= p.clamp[1])
            {
                return Err(bad(format!(
                    "program {} ({}): slope, intercept and clamp must be finite (clamp low <= high)",
                    k + 1,
                    p.output
                )));
            }
            programs.push(EvolvedProgram {
                output: p.output.clone(),
                model: gpcal_evolve::model::Model {
                    program,
                    scaling: (p.slope, p.intercept),
                },
                infix: p.infix.clone(),
                convergence: Vec::new(),
                bounds: (p.clamp[0], p.clamp[1]),
            });
        }
        Ok(Some(match record.form.as_str() {
            "inverse" => Correction::Inverse(InverseCorrection {
                base: robot,
                features,
                names,
                programs,
                skipped: 0,
            }),
            _ => Correction::Forward(ForwardCorrection {
                base: robot,
                features,
                names,
                programs,
            }),
        }))
    }

    /// Extra measurement columns the model reads, in order.
    pub fn extra_inputs(&self) -> &[String] {
        self.correction.as_ref().map_or(&[], |c| &c.extra_names)
    }

    /// The nominal robot as this model's device sees it (its frame, the
    /// marker): for choosing configurations and first-order estimates.
    pub fn registered_nominal(&self, path: &str) -> Result<Robot, CalibrateError> {
        let nominal = self.nominal_robot(path)?;
        Ok(self.cell(path)?.as_measured(&nominal))
    }
}
