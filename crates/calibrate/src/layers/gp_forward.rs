//! GP forward residual: programs for the position error a base model leaves,
//! as functions of the commanded joints (and extra inputs), added to the base
//! model's forward kinematics. Errors are modelled in the robot base frame,
//! where gravity has a fixed direction. The inverse iterates: IK of the target
//! shifted by the predicted error, until the shift stops changing.

use glam::{DAffine3, DVec3};
use gpcal_kinematics::Robot;

use crate::error::CalibrateError;
use crate::features::{Features, measured_chain};
use crate::gp_fit::{EvolvedProgram, GpSettings, LayerBudget, fit_outputs, predict_row};
use crate::gp_inverse::base_ik;
use crate::measurement::{Measurement, MeasurementSet};
use crate::pose_model::PoseModel;

/// A base model plus evolved position corrections of its forward kinematics.
#[derive(Clone, Debug)]
pub struct ForwardCorrection {
    pub base: Robot,
    pub features: Features,
    pub names: Vec<String>,
    /// `dx, dy, dz` in the robot base frame (m).
    pub programs: Vec<EvolvedProgram>,
}

impl ForwardCorrection {
    pub fn fit(
        base: &Robot,
        nominal: &Robot,
        set: &MeasurementSet,
        settings: &GpSettings,
    ) -> Result<ForwardCorrection, CalibrateError> {
        // Sensitivities are joint shares: inputs for inverse layers only.
        let spec = crate::features::FeatureSpec {
            sensitivity: false,
            ..settings.inputs
        };
        let features = Features::new(spec, &measured_chain(nominal, base), &set.extra_names);
        let names = features.names();
        let to_base = base.base.matrix3.transpose();
        let mut targets: Vec<Vec<f64>> = (0..3).map(|_| Vec::with_capacity(set.len())).collect();
        let mut rows = Vec::with_capacity(set.len());
        for m in &set.measurements {
            let predicted = m.marker_position(&base.fk(&m.q)?);
            let error = to_base * (m.position - predicted);
            for (t, e) in targets.iter_mut().zip(error.to_array()) {
                t.push(e);
            }
            rows.push((m.q.clone(), m.extra.clone()));
        }
        let columns = features.columns(&rows);
        let programs = fit_outputs(
            settings,
            &LayerBudget::GENERAL,
            &names,
            columns,
            &["dx", "dy", "dz"],
            &targets,
        )?;
        Ok(ForwardCorrection {
            base: base.clone(),
            features,
            names,
            programs,
        })
    }

    /// Predicted position error at commanded `q`, in the measurement frame.
    pub fn error_at(&self, q: &[f64], extra: &[f64]) -> DVec3 {
        let e = predict_row(&self.programs, &self.names, &self.features.rows(q, extra));
        self.base.base.matrix3 * DVec3::new(e[0], e[1], e[2])
    }
}

impl PoseModel for ForwardCorrection {
    fn predict(&self, m: &Measurement) -> Option<DAffine3> {
        let mut pose = self.base.fk(&m.q).ok()?;
        pose.translation += self.error_at(&m.q, &m.extra);
        Some(pose)
    }

    fn command(&self, target: &DAffine3, m: &Measurement) -> Option<Vec<f64>> {
        let mut q = m.q.clone();
        let mut shift = DVec3::ZERO;
        for _ in 0..20 {
            let aim = DAffine3 {
                matrix3: target.matrix3,
                translation: target.translation - shift,
            };
            q = base_ik(&self.base, &aim, &q)?;
            let next = self.error_at(&q, &m.extra);
            let change = (next - shift).length();
            shift = next;
            if change < 1e-12 {
                break;
            }
        }
        Some(q)
    }
}
