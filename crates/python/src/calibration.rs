//! `gpcal.calibrate` and saved models' `apply`: the comparison protocol of
//! `gpcal calibrate` on arrays, and joint commands from a MODEL.json. The
//! results travel as the JSON the CLI writes (report and model file), so a
//! Python caller and the CLI read the same documents.

use gpcal_calibrate::commands::{TargetFrame, TargetPoint};
use gpcal_calibrate::comparison::{
    CompareOptions, ComparisonReport, EvaluationReport, Poses, Validation, compare,
};
use gpcal_calibrate::gp_fit::GpSettings;
use gpcal_calibrate::measurement::MeasurementSet;
use gpcal_calibrate::measurement_csv::{from_arrays, read_measurements};
use gpcal_calibrate::methods::Method;
use gpcal_calibrate::model_file::CalibrationModel;
use gpcal_calibrate::parametric::ParametricOptions;
use gpcal_calibrate::progress::{FitProgress, ProgressSink};
use gpcal_calibrate::reregistration::reregistered;
use gpcal_evolve::StopSignal;
use gpcal_vm::Op;
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyReadonlyArray2, PyReadonlyArray3};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::sync::{Arc, Mutex};

use crate::interrupt::run_interruptible;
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
            "local_search_rows" => gp.search.local_search_rows = value.extract().map_err(bad)?,
            "precision" => {
                let text: String = value.extract().map_err(bad)?;
                gp.precision = match text.as_str() {
                    "f32" => gpcal_evolve::Precision::F32,
                    "f64" => gpcal_evolve::Precision::F64,
                    _ => {
                        return Err(value_error(format!(
                            "precision: `{text}` is not f32 or f64"
                        )));
                    }
                };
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
                    "{other}: not a calibration setting (population_size, generations, max_length, random_state, local_search_iterations, local_search_rows, precision, functions, gp_inputs)"
                )));
            }
        }
    }
    let _bytes = gp
        .validate()
        .map_err(|e| value_error(format!("{}: {}", e.field, e.message)))?;
    Ok(gp)
}

/// A measurement set from a dict of arrays (`q`, `positions`, and
/// optionally `orientations`, `std`, `markers`, `extra`: name -> column),
/// checked as a measurement file is.
fn measurement_set(
    data: &Bound<'_, PyDict>,
    nominal: &gpcal_kinematics::Robot,
) -> PyResult<MeasurementSet> {
    let item = |key: &str| -> PyResult<Option<Bound<'_, PyAny>>> {
        Ok(data.get_item(key)?.filter(|v| !v.is_none()))
    };
    let required =
        |key: &str| item(key)?.ok_or_else(|| value_error(format!("measurements need `{key}`")));
    let q: PyReadonlyArray2<'_, f64> = required("q")?.extract()?;
    let joints: Vec<Vec<f64>> = q
        .as_array()
        .rows()
        .into_iter()
        .map(|r| r.to_vec())
        .collect();
    let positions: PyReadonlyArray2<'_, f64> = required("positions")?.extract()?;
    let positions = rows::<3>(&positions, "positions")?;
    let std = match item("std")? {
        Some(s) => Some(rows::<3>(&s.extract()?, "std")?),
        None => None,
    };
    let orientations: Option<Vec<[f64; 9]>> = match item("orientations")? {
        Some(o) => {
            let o: PyReadonlyArray3<'_, f64> = o.extract()?;
            let v = o.as_array();
            if v.shape()[1..] != [3, 3] {
                return Err(value_error(format!(
                    "orientations must be (N, 3, 3), got {:?}",
                    v.shape()
                )));
            }
            Some(
                (0..v.shape()[0])
                    .map(|i| std::array::from_fn(|k| v[[i, k / 3, k % 3]]))
                    .collect(),
            )
        }
        None => None,
    };
    let markers: Option<Vec<String>> = item("markers")?.map(|m| m.extract()).transpose()?;
    let extra: Vec<(String, Vec<f64>)> = match item("extra")? {
        Some(e) => e
            .cast::<PyDict>()?
            .iter()
            .map(|(k, v)| Ok((k.extract::<String>()?, v.extract::<Vec<f64>>()?)))
            .collect::<PyResult<_>>()?,
        None => Vec::new(),
    };
    from_arrays(
        &joints,
        &positions,
        orientations.as_deref(),
        std.as_deref(),
        markers.as_deref(),
        &extra,
        nominal,
    )
    .map_err(value_error)
}

