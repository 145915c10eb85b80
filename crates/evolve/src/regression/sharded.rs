//! Symbolic regression on rows split among ranks (`gpcal regress
//! --distributed data` under MPI): each rank reads only its share of the
//! CSV's rows, the rows move so every rank holds whole chunks of the
//! training (and test) rows, and the fit, the front's scores and the chosen
//! model are every rank's the single process's on the whole file, to the bit.

use std::path::Path;

use gpcal_table::parts::{read_table_part, table_part};
use gpcal_vm::{Dataset, Real};

use super::ProblemError;
use super::fit::{FitError, Regression};
use super::front::{ModelChoice, Scorer};
use super::problem::{Problem, ProblemSpec, input_names_with, used_columns};
use super::report::DataParallelReport;
use crate::algorithm::{EngineError, RunState, run_sharded};
use crate::config::Config;
use crate::model::Model;
use crate::shards::{Collective, Shard, rebalance};

/// One rank's share of a regression problem read from a file.
pub struct ProblemShard<T> {
    /// This rank's training (and test) rows as a problem, each part whole
    /// chunks of every rank's; its names, text columns, dropped lines and
    /// column bytes are the whole file's.
    pub problem: Problem<T>,
    /// Training rows over every rank.
    pub train_rows: usize,
    /// Test rows over every rank.
    pub test_rows: usize,
}

impl<T: Real> ProblemShard<T> {
    /// How the rows are shared, gathered from every rank for the run
    /// report, with rank 0's `traffic` (collective; every rank returns its
    /// own `traffic` beside the same rest).
    pub fn data_parallel_report(
        &self,
        collective: &dyn Collective,
        traffic: crate::shards::Traffic,
    ) -> DataParallelReport {
        let memory = collective.gather(&super::peak_memory_bytes().unwrap_or(0).to_le_bytes());
        DataParallelReport {
            ranks: collective.ranks(),
            train_rows: counts(collective, self.problem.train.rows()),
            peak_memory_bytes: memory
                .iter()
                .map(|b| Some(u64::from_le_bytes(b[..8].try_into().expect("a byte count"))))
                .map(|m| m.filter(|&m| m > 0))
                .collect(),
            traffic,
        }
    }
}

/// This rank's share of the problem `spec` describes in the CSV file at
/// `path`, each rank reading only its part of the rows. Collective: every
/// rank calls it; an error on any rank is every rank's (naming the rank when
/// not all failed alike). A random holdout is refused (no rank holds the
/// rows it would draw from); test rows are a range.
pub fn read_problem_shard<T: Real + Into<f64>>(
    path: &Path,
    spec: &ProblemSpec,
    collective: &dyn Collective,
) -> Result<ProblemShard<T>, ProblemError> {
    let (rank, ranks) = (collective.rank(), collective.ranks());
    let part = agreed(
        collective,
        table_part(path, rank, ranks).map_err(Into::into),
    )?;
    let lines = counts(collective, part.lines);
    let lines_before = 1 + lines[..rank].iter().sum::<usize>();
    let table = read_table_part::<T>(path, &part, lines_before, &[]).map_err(Into::into);
    let table = agreed(collective, table)?;
    let where_ = path.display().to_string();
    if counts(collective, table.rows()).iter().sum::<usize>() == 0 {
        return Err(gpcal_table::TableError::NoRows {
            path: path.to_owned(),
        }
        .into());
    }
    // A column is numeric when it is on every rank.
    let flags: Vec<u8> = (0..table.names().len())
        .map(|k| u8::from(table.is_numeric(k)))
        .collect();
    let all = collective.gather(&flags);
    let numeric = |k: usize| all.iter().all(|f| f[k] == 1);
    let target_index = table.find(&spec.target)?;
    let (inputs, text_columns) = input_names_with(table.names(), numeric, spec, target_index)?;
    let (input_indices, used) = used_columns(&table, &inputs, target_index)?;
    let cells = spec.cells();
    agreed(
        collective,
        table.check_all(&used, cells).map_err(Into::into),
    )?;
    let keep = table.finite_rows(&used);
    let dropped: Vec<usize> = (0..table.rows()).filter(|&r| !keep[r]).collect();
    let dropped_lines = gather_lines(collective, &dropped, |r| table.line_of(r));
    let kept = counts(collective, table.rows() - dropped.len());
    let total_kept: usize = kept.iter().sum();
    if total_kept == 0 {
        return Err(ProblemError::new(
            "drop_invalid",
            format!("{where_}: every row has an empty, NaN, infinite or out-of-range cell"),
        ));
    }
    let (train_ranges, test_range) = spec.split.ranges(total_kept)?;
    let kept_before: usize = kept[..rank].iter().sum();
    // This rank's kept rows by global index, and which part each goes to.
    let local_kept: Vec<usize> = (0..table.rows()).filter(|&r| keep[r]).collect();
    let global = |i: usize| kept_before + i;
    let in_train = |g: usize| train_ranges.iter().any(|r| r.contains(&g));
    let train_local: Vec<usize> = (0..local_kept.len())
        .filter(|&i| in_train(global(i)))
        .collect();
    let test_local: Vec<usize> = (0..local_kept.len())
        .filter(|&i| test_range.contains(&global(i)))
        .collect();
    let mut table = table;
    let mut train_columns = Vec::with_capacity(inputs.len());
    let mut test_columns = Vec::with_capacity(inputs.len());
    let mut take = |k: usize| -> Result<(Vec<T>, Vec<T>), ProblemError> {
        let column = table.take_column(k, cells)?;
        let pick = |rows: &[usize]| rows.iter().map(|&i| column[local_kept[i]]).collect();
        Ok((pick(&train_local), pick(&test_local)))
    };
    let (train_target, test_target) = take(target_index)?;
    for &k in &input_indices {
        let (train, test) = take(k)?;
        train_columns.push(train);
        test_columns.push(test);
    }
    drop(table);
    let dataset = |columns| {
        Dataset::from_columns(inputs.clone(), columns)
            .expect("distinct input names and equal columns")
    };
    let (train, train_target) = rebalance(collective, &dataset(train_columns), &train_target);
    let (test, test_target) = rebalance(collective, &dataset(test_columns), &test_target);
    let train_shard =
        Shard::new(train.rows(), collective).map_err(|e| ProblemError::Data(e.to_string()))?;
    let [(lo, hi)] = train_shard.column_ranges(std::slice::from_ref(&train_target))[..] else {
        unreachable!("one column's range")
    };
    if lo == hi {
        return Err(ProblemError::Data(format!(
            "{where_}: the target `{}` is constant on the training rows; there is nothing to fit",
            spec.target
        )));
    }
    let train_rows = train_shard.total_rows();
    let test_rows = test_range.len();
    Ok(ProblemShard {
        problem: Problem {
            target: spec.target.clone(),
            train,
            train_target,
            test: (test_rows > 0).then_some((test, test_target)),
            column_bytes: (total_kept * (inputs.len() + 1) * std::mem::size_of::<T>()) as u64,
            inputs,
            text_columns,
            dropped_lines,
        },
        train_rows,
        test_rows,
    })
}

