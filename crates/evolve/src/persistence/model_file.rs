//! The regression model file (`gpcal regress -o`): versioned JSON holding the
//! program (bytecode and infix), its linear scaling, the inputs by name, and
//! the settings and scores of the run that made it.

use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::model::Model;

pub const MODEL_FORMAT: &str = "gpcal-model";
pub const MODEL_VERSION: u32 = 1;

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ModelFile {
    pub format: String,
    pub version: u32,
    pub target: String,
    pub inputs: Vec<String>,
    pub infix: String,
    /// The program's binary encoding (see gpcal-vm's `encoding`), hex.
    pub bytecode_hex: String,
    pub slope: f64,
    pub intercept: f64,
    pub settings: ModelSettings,
    pub scores: ModelScores,
}

/// The settings of the run that made a model, as `gpcal regress` names them
/// (fields in alphabetical order, the order version 1 files have them in).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ModelSettings {
    /// The constants' distribution (`normal:0,1`, `uniform:-1,1`).
    pub constants: String,
    pub crossover_probability: f64,
    pub functions: Vec<String>,
    pub generations: usize,
    /// `ptc2` or `ramped`.
    pub init: String,
    pub init_max_length: usize,
    pub linear_scaling: bool,
    pub local_search_iterations: usize,
    pub local_search_rows: usize,
    pub max_depth: usize,
    pub max_length: usize,
    pub mutation_probability: f64,
    pub mutations: Vec<String>,
    /// `off`, `box` or `sample`.
    pub pole_check: String,
    pub population: usize,
    pub random_weights: bool,
    pub seed: u64,
    /// The rule that picked the model from the front (files written before
    /// there was a choice hold the most accurate member).
    #[serde(default = "most_accurate")]
    pub selection: String,
    /// Nodes pruned from that member because they changed nothing on the
    /// training rows (files written before pruning: none).
    #[serde(default)]
    pub pruned_nodes: usize,
    pub tournament: usize,
    pub weighted_variables: bool,
}

fn most_accurate() -> String {
    "accuracy".into()
}

/// How well the model fits (absent: no test rows, or not a number).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ModelScores {
    pub r2_test: Option<f64>,
    pub r2_train: Option<f64>,
    pub rmse_test: Option<f64>,
    pub rmse_train: Option<f64>,
}

impl ModelScores {
    /// Scores as the file keeps them: a NaN (R^2 of a constant target) as absent.
    pub fn new(train: crate::Scores, test: Option<crate::Scores>) -> ModelScores {
        let finite = |v: f64| v.is_finite().then_some(v);
        ModelScores {
            r2_test: test.and_then(|s| finite(s.r2)),
            r2_train: finite(train.r2),
            rmse_test: test.and_then(|s| finite(s.rmse)),
            rmse_train: finite(train.rmse),
        }
    }
}

/// A model file that cannot be used, with the file's name.
#[derive(Clone, Debug, PartialEq, Eq, Error)]
#[error("{label}: {message}")]
pub struct ModelFileError {
    pub label: String,
    pub message: String,
}

impl ModelFile {
    /// The file for `model`, predicting `target` from `inputs` (in the model's variable order).
    pub fn new(
        target: &str,
        inputs: &[String],
        model: &Model,
        settings: ModelSettings,
        scores: ModelScores,
    ) -> ModelFile {
        ModelFile {
            format: MODEL_FORMAT.into(),
            version: MODEL_VERSION,
            target: target.to_string(),
            inputs: inputs.to_vec(),
            infix: gpcal_vm::infix::print(&model.program, inputs),
            bytecode_hex: gpcal_vm::encoding::to_hex(&model.program.encode()),
            slope: model.scaling.0,
            intercept: model.scaling.1,
            settings,
            scores,
        }
    }

