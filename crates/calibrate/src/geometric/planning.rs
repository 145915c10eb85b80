//! Which poses to measure: from a pool of reachable candidates, the `count`
//! that make the geometric parameters best identifiable. Greedy D-optimal
//! selection (each step adds the candidate that most increases the
//! determinant of the information matrix `JᵀJ`), as FIGAROH and the
//! calibration literature choose poses; compared with random poses of the
//! same count by the condition number and Borm and Menq's observability
//! index O1 calibration reports. For a fixed count O1 (the singular values'
//! geometric mean over the square root of the poses) ranks pose sets as the
//! determinant does, so the D-optimal choice is the O1-optimal one.
//!
//! A device that measures orientation (a 6D probe) gives six rows a pose,
//! and identifies the tool's rotation too: plan with `orientation`.

use nalgebra::DMatrix;
use rand::SeedableRng;
use rand::seq::index::sample;

use super::identifiability::analyse;
use super::parametric::parameter_jacobian;
use crate::error::CalibrateError;
use crate::measurement::{Measurement, MeasurementSet};
use gpcal_kinematics::Robot;

/// Random subsets the planned poses are compared with.
const RANDOM_DRAWS: usize = 5;

/// The chosen poses and how well they condition the calibration.
#[derive(Clone, Debug, PartialEq)]
pub struct Plan {
    /// Indices into the candidates, in the order they were chosen.
    pub chosen: Vec<usize>,
    /// Condition number of the identifiable parameters on the chosen poses.
    pub condition_number: f64,
    /// The median of the same over random subsets of the same size.
    pub random_condition_number: f64,
    /// Observability index O1 on the chosen poses.
    pub observability_o1: f64,
    /// The median of the same over the random subsets.
    pub random_observability_o1: f64,
}

/// Choose `count` of `candidates` (joint vectors of `robot`) for calibration
/// by a device that measures positions (and, with `orientation`, orientations
/// too); `seed` draws the random subsets the plan is compared with.
pub fn plan_poses(
    robot: &Robot,
    candidates: &[Vec<f64>],
    count: usize,
    orientation: bool,
    seed: u64,
) -> Result<Plan, CalibrateError> {
    let set = candidate_set(robot, candidates, orientation)?;
    let jacobian = parameter_jacobian(robot, &set);
    let rows_per_pose = jacobian.nrows() / candidates.len().max(1);
    // Parameters no candidate set can separate are left out of the criterion.
    let active = analyse(&jacobian, candidates.len()).active;
    if count * rows_per_pose <= active.len() || count > candidates.len() {
        return Err(CalibrateError::setting(
            "count",
            format!(
                "{count} poses cannot identify {} parameters from {} candidates: \
                 give at least {} and at most the candidates",
                active.len(),
                candidates.len(),
                active.len() / rows_per_pose + 1
            ),
        ));
    }
    let columns = scaled_columns(&jacobian, &active);
    let chosen = greedy_d_optimal(&columns, rows_per_pose, count);
    let scores = |poses: &[usize]| {
        let found = analyse(&pose_rows(&jacobian, rows_per_pose, poses), poses.len());
        (found.condition_number, found.observability_o1)
    };
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(seed);
    let random: Vec<(f64, f64)> = (0..RANDOM_DRAWS)
        .map(|_| scores(&sample(&mut rng, candidates.len(), count).into_vec()))
        .collect();
    let median = |mut values: Vec<f64>| {
        values.sort_by(f64::total_cmp);
        values[RANDOM_DRAWS / 2]
    };
    let (condition_number, observability_o1) = scores(&chosen);
    Ok(Plan {
        condition_number,
        random_condition_number: median(random.iter().map(|r| r.0).collect()),
        observability_o1,
        random_observability_o1: median(random.iter().map(|r| r.1).collect()),
        chosen,
    })
}

/// The candidates as a measurement set the Jacobian can be taken on (the
/// positions are the nominal ones: they do not enter the derivatives).
fn candidate_set(
    robot: &Robot,
    candidates: &[Vec<f64>],
    orientation: bool,
) -> Result<MeasurementSet, CalibrateError> {
    let measurements = candidates
        .iter()
        .enumerate()
        .map(|(i, q)| {
            if q.len() != robot.dof() {
                return Err(CalibrateError::Options(format!(
                    "candidate {} has {} joints, {} has {}",
                    i + 1,
                    q.len(),
                    robot.name,
                    robot.dof()
                )));
            }
            if !robot.within_limits(q) {
                return Err(CalibrateError::Options(format!(
                    "candidate {} is outside {}'s joint limits: it could not be measured",
                    i + 1,
                    robot.name
                )));
            }
            let pose = robot.fk(q)?;
            Ok(Measurement {
                q: q.clone(),
                position: pose.translation,
                orientation: orientation.then_some(pose.matrix3),
                position_std: None,
                extra: Vec::new(),
                marker: 0,
                marker_offset: glam::DAffine3::IDENTITY,
            })
        })
        .collect::<Result<_, CalibrateError>>()?;
    Ok(MeasurementSet {
        measurements,
        extra_names: Vec::new(),
        unreadable: Vec::new(),
        markers: Vec::new(),
    })
}

/// The `active` columns, each divided by its norm over the whole pool.
fn scaled_columns(jacobian: &DMatrix<f64>, active: &[usize]) -> DMatrix<f64> {
    let mut out = DMatrix::zeros(jacobian.nrows(), active.len());
    for (c, &k) in active.iter().enumerate() {
        let column = jacobian.column(k);
        out.set_column(c, &(column / column.norm().max(f64::MIN_POSITIVE)));
    }
    out
}

/// The rows of `poses` (`per_pose` each).
fn pose_rows(jacobian: &DMatrix<f64>, per_pose: usize, poses: &[usize]) -> DMatrix<f64> {
    let mut out = DMatrix::zeros(per_pose * poses.len(), jacobian.ncols());
    for (r, &i) in poses.iter().enumerate() {
        out.rows_mut(per_pose * r, per_pose)
            .copy_from(&jacobian.rows(per_pose * i, per_pose));
    }
    out
}

/// `count` poses, each adding the most to `ln det(JᵀJ)`: for pose rows `J_i`
/// the gain is `ln det(I + J_i M⁻¹ J_iᵀ)` (the matrix determinant lemma), with
/// `M` the information so far plus a small ridge that lets the first steps
/// compare candidates before the matrix is full rank.
fn greedy_d_optimal(columns: &DMatrix<f64>, per_pose: usize, count: usize) -> Vec<usize> {
    let p = columns.ncols();
    let poses = columns.nrows() / per_pose;
    let ridge = 1e-6 * (per_pose * poses) as f64 / p as f64;
    let mut information = DMatrix::<f64>::identity(p, p) * ridge;
    let mut chosen: Vec<usize> = Vec::with_capacity(count);
    let mut taken = vec![false; poses];
    for _ in 0..count {
        let inverse = information
            .clone()
            .cholesky()
            .expect("the ridge keeps the information positive definite")
            .inverse();
        let mut best = (f64::NEG_INFINITY, 0);
        for i in (0..poses).filter(|&i| !taken[i]) {
            let rows = columns.rows(per_pose * i, per_pose);
            let s =
                DMatrix::<f64>::identity(per_pose, per_pose) + rows * &inverse * rows.transpose();
            let gain = s.determinant().max(f64::MIN_POSITIVE).ln();
            if gain > best.0 {
                best = (gain, i);
            }
        }
        let i = best.1;
        taken[i] = true;
        chosen.push(i);
        let rows = columns.rows(per_pose * i, per_pose);
        information += rows.transpose() * rows;
    }
    chosen
}
