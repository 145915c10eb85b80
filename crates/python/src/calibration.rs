//! `gpcal.calibrate` and saved models' `apply`: the comparison protocol of
//! `gpcal calibrate` on arrays, and joint commands from a MODEL.json. The
//! results travel as the JSON the CLI writes (report and model file), so a
//! Python caller and the CLI read the same documents.

use gpcal_calibrate::commands::{TargetFrame, TargetPoint};
use gpcal_calibrate::comparison::{CompareOptions, ComparisonReport, Poses, Validation, compare};
use gpcal_calibrate::gp_fit::GpSettings;
use gpcal_calibrate::measurement_csv::from_arrays;
use gpcal_calibrate::methods::Method;
use gpcal_calibrate::model_file::CalibrationModel;
use gpcal_calibrate::parametric::ParametricOptions;
use gpcal_vm::Op;
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyReadonlyArray2, PyReadonlyArray3};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::robot::PyRobot;
use crate::value_error;

/// Rows of a `N x k` array.
fn rows<const K: usize>(a: &PyReadonlyArray2<'_, f64>, what: &str) -> PyResult<Vec<[f64; K]>> {
    let v = a.as_array();
    if v.ncols() != K {
        return Err(value_error(format!(
            "{what} must have {K} columns, got {}",
            v.ncols()
        )));
    }
    Ok(v.rows()
        .into_iter()
        .map(|r| std::array::from_fn(|k| r[k]))
        .collect())
}

/// The evolved layers' settings from keyword arguments (the CLI's defaults otherwise).
fn gp_settings(params: Option<&Bound<'_, PyDict>>) -> PyResult<GpSettings> {
    let mut gp = GpSettings::default();
    let Some(params) = params else {
        return Ok(gp);
    };
    for (key, value) in params.iter() {
        let key: String = key.extract()?;
        let bad = |e: PyErr| value_error(format!("{key}: {e}"));
        match key.as_str() {
            "population_size" => gp.search.population = value.extract().map_err(bad)?,
            "generations" => gp.generations = Some(value.extract().map_err(bad)?),
            "max_length" => gp.search.max_length = value.extract().map_err(bad)?,
            "random_state" => gp.search.seed = value.extract().map_err(bad)?,
            "local_search_iterations" => {
                gp.search.local_search_iterations = value.extract().map_err(bad)?
            }
            "functions" => {
                let text: String = value.extract().map_err(bad)?;
                gp.functions = Some(
                    Op::parse_functions(text.split(',').map(str::trim))
                        .map_err(|e| value_error(format!("functions: {e}")))?,
                );
            }
            "gp_inputs" => {
                let text: String = value.extract().map_err(bad)?;
                gp.inputs = gpcal_calibrate::features::FeatureSpec::parse(&text)
                    .map_err(|e| value_error(format!("gp_inputs: {e}")))?;
            }
            other => {
                return Err(value_error(format!(
                    "{other}: not a calibration setting (population_size, generations, max_length, random_state, local_search_iterations, functions, gp_inputs)"
                )));
            }
        }
    }
    let _bytes = gp
        .validate()
        .map_err(|e| value_error(format!("{}: {}", e.field, e.message)))?;
    Ok(gp)
}

/// Calibrate `robot` on measured poses (every method of `methods`, scored
/// on a held-out share): returns the comparison report's and the best
/// model's JSON, as `gpcal calibrate --report` and `-o` write them.
#[pyfunction]
#[pyo3(signature = (robot, q, positions, orientations=None, std=None, markers=None,
                    methods="all", holdout=0.3, split_seed=1, threads=0, settings=None))]
