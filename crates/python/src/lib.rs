//! `gpcal._native`: the Rust half of gpcal's Python package. It only turns
//! arrays and dicts into the library's types, calls `gpcal_evolve::regression`
//! and returns plain Python values (the estimator in `python/gpcal` keeps
//! them, so a fitted estimator pickles as ordinary data).

mod calibration;
mod interrupt;
mod robot;
mod settings;
mod simulation;

use gpcal_evolve::model_file::ModelFile;
use gpcal_evolve::regression::{Problem, fit};
use gpcal_vm::{Dataset, Real, infix};
use numpy::ndarray::ArrayView2;
use numpy::{IntoPyArray, PyArray1, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

fn value_error(e: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// The columns of `x` (rows x inputs) as owned vectors, one per input.
fn columns<T: Copy>(x: &ArrayView2<'_, T>) -> Vec<Vec<T>> {
    x.columns().into_iter().map(|c| c.to_vec()).collect()
}

/// The library's settings defaults under the estimator's parameter names.
#[pyfunction]
fn default_settings(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    settings::defaults(py)
}

/// Fit `y` from the columns of `x` named `names`, with `params` (see
/// `default_settings`). Returns the fitted model as plain values: the model
/// file's JSON (what `gpcal regress -o` writes), its formula, the Pareto
/// front and the run's history.
#[pyfunction]
#[pyo3(signature = (x, y, names, target, params, callback=None, resume=None, weights=None))]
// The arguments are Python's keywords, one each.
#[allow(clippy::too_many_arguments)]
fn fit_regression<'py>(
    py: Python<'py>,
    x: &Bound<'py, PyAny>,
    y: &Bound<'py, PyAny>,
    names: Vec<String>,
    target: String,
    params: &Bound<'py, PyDict>,
    callback: Option<Py<PyAny>>,
    resume: Option<Vec<u8>>,
    weights: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let run = settings::from_dict(params)?;
    // A previous fit's final state (warm start): it continues that run.
    let resume = resume
        .map(|bytes| gpcal_evolve::checkpoint::decode(&bytes))
        .transpose()
        .map_err(|e| value_error(format!("warm start: {e}")))?;
    if run.precision == "f32" {
        fit_arrays::<f32>(py, (x, y, weights), names, &target, &run, callback, resume)
    } else {
        fit_arrays::<f64>(py, (x, y, weights), names, &target, &run, callback, resume)
    }
}

/// The arrays of a fit: inputs, target and (optional) row weights.
type FitArrays<'a, 'py> = (
    &'a Bound<'py, PyAny>,
    &'a Bound<'py, PyAny>,
    Option<&'a Bound<'py, PyAny>>,
);

/// [`fit_problem`] on `x`, `y` and the row weights read as arrays of `T`
/// (the fit's precision).
fn fit_arrays<'py, T: Real + Into<f64> + numpy::Element>(
    py: Python<'py>,
    (x, y, weights): FitArrays<'_, 'py>,
    names: Vec<String>,
    target: &str,
    run: &settings::RunSettings,
    callback: Option<Py<PyAny>>,
    resume: Option<gpcal_evolve::RunState>,
) -> PyResult<Bound<'py, PyDict>> {
    let (x, y): (PyReadonlyArray2<T>, PyReadonlyArray1<T>) = (x.extract()?, y.extract()?);
    let mut problem =
        Problem::from_columns(target, names, columns(&x.as_array()), y.as_array().to_vec())
            .map_err(value_error)?;
    if let Some(weights) = weights {
        let weights: PyReadonlyArray1<T> = weights.extract()?;
        problem = problem
            .with_weights(weights.as_array().to_vec())
            .map_err(|e| value_error(format!("sample_weight: {e}")))?;
    }
    fit_problem(py, &problem, run, callback, resume)
}

