//! The seed paper's inverse static calibration: for each measured pose, the
//! joints commanded minus the joints the base model's inverse kinematics gives
//! for the pose reached; GP evolves one correction per joint. At run time:
//! target pose -> base IK -> + evolved corrections -> joint command. Where only
//! position was measured that difference is known in three directions only;
//! [`crate::joint_targets`] chooses the rest.
//!
//! The base model is the registered nominal robot (the paper's method) or a
//! parametrically calibrated one (the hybrid): the corrections are a separate
//! layer, so the base stays untouched and the layer can be switched off.

use glam::{DAffine3, DMat3, DVec3};
use gpcal_kinematics::Robot;
use gpcal_kinematics::ik::numeric::{Options, solve};
use rayon::prelude::*;

use crate::blend::mean_of;
use crate::error::CalibrateError;
use crate::features::{Features, PoseInputs, measured_chain};
use crate::gp_fit::{
    EvolvedProgram, GpSettings, LayerBudget, bounds_of, fit_outputs, predict_columns, predict_row,
};
use crate::joint_errors::{JointErrorBasis, OFFSET_PRIOR_RAD, PRIOR_RAD, TERMS};
use crate::joint_model::JointModel;
use crate::joint_targets::JointTargets;
use crate::measurement::{Measurement, MeasurementSet};
use crate::pose_model::PoseModel;
use crate::singularity::MIN_CONDITIONING;
use crate::singularity::conditioning;

/// A pose whose base-model IK lands further than this from the commanded joints
/// (rad, about 1 degree) reached another configuration (near a branch boundary
/// or a limit): no calibration error is that large, so the pose is left out of
/// fitting. So are poses near a singularity, where IK amplifies every error.
pub const MAX_CORRECTION_RAD: f64 = 0.02;

/// A base model plus evolved per-joint corrections of its inverse kinematics.
#[derive(Clone, Debug)]
pub struct InverseCorrection {
    pub base: Robot,
    pub features: Features,
    pub names: Vec<String>,
    /// One per joint: `q_command - q_base` as a function of the features at `q_base`.
    pub programs: Vec<EvolvedProgram>,
    /// Fitting poses left out: base IK unreachable or in another configuration.
    pub skipped: usize,
}

/// Joints of `robot` reaching `target`, nearest `near`: closed form when the
/// model has one, numeric (seeded at `near`) otherwise.
pub fn base_ik(robot: &Robot, target: &DAffine3, near: &[f64]) -> Option<Vec<f64>> {
    if robot.analytic_class().is_some() {
        return robot.ik(target, near).ok().map(|s| s.q.into_vec());
    }
    solve(robot, target, near, &Options::default()).ok()
}

/// The first marker's pose a measurement asks for: its measured position,
/// and its measured orientation or else the one the commanded joints give on
/// `robot`, carried from the pose's own marker to the first.
pub fn target_of(robot: &Robot, m: &Measurement) -> Option<DAffine3> {
    let orientation: DMat3 = match m.orientation {
        Some(r) => r,
        None => (robot.fk(&m.q).ok()? * m.marker_offset).matrix3,
    };
    Some(m.first_marker_target(&DAffine3 {
        matrix3: orientation,
        translation: m.position,
    }))
}

/// Per joint, the functions its own error is made of at each pose: a
/// constant (offset) and the joint error model's terms.
fn joint_basis(basis: &JointErrorBasis, rows: &[PoseInputs]) -> Vec<Vec<Vec<f64>>> {
    let mut out = vec![vec![Vec::new(); TERMS + 1]; basis.dof()];
    for (q, _) in rows {
        for (joint, values) in out.iter_mut().zip(basis.values(q)) {
            joint[0].push(1.0);
            for (column, v) in joint[1..].iter_mut().zip(values) {
                column.push(v);
            }
        }
    }
    out
}

impl InverseCorrection {
    /// Fits corrections of `base`'s IK on `set`; torques come from `nominal`'s
    /// masses. With `joint_model` (and a layer of the joint angles, not the
    /// sensitivities) each joint's correction is the mean of two: the joint
    /// error model ([`JointModel`]) plus an evolved program of what it leaves,
    /// and an evolved program of the whole correction. The first extrapolates
    /// the way joint errors do (half-workspace twins: 2-7x smaller error than
    /// the second), the second fits what the model's terms cannot; their
    /// errors differ enough that the mean predicts held-out poses better than
    /// either (UR10 Series D, five splits: docs/experiments.md).
    pub fn fit(
        base: &Robot,
        nominal: &Robot,
        set: &MeasurementSet,
        settings: &GpSettings,
        joint_model: bool,
    ) -> Result<InverseCorrection, CalibrateError> {
        let (layer, modelled) = Self::fit_one(base, nominal, set, settings, joint_model)?;
        if !modelled {
            return Ok(layer);
        }
        let (alone, _) = Self::fit_one(base, nominal, set, settings, false)?;
        Ok(layer.mean_with(&alone))
    }

