//! The comparison report (`gpcal calibrate --report`): every method's scores,
//! fit, identified parameters and evolved programs. Fields are declared in
//! alphabetical order, the order the report has always had.

use serde::Serialize;

use super::{Comparison, Poses, Scored};
use crate::evaluate::Stats;
use crate::joint_errors;

/// Error statistics in mm (or degrees), over `poses` poses.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct StatsReport {
    pub max: f64,
    pub mean: f64,
    pub p95: f64,
    pub poses: usize,
    pub rms: f64,
}

impl From<&Stats> for StatsReport {
    fn from(s: &Stats) -> StatsReport {
        StatsReport {
            max: s.max,
            mean: s.mean,
            p95: s.p95,
            poses: s.count,
            rms: s.rms,
        }
    }
}

/// Where a method's fit time went (s).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TimeReport {
    pub base: f64,
    pub layer: f64,
    pub scoring: f64,
}

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ProgramReport {
    pub convergence: Vec<f64>,
    pub infix: String,
    pub intercept: f64,
    pub length: usize,
    pub output: String,
    pub slope: f64,
}

/// An evolved correction: its form, what it reads, its programs.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CorrectionReport {
    pub form: &'static str,
    pub inputs: Vec<String>,
    pub outputs: Vec<ProgramReport>,
}

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct JointErrorTerm {
    pub joint: usize,
    pub term: &'static str,
    pub value: f64,
}

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ParameterReport {
    pub delta: f64,
    pub fixed: bool,
    pub name: String,
    pub nominal: f64,
    pub sigma: f64,
}

/// Held-out RMS position error with and without the joint error model, and
/// whether it was kept.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct JointErrorCheckReport {
    pub kept: bool,
    pub with_rms_mm: f64,
    pub without_rms_mm: f64,
}

/// An evolved layer away from its fitting poses (values in `unit`).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ExtrapolationReport {
    pub outputs: Vec<ReachReport>,
    /// Poses drawn outside the fitting poses' joint ranges.
    pub poses: usize,
    pub unit: &'static str,
}

/// One output's largest |correction| on the fitting poses and outside them,
/// and the bound its clamp allows.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ReachReport {
    pub bound: f64,
    pub fitted_max: f64,
    pub output: String,
    pub outside_max: f64,
}

/// One method in the report.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MethodReport {
    pub compensation_mm: StatsReport,
    pub condition_number: Option<f64>,
    /// The evolved layer's largest corrections on poses outside the fitting
    /// poses' joint ranges, beside their largest on the fitting poses.
    pub extrapolation: Option<ExtrapolationReport>,
    pub fit_s: f64,
    pub fixed: Vec<String>,
    pub iterations: usize,
    /// The hybrid's held-out comparison of its base with and without the
    /// joint error model.
    pub joint_error_check: Option<JointErrorCheckReport>,
    pub joint_errors_rad: Option<Vec<JointErrorTerm>>,
    pub method: &'static str,
    pub observability_o1: f64,
    pub orientation_deg: Option<StatsReport>,
    pub parameters: Vec<ParameterReport>,
    pub programs: Option<CorrectionReport>,
    pub singular: usize,
    pub time_s: TimeReport,
    pub train_mean_mm: f64,
    pub train_rms_mm: f64,
    pub unpredicted: usize,
    pub unreachable: usize,
    pub val_max_mm: f64,
    pub val_mean_mm: f64,
    pub val_p95_mm: f64,
    pub val_rms_mm: f64,
}

impl From<&Scored> for MethodReport {
    fn from(s: &Scored) -> MethodReport {
        let c = &s.fitted.calibration;
        let v = &s.validation.forward;
        let condition = c.identifiability.condition_number;
        MethodReport {
            compensation_mm: (&s.validation.compensation).into(),
            condition_number: condition.is_finite().then_some(condition),
            extrapolation: s.extrapolation.as_ref().map(|e| ExtrapolationReport {
                poses: e.poses,
                unit: match &s.fitted.correction {
                    Some(crate::methods::Correction::Forward(_)) => "m",
                    _ => "rad",
                },
                outputs: e
                    .outputs
                    .iter()
                    .map(|o| ReachReport {
                        bound: o.bound,
                        fitted_max: o.fitted_max,
                        output: o.output.clone(),
                        outside_max: o.outside_max,
                    })
                    .collect(),
            }),
            fit_s: s.fitted.fit_s,
            fixed: c.fixed_names(),
            iterations: c.iterations,
            joint_error_check: s.fitted.joint_error_choice.map(|c| JointErrorCheckReport {
                kept: c.kept,
                with_rms_mm: c.with_rms_m * 1e3,
                without_rms_mm: c.without_rms_m * 1e3,
            }),
            joint_errors_rad: c.joint_error_coefficients.as_ref().map(|k| {
                joint_errors::terms(k)
                    .into_iter()
                    .map(|(joint, term, value)| JointErrorTerm { joint, term, value })
                    .collect()
            }),
            method: s.fitted.method.name(),
            observability_o1: c.identifiability.observability_o1,
            orientation_deg: s.validation.orientation_deg.as_ref().map(Into::into),
            parameters: c
                .estimates
                .iter()
                .map(|e| ParameterReport {
                    delta: e.delta,
                    fixed: e.fixed,
                    name: e.parameter.to_string(),
                    nominal: e.nominal,
                    sigma: e.sigma,
                })
                .collect(),
            programs: s.fitted.correction.as_ref().map(|k| CorrectionReport {
                form: k.form(),
                inputs: k.names().to_vec(),
                outputs: k
                    .programs()
                    .iter()
                    .map(|p| ProgramReport {
                        convergence: p.convergence.clone(),
                        infix: p.infix.clone(),
                        intercept: p.model.scaling.1,
                        length: p.length(),
                        output: p.output.clone(),
                        slope: p.model.scaling.0,
                    })
                    .collect(),
            }),
            singular: s.validation.singular,
            time_s: TimeReport {
                base: s.fitted.base_s,
                layer: s.fitted.layer_s,
                scoring: s.scoring_s,
            },
            train_mean_mm: s.train.forward.mean,
            train_rms_mm: s.train.forward.rms,
            unpredicted: s.validation.unpredicted,
            unreachable: s.validation.unreachable,
            val_max_mm: v.max,
            val_mean_mm: v.mean,
            val_p95_mm: v.p95,
            val_rms_mm: v.rms,
        }
    }
}

/// The whole comparison.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ComparisonReport {
    pub compensation_basis: &'static str,
    pub data: String,
    pub fit_poses: usize,
    pub gravity: String,
    pub methods: Vec<MethodReport>,
    pub robot: String,
    pub split: String,
    pub validation_poses: usize,
}

impl ComparisonReport {
    /// The report of `comparison` of `robot` on `poses` from `data`.
    pub fn new(comparison: &Comparison, robot: &str, data: &str, poses: &Poses) -> Self {
        ComparisonReport {
            compensation_basis: comparison.compensation_basis,
            data: data.to_string(),
            fit_poses: poses.fit.len(),
            gravity: comparison.gravity.clone(),
            methods: comparison.methods.iter().map(Into::into).collect(),
            robot: robot.to_string(),
            split: poses.split.clone(),
            validation_poses: poses.validation.len(),
        }
    }

    /// The report as pretty JSON with a final newline.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("reports serialise") + "\n"
    }
}
