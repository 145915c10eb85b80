//! Geometric calibration: the parameters a chain can be wrong in, the
//! registration of the measurement frame, Levenberg-Marquardt on the
//! parameters with their identifiability, the joint error model the hybrid's
//! geometry is identified beside, the conditioning that marks singular poses,
//! and the choice of poses that identify the parameters best.

pub mod identifiability;
pub mod joint_error_choice;
pub mod joint_errors;
pub mod lm;
pub mod parametric;
pub mod params;
pub mod planning;
pub mod registration;
pub mod singularity;
