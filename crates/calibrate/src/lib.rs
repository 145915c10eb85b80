//! # gpcal-calibrate: from measurements to a more accurate robot
//!
//! Turns measurements of a real robot (commanded joints, measured tool
//! positions, optionally orientations and extra inputs such as temperature)
//! into a more accurate model of it, and that model into joint commands. The
//! subsystems, bottom up: [`data`] (measurement files, units, splits),
//! [`geometric`] (registration, parametric calibration, identifiability, the
//! joint error model), [`simulator`] (imperfect twins with known errors, the
//! test bench), [`layers`] (the evolved corrections: the seed paper's inverse
//! layer and a forward one), then [`methods`], [`evaluate`], [`model_file`] and
//! [`export`] on top.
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

pub mod cell;
pub mod checks;
pub mod commands;
pub mod comparison;
pub mod data;
pub mod error;
pub mod evaluate;
pub mod export;
pub mod fleet;
pub mod geometric;
pub mod gravity;
pub mod layers;
pub mod methods;
pub mod model_file;
pub mod pose_model;
pub mod progress;
pub mod reregistration;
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
    identifiability, joint_error_choice, joint_errors, lm, parametric, params, planning,
    registration, singularity,
};
pub use layers::{
    blend, features, gp_fit, gp_forward, gp_inverse, joint_model, joint_targets, sensitivity,
};
pub use measurement::{Measurement, MeasurementSet};
/// The simulator under its old name, `gpcal_calibrate::simulate`.
pub use simulator as simulate;
pub use simulator::truth;