/// A calibration's progress as Python sees it: a dict per step.
fn progress_sink(
    callback: Py<PyAny>,
    failed: Arc<Mutex<Option<String>>>,
    stop: StopSignal,
) -> ProgressSink {
    ProgressSink(Arc::new(move |step: &FitProgress| {
        if failed.lock().expect("no panic holds it").is_some() {
            return;
        }
        let outcome = Python::attach(|py| -> PyResult<()> {
            let event = PyDict::new(py);
            match *step {
                FitProgress::Method { method, index, of } => {
                    event.set_item("kind", "method")?;
                    event.set_item("method", method)?;
                    event.set_item("index", index)?;
                    event.set_item("of", of)?;
                }
                FitProgress::Generations {
                    search,
                    searches,
                    done,
                    total,
                } => {
                    event.set_item("kind", "generations")?;
                    event.set_item("search", search)?;
                    event.set_item("searches", searches)?;
                    event.set_item("done", done)?;
                    event.set_item("total", total)?;
                }
            }
            callback.call1(py, (event,)).map(|_| ())
        });
        if let Err(e) = outcome {
            // An exception in the callback ends the calibration: the searches
            // stop, and the caller raises it.
            *failed.lock().expect("no panic holds it") = Some(format!("the callback raised {e}"));
            stop.raise();
        }
    }))
}

/// Calibrate `robot` on the measurements in `data` (see [`measurement_set`];
/// every method of `methods`), scored on the poses of `validate` (a dict of
/// arrays, or a measurement file's path) or else a held-out share: returns
/// the comparison report's and the best model's JSON, as `gpcal calibrate
/// --report` and `-o` write them, and whether Ctrl-C cut the searches short.
#[pyfunction]
#[pyo3(signature = (robot, data, methods="all", holdout=0.3, split_seed=1, threads=0,
                    settings=None, validate=None, callback=None))]
#[allow(clippy::too_many_arguments)]
pub fn calibrate_arrays<'py>(
    py: Python<'py>,
    robot: &PyRobot,
    data: &Bound<'py, PyDict>,
    methods: &str,
    holdout: f64,
    split_seed: u64,
    threads: usize,
    settings: Option<&Bound<'py, PyDict>>,
    validate: Option<&Bound<'py, PyAny>>,
    callback: Option<Py<PyAny>>,
) -> PyResult<(String, String, bool)> {
    let nominal = &robot.robot;
    let set = measurement_set(data, nominal)?;
    let methods = Method::parse_list(methods).map_err(value_error)?;
    let mut gp = gp_settings(settings)?;
    let stop = gp.stop.clone();
    let failed = Arc::new(Mutex::new(None));
    if let Some(callback) = callback {
        gp.progress = Some(progress_sink(callback, failed.clone(), stop.clone()));
    }
    let options = CompareOptions {
        parametric: ParametricOptions::default(),
        gp,
    };
    let (label, validation) = match validate {
        None => (
            "the arrays".to_string(),
            Validation::Holdout {
                fraction: holdout,
                seed: split_seed,
            },
        ),
        Some(v) if v.is_instance_of::<PyDict>() => (
            "the arrays".to_string(),
            Validation::Poses {
                set: measurement_set(v.cast::<PyDict>()?, nominal)?,
                label: "the validation arrays".into(),
            },
        ),
        Some(v) => {
            let path: std::path::PathBuf = v.extract().map_err(|_| {
                value_error("validate: give a dict of arrays (as for the data) or a measurement file's path")
            })?;
            let set = read_measurements(&path, Some(nominal)).map_err(value_error)?;
            (
                "the arrays".to_string(),
                Validation::Poses {
                    set,
                    label: path.display().to_string(),
                },
            )
        }
    };
    let poses = Poses::new(set, &label, validation).map_err(value_error)?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(value_error)?;
    let (comparison, interrupted) = run_interruptible(py, &stop, || {
        pool.install(|| compare(&methods, nominal, &poses, &options, None))
    });
    if let Some(message) = failed.lock().expect("no panic holds it").take() {
        return Err(value_error(message));
    }
    let comparison = comparison.map_err(value_error)?;
    let best = comparison.best();
    let model = CalibrationModel::new(
        &best.fitted,
        nominal,
        poses.fit.len(),
        Some(&best.validation),
    );
    let report = ComparisonReport::new(&comparison, &nominal.name, &label, &poses);
    Ok((report.to_json(), model.to_json(), interrupted))
}

