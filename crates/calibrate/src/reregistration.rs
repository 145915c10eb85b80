//! A calibration taken to another setup: the tracker moved, the robot was
//! moved, or the marker was mounted anew. The robot's own errors (geometry,
//! joint errors, the evolved layer) stay; where the device stands and where
//! its marker sits are fitted again on poses measured in the new setup.
//!
//! An inverse layer changes the joints, not the frame: the pose a command `q`
//! reaches is the base chain's at the joints whose corrected command is `q`
//! (`q_b + dq(q_b) = q`, found by fixed-point steps; the correction is small
//! and smooth), so the new registration is that of the calibrated chain at
//! those joints, the same fit as a calibration's registration. A forward
//! layer adds a position offset in the robot's frame, tenths of a millimetre
//! that barely move a registration fitted over many poses; it is registered
//! on the chain alone.

use crate::cell::Cell;
use crate::error::CalibrateError;
use crate::measurement::MeasurementSet;
use crate::methods::Correction;
use crate::model_file::{CalibrationModel, Registration};
use crate::parametric::{ParametricOptions, calibrate};
use crate::truth::{Frame, NamedMarker};

/// Fixed-point steps for the joints behind each command: the correction's
/// change between steps is its own slope times the last change (about
/// 1e-3 per step for corrections of a few milliradians), so a few suffice.
const STEPS: usize = 6;

/// A marker found further than this (m) from where the calibration had it
/// was mounted elsewhere: the calibration never saw that point's lever arm.
pub const MARKER_MOVED_M: f64 = 1e-3;

/// How far (m) `moved`'s marker sits from `model`'s, when further than
/// [`MARKER_MOVED_M`]: targets of it carry errors the calibration never saw.
pub fn marker_moved(
    model: &CalibrationModel,
    moved: &CalibrationModel,
    path: &str,
) -> Result<Option<f64>, CalibrateError> {
    let shift =
        (moved.cell(path)?.marker.translation - model.cell(path)?.marker.translation).length();
    Ok((shift > MARKER_MOVED_M).then_some(shift))
}

/// `model` registered anew on `set` (poses of the same robot measured in
/// another setup): the returned model has `set`'s device frame and markers;
/// everything the calibration found about the robot is `model`'s. Its
/// validation scores are dropped (they were of the old setup).
pub fn reregistered(
    model: &CalibrationModel,
    set: &MeasurementSet,
    path: &str,
) -> Result<CalibrationModel, CalibrateError> {
    let cell = model.cell(path)?;
    if set.dof() != cell.robot.dof() {
        return Err(CalibrateError::Measurements(format!(
            "the measurements have {} joints but the model's robot has {}",
            set.dof(),
            cell.robot.dof()
        )));
    }
    let set = set
        .with_extras(model.extra_inputs())
        .map_err(|e| CalibrateError::Options(format!("{path}: {e}")))?;
    set.check_calibratable("the new setup's poses")
        .map_err(CalibrateError::Options)?;
    let reached = match model.correction_layer(path)? {
        Some(Correction::Inverse(layer)) => behind_commands(&layer, &set),
        _ => set,
    };
    let options = ParametricOptions {
        geometry: false,
        joint_errors: false,
        tool_guess: cell.marker.translation,
        ..ParametricOptions::default()
    };
    let fitted = calibrate(&cell.robot, &reached, &options)?;
    let new = Cell::from_measured(&cell.robot, &fitted.robot)
        .with_markers(&fitted.marker_names, &fitted.markers);
    Ok(CalibrationModel {
        registration: Registration {
            measurement_from_robot: Frame::from_affine(&new.measurement_from_robot),
            marker: Frame::from_affine(&new.marker),
            markers: NamedMarker::all(&new.markers),
        },
        validation: None,
        ..model.clone()
    })
}

/// `set` with each pose's joints replaced by those the layer's base chain
/// stands at when the corrected command is the pose's: `q_b = q - dq(q_b)`.
fn behind_commands(
    layer: &crate::gp_inverse::InverseCorrection,
    set: &MeasurementSet,
) -> MeasurementSet {
    let mut out = set.clone();
    for m in &mut out.measurements {
        let command = m.q.clone();
        for _ in 0..STEPS {
            let dq = layer.correction(&m.q, &m.extra);
            m.q = command.iter().zip(dq).map(|(c, d)| c - d).collect();
        }
    }
    out
}
