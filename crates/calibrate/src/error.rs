//! Errors of the calibration crate, written for the person at the terminal.

use std::path::PathBuf;

use thiserror::Error;

#[derive(Debug, Error)]
pub enum CalibrateError {
    #[error(transparent)]
    Table(#[from] gpcal_table::TableError),
    #[error("cannot read {path}: {reason}")]
    Io {
        path: PathBuf,
        reason: std::io::Error,
    },
    #[error("{path}: missing column `{column}`")]
    MissingColumn { path: PathBuf, column: String },
    #[error("{path}: {message}")]
    BadHeader { path: PathBuf, message: String },
    #[error("{path}: the file has {found} joint columns but robot `{robot}` has {expected} joints")]
    JointCount {
        path: PathBuf,
        robot: String,
        found: usize,
        expected: usize,
    },
    #[error("{path}, line {line}, column `{column}`: {message}")]
    BadCell {
        path: PathBuf,
        line: usize,
        column: String,
        message: String,
    },
    #[error("{path}: {message}")]
    BadFile { path: PathBuf, message: String },
    #[error("measurements: {0}")]
    Measurements(String),
    #[error("{0}")]
    Kinematics(#[from] gpcal_kinematics::KinematicsError),
    #[error("{0}")]
    Description(#[from] gpcal_kinematics::DescriptionError),
    #[error("{0}")]
    Options(String),
    /// A setting that cannot make a run, by its parameter name.
    #[error(transparent)]
    Setting(#[from] gpcal_evolve::ConfigError),
}

impl CalibrateError {
    /// A setting called `field` that cannot be used, and why.
    pub fn setting(field: &'static str, message: String) -> CalibrateError {
        CalibrateError::Setting(gpcal_evolve::ConfigError { field, message })
    }
}
