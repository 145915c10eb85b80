//! # gpcal-kinematics: the nominal robot model that calibration corrects
//!
//! A [`Robot`] is a serial chain of [`Joint`]s, each described by standard DH,
//! modified DH (Craig), Hayati's modified DH (for nearly parallel axes) or a
//! general origin-plus-axis transform (as URDF gives), between a base and a
//! tool transform. Data flows:
//!
//! ```text
//! joint values q ──fk──▶ tool pose (DAffine3)      q ──jacobian──▶ 6 x n geometric Jacobian
//! ```
//!
//! Everything is f64 (glam's `D` types): calibration works in micrometres.
//! This crate stands alone: no GP, no VM.
//!
//! ```
//! use gpcal_kinematics::builtin;
//!
//! let puma = builtin("puma560").unwrap();
//! let pose = puma.fk(&[0.0; 6]).unwrap();
//! assert!((pose.translation.z - (0.67183 + 0.4318)).abs() < 1e-12);
//! ```

pub mod builtin;
pub mod checks;
pub mod description;
pub mod error;
pub mod ik;
pub mod link;
pub mod mass;
pub mod robot;
pub mod trig;
pub mod urdf;
mod urdf_export;
pub mod validity;

pub use builtin::{BUILTIN_NAMES, builtin};
pub use description::{DescriptionError, rotation_from_rpy, rpy_from_rotation};
pub use error::KinematicsError;
pub use ik::{AnalyticClass, Configuration, IkError, JointValues, Solution};
pub use link::{Geometry, Joint, JointKind};
pub use mass::{LinkMass, Masses, Payload};
pub use robot::{Jacobian, Robot};