    /// The mean of this layer and `other`, fitted over the same base and
    /// inputs: one program per joint, clamped to the span of both clamps.
    fn mean_with(mut self, other: &InverseCorrection) -> InverseCorrection {
        for (p, q) in self.programs.iter_mut().zip(&other.programs) {
            p.model = mean_of(&[&p.model, &q.model]);
            p.infix = gpcal_vm::infix::print(&p.model.program, &self.names);
            p.bounds = (p.bounds.0.min(q.bounds.0), p.bounds.1.max(q.bounds.1));
        }
        self
    }

    /// One layer, and whether the joint error model is in it.
    fn fit_one(
        base: &Robot,
        nominal: &Robot,
        set: &MeasurementSet,
        settings: &GpSettings,
        joint_model: bool,
    ) -> Result<(InverseCorrection, bool), CalibrateError> {
        // Deflections are Cartesian displacements: inputs for forward layers. In
        // joint space they only add ways to overfit (measured on the UR10 series).
        let spec = crate::features::FeatureSpec {
            deflection: false,
            ..settings.inputs
        };
        let features = Features::new(spec, &measured_chain(nominal, base), &set.extra_names);
        let names = features.names();
        let rows: Vec<Option<PoseInputs>> = set
            .measurements
            .par_iter()
            .map(|m| {
                let target = target_of(base, m)?;
                let q = base_ik(base, &target, &m.q)?;
                let consistent = q
                    .iter()
                    .zip(&m.q)
                    .all(|(a, b)| (a - b).abs() <= MAX_CORRECTION_RAD)
                    && conditioning(base, &m.q) >= MIN_CONDITIONING;
                consistent.then(|| (q, m.extra.clone()))
            })
            .collect();
        let missing = rows.iter().filter(|r| r.is_none()).count();
        let kept: Vec<(usize, PoseInputs)> = rows
            .into_iter()
            .enumerate()
            .filter_map(|(i, r)| r.map(|r| (i, r)))
            .collect();
        if kept.len() < 10 {
            return Err(CalibrateError::Measurements(format!(
                "GP inverse: only {} of {} poses are usable (base IK unreachable, in another configuration or near a singularity for {missing})",
                kept.len(),
                set.len()
            )));
        }
        let dof = base.dof();
        let mut observed = Vec::with_capacity(kept.len());
        let mut constraints = Vec::with_capacity(kept.len());
        for (i, (q, _)) in &kept {
            let m = &set.measurements[*i];
            observed.push(m.q.iter().zip(q).map(|(c, b)| c - b).collect::<Vec<f64>>());
            // At the measured marker: its lever arm, not the first's.
            let jacobian = m.robot_at_marker(base).jacobian(q)?;
            let measured = if m.orientation.is_some() { 6 } else { 3 };
            constraints.push(
                (0..measured)
                    .map(|r| (0..dof).map(|j| jacobian.get(r, j)).collect())
                    .collect::<Vec<Vec<f64>>>(),
            );
        }
        let joint_targets = JointTargets::new(&constraints, &observed, dof);
        let rows: Vec<PoseInputs> = kept.into_iter().map(|(_, r)| r).collect();
        let columns = features.columns(&rows);
        let outputs: Vec<String> = (1..=dof).map(|j| format!("q{j}")).collect();
        let outputs: Vec<&str> = outputs.iter().map(String::as_str).collect();
        // Position-only poses leave dof - 3 components of each target free.
        // Programs that read the geometric sensitivities start from the
        // smallest correction that explains each pose: the sensitivities are
        // minimum-norm shares, so a weighted sum of them lands exactly there
        // (simulated Puma 560, all error kinds: 0.103 mm compensation RMS
        // against 0.140 from the joint error model's targets). Programs of the
        // joint angles alone start from the joint-space error model that best
        // explains every pose, the way a robot's own joint errors would.
        let physical = (joint_model && !features.per_joint())
            .then(|| JointModel::fit(&joint_targets, &names, &columns[0], &rows, dof))
            .flatten();
        let physical_values = physical.as_ref().map(|m| m.values(&rows, &columns[0]));
        let mut targets = if features.per_joint() {
            joint_targets.least()
        } else if let Some(values) = &physical_values {
            joint_targets.nearest(values)
        } else {
            let basis = JointErrorBasis::new(nominal, rows.iter().map(|(q, _)| &q[..]));
            let prior = |k: usize| if k == 0 { OFFSET_PRIOR_RAD } else { PRIOR_RAD };
            joint_targets.nearest(&joint_targets.additive(&joint_basis(&basis, &rows), prior))
        };
        // Further rounds let targets and programs settle together: move each
        // pose's target to the correction nearest the fit that still explains
        // the measurement, and fit again. With the joint error model the
        // programs fit what it leaves of each target.
        let budget = if features.per_joint() {
            LayerBudget::SENSITIVITIES
        } else {
            LayerBudget::GENERAL
        };
        let beyond = |total: &[Vec<f64>]| -> Vec<Vec<f64>> {
            match &physical_values {
                Some(model) => total
                    .iter()
                    .zip(model)
                    .map(|(t, m)| t.iter().zip(m).map(|(a, b)| a - b).collect())
                    .collect(),
                None => total.to_vec(),
            }
        };
        let mut programs = Vec::new();
        for round in 0..settings.coupling_rounds.max(1) {
            if round > 0 {
                let mut fit = predict_columns(&programs, &names, &columns);
                if let Some(model) = &physical_values {
                    for (f, m) in fit.iter_mut().zip(model) {
                        f.iter_mut().zip(m).for_each(|(a, b)| *a += b);
                    }
                }
                targets = joint_targets.nearest(&fit);
            }
            programs = fit_outputs(
                settings,
                &budget,
                &names,
                columns.clone(),
                &outputs,
                &beyond(&targets),
            )?;
        }
        // One program per joint carries both parts (files, clamps and exports
        // see a plain program); its clamp is the whole targets'.
        if let Some(model) = &physical {
            for (j, (p, t)) in programs.iter_mut().zip(&targets).enumerate() {
                p.model = model.combined(j, &p.model);
                p.infix = gpcal_vm::infix::print(&p.model.program, &names);
                p.bounds = bounds_of(t);
            }
        }
        let modelled = physical.is_some();
        Ok((
            InverseCorrection {
                base: base.clone(),
                features,
                names,
                programs,
                skipped: missing,
            },
            modelled,
        ))
    }

