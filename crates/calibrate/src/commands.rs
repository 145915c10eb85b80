//! Joint commands for Cartesian targets with a saved calibration: the
//! nominal model's closed form picks the configuration nearest a seed (and,
//! where it finds none, says why), the calibrated model and its evolved layer
//! refine from there, and the joint limits filter what comes out.
//!
//! ```text
//! target ──frame──▶ measurement frame ──nominal IK──▶ configuration
//!        ──calibrated model + layer──▶ joints ──limits──▶ command (or why not)
//! ```

use glam::DAffine3;
use gpcal_kinematics::Robot;
use rayon::prelude::*;

use crate::error::CalibrateError;
use crate::measurement::Measurement;
use crate::model_file::CalibrationModel;
use crate::pose_model::PoseModel;

/// The frame targets are given in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum TargetFrame {
    /// The calibrated robot's base frame (where offline programs live).
    Robot,
    /// The measurement device's frame the model was calibrated in.
    Measurement,
}

/// A saved model ready to turn targets into joint commands.
pub struct Commander {
    robot: Robot,
    nominal: Robot,
    model: Box<dyn PoseModel>,
    extra_inputs: Vec<String>,
}

impl CalibrationModel {
    /// The model's commander (`label` names the file in errors).
    pub fn commander(&self, label: &str) -> Result<Commander, CalibrateError> {
        Ok(Commander {
            robot: self.calibrated_robot(label)?,
            nominal: self.registered_nominal(label)?,
            model: self.pose_model(label)?,
            extra_inputs: self.extra_inputs().to_vec(),
        })
    }
}

impl Commander {
    /// The calibrated robot (its joints, limits and base).
    pub fn robot(&self) -> &Robot {
        &self.robot
    }

    /// The extra inputs (columns beside the pose) the layer reads, in order.
    pub fn extra_inputs(&self) -> &[String] {
        &self.extra_inputs
    }

    /// A joint command per target, in `frame`, with `extras[k][row]` the
    /// value of extra input `k` for the target of that row, and the
    /// configuration nearest `seed`; a target without one says why.
    pub fn commands(
        &self,
        targets: &[DAffine3],
        frame: TargetFrame,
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
        if seed.len() != self.robot.dof() {
            return Err(CalibrateError::Options(format!(
                "the seed has {} joints, the robot {}",
                seed.len(),
                self.robot.dof()
            )));
        }
        let to_measurement = match frame {
            TargetFrame::Robot => self.robot.base,
            TargetFrame::Measurement => DAffine3::IDENTITY,
        };
        let prepared: Vec<((DAffine3, Measurement), Option<String>)> = (0..targets.len())
            .into_par_iter()
            .map(|row| {
                let target = to_measurement * targets[row];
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
                q.filter(|q| self.robot.within_limits(q)).ok_or_else(|| {
                    why.unwrap_or_else(|| "no joints within limits reach this target".to_string())
                })
            })
            .collect())
    }
}
