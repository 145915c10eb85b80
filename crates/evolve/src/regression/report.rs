//! The run report (`gpcal regress --report`): what a run cost and scored.

use serde::Serialize;

use super::fit::{FrontEntry, Regression};

/// A regression run's figures, as JSON.
#[derive(Clone, Debug, Serialize)]
pub struct RegressionReport {
    pub wall_s: f64,
    pub generations: usize,
    pub evaluations: u64,
    pub node_evals: u64,
    pub node_evals_local_search: u64,
    pub gpops: f64,
    pub r2_train: f64,
    pub r2_test: Option<f64>,
    pub rmse_train: f64,
    pub rmse_test: Option<f64>,
    pub model: String,
    pub model_length: usize,
    pub threads: usize,
    pub seed: u64,
    /// Peak resident memory of the whole run (Linux; absent elsewhere).
    pub peak_memory_bytes: Option<u64>,
    /// Bytes of the columns the fit uses (inputs and target, every row) in the
    /// evolution's precision: the yardstick for `peak_memory_bytes`.
    pub column_bytes: u64,
    /// Accuracy (training MSE after scaling) against length over the run.
    pub front: Vec<FrontEntry>,
}

impl RegressionReport {
    /// The report of `fit` over `inputs`, which took `wall_s` seconds on
    /// `threads` threads with `seed`, its columns `column_bytes` long.
    pub fn new(
        fit: &Regression,
        inputs: &[String],
        wall_s: f64,
        threads: usize,
        seed: u64,
        column_bytes: u64,
    ) -> RegressionReport {
        let summary = &fit.summary;
        RegressionReport {
            wall_s,
            generations: summary.generations,
            evaluations: summary.evaluations,
            node_evals: summary.node_evals,
            node_evals_local_search: summary.node_evals_local_search,
            gpops: summary.node_evals as f64 / wall_s / 1e9,
            r2_train: fit.train_scores.r2,
            r2_test: fit.test_scores.map(|s| s.r2),
            rmse_train: fit.train_scores.rmse,
            rmse_test: fit.test_scores.map(|s| s.rmse),
            model: fit.infix(inputs),
            model_length: fit.model.program.len(),
            threads,
            seed,
            peak_memory_bytes: peak_memory_bytes(),
            column_bytes,
            front: fit.front(inputs),
        }
    }

    /// The report as pretty JSON with a final newline.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("reports serialise") + "\n"
    }
}

/// The process's peak resident set (`VmHWM` in `/proc/self/status`).
pub fn peak_memory_bytes() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024)
}
