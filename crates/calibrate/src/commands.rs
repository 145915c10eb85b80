//! Joint commands for Cartesian targets with a saved calibration: a tool
//! (or marker) target becomes the marker pose it implies in the device's
//! frame, where the model was calibrated; the nominal model's closed form
//! picks the configuration nearest a seed (and, where it finds none, says
//! why), the calibrated model and its evolved layer refine from there, and
//! the joint limits filter what comes out.
//!
//! ```text
//! target ──frame, point──▶ marker pose in the device frame ──nominal IK──▶ configuration
//!        ──calibrated model + layer──▶ joints ──limits──▶ command (or why not)
//! ```

use glam::DAffine3;
use gpcal_kinematics::Robot;
use rayon::prelude::*;

use crate::cell::Cell;
pub use crate::cell::{TargetFrame, TargetPoint};
use crate::error::CalibrateError;
use crate::measurement::Measurement;
use crate::model_file::CalibrationModel;
use crate::pose_model::PoseModel;

/// A saved model ready to turn targets into joint commands.
pub struct Commander {
    cell: Cell,
    /// The nominal robot as the device sees it (picks configurations).
    nominal: Robot,
    model: Box<dyn PoseModel>,
    extra_inputs: Vec<String>,
    /// The first marker <- the marker `Marker` targets are of (identity: the first).
    aimed: DAffine3,
}

impl CalibrationModel {
    /// The model's commander (`label` names the file in errors).
    pub fn commander(&self, label: &str) -> Result<Commander, CalibrateError> {
        Ok(Commander {
            cell: self.cell(label)?,
            nominal: self.registered_nominal(label)?,
            model: self.pose_model(label)?,
            extra_inputs: self.extra_inputs().to_vec(),
            aimed: DAffine3::IDENTITY,
        })
    }
}

impl Commander {
    /// The calibrated robot (its joints, limits, base and tool).
    pub fn robot(&self) -> &Robot {
        &self.cell.robot
    }

    /// Marker targets ([`TargetPoint::Marker`]) are of the marker `name`
    /// (one the model was calibrated with), not the first.
    pub fn aim_marker(&mut self, name: &str) -> Result<(), CalibrateError> {
        self.aimed = self
            .cell
            .marker_offset(name)
            .map_err(CalibrateError::Options)?;
        Ok(())
    }

    /// The extra inputs (columns beside the pose) the layer reads, in order.
    pub fn extra_inputs(&self) -> &[String] {
        &self.extra_inputs
    }

    /// A joint command per target of `point`, given in `frame`, with
    /// `extras[k][row]` the value of extra input `k` for the target of that
    /// row, and the configuration nearest `seed`; a target without one says why.
    pub fn commands(
        &self,
        targets: &[DAffine3],
        frame: TargetFrame,
        point: TargetPoint,
        extras: &[&[f64]],
        seed: &[f64],
    ) -> Result<Vec<Result<Vec<f64>, String>>, CalibrateError> {
        if extras.len() != self.extra_inputs.len() {
            return Err(CalibrateError::Options(format!(
                "the model reads {} extra input(s) ({}), {} given",
                self.extra_inputs.len(),
                self.extra_inputs.join(", "),
                extras.len()
            )));
        }
        if let Some(column) = extras.iter().find(|c| c.len() != targets.len()) {
            return Err(CalibrateError::Options(format!(
                "an extra input has {} values for {} targets",
                column.len(),
                targets.len()
            )));
        }
        let robot = &self.cell.robot;
        if seed.len() != robot.dof() {
            return Err(CalibrateError::Options(format!(
                "the seed has {} joints, the robot {}",
                seed.len(),
                robot.dof()
            )));
        }
        let prepared: Vec<((DAffine3, Measurement), Option<String>)> = (0..targets.len())
            .into_par_iter()
            .map(|row| {
                let target = match point {
                    // The first marker's pose that puts the aimed one there.
                    TargetPoint::Marker => {
                        self.cell.marker_target(&targets[row], frame, point) * self.aimed.inverse()
                    }
                    TargetPoint::Tool => self.cell.marker_target(&targets[row], frame, point),
                };
                let (near, why) = match self.nominal.ik(&target, seed) {
                    Ok(s) => (s.q.into_vec(), None),
                    Err(e) => (seed.to_vec(), Some(format!("nominal model: {e}"))),
                };
                let m = Measurement {
                    q: near,
                    position: target.translation,
                    orientation: Some(target.matrix3),
                    position_std: None,
                    extra: extras.iter().map(|column| column[row]).collect(),
                    marker: 0,
                    marker_offset: glam::DAffine3::IDENTITY,
                };
                ((target, m), why)
            })
            .collect();
        let (jobs, why): (Vec<_>, Vec<_>) = prepared.into_iter().unzip();
        Ok(self
            .model
            .commands(&jobs)
            .into_iter()
            .zip(why)
            .map(|(q, why)| {
                q.filter(|q| robot.within_limits(q)).ok_or_else(|| {
                    why.unwrap_or_else(|| "no joints within limits reach this target".to_string())
                })
            })
            .collect())
    }
}