/// [`super::fit`] of a [`ProblemShard`]: the run over every rank's rows
/// ([`run_sharded`]), the front scored on every rank's training and test
/// rows. Collective; every rank returns the same regression, the single
/// process's on the whole file.
pub fn fit_sharded<T: Real + Into<f64>>(
    shard: &ProblemShard<T>,
    collective: &dyn Collective,
    config: &Config,
    choice: impl Into<ModelChoice>,
    resume: Option<RunState>,
    observer: &mut dyn FnMut(&RunState) -> Result<(), String>,
) -> Result<Regression, FitError> {
    let problem = &shard.problem;
    let shard_of =
        |rows: usize| Shard::new(rows, collective).map_err(|e| EngineError::Shards(e.to_string()));
    let train = shard_of(problem.train.rows())?;
    let summary = run_sharded(
        config,
        &problem.train,
        &problem.train_target,
        &train,
        resume,
        observer,
    )?;
    let on_train = |m: &Model| m.score_sharded(&problem.train, &problem.train_target, &train);
    let test = match &problem.test {
        Some((data, target)) => Some((data, target, shard_of(data.rows())?)),
        None => None,
    };
    let on_test = test
        .as_ref()
        .map(|(data, target, shard)| move |m: &Model| m.score_sharded(data, target, shard));
    Regression::scored_by(
        summary,
        choice.into(),
        &on_train,
        on_test.as_ref().map(|f| f as &Scorer),
    )
}

/// Every rank's `mine`, in rank order.
fn counts(collective: &dyn Collective, mine: usize) -> Vec<usize> {
    collective
        .gather(&(mine as u64).to_le_bytes())
        .iter()
        .map(|b| u64::from_le_bytes(b[..8].try_into().expect("a count")) as usize)
        .collect()
}

/// The file lines of every rank's rows `rows` (`line` gives a row's), in rank order.
fn gather_lines(
    collective: &dyn Collective,
    rows: &[usize],
    line: impl Fn(usize) -> usize,
) -> Vec<usize> {
    let bytes: Vec<u8> = rows
        .iter()
        .flat_map(|&r| (line(r) as u64).to_le_bytes())
        .collect();
    collective
        .gather(&bytes)
        .iter()
        .flat_map(|part| part.chunks_exact(8))
        .map(|b| u64::from_le_bytes(b.try_into().expect("eight bytes")) as usize)
        .collect()
}

/// `mine` when every rank's step succeeded; else every rank's error: its
/// own when every rank failed alike, otherwise the first failed rank's,
/// named by rank. Collective.
fn agreed<X>(
    collective: &dyn Collective,
    mine: Result<X, ProblemError>,
) -> Result<X, ProblemError> {
    let message = mine
        .as_ref()
        .err()
        .map(ToString::to_string)
        .unwrap_or_default();
    let all = collective.gather(message.as_bytes());
    let failed: Vec<usize> = (0..all.len()).filter(|&r| !all[r].is_empty()).collect();
    let Some(&first) = failed.first() else {
        return mine;
    };
    if failed.len() == all.len() && all.iter().all(|m| *m == all[0]) {
        return mine;
    }
    Err(ProblemError::Data(format!(
        "rank {first}: {}",
        String::from_utf8_lossy(&all[first])
    )))
}
