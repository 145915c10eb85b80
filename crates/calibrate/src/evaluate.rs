//! How good a calibrated model is, measured the same way for every method:
//! forward accuracy (predicted against measured positions) and compensation
//! accuracy (where the robot lands when the model chooses the joints).

use glam::{DAffine3, DMat3, DVec3};
use gpcal_kinematics::Robot;
use serde::Serialize;

use crate::measurement::{Measurement, MeasurementSet};
use crate::simulate::Simulator;
use crate::singularity::conditioning;

pub use crate::measurement::TEMPERATURE_COLUMN;
pub use crate::pose_model::{PoseModel, RobotModel};
/// Temperature assumed when a set has no temperature column.
const REFERENCE_C: f64 = 20.0;

/// Error statistics (mm for positions, degrees for orientations).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Stats {
    pub count: usize,
    pub mean: f64,
    pub rms: f64,
    pub p95: f64,
    pub max: f64,
}

impl Stats {
    /// Statistics in mm of distances given in metres.
    pub fn of(errors_m: &[f64]) -> Stats {
        let mm: Vec<f64> = errors_m.iter().map(|e| e * 1e3).collect();
        Stats::of_values(&mm)
    }

    /// Statistics of values in their own unit.
    pub fn of_values(values: &[f64]) -> Stats {
        let n = values.len();
        if n == 0 {
            return Stats {
                count: 0,
                mean: f64::NAN,
                rms: f64::NAN,
                p95: f64::NAN,
                max: f64::NAN,
            };
        }
        let mut sorted = values.to_vec();
        sorted.sort_by(f64::total_cmp);
        let mean = sorted.iter().sum::<f64>() / n as f64;
        let rms = (sorted.iter().map(|e| e * e).sum::<f64>() / n as f64).sqrt();
        // Nearest-rank percentile: the smallest error at or above 95 % of the poses.
        let rank = ((0.95 * n as f64).ceil() as usize).clamp(1, n);
        Stats {
            count: n,
            mean,
            rms,
            p95: sorted[rank - 1],
            max: sorted[n - 1],
        }
    }
}

/// How the pose a commanded joint vector reaches is known.
pub enum Reality<'a> {
    /// Simulated data: run the simulated robot (exact).
    Simulated(&'a Simulator),
    /// Real data: the first-order estimate `|J(q_cmd) (q_method - q_cmd)|` in
    /// position, with this robot's Jacobian (the measured pose was reached at
    /// `q_cmd`). The command was chosen to reach the *measured* position, so
    /// the estimate also holds that measurement's noise, which the real robot
    /// (starting from where it truly was) does not; where the poses carry
    /// standard deviations, their share is taken out in quadrature (see
    /// [`without_noise`]).
    FirstOrder(&'a Robot),
}

impl Reality<'_> {
    /// The chain the commanded joints are judged on for singularities.
    fn robot(&self) -> &Robot {
        match self {
            Reality::Simulated(simulator) => simulator.true_geometry(),
            Reality::FirstOrder(robot) => robot,
        }
    }

    /// What the compensation figures on `set` are.
    pub fn describe(&self, set: &MeasurementSet) -> &'static str {
        match self {
            Reality::Simulated(_) => "exact (simulated robot run at the commanded joints)",
            Reality::FirstOrder(_) if set.measurements.iter().any(|m| m.position_std.is_some()) => {
                "first-order estimate |J(q_cmd) (q_method - q_cmd)| in position, the measurement noise (the file's std columns) taken out in quadrature"
            }
            Reality::FirstOrder(_) => {
                "first-order estimate |J(q_cmd) (q_method - q_cmd)| in position, measurement noise included (the file has no std columns): an upper bound"
            }
        }
    }
}