/// The model in `model_json` and the measurements in `data` of its robot.
fn model_and_poses(
    model_json: &str,
    data: &Bound<'_, PyDict>,
) -> PyResult<(CalibrationModel, MeasurementSet)> {
    let model = CalibrationModel::from_json(model_json, "the model").map_err(value_error)?;
    let robot = model.calibrated_robot("the model").map_err(value_error)?;
    let set = measurement_set(data, &robot)?;
    Ok((model, set))
}

/// The model in `model_json` registered anew on the measurements in `data`
/// (see [`measurement_set`]) of another setup: device frame and markers
/// fitted, the robot's calibration kept. Returns the new model's JSON.
#[pyfunction]
pub fn reregister_model(
    py: Python<'_>,
    model_json: &str,
    data: &Bound<'_, PyDict>,
) -> PyResult<String> {
    let (model, set) = model_and_poses(model_json, data)?;
    let moved = py.detach(|| reregistered(&model, &set, "the model"));
    Ok(moved.map_err(value_error)?.to_json())
}

/// The evaluation report (JSON, as `gpcal evaluate --report` writes it) of
/// the model in `model_json` on the measurements in `data` (see
/// [`measurement_set`]): forward accuracy, and compensation to first order.
#[pyfunction]
pub fn evaluate_model(
    py: Python<'_>,
    model_json: &str,
    data: &Bound<'_, PyDict>,
) -> PyResult<String> {
    let (model, set) = model_and_poses(model_json, data)?;
    let evaluation = py
        .detach(|| model.evaluate("the model", &set, "the arrays", None))
        .map_err(value_error)?;
    Ok(EvaluationReport::new(&evaluation, "the model", &model.method, "the arrays").to_json())
}

/// Joint commands from the model in `model_json` for `targets` (N x 4 x 4,
/// m) of `point` (`tool` or `marker`, `marker` naming one of several) in
/// `frame` (`robot` or `measurement`), nearest `near`. Returns the joints
/// (N x dof, NaN where none), a reached mask and, per target, why not ("" when reached).
#[pyfunction]
#[pyo3(signature = (model_json, targets, frame="robot", point="tool", marker=None, near=None, extra=None))]
#[allow(clippy::too_many_arguments)]
pub fn apply_model<'py>(
    py: Python<'py>,
    model_json: &str,
    targets: PyReadonlyArray3<'py, f64>,
    frame: &str,
    point: &str,
    marker: Option<&str>,
    near: Option<Vec<f64>>,
    extra: Option<std::collections::HashMap<String, Vec<f64>>>,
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
    // The values of the extra inputs the model reads (temperature, ...), one per target.
    let extra = extra.unwrap_or_default();
    let columns: Vec<&[f64]> = commander
        .extra_inputs()
        .iter()
        .map(|name| match extra.get(name) {
            Some(column) if column.len() == poses.len() && column.iter().all(|v| v.is_finite()) => {
                Ok(column.as_slice())
            }
            Some(_) => Err(value_error(format!(
                "extra `{name}`: give {} finite numbers, one per target",
                poses.len()
            ))),
            None => Err(value_error(format!(
                "the model reads extra inputs ({}): give them as extra={{name: values}}",
                commander.extra_inputs().join(", ")
            ))),
        })
        .collect::<PyResult<_>>()?;
    if let Some(name) = extra.keys().find(|k| !commander.extra_inputs().contains(k)) {
        return Err(value_error(format!(
            "extra `{name}`: the model reads no such input (it reads: {})",
            if commander.extra_inputs().is_empty() {
                "none".to_string()
            } else {
                commander.extra_inputs().join(", ")
            }
        )));
    }
    let rows = py
        .detach(|| commander.commands(&poses, frame, point, &columns, &near))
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
