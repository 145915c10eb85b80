//! What can go wrong when using a robot model.

use thiserror::Error;

#[derive(Clone, Debug, PartialEq, Error)]
pub enum KinematicsError {
    #[error("robot `{robot}` has {expected} joints, but {got} joint values were given")]
    JointCount {
        robot: String,
        expected: usize,
        got: usize,
    },
    #[error("joint value {index} is {value}, not a finite number")]
    NonFiniteJoint { index: usize, value: f64 },
}
