//! The estimator's parameters (a Python dict) as the library's
//! `RegressionSettings`, and those settings' defaults as a dict: the
//! estimator's defaults are the CLI's because both come from here.

use gpcal_evolve::regression::{
    ConstantsChoice, Init, InitialWeights, RegressionSettings, Selection,
};
use gpcal_evolve::{Mutation, PoleCheck, Replacement};
use gpcal_vm::Op;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// What a fit runs with besides the engine's settings.
pub struct RunSettings {
    pub settings: RegressionSettings,
    /// `f32` or `f64`: the precision the evolution evaluates in.
    pub precision: String,
    /// Worker threads (0: one per core).
    pub threads: usize,
}

fn bad(key: &str, message: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(format!("{key}: {message}"))
}

fn names_of<T>(items: &[T], name: impl Fn(&T) -> &'static str) -> String {
    items.iter().map(name).collect::<Vec<_>>().join(",")
}

fn init_name(init: Init) -> &'static str {
    match init {
        Init::Ptc2 => "ptc2",
        Init::Ramped => "ramped",
    }
}

fn weights_name(w: InitialWeights) -> &'static str {
    match w {
        InitialWeights::Auto => "auto",
        InitialWeights::One => "one",
        InitialWeights::Random => "random",
    }
}

fn replacement_name(r: Replacement) -> &'static str {
    match r {
        Replacement::Generational => "generational",
        Replacement::SteadyState => "steady-state",
        Replacement::KeepBest => "keep-best",
    }
}

fn pole_check_name(p: PoleCheck) -> &'static str {
    match p {
        PoleCheck::Off => "off",
        PoleCheck::Box => "box",
        PoleCheck::Sample => "sample",
    }
}

/// One of `choices` (name, value) by name, else an error listing them.
fn choose<T: Copy>(key: &str, text: &str, choices: &[(&str, T)]) -> PyResult<T> {
    choices
        .iter()
        .find(|(name, _)| *name == text)
        .map(|(_, v)| *v)
        .ok_or_else(|| {
            let names: Vec<&str> = choices.iter().map(|(n, _)| *n).collect();
            bad(
                key,
                format!(
                    "unknown value `{text}` (expected one of: {})",
                    names.join(", ")
                ),
            )
        })
}

/// The library's defaults, under the estimator's parameter names.
pub fn defaults<'py>(py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
    let s = RegressionSettings::default();
    let d = PyDict::new(py);
    d.set_item("population_size", s.search.population)?;
    d.set_item("generations", s.generations)?;
    d.set_item("max_length", s.search.max_length)?;
    d.set_item("max_depth", s.search.max_depth)?;
    d.set_item("tournament_size", s.search.tournament)?;
    d.set_item("functions", names_of(&s.functions, |op| op.name()))?;
    d.set_item("crossover_probability", s.crossover_probability)?;
    d.set_item("mutation_probability", s.mutation_probability)?;
    d.set_item("mutations", names_of(&s.search.mutations, |m| m.name()))?;
    d.set_item("linear_scaling", s.linear_scaling)?;
    d.set_item("initial_weights", weights_name(s.initial_weights))?;
    d.set_item("constants", s.constants.to_string())?;
    d.set_item("init", init_name(s.search.init))?;
    d.set_item("init_max_length", s.search.init_max_length)?;
    d.set_item("weighted_variables", s.search.weighted_variables)?;
    d.set_item("local_search_iterations", s.search.local_search_iterations)?;
    d.set_item("local_search_rows", s.search.local_search_rows)?;
    d.set_item("random_state", s.search.seed)?;
    d.set_item("time_limit", s.search.time_limit.map(|t| t.as_secs_f64()))?;
    d.set_item("max_evaluations", s.max_evaluations)?;
    d.set_item("target_fitness", s.target_fitness)?;
    d.set_item("sample_rows", s.sample_rows)?;
    d.set_item("replacement", replacement_name(s.replacement))?;
    d.set_item("pole_check", pole_check_name(s.pole_check))?;
    d.set_item("select", s.selection.name())?;
    d.set_item("prune", s.prune)?;
    d.set_item("precision", "f64")?;
    d.set_item("n_threads", 0usize)?;
    Ok(d)
}