/// Forward and compensation accuracy of a model on a measurement set.
#[derive(Clone, Debug, Serialize)]
pub struct Accuracy {
    pub forward: Stats,
    pub compensation: Stats,
    /// Orientation error (degrees) of the forward prediction, where measured.
    pub orientation_deg: Option<Stats>,
    /// Poses where the model found no joints for the target.
    pub unreachable: usize,
    /// Poses at a singularity (conditioning below [`SINGULAR_CONDITIONING`]
    /// at the commanded joints), left out of every score: there an inverse
    /// model's prediction and command depend on how IK resolves the
    /// singularity, not on the model.
    pub singular: usize,
    /// Poses where the model gave no forward prediction (an inverse model whose
    /// inversion left the joint limits); left out of `forward`.
    pub unpredicted: usize,
}

/// Distances (m) between predicted and measured positions (infinite where the
/// model gives no prediction).
pub fn forward_errors(model: &dyn PoseModel, set: &MeasurementSet) -> Vec<f64> {
    forward_residuals(model, set)
        .into_iter()
        .map(|r| r.map_or(f64::INFINITY, |r| r.length()))
        .collect()
}

/// Measured minus predicted position (m) of every pose, in the measurement
/// frame (none where the model gives no prediction).
pub fn forward_residuals(model: &dyn PoseModel, set: &MeasurementSet) -> Vec<Option<DVec3>> {
    set.measurements
        .iter()
        .map(|m| model.predict(m).map(|p| m.position - m.marker_position(&p)))
        .collect()
}

/// Conditioning (see [`conditioning`]) below which a pose counts as singular.
/// Far below the margin poses are sampled with: only poses at a singularity
/// (a stretched arm's zero pose) fall under it.
pub const SINGULAR_CONDITIONING: f64 = 0.01;

/// Scores `model` on `set`.
pub fn accuracy(model: &dyn PoseModel, set: &MeasurementSet, reality: &Reality) -> Accuracy {
    use rayon::prelude::*;
    let regular: Vec<usize> = (0..set.len())
        .filter(|&i| conditioning(reality.robot(), &set.measurements[i].q) >= SINGULAR_CONDITIONING)
        .collect();
    let singular = set.len() - regular.len();
    let scored = set.select(&regular);
    let set = &scored;
    let forward = forward_errors(model, set);
    let unpredicted = forward.iter().filter(|e| !e.is_finite()).count();
    let forward: Vec<f64> = forward.into_iter().filter(|e| e.is_finite()).collect();
    let orientation: Vec<f64> = set
        .measurements
        .iter()
        .filter_map(|m| {
            let measured = m.orientation?;
            let predicted = model.predict(m)? * m.marker_offset;
            Some(angle_between(&measured, &predicted.matrix3).to_degrees())
        })
        .collect();
    let temperature = set.extra_index(TEMPERATURE_COLUMN);
    let compensation: Vec<Option<f64>> = set
        .measurements
        .par_iter()
        .map(|m| compensation_error(model, m, reality, temperature))
        .collect();
    let unreachable = compensation.iter().filter(|e| e.is_none()).count();
    let reached: Vec<f64> = compensation.into_iter().flatten().collect();
    let compensation = match reality {
        Reality::Simulated(_) => Stats::of(&reached),
        Reality::FirstOrder(_) => without_noise(Stats::of(&reached), set),
    };
    Accuracy {
        forward: Stats::of(&forward),
        compensation,
        orientation_deg: (!orientation.is_empty()).then(|| Stats::of_values(&orientation)),
        unreachable,
        singular,
        unpredicted,
    }
}

/// First-order compensation statistics with the measurement noise taken out:
/// the estimate's squared errors exceed the true ones by the noise's variance
/// on average (`E|e + n|^2 = E|e|^2 + E|n|^2`, the validation poses' noise
/// independent of the model), so the RMS shrinks to `sqrt(rms^2 - mean |std|^2)`
/// and the other figures by the same factor. Unchanged when no pose carries
/// standard deviations; zero when the noise explains it all.
pub fn without_noise(stats: Stats, set: &MeasurementSet) -> Stats {
    let variances: Vec<f64> = set
        .measurements
        .iter()
        .filter_map(|m| m.position_std.map(|s| s.length_squared() * 1e6))
        .collect();
    if variances.is_empty() || stats.rms.is_nan() || stats.rms <= 0.0 {
        return stats;
    }
    let noise = variances.iter().sum::<f64>() / variances.len() as f64;
    let factor = ((stats.rms * stats.rms - noise).max(0.0)).sqrt() / stats.rms;
    Stats {
        count: stats.count,
        mean: stats.mean * factor,
        rms: stats.rms * factor,
        p95: stats.p95 * factor,
        max: stats.max * factor,
    }
}

