//! Whether a pose set shows joint errors: the joint error model earns its place
//! beside the geometry only where it predicts poses it was not fitted on
//! better than the geometry alone.
//!
//! On an arm whose errors are all geometric, the model's thirty terms have
//! nothing to find but the tracker's noise; identified beside the geometry they
//! pull it off the truth (simulated IRB 120, geometric errors only: the hybrid
//! missed targets by 0.008-0.014 mm end to end against parametric's 0.003).
//! Where compliance or gear errors are real the model's held-out gain is large
//! (tenths of a millimetre), so a cross-validated comparison tells the two apart.

use gpcal_kinematics::Robot;
use rand::seq::SliceRandom;

use crate::error::CalibrateError;
use crate::joint_errors::JointErrorBasis;
use crate::measurement::MeasurementSet;
use crate::parametric::{ParametricCalibration, ParametricOptions, calibrate};
use crate::streams::stream;

/// Folds of the comparison: each pose is predicted once, by a fit on the
/// other four fifths.
pub const FOLDS: usize = 5;

/// The joint error model is kept when its held-out mean square error is
/// below this fraction of the geometry alone's: a gain within the folds'
/// scatter is not evidence of joint errors.
pub const KEEP_BELOW: f64 = 0.95;

/// Fewest poses the comparison runs on; on fewer, a fifth left out would
/// leave the fits without the poses they need, and the model is kept (the
/// hybrid's behaviour before this check).
pub const MIN_POSES: usize = 50;

/// The comparison's outcome, for the report.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointErrorChoice {
    /// Held-out RMS position error (m) with the joint error model.
    pub with_rms_m: f64,
    /// Held-out RMS position error (m) of the geometry alone.
    pub without_rms_m: f64,
    pub kept: bool,
}

/// Compares, by `FOLDS`-fold cross-validation on `set`, the geometry fitted
/// with the joint error model against the geometry alone (`options` as the
/// hybrid uses them; the registration is `registration`, shared by every fold
/// so both candidates start from the same frame). `None` on too few poses or
/// when a fold cannot be fitted (too few poses of a marker, say).
pub fn choose(
    nominal: &Robot,
    set: &MeasurementSet,
    options: &ParametricOptions,
    registration: &ParametricCalibration,
) -> Option<JointErrorChoice> {
    if set.len() < MIN_POSES {
        return None;
    }
    let folds = folds(set);
    let mut sums = [0.0f64; 2];
    for fold in 0..FOLDS {
        let (fitting, held): (Vec<usize>, Vec<usize>) =
            (0..set.len()).partition(|&i| folds[i] != fold);
        let fitting_set = set.select(&fitting);
        let held_set = set.select(&held);
        for (sum, joint_errors) in sums.iter_mut().zip([true, false]) {
            let options = ParametricOptions {
                geometry: true,
                joint_errors,
                registration: Some(registration.registration.clone()),
                ..options.clone()
            };
            let fitted = calibrate(nominal, &fitting_set, &options).ok()?;
            *sum += held_square_error(nominal, &fitting_set, &held_set, &fitted).ok()?;
        }
    }
    let n = set.len() as f64;
    let (with, without) = (sums[0] / n, sums[1] / n);
    Some(JointErrorChoice {
        with_rms_m: with.sqrt(),
        without_rms_m: without.sqrt(),
        kept: with < KEEP_BELOW * without,
    })
}

/// Each pose's fold: shuffled by a fixed stream, then dealt round-robin per
/// marker, so every fold's fitting poses hold every marker.
fn folds(set: &MeasurementSet) -> Vec<usize> {
    let mut order: Vec<usize> = (0..set.len()).collect();
    order.shuffle(&mut stream(0, 11));
    let mut dealt = vec![0usize; set.marker_count().max(1)];
    let mut out = vec![0usize; set.len()];
    for i in order {
        let marker = set.measurements[i].marker;
        out[i] = dealt[marker] % FOLDS;
        dealt[marker] += 1;
    }
    out
}

/// Sum over `held`'s poses of the squared position error (m^2) of `fitted`,
/// with its joint error model applied when it has one (the basis scaled over
/// the poses it was fitted on, as in the fit).
fn held_square_error(
    nominal: &Robot,
    fitting: &MeasurementSet,
    held: &MeasurementSet,
    fitted: &ParametricCalibration,
) -> Result<f64, CalibrateError> {
    let basis = fitted.joint_error_coefficients.as_ref().map(|k| {
        (
            JointErrorBasis::new(nominal, fitting.measurements.iter().map(|m| &m.q[..])),
            k,
        )
    });
    let placed = held.with_marker_offsets(&fitted.marker_offsets());
    let mut sum = 0.0;
    for m in &placed.measurements {
        let q: Vec<f64> = match &basis {
            Some((basis, k)) => {
                let deviation = JointErrorBasis::deviation(&basis.values(&m.q), k);
                m.q.iter().zip(deviation).map(|(a, b)| a + b).collect()
            }
            None => m.q.clone(),
        };
        let pose = fitted.robot.fk(&q)?;
        sum += (m.marker_position(&pose) - m.position).length_squared();
    }
    Ok(sum)
}