/// The settings `params` give; every key must be one [`defaults`] names.
pub fn from_dict(params: &Bound<'_, PyDict>) -> PyResult<RunSettings> {
    let known = defaults(params.py())?;
    for key in params.keys() {
        let key: String = key.extract()?;
        if !known.contains(&key)? {
            return Err(bad(&key, "not a parameter of gpcal's regressor"));
        }
    }
    let get = |key: &str| -> PyResult<Bound<'_, PyAny>> {
        match params.get_item(key)? {
            Some(v) => Ok(v),
            None => Ok(known.get_item(key)?.expect("every key has a default")),
        }
    };
    let value = |key: &str| -> PyResult<Bound<'_, PyAny>> { get(key) };
    macro_rules! take {
        ($key:literal) => {
            value($key)?.extract().map_err(|e| bad($key, e))?
        };
    }
    let mut s = RegressionSettings::default();
    s.search.population = take!("population_size");
    s.generations = take!("generations");
    s.search.max_length = take!("max_length");
    s.search.max_depth = take!("max_depth");
    s.search.tournament = take!("tournament_size");
    let functions: String = take!("functions");
    s.functions = Op::parse_functions(functions.split(',').map(str::trim))
        .map_err(|e| bad("functions", e))?;
    s.crossover_probability = take!("crossover_probability");
    s.mutation_probability = take!("mutation_probability");
    let mutations: String = take!("mutations");
    s.search.mutations = Mutation::parse_set(mutations.split(',').map(str::trim))
        .map_err(|e| bad("mutations", e))?;
    s.linear_scaling = take!("linear_scaling");
    let weights: String = take!("initial_weights");
    s.initial_weights = choose(
        "initial_weights",
        &weights,
        &[
            ("auto", InitialWeights::Auto),
            ("one", InitialWeights::One),
            ("random", InitialWeights::Random),
        ],
    )?;
    let constants: String = take!("constants");
    s.constants = constants
        .parse::<ConstantsChoice>()
        .map_err(|e| bad("constants", e))?;
    let init: String = take!("init");
    s.search.init = choose(
        "init",
        &init,
        &[("ptc2", Init::Ptc2), ("ramped", Init::Ramped)],
    )?;
    s.search.init_max_length = take!("init_max_length");
    s.search.weighted_variables = take!("weighted_variables");
    s.search.local_search_iterations = take!("local_search_iterations");
    s.search.local_search_rows = take!("local_search_rows");
    s.search.seed = take!("random_state");
    let time_limit: Option<f64> = take!("time_limit");
    s.search.time_limit = match time_limit {
        Some(t) => Some(gpcal_evolve::time_limit(t).map_err(|e| bad("time_limit", e))?),
        None => None,
    };
    s.max_evaluations = take!("max_evaluations");
    s.target_fitness = take!("target_fitness");
    s.sample_rows = take!("sample_rows");
    let replacement: String = take!("replacement");
    s.replacement = choose(
        "replacement",
        &replacement,
        &[
            ("keep-best", Replacement::KeepBest),
            ("generational", Replacement::Generational),
            ("steady-state", Replacement::SteadyState),
        ],
    )?;
    let pole_check: String = take!("pole_check");
    s.pole_check = choose(
        "pole_check",
        &pole_check,
        &[
            ("sample", PoleCheck::Sample),
            ("box", PoleCheck::Box),
            ("off", PoleCheck::Off),
        ],
    )?;
    let select: String = take!("select");
    s.selection = select.parse::<Selection>().map_err(|e| bad("select", e))?;
    s.prune = take!("prune");
    let precision: String = take!("precision");
    if precision != "f32" && precision != "f64" {
        return Err(bad("precision", format!("`{precision}` is not f32 or f64")));
    }
    Ok(RunSettings {
        settings: s,
        precision,
        threads: take!("n_threads"),
    })
}
