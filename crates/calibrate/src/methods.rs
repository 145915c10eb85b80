//! The calibration methods `gpcal calibrate` compares, fitted on the same poses.

use std::time::Instant;

use gpcal_kinematics::Robot;

use crate::error::CalibrateError;
use crate::measurement::MeasurementSet;
use crate::parametric::{ParametricCalibration, ParametricOptions, calibrate};

/// A way of building a model of the real robot from measurements.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Method {
    /// The nominal chain, only registered (base and marker fitted).
    Nominal,
    /// Nominal plus identified geometric deviations.
    Parametric,
}

impl Method {
    pub const ALL: [Method; 2] = [Method::Nominal, Method::Parametric];

    pub fn name(self) -> &'static str {
        match self {
            Method::Nominal => "nominal",
            Method::Parametric => "parametric",
        }
    }

    /// Parses `nominal,parametric` or `all`.
    pub fn parse_list(text: &str) -> Result<Vec<Method>, CalibrateError> {
        let mut out = Vec::new();
        for word in text.split(',').map(str::trim).filter(|w| !w.is_empty()) {
            let found: &[Method] = match word {
                "all" => &Method::ALL,
                "nominal" => &[Method::Nominal],
                "parametric" => &[Method::Parametric],
                other => {
                    return Err(CalibrateError::Options(format!(
                        "unknown method `{other}` (choose from nominal, parametric, all)"
                    )));
                }
            };
            for m in found {
                if !out.contains(m) {
                    out.push(*m);
                }
            }
        }
        if out.is_empty() {
            return Err(CalibrateError::Options("no method given".into()));
        }
        Ok(out)
    }
}

/// A fitted method.
#[derive(Clone, Debug)]
pub struct Fitted {
    pub method: Method,
    pub calibration: ParametricCalibration,
    /// Wall time of the fit (s).
    pub fit_s: f64,
}

/// Fits `method` to `set`.
pub fn fit(
    method: Method,
    nominal: &Robot,
    set: &MeasurementSet,
    options: &ParametricOptions,
) -> Result<Fitted, CalibrateError> {
    let start = Instant::now();
    let options = ParametricOptions {
        geometry: method == Method::Parametric,
        ..options.clone()
    };
    let calibration = calibrate(nominal, set, &options)?;
    Ok(Fitted {
        method,
        calibration,
        fit_s: start.elapsed().as_secs_f64(),
    })
}