    /// The file as JSON text (what [`ModelFile::load`] reads).
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("model files serialise") + "\n"
    }

    /// Read and check a model file: its format and version, finite numbers, a
    /// program that decodes and reads only its inputs. `label` names it in errors.
    pub fn load(text: &str, label: &str) -> Result<(ModelFile, Model), ModelFileError> {
        let fail = |message: String| ModelFileError {
            label: label.to_string(),
            message,
        };
        let value: serde_json::Value = serde_json::from_str(text)
            .map_err(|e| fail(format!("not a gpcal model file (JSON): {e}")))?;
        let shown = |key: &str| {
            value
                .get(key)
                .map_or("missing".to_string(), |v| v.to_string())
        };
        if value.get("format").and_then(|f| f.as_str()) != Some(MODEL_FORMAT) {
            return Err(fail(format!(
                "`format` is {}, not \"{MODEL_FORMAT}\" (a model written by `gpcal regress -o`)",
                shown("format")
            )));
        }
        if value.get("version").and_then(|v| v.as_u64()) != Some(u64::from(MODEL_VERSION)) {
            return Err(fail(format!(
                "`version` is {}; this build reads version {MODEL_VERSION}",
                shown("version")
            )));
        }
        let file: ModelFile = serde_json::from_value(value)
            .map_err(|e| fail(format!("not a gpcal model file: {e}")))?;
        if file.inputs.is_empty() {
            return Err(fail("`inputs` is empty".into()));
        }
        let mut seen = std::collections::HashSet::with_capacity(file.inputs.len());
        if let Some(name) = file.inputs.iter().find(|n| !seen.insert(n.as_str())) {
            return Err(fail(format!("`inputs` names `{name}` twice")));
        }
        for (field, v) in [("slope", file.slope), ("intercept", file.intercept)] {
            if !v.is_finite() {
                return Err(fail(format!("`{field}` is {v}, not a finite number")));
            }
        }
        let program = gpcal_vm::encoding::program_from_hex(&file.bytecode_hex, file.inputs.len())
            .map_err(|e| fail(format!("`bytecode_hex`: {e}")))?;
        let model = Model {
            program,
            scaling: (file.slope, file.intercept),
        };
        Ok((file, model))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn example() -> ModelFile {
        let inputs = vec!["x".to_string(), "my var".to_string()];
        let program = gpcal_vm::infix::parse("sin(x) * `my var` + 0.5", &inputs).unwrap();
        let model = Model {
            program,
            scaling: (2.0, -1.0),
        };
        let settings = ModelSettings {
            constants: "uniform:-1,1".into(),
            crossover_probability: 0.9,
            functions: vec!["add".into(), "sin".into()],
            generations: 3,
            init: "ptc2".into(),
            init_max_length: 20,
            linear_scaling: true,
            local_search_iterations: 0,
            local_search_rows: 5000,
            max_depth: 12,
            max_length: 50,
            mutation_probability: 0.25,
            mutations: vec!["point".into()],
            pole_check: "sample".into(),
            population: 10,
            random_weights: true,
            seed: 1,
            selection: "best".into(),
            pruned_nodes: 0,
            tournament: 5,
            weighted_variables: true,
        };
        let scores = ModelScores::new(
            crate::Scores { r2: 0.5, rmse: 1.0 },
            Some(crate::Scores {
                r2: f64::NAN,
                rmse: 2.0,
            }),
        );
        ModelFile::new("y", &inputs, &model, settings, scores)
    }

    #[test]
    fn files_read_back_to_the_same_model() {
        let file = example();
        let (back, model) = ModelFile::load(&file.to_json(), "m.json").unwrap();
        assert_eq!(back, file);
        assert_eq!(back.scores.r2_test, None);
        assert_eq!(model.scaling, (2.0, -1.0));
        assert_eq!(
            gpcal_vm::infix::print(&model.program, &back.inputs),
            file.infix
        );
    }

    #[test]
    fn damaged_files_say_what_is_wrong() {
        let good = example().to_json();
        let msg = |text: &str| ModelFile::load(text, "m.json").unwrap_err().to_string();
        assert!(msg("{").starts_with("m.json: not a gpcal model file (JSON)"));
        assert!(
            msg(&good.replace("\"version\": 1", "\"version\": \"2\""))
                .contains("`version` is \"2\"")
        );
        assert!(msg(&good.replace("gpcal-model", "other")).contains("`format` is \"other\""));
        assert!(msg(&good.replace("\"my var\"", "\"x\"")).contains("names `x` twice"));
        let hex = &example().bytecode_hex;
        assert!(msg(&good.replace(hex.as_str(), "zz")).contains("`bytecode_hex`: not hex"));
        assert!(msg(&good.replace(hex.as_str(), &hex[..10])).contains("`bytecode_hex`: truncated"));
        assert!(msg(&good.replace("\"slope\": 2.0", "\"slope\": 1e999")).contains("JSON"));
    }
}
