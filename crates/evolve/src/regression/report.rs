//! The run report (`gpcal regress --report`): what a run cost and scored.

use serde::Serialize;

use super::fit::Regression;

/// A regression run's figures, as JSON.
#[derive(Clone, Debug, Serialize)]
pub struct RegressionReport {
    /// The whole command: reading the data, the fit, writing.
    pub wall_s: f64,
    /// The fit alone (evolution and choosing from the front): what grows
    /// with rows and population, apart from parsing the file.
    pub fit_s: f64,
    pub generations: usize,
    pub evaluations: u64,
    pub node_evals: u64,
    pub node_evals_local_search: u64,
    /// `node_evals` per second of `fit_s`, in billions.
    pub gpops: f64,
    pub r2_train: f64,
    pub r2_test: Option<f64>,
    pub rmse_train: f64,
    pub rmse_test: Option<f64>,
    /// The chosen model as one formula (scaling folded in, simplified).
    pub model: String,
    pub model_length: usize,
    /// The rule that chose it from the front.
    pub selection: &'static str,
    /// Nodes pruned from the chosen member (subtrees that changed nothing).
    pub pruned_nodes: usize,
    pub threads: usize,
    pub seed: u64,
    /// Peak resident memory of the whole run (Linux; absent elsewhere).
    pub peak_memory_bytes: Option<u64>,
    /// Bytes of the columns the fit uses (inputs and target, every row) in the
    /// evolution's precision: the yardstick for `peak_memory_bytes`.
    pub column_bytes: u64,
    /// Accuracy against length over the run, shortest first.
    pub front: Vec<FrontRow>,
    /// How the islands traded, for an island job (absent for one run).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub islands: Option<IslandsReport>,
    /// How the rows were shared, for a data-parallel job (absent otherwise).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub data_parallel: Option<DataParallelReport>,
}

/// How a data-parallel job shared its rows (`regress --distributed data`);
/// `column_bytes` is then every rank's columns together.
#[derive(Clone, Debug, Serialize)]
pub struct DataParallelReport {
    pub ranks: usize,
    /// Training rows each rank held, by rank.
    pub train_rows: Vec<usize>,
    /// Each rank's peak resident memory, by rank (Linux; absent elsewhere).
    pub peak_memory_bytes: Vec<Option<u64>>,
    /// What rank 0 sent through the ranks' collective calls over the whole
    /// job (reading the file, the run, scoring the front): the message
    /// sizes a communication cost is reckoned from.
    pub traffic: crate::shards::Traffic,
}

/// How an island job's islands traded (`regress --distributed islands`):
/// the figures a communication cost is reckoned from.
#[derive(Clone, Debug, Serialize)]
pub struct IslandsReport {
    pub ranks: usize,
    pub migration_interval: usize,
    pub migrants: usize,
    /// Migrations each island took part in.
    pub migrations: usize,
    /// Bytes island 0 sent its neighbour over the run (programs and their
    /// lengths; the others send alike).
    pub bytes_sent: u64,
}

/// One front member as the report shows it.
#[derive(Clone, Debug, Serialize)]
pub struct FrontRow {
    pub length: usize,
    pub mse_train: f64,
    pub mse_test: Option<f64>,
    pub score: f64,
    pub chosen: bool,
    /// Evaluated as written, this gives `mse_train` (full precision).
    pub formula: String,
}

impl RegressionReport {
    /// The report of `fit` over `inputs`, which took `fit_s` seconds of a
    /// command's `wall_s` on `threads` threads with `seed`, its columns
    /// `column_bytes` long.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        fit: &Regression,
        inputs: &[String],
        wall_s: f64,
        fit_s: f64,
        threads: usize,
        seed: u64,
        column_bytes: u64,
    ) -> RegressionReport {
        let summary = &fit.summary;
        RegressionReport {
            wall_s,
            fit_s,
            generations: summary.generations,
            evaluations: summary.evaluations,
            node_evals: summary.node_evals,
            node_evals_local_search: summary.node_evals_local_search,
            gpops: summary.node_evals as f64 / fit_s.max(f64::MIN_POSITIVE) / 1e9,
            r2_train: fit.train_scores.r2,
            r2_test: fit.test_scores.map(|s| s.r2),
            rmse_train: fit.train_scores.rmse,
            rmse_test: fit.test_scores.map(|s| s.rmse),
            model: fit.formula(inputs),
            model_length: fit.model.program.len(),
            selection: fit.selection.name(),
            pruned_nodes: fit.pruned_nodes,
            threads,
            seed,
            peak_memory_bytes: peak_memory_bytes(),
            column_bytes,
            front: fit
                .front
                .iter()
                .enumerate()
                .map(|(i, e)| FrontRow {
                    length: e.length,
                    mse_train: e.mse_train,
                    mse_test: e.mse_test,
                    score: e.score,
                    chosen: i == fit.chosen,
                    formula: e.formula_text(inputs),
                })
                .collect(),
            islands: None,
            data_parallel: None,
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
