//! How an evolved correction behaves away from the poses it was fitted on: a
//! calibration is used all over the cell, not only where it was measured.
//! Poses are drawn inside the joint limits with at least one joint outside
//! the fitting poses' range, and each output's largest correction there is
//! set beside its largest on the fitting poses and the bound it is clamped
//! to ([`crate::gp_fit::bounds_of`]: the fitted targets' range widened by half).

use gpcal_kinematics::Robot;
use rand::RngExt;

use crate::features::PoseInputs;
use crate::measurement::MeasurementSet;
use crate::methods::Correction;
use crate::streams::stream;

/// Poses drawn outside the fitting box.
pub const SAMPLES: usize = 2000;

/// Draws per pose kept before giving up: where the fitting poses span nearly
/// every joint's limits, little lies outside them.
const ATTEMPTS_PER_SAMPLE: usize = 50;

/// One output's reach.
#[derive(Clone, Debug, PartialEq)]
pub struct OutputReach {
    /// `q1`, `dx`, ...
    pub output: String,
    /// Largest |correction| on the fitting poses (rad or m).
    pub fitted_max: f64,
    /// Largest |correction| on the poses outside the fitting box.
    pub outside_max: f64,
    /// Largest |value| the clamp allows.
    pub bound: f64,
}

/// Every output's reach over `poses` poses outside the fitting box (none
/// when the fitting poses span the joint limits).
#[derive(Clone, Debug, PartialEq)]
pub struct Extrapolation {
    pub poses: usize,
    pub outputs: Vec<OutputReach>,
}

impl Extrapolation {
    /// The output whose correction outside grows most beyond its largest on
    /// the fitting poses.
    pub fn worst(&self) -> Option<&OutputReach> {
        self.outputs.iter().max_by(|a, b| {
            let growth = |o: &OutputReach| o.outside_max / o.fitted_max.max(f64::MIN_POSITIVE);
            growth(a).total_cmp(&growth(b))
        })
    }
}

/// The reach of `correction` (fitted on `set`, a model of `robot`) on poses
/// outside the fitting poses' joint ranges; extra inputs take the values of
/// fitting poses drawn at random. Seeded: the same fit gives the same report.
pub fn extrapolation(
    correction: &Correction,
    robot: &Robot,
    set: &MeasurementSet,
) -> Extrapolation {
    let dof = robot.dof();
    let mut low = vec![f64::INFINITY; dof];
    let mut high = vec![f64::NEG_INFINITY; dof];
    for m in &set.measurements {
        for (j, &v) in m.q.iter().enumerate() {
            low[j] = low[j].min(v);
            high[j] = high[j].max(v);
        }
    }
    let limits: Vec<(f64, f64)> = robot
        .joints
        .iter()
        .map(|j| {
            (
                j.limits.0.max(-std::f64::consts::PI),
                j.limits.1.min(std::f64::consts::PI),
            )
        })
        .collect();
    let mut rng = stream(0, 12);
    let mut outside: Vec<PoseInputs> = Vec::with_capacity(SAMPLES);
    for _ in 0..SAMPLES * ATTEMPTS_PER_SAMPLE {
        if outside.len() == SAMPLES || set.is_empty() {
            break;
        }
        let q: Vec<f64> = limits
            .iter()
            .map(|&(lo, hi)| {
                if lo < hi {
                    rng.random_range(lo..hi)
                } else {
                    lo
                }
            })
            .collect();
        if q.iter()
            .enumerate()
            .all(|(j, v)| (low[j]..=high[j]).contains(v))
        {
            continue;
        }
        let extra = set.measurements[rng.random_range(0..set.len())]
            .extra
            .clone();
        outside.push((q, extra));
    }
    let fitted: Vec<PoseInputs> = set
        .measurements
        .iter()
        .map(|m| (m.q.clone(), m.extra.clone()))
        .collect();
    let largest = |rows: &[PoseInputs]| -> Vec<f64> {
        if rows.is_empty() {
            return vec![0.0; correction.programs().len()];
        }
        correction
            .values(rows)
            .iter()
            .map(|v| v.iter().fold(0.0f64, |a, x| a.max(x.abs())))
            .collect()
    };
    let (inside, beyond) = (largest(&fitted), largest(&outside));
    Extrapolation {
        poses: outside.len(),
        outputs: correction
            .programs()
            .iter()
            .zip(inside.into_iter().zip(beyond))
            .map(|(p, (fitted_max, outside_max))| OutputReach {
                output: p.output.clone(),
                fitted_max,
                outside_max,
                bound: p.bounds.0.abs().max(p.bounds.1.abs()),
            })
            .collect(),
    }
}