    /// The evolved correction at base joints `q` with extra inputs `extra`.
    pub fn correction(&self, q: &[f64], extra: &[f64]) -> Vec<f64> {
        predict_row(&self.programs, &self.names, &self.features.rows(q, extra))
    }

    /// Corrected commands for many `(target, near, extra)` jobs: base IK for
    /// each in parallel, then every program once over a block of targets (one
    /// VM pass each, instead of a one-row dataset per target).
    pub fn commands_for(&self, jobs: &[(DAffine3, &[f64], &[f64])]) -> Vec<Option<Vec<f64>>> {
        const BLOCK: usize = 4096;
        jobs.par_chunks(BLOCK)
            .flat_map_iter(|block| {
                let base: Vec<Option<PoseInputs>> = block
                    .iter()
                    .map(|(target, near, extra)| {
                        Some((base_ik(&self.base, target, near)?, extra.to_vec()))
                    })
                    .collect();
                let solved: Vec<PoseInputs> = base.iter().flatten().cloned().collect();
                let corrections = if solved.is_empty() {
                    Vec::new()
                } else {
                    predict_columns(&self.programs, &self.names, &self.features.columns(&solved))
                };
                let mut next = 0;
                base.into_iter()
                    .map(|inputs| {
                        let (q, _) = inputs?;
                        let k = next;
                        next += 1;
                        Some(
                            q.iter()
                                .enumerate()
                                .map(|(j, v)| v + corrections[j][k])
                                .collect(),
                        )
                    })
                    .collect::<Vec<_>>()
            })
            .collect()
    }

    /// The corrected command for `target`, nearest `near`.
    pub fn command_for(&self, target: &DAffine3, near: &[f64], extra: &[f64]) -> Option<Vec<f64>> {
        let q = base_ik(&self.base, target, near)?;
        let dq = self.correction(&q, extra);
        Some(q.iter().zip(dq).map(|(a, b)| a + b).collect())
    }
}

impl PoseModel for InverseCorrection {
    /// Where the commanded joints lead according to this model: the position
    /// whose corrected command is `m.q`, found by Newton steps through the base
    /// model's Jacobian (the correction is small and smooth).
    fn predict(&self, m: &Measurement) -> Option<DAffine3> {
        let start = self.base.fk(&m.q).ok()?;
        let mut target = start;
        for _ in 0..20 {
            let q = self.command_for(&target, &m.q, &m.extra)?;
            let jacobian = self.base.jacobian(&q).ok()?;
            let mut step = DVec3::ZERO;
            for (column, (want, got)) in jacobian.columns.iter().zip(m.q.iter().zip(&q)) {
                step += DVec3::new(column[0], column[1], column[2]) * (want - got);
            }
            target.translation += step;
            if step.length() < 1e-12 {
                break;
            }
        }
        Some(target)
    }

    fn command(&self, target: &DAffine3, m: &Measurement) -> Option<Vec<f64>> {
        self.command_for(target, &m.q, &m.extra)
    }

    fn commands(&self, jobs: &[(DAffine3, Measurement)]) -> Vec<Option<Vec<f64>>> {
        let jobs: Vec<(DAffine3, &[f64], &[f64])> = jobs
            .iter()
            .map(|(t, m)| (*t, &m.q[..], &m.extra[..]))
            .collect();
        self.commands_for(&jobs)
    }
}