fn fit_problem<'py, T: Real + Into<f64>>(
    py: Python<'py>,
    problem: &Problem<T>,
    run: &settings::RunSettings,
    callback: Option<Py<PyAny>>,
    resume: Option<gpcal_evolve::RunState>,
) -> PyResult<Bound<'py, PyDict>> {
    let mut config = run
        .settings
        .config(problem.inputs.len())
        .map_err(|e| value_error(format!("{}: {}", e.field, e.message)))?;
    let stop = gpcal_evolve::StopSignal::default();
    config.stop = stop.clone();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(run.threads)
        .build()
        .map_err(value_error)?;
    let choice = run.settings.choice();
    let started = std::time::Instant::now();
    let last_state = std::sync::Mutex::new(None);
    let (result, interrupted) = interrupt::run_interruptible(py, &stop, || {
        // Each generation, `callback(generation, best training error,
        // evaluations)` if given; an exception it raises ends the fit.
        let mut observe = |state: &gpcal_evolve::RunState| -> Result<(), String> {
            // The last state seen is the run's end: what a warm start continues.
            *last_state.lock().expect("no panic holds it") = Some(state.clone());
            let Some(callback) = &callback else {
                return Ok(());
            };
            let best = state
                .population
                .iter()
                .map(|i| i.fitness)
                .fold(f64::INFINITY, f64::min);
            Python::attach(|py| {
                callback
                    .call1(py, (state.generation, best, state.evaluations))
                    .map(|_| ())
                    .map_err(|e| format!("the callback raised {e}"))
            })
        };
        pool.install(|| fit(problem, &config, choice, resume, &mut observe))
    });
    let result = result.map_err(value_error)?;
    let fit_s = started.elapsed().as_secs_f64();
    let out = PyDict::new(py);
    let file = result.model_file(&problem.target, &problem.inputs, &run.settings, &config);
    out.set_item("model_json", file.to_json())?;
    out.set_item("formula", result.formula(&problem.inputs))?;
    out.set_item("chosen", result.chosen)?;
    let front = PyList::empty(py);
    for entry in &result.front {
        let member = PyDict::new(py);
        member.set_item("length", entry.length)?;
        member.set_item("mse_train", entry.mse_train)?;
        member.set_item("mse_test", entry.mse_test)?;
        member.set_item("score", entry.score)?;
        member.set_item("formula", entry.formula_text(&problem.inputs))?;
        front.append(member)?;
    }
    out.set_item("front", front)?;
    let history: Vec<f64> = result
        .summary
        .history
        .iter()
        .map(|g| g.best_fitness)
        .collect();
    out.set_item("history", history)?;
    out.set_item("r2_train", result.train_scores.r2)?;
    out.set_item("rmse_train", result.train_scores.rmse)?;
    out.set_item("generations", result.summary.generations)?;
    out.set_item("evaluations", result.summary.evaluations)?;
    // The engine's own time: what the binding adds is the rest of `fit`'s.
    out.set_item("fit_s", fit_s)?;
    out.set_item("interrupted", interrupted)?;
    let state = last_state.into_inner().expect("no panic holds it");
    let state = state.map(|s| pyo3::types::PyBytes::new(py, &gpcal_evolve::checkpoint::encode(&s)));
    out.set_item("state", state)?;
    Ok(out)
}

/// A dataset of `x`'s columns named `names`, checked finite.
fn dataset(x: &ArrayView2<'_, f64>, names: &[String]) -> PyResult<Dataset<f64>> {
    if x.ncols() != names.len() {
        return Err(value_error(format!(
            "X has {} columns; the model reads {} ({})",
            x.ncols(),
            names.len(),
            names.join(", ")
        )));
    }
    if let Some(((row, column), v)) = x.indexed_iter().find(|(_, v)| !v.is_finite()) {
        return Err(value_error(format!(
            "X[{row}, {column}] (`{}`) is {v}, not a finite number",
            names[column]
        )));
    }
    Dataset::from_columns(names.to_vec(), columns(x)).map_err(value_error)
}

/// Predictions of the model in `model_json` (a model file) for `x`, whose
/// columns are the model's inputs in order.
#[pyfunction]
fn predict<'py>(
    py: Python<'py>,
    model_json: &str,
    x: PyReadonlyArray2<'py, f64>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let (file, model) = ModelFile::load(model_json, "the fitted model").map_err(value_error)?;
    let data = dataset(&x.as_array(), &file.inputs)?;
    let predicted = py.detach(|| model.predict(&data)).map_err(value_error)?;
    Ok(predicted.into_pyarray(py))
}

/// The value of infix `formula` over `names` for every row of `x` (a front
/// member predicts as printed).
#[pyfunction]
fn evaluate_formula<'py>(
    py: Python<'py>,
    formula: &str,
    names: Vec<String>,
    x: PyReadonlyArray2<'py, f64>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let data = dataset(&x.as_array(), &names)?;
    let program = infix::parse(formula, &names)
        .map_err(value_error)?
        .validate(names.len())
        .map_err(value_error)?;
    let mut out = vec![0.0; data.rows()];
    program
        .evaluate(&data, &mut out, &mut gpcal_vm::Scratch::new())
        .map_err(value_error)?;
    Ok(out.into_pyarray(py))
}

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(default_settings, m)?)?;
    m.add_function(wrap_pyfunction!(fit_regression, m)?)?;
    m.add_function(wrap_pyfunction!(predict, m)?)?;
    m.add_function(wrap_pyfunction!(evaluate_formula, m)?)?;
    m.add_class::<robot::PyRobot>()?;
    m.add_class::<simulation::PyTwin>()?;
    m.add_function(wrap_pyfunction!(calibration::calibrate_arrays, m)?)?;
    m.add_function(wrap_pyfunction!(calibration::apply_model, m)?)?;
    m.add_function(wrap_pyfunction!(calibration::reregister_model, m)?)?;
    m.add_function(wrap_pyfunction!(calibration::evaluate_model, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
