//! # gpcal-calibrate: from measurements to a more accurate robot
//!
//! Reads measurement sets (commanded joints, measured tool positions and
//! optionally orientations, extra inputs such as temperature), simulates
//! imperfect twins of nominal robots to test against, registers the measurement
//! frame, and calibrates: the parametric baseline, and evolved correction
//! layers (the seed paper's GP inverse, a GP forward residual, and hybrids on
//! top of parametric calibration; the inverse hybrid's geometry is identified
//! beside a joint error model, `joint_errors`, and an inverse layer's targets
//! where only position was measured come from `joint_targets`; the GP
//! inverse over the nominal geometry also reads each joint's geometric
//! sensitivities, `sensitivity`). Every method
//! is scored the same way on held-out poses; models are saved, reloaded,
//! applied and exported.
//!
//! Start reading at [`comparison`] (the experiment `gpcal calibrate` runs:
//! [`comparison::compare`]) and [`commands`] (a saved model turning targets
//! into joint commands); `docs/architecture.md` maps the data's whole path.
//!
//! ```text
//! measurements.csv ─▶ MeasurementSet ─▶ registration ─▶ parametric LM ─▶ base Robot
//!                                          (+ joint error model for the hybrid)
//!                                                                          │
//!              GP layer (gpcal-evolve): per-joint IK or per-axis FK corrections
//!                                                                          │
//! target pose ─▶ base IK ─▶ + corrections ─▶ joint command  (methods, model_file, export)
//!       ▲                                                                  │
//!   Simulator (truth) ◀── exact compensation check ◀── evaluate ◀──────────┘
//! ```
//!
//! ```
//! use gpcal_calibrate::{parametric, simulate};
//! use gpcal_kinematics::builtin;
//!
//! let nominal = builtin("irb140").unwrap();
//! let twin = simulate::Simulator::new(&nominal, &simulate::SimulationOptions::default());
//! let joints = simulate::sample_joints(&nominal, 60, &mut simulate::stream(1, 0)).unwrap();
//! let set = twin.measure(&joints, &vec![20.0; 60], 1).unwrap();
//! let fit = parametric::calibrate(&nominal, &set, &Default::default()).unwrap();
//! assert!(fit.rms_position_m < 5e-5);
//! ```

pub mod checks;
pub mod commands;
pub mod comparison;
pub mod data;
pub mod error;
pub mod evaluate;
pub mod export;
pub mod geometric;
pub mod gravity;
pub mod layers;
pub mod methods;
pub mod model_file;
pub mod pose_model;
pub mod simulator;
mod streams;

/// Most sweeps an SVD may take: it converges in a few dozen on any finite
/// input, and an overflowed one must end instead of spinning.
pub const SVD_ITERATIONS: usize = 10_000;
/// The SVDs' convergence tolerance: nalgebra's own default, so bounding the
/// sweeps changes no result.
pub const SVD_EPSILON: f64 = 5.0 * f64::EPSILON;

pub use data::{ipa, measurement, measurement_csv, pose_table, split, units};
pub use error::CalibrateError;
pub use geometric::{
    identifiability, joint_errors, lm, parametric, params, registration, singularity,
};
pub use layers::{features, gp_fit, gp_forward, gp_inverse, joint_targets, sensitivity};
pub use measurement::{Measurement, MeasurementSet};
/// The simulator under its old name, `gpcal_calibrate::simulate`.
pub use simulator as simulate;
pub use simulator::truth;
