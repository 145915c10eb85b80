//! A saved model scored on new measurements (`gpcal evaluate`): the same
//! scores a comparison gives, refused when nothing could be scored.

use serde::Serialize;

use super::report::StatsReport;
use crate::error::CalibrateError;
use crate::evaluate::{Accuracy, Reality, accuracy};
use crate::measurement::MeasurementSet;
use crate::model_file::CalibrationModel;
use crate::simulate::Simulator;

/// A saved model's scores on a measurement set.
#[derive(Clone, Debug)]
pub struct Evaluation {
    pub accuracy: Accuracy,
    pub poses: usize,
    /// How compensation was judged.
    pub compensation_basis: &'static str,
}

impl CalibrationModel {
    /// This model (`label` names its file) scored on `set` (named `data`),
    /// exactly against `twin` when given, else by the first-order estimate.
    /// The set's extra columns are matched to the model's by name.
    pub fn evaluate(
        &self,
        label: &str,
        set: &MeasurementSet,
        data: &str,
        twin: Option<&Simulator>,
    ) -> Result<Evaluation, CalibrateError> {
        let set = set
            .with_extras(self.extra_inputs())
            .map_err(|e| CalibrateError::Options(format!("{data}: {e}")))?;
        // Each pose's marker where the calibration placed it.
        let offsets = self
            .cell(label)?
            .marker_offsets_for(&set)
            .map_err(|e| CalibrateError::Options(format!("{data}: {e}")))?;
        let set = set.with_marker_offsets(&offsets);
        if let Some(twin) = twin {
            twin.check_twin_of(&self.nominal_robot(label)?)?;
        }
        let model = self.pose_model(label)?;
        let registered = self.registered_nominal(label)?;
        let reality = match twin {
            Some(t) => Reality::Simulated(t),
            None => Reality::FirstOrder(&registered),
        };
        let scores = accuracy(model.as_ref(), &set, &reality);
        let (f, c) = (&scores.forward, &scores.compensation);
        let fail = |message: String| Err(CalibrateError::Options(format!("{label}: {message}")));
        if f.count == 0 {
            return fail(format!(
                "none of the {} poses of {data} could be scored",
                set.len()
            ));
        }
        if c.count == 0 {
            return fail(format!(
                "no pose of {data} could be commanded ({} unreachable, {} at a singularity)",
                scores.unreachable, scores.singular
            ));
        }
        if ![f.mean, f.rms, f.max, c.mean, c.rms, c.max]
            .iter()
            .all(|v| v.is_finite())
        {
            return fail("the scores are not finite numbers (the model's values overflow)".into());
        }
        Ok(Evaluation {
            compensation_basis: reality.describe(&set),
            accuracy: scores,
            poses: set.len(),
        })
    }
}

/// The report of `gpcal evaluate --report` (keys in alphabetical order).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct EvaluationReport {
    pub compensation_basis: &'static str,
    pub compensation_mm: StatsReport,
    pub data: String,
    pub method: String,
    pub model: String,
    pub poses: usize,
    pub singular: usize,
    pub unreachable: usize,
    pub val_max_mm: f64,
    pub val_mean_mm: f64,
    pub val_p95_mm: f64,
    pub val_rms_mm: f64,
}

impl EvaluationReport {
    /// The report of `evaluation` of the `method` model in file `model` on `data`.
    pub fn new(evaluation: &Evaluation, model: &str, method: &str, data: &str) -> Self {
        let a = &evaluation.accuracy;
        EvaluationReport {
            compensation_basis: evaluation.compensation_basis,
            compensation_mm: (&a.compensation).into(),
            data: data.to_string(),
            method: method.to_string(),
            model: model.to_string(),
            poses: evaluation.poses,
            singular: a.singular,
            unreachable: a.unreachable,
            val_max_mm: a.forward.max,
            val_mean_mm: a.forward.mean,
            val_p95_mm: a.forward.p95,
            val_rms_mm: a.forward.rms,
        }
    }

    /// The report as pretty JSON with a final newline.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("reports serialise") + "\n"
    }
}