/// The target is the measured pose; its orientation, when not measured, is the
/// one the commanded joints give on the model (what an offline programming
/// system would have asked for).
fn compensation_error(
    model: &dyn PoseModel,
    m: &Measurement,
    reality: &Reality,
    temperature: Option<usize>,
) -> Option<f64> {
    let orientation: DMat3 = match m.orientation {
        Some(r) => r,
        None => (model.predict(m)? * m.marker_offset).matrix3,
    };
    // The measured marker's target, as the first marker's (what models command).
    let target = m.first_marker_target(&DAffine3 {
        matrix3: orientation,
        translation: m.position,
    });
    let q = model.command(&target, m)?;
    match reality {
        Reality::Simulated(simulator) => {
            let temperature = temperature.map_or(REFERENCE_C, |k| m.extra[k]);
            let reached = simulator.reached_marker(&q, temperature, m.marker).ok()?;
            Some((reached.translation - m.position).length())
        }
        Reality::FirstOrder(robot) => {
            // The Jacobian at the measured marker (its lever arm, not the first's).
            let jacobian = m.robot_at_marker(robot).jacobian(&m.q).ok()?;
            let mut moved = DVec3::ZERO;
            for (column, (a, b)) in jacobian.columns.iter().zip(q.iter().zip(&m.q)) {
                moved += DVec3::new(column[0], column[1], column[2]) * (a - b);
            }
            Some(moved.length())
        }
    }
}

fn angle_between(a: &DMat3, b: &DMat3) -> f64 {
    gpcal_kinematics::ik::numeric::rotation_vector(*a * b.transpose()).length()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stats_of_known_errors() {
        let errors: Vec<f64> = (1..=100).map(|i| i as f64 * 1e-3).collect();
        let s = Stats::of(&errors);
        assert_eq!(s.count, 100);
        assert!((s.mean - 50.5).abs() < 1e-9);
        assert!((s.p95 - 95.0).abs() < 1e-9);
        assert!((s.max - 100.0).abs() < 1e-9);
        assert!((s.rms - (338350.0f64 / 100.0).sqrt()).abs() < 1e-9);
    }

    #[test]
    fn singular_poses_are_counted_and_left_out() {
        let robot = gpcal_kinematics::builtin::builtin("ur10").unwrap();
        let pose = |q: Vec<f64>| Measurement {
            position: robot.fk(&q).unwrap().translation + DVec3::new(1e-3, 0.0, 0.0),
            q,
            orientation: None,
            position_std: None,
            extra: Vec::new(),
            marker: 0,
            marker_offset: glam::DAffine3::IDENTITY,
        };
        let set = MeasurementSet {
            extra_names: Vec::new(),
            unreadable: Vec::new(),
            markers: Vec::new(),
            measurements: vec![
                // The stretched zero pose: elbow and wrist singular at once.
                pose(vec![0.0, -std::f64::consts::FRAC_PI_2, 0.0, 0.0, 0.0, 0.0]),
                pose(vec![0.3, -1.2, 1.4, -0.9, 1.1, 0.4]),
            ],
        };
        let scores = accuracy(&robot, &set, &Reality::FirstOrder(&robot));
        assert_eq!(scores.singular, 1);
        assert_eq!(scores.forward.count, 1);
        assert!(
            (scores.forward.mean - 1.0).abs() < 1e-9,
            "{}",
            scores.forward.mean
        );
    }
}
