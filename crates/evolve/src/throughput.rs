//! A whole run's node throughput beside the interpreter's on the same work:
//! the run is timed, run again with every evaluated program recorded (the
//! same seed evolves the same programs), and the interpreter alone is timed
//! on those programs over the same rows. What the run spends outside the
//! interpreter (selection, variation, fitness sums, pole checks, local
//! search, bookkeeping) is the gap between the two.

use std::time::Instant;

use gpcal_vm::timing::measure;
use gpcal_vm::{Dataset, Real, ValidProgram};

use crate::algorithm::{EngineError, RunSummary, run};
use crate::config::{Config, ConfigError};
use crate::evaluation::program_log::ProgramLog;

/// What [`measure_run`] found.
#[derive(Clone, Debug)]
pub struct RunThroughput {
    /// Wall time of the fastest whole run (s).
    pub run_seconds: f64,
    /// Program length x rows over the run's evaluations (local search not counted).
    pub node_evals: u64,
    /// The same over the local search's evaluations.
    pub node_evals_local_search: u64,
    /// Programs the run evaluated.
    pub programs: usize,
    /// The interpreter's fastest pass over all of them (s).
    pub vm_seconds: f64,
    pub summary: RunSummary,
}

impl RunThroughput {
    /// The run's node evaluations per second, in billions.
    pub fn run_gpops(&self) -> f64 {
        self.node_evals as f64 / self.run_seconds / 1e9
    }

    /// The interpreter's, on the same programs and rows.
    pub fn vm_gpops(&self) -> f64 {
        self.node_evals as f64 / self.vm_seconds / 1e9
    }

    /// The run's throughput as a share of the interpreter's.
    pub fn share(&self) -> f64 {
        self.vm_seconds / self.run_seconds
    }
}

/// Times `repeats` runs of `config` on `data` (the fastest counts), then the
/// interpreter on every program the run evaluated (fastest of `repeats`
/// passes), on the current rayon pool. Runs that score sampled rows are
/// refused: their programs were not evaluated on `data`.
pub fn measure_run<T: Real + Into<f64>>(
    config: &Config,
    data: &Dataset<T>,
    target: &[T],
    repeats: usize,
) -> Result<RunThroughput, EngineError> {
    if config.sample_rows.is_some() {
        return Err(ConfigError {
            field: "sample_rows",
            message: "a run on sampled rows cannot be replayed on the whole data".into(),
        }
        .into());
    }
    let quiet = Config {
        program_log: None,
        ..config.clone()
    };
    let mut fastest = f64::INFINITY;
    let mut summary = None;
    for _ in 0..repeats.max(1) {
        let started = Instant::now();
        let done = run(&quiet, data, target)?;
        fastest = fastest.min(started.elapsed().as_secs_f64());
        summary = Some(done);
    }
    let summary = summary.expect("at least one run");
    let log = ProgramLog::default();
    let logged = Config {
        program_log: Some(log.clone()),
        ..config.clone()
    };
    run(&logged, data, target)?;
    let programs: Vec<ValidProgram> = log
        .take()
        .into_iter()
        .map(|p| ValidProgram::new(p, data.num_vars()))
        .collect::<Result<_, _>>()?;
    let vm = measure(&programs, data, repeats);
    Ok(RunThroughput {
        run_seconds: fastest,
        node_evals: summary.node_evals,
        node_evals_local_search: summary.node_evals_local_search,
        programs: programs.len(),
        vm_seconds: vm.seconds,
        summary,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::primitives::PrimitiveSet;
    use gpcal_vm::Op;

    #[test]
    fn the_interpreter_is_timed_on_exactly_the_runs_evaluations() {
        let x: Vec<f64> = (0..300).map(|i| i as f64 / 100.0 - 1.5).collect();
        let y: Vec<f64> = x.iter().map(|v| v * v * v - v).collect();
        let data = Dataset::from_columns(vec!["x".into()], vec![x]).unwrap();
        let mut config = Config::regression(PrimitiveSet::new(&[Op::Add, Op::Mul, Op::Div], 1));
        config.population_size = 40;
        config.generations = 3;
        let measured = measure_run(&config, &data, &y, 1).unwrap();
        // Generation 0 and three of children (keep-best scores only children).
        assert_eq!(measured.programs, 40 * 4);
        assert_eq!(measured.summary.evaluations, 160);
        // The logged run evaluated what the timed one did: the same nodes.
        let log = ProgramLog::default();
        let logged = Config {
            program_log: Some(log.clone()),
            ..config.clone()
        };
        let again = run(&logged, &data, &y).unwrap();
        let nodes: u64 = log.take().iter().map(|p| p.len() as u64 * 300).sum();
        assert_eq!(nodes, measured.node_evals);
        assert_eq!(again.best.program, measured.summary.best.program);
        assert_eq!(again.history, measured.summary.history);
        assert!(measured.run_seconds > 0.0 && measured.vm_seconds > 0.0);
    }

    #[test]
    fn sampled_runs_are_refused() {
        let data = Dataset::from_columns(vec!["x".into()], vec![vec![1.0; 30]]).unwrap();
        let mut config = Config::regression(PrimitiveSet::new(&[Op::Add], 1));
        config.sample_rows = Some(10);
        let e = measure_run(&config, &data, &[0.0; 30], 1).unwrap_err();
        assert!(e.to_string().contains("sample_rows"), "{e}");
    }
}