#[allow(clippy::too_many_arguments)]
pub fn calibrate_arrays<'py>(
    py: Python<'py>,
    robot: &PyRobot,
    q: PyReadonlyArray2<'py, f64>,
    positions: PyReadonlyArray2<'py, f64>,
    orientations: Option<PyReadonlyArray3<'py, f64>>,
    std: Option<PyReadonlyArray2<'py, f64>>,
    markers: Option<Vec<String>>,
    methods: &str,
    holdout: f64,
    split_seed: u64,
    threads: usize,
    settings: Option<&Bound<'py, PyDict>>,
) -> PyResult<(String, String)> {
    let nominal = &robot.robot;
    let joints: Vec<Vec<f64>> = q
        .as_array()
        .rows()
        .into_iter()
        .map(|r| r.to_vec())
        .collect();
    let positions = rows::<3>(&positions, "positions")?;
    let std = std.as_ref().map(|s| rows::<3>(s, "std")).transpose()?;
    let orientations: Option<Vec<[f64; 9]>> = orientations
        .as_ref()
        .map(|o| {
            let v = o.as_array();
            if v.shape()[1..] != [3, 3] {
                return Err(value_error(format!(
                    "orientations must be (N, 3, 3), got {:?}",
                    v.shape()
                )));
            }
            Ok((0..v.shape()[0])
                .map(|i| std::array::from_fn(|k| v[[i, k / 3, k % 3]]))
                .collect())
        })
        .transpose()?;
    let set = from_arrays(
        &joints,
        &positions,
        orientations.as_deref(),
        std.as_deref(),
        markers.as_deref(),
        &[],
        nominal,
    )
    .map_err(value_error)?;
    let methods = Method::parse_list(methods).map_err(value_error)?;
    let options = CompareOptions {
        parametric: ParametricOptions::default(),
        gp: gp_settings(settings)?,
    };
    let poses = Poses::new(
        set,
        "the arrays",
        Validation::Holdout {
            fraction: holdout,
            seed: split_seed,
        },
    )
    .map_err(value_error)?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(value_error)?;
    let comparison = py
        .detach(|| pool.install(|| compare(&methods, nominal, &poses, &options, None)))
        .map_err(value_error)?;
    let best = comparison.best();
    let model = CalibrationModel::new(
        &best.fitted,
        nominal,
        poses.fit.len(),
        Some(&best.validation),
    );
    let report = ComparisonReport::new(&comparison, &nominal.name, "the arrays", &poses);
    Ok((report.to_json(), model.to_json()))
}

/// Joint commands from the model in `model_json` for `targets` (N x 4 x 4,
/// m) of `point` (`tool` or `marker`, `marker` naming one of several) in
/// `frame` (`robot` or `measurement`), nearest `near`. Returns the joints
/// (N x dof, NaN where none), a reached mask and, per target, why not ("" when reached).
#[pyfunction]
#[pyo3(signature = (model_json, targets, frame="robot", point="tool", marker=None, near=None))]
pub fn apply_model<'py>(
    py: Python<'py>,
    model_json: &str,
    targets: PyReadonlyArray3<'py, f64>,
    frame: &str,
    point: &str,
    marker: Option<&str>,
    near: Option<Vec<f64>>,
) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>, Vec<String>)> {
    let model = CalibrationModel::from_json(model_json, "the model").map_err(value_error)?;
    let mut commander = model.commander("the model").map_err(value_error)?;
    let frame = match frame {
        "robot" => TargetFrame::Robot,
        "measurement" => TargetFrame::Measurement,
        other => {
            return Err(value_error(format!(
                "frame: `{other}` is not robot or measurement"
            )));
        }
    };
    let point = match point {
        "tool" => TargetPoint::Tool,
        "marker" => TargetPoint::Marker,
        other => {
            return Err(value_error(format!(
                "point: `{other}` is not tool or marker"
            )));
        }
    };
    if let Some(name) = marker {
        if point != TargetPoint::Marker {
            return Err(value_error(format!(
                "marker {name}: targets of a marker need point=\"marker\""
            )));
        }
        commander.aim_marker(name).map_err(value_error)?;
    }
    if !commander.extra_inputs().is_empty() {
        return Err(value_error(format!(
            "the model reads extra inputs ({}); apply them with the CLI's --targets columns",
            commander.extra_inputs().join(", ")
        )));
    }
    let dof = commander.robot().dof();
    let near = near.unwrap_or_else(|| vec![0.0; dof]);
    let view = targets.as_array();
    if view.shape()[1..] != [4, 4] {
        return Err(value_error(format!(
            "targets must be (N, 4, 4), got {:?}",
            view.shape()
        )));
    }
    let poses = crate::robot::poses(&view)?;
    let rows = py
        .detach(|| commander.commands(&poses, frame, point, &[], &near))
        .map_err(value_error)?;
    let mut q = Array2::from_elem((rows.len(), dof), f64::NAN);
    let mut reached = vec![false; rows.len()];
    let mut why = vec![String::new(); rows.len()];
    for (i, row) in rows.into_iter().enumerate() {
        match row {
            Ok(joints) => {
                for (j, v) in joints.into_iter().enumerate() {
                    q[[i, j]] = v;
                }
                reached[i] = true;
            }
            Err(e) => why[i] = e,
        }
    }
    Ok((
        q.into_pyarray(py).into_any(),
        reached.into_pyarray(py).into_any(),
        why,
    ))
}
