//! The algorithm: start a run (or resume one from a checkpoint), step one
//! generation at a time, stop on the first criterion met; reproducible for
//! any thread count because every random draw comes from a stream named by
//! (seed, generation, index).

use gpcal_vm::{Dataset, Program, ProgramError, Real};
use rayon::prelude::*;
use thiserror::Error;

use crate::breeding::breed;
use crate::config::{Config, ConfigError, Replacement};
use crate::evaluation::evaluator::Evaluator;
use crate::front::ParetoFront;
use crate::individual::{Individual, ranking};
use crate::local_search::stage::Search;
use crate::operators::creator;
use crate::operators::selection::Rank;
use crate::persistence::run_settings::{differences, run_settings};
use crate::primitives::Limits;
use crate::reinsertion::{keep_best, steady_state_insert};
use crate::shards::Shard;
use crate::streams::individual_rng;

/// Per-generation figures.
#[derive(Clone, Debug, PartialEq)]
pub struct GenerationStats {
    pub generation: usize,
    pub best_fitness: f64,
    pub mean_length: f64,
}

/// What a run produced.
#[derive(Clone, Debug)]
pub struct RunSummary {
    pub best: Individual,
    pub generations: usize,
    pub evaluations: u64,
    /// Sum of program length x rows over every evaluation.
    pub node_evals: u64,
    /// The same, over the local search's evaluations (values and derivatives).
    pub node_evals_local_search: u64,
    pub history: Vec<GenerationStats>,
    /// Accuracy against length over the whole run.
    pub front: ParetoFront,
}

#[derive(Debug, Error)]
pub enum EngineError {
    #[error("population size must be at least 1")]
    EmptyPopulation,
    #[error(transparent)]
    Config(#[from] ConfigError),
    #[error("the target has {target} values but the dataset has {rows} rows")]
    TargetLength { target: usize, rows: usize },
    #[error("the dataset has no rows")]
    NoRows,
    #[error("an operator produced an invalid program: {0} (a bug; please report it)")]
    InvalidProgram(#[from] ProgramError),
    #[error("evaluation failed: {0}")]
    Evaluation(#[from] gpcal_vm::EvalError),
    #[error("cannot resume: {0}")]
    Resume(String),
    #[error("{0}")]
    Observer(String),
    #[error("migration: {0}")]
    Migration(String),
    #[error("{0}")]
    Shards(String),
}

/// Everything a run needs to go on from the start of a generation: the scored
/// population, the front and history so far, and the counters. Random streams
/// are derived from (seed, generation, index), so nothing else is needed for a
/// resumed run to end exactly where the uninterrupted one would.
#[derive(Clone, Debug, PartialEq)]
pub struct RunState {
    pub seed: u64,
    pub generation: usize,
    pub population: Vec<Individual>,
    pub front: ParetoFront,
    pub history: Vec<GenerationStats>,
    pub evaluations: u64,
    pub node_evals: u64,
    pub node_evals_local_search: u64,
    /// The run's settings and data digest ([`run_settings`]): a resume
    /// refuses a checkpoint whose settings differ, naming them. Empty in
    /// version 1 checkpoints, which are resumed unchecked.
    pub settings: Vec<(String, String)>,
}

/// Evolve programs predicting `target` from `data`.
pub fn run<T: Real + Into<f64>>(
    config: &Config,
    data: &Dataset<T>,
    target: &[T],
) -> Result<RunSummary, EngineError> {
    run_resumable(config, data, target, None, &mut |_| Ok(()))
}

/// [`run`], starting from `resume` when given, and showing `observer` the
/// state at the start of every generation (to save checkpoints, report progress).
/// An observer's error stops the run.
pub fn run_resumable<T: Real + Into<f64>>(
    config: &Config,
    data: &Dataset<T>,
    target: &[T],
    resume: Option<RunState>,
    observer: &mut dyn FnMut(&RunState) -> Result<(), String>,
) -> Result<RunSummary, EngineError> {
    run_with(config, data, target, resume, observer, None, None)
}

/// [`run_resumable`] on rows split among ranks: `data` and `target` are
/// this rank's `shard` of them. Every rank runs this together (collective);
/// each evaluates every program on its own rows, the totals over rows are
/// every rank's added exactly, and every rank returns the run the single
/// process makes on all the rows, to the bit, whatever the rank count.
pub fn run_sharded<T: Real + Into<f64>>(
    config: &Config,
    data: &Dataset<T>,
    target: &[T],
    shard: &Shard,
    resume: Option<RunState>,
    observer: &mut dyn FnMut(&RunState) -> Result<(), String>,
) -> Result<RunSummary, EngineError> {
    run_with(config, data, target, resume, observer, None, Some(shard))
}

/// What must hold on this rank before a sharded run's first collective
/// call: the same everywhere or said by every rank.
fn sharded_inputs<T: Real>(data: &Dataset<T>, target: &[T]) -> Result<(), String> {
    if target.len() != data.rows() {
        return Err(format!(
            "the target has {} values but the rank's rows are {}",
            target.len(),
            data.rows()
        ));
    }
    Ok(())
}

/// Every rank's outcome of a local check: `Ok` on every rank when all
/// passed, else the same error on every rank naming the ranks that failed
/// (the first failure's reason). Collective.
pub(crate) fn agree(shard: &Shard, mine: Result<(), String>) -> Result<(), EngineError> {
    let bytes = match &mine {
        Ok(()) => Vec::new(),
        Err(message) => message.as_bytes().to_vec(),
    };
    let all = shard.collective().gather(&bytes);
    let failed: Vec<usize> = (0..all.len()).filter(|&r| !all[r].is_empty()).collect();
    let Some(&first) = failed.first() else {
        return Ok(());
    };
    let ranks: Vec<String> = failed.iter().map(usize::to_string).collect();
    Err(EngineError::Shards(format!(
        "rank{} {}: {}",
        if failed.len() > 1 { "s" } else { "" },
        ranks.join(", "),
        String::from_utf8_lossy(&all[first])
    )))
}

/// [`run_resumable`], exchanging programs with other islands through
/// `migration` when given ([`crate::islands`]).
pub(crate) fn run_with<T: Real + Into<f64>>(
    config: &Config,
    data: &Dataset<T>,
    target: &[T],
    resume: Option<RunState>,
    observer: &mut dyn FnMut(&RunState) -> Result<(), String>,
    mut migration: Option<Migrants<'_>>,
    shard: Option<&Shard>,
) -> Result<RunSummary, EngineError> {
    if let Some(shard) = shard {
        agree(shard, sharded_inputs(data, target))?;
    }
    if config.population_size == 0 {
        return Err(EngineError::EmptyPopulation);
    }
    config.validate()?;
    if shard.map_or(data.rows(), Shard::total_rows) == 0 {
        return Err(EngineError::NoRows);
    }
    if target.len() != data.rows() {
        return Err(EngineError::TargetLength {
            target: target.len(),
            rows: data.rows(),
        });
    }
    let mut run = Run {
        config,
        data,
        target,
        started: std::time::Instant::now(),
        evaluator: Evaluator::new(config, data, target, shard),
        search: Search::new(config, data, target, shard),
        shard,
    };
    let mut settings = match shard {
        Some(shard) => crate::run_settings::run_settings_sharded(config, data, target, shard),
        None => run_settings(config, data, target),
    };
    if let Some(m) = &migration {
        settings.push(migration_setting(m.interval, m.count));
    }
    let mut state = match resume {
        Some(state) => run.resume(state, settings)?,
        None => run.start(settings)?,
    };
    loop {
        state.evaluations = run.evaluator.evaluations;
        state.node_evals = run.evaluator.node_evals;
        state.node_evals_local_search = run.search.node_evals;
        observer(&state).map_err(EngineError::Observer)?;
        let order = ranking(&state.population);
        for &i in &order {
            state.front.offer(&state.population[i]);
        }
        let best = &state.population[order[0]];
        state.history.push(GenerationStats {
            generation: state.generation,
            best_fitness: best.fitness,
            mean_length: state
                .population
                .iter()
                .map(|i| i.program.len())
                .sum::<usize>() as f64
                / config.population_size as f64,
        });
        let mut stop = run.should_stop(state.generation, best.fitness);
        if let Some(shard) = shard {
            // A time limit or a stop seen on one rank stops them all.
            let mut votes = [i64::from(stop)];
            shard.collective().sum(&mut votes);
            stop = votes[0] > 0;
        }
        if let Some(m) = migration.as_mut() {
            stop = m
                .transport
                .agree_to_stop(stop)
                .map_err(EngineError::Migration)?;
        }
        if stop {
            return Ok(RunSummary {
                best: best.clone(),
                generations: state.generation,
                evaluations: run.evaluator.evaluations,
                node_evals: run.evaluator.node_evals,
                node_evals_local_search: run.search.node_evals,
                history: state.history,
                front: state.front,
            });
        }
        state.generation += 1;
        let parents = std::mem::take(&mut state.population);
        state.population = run.step(parents, &order, state.generation as u64)?;
        // After the step, so the next checkpoint holds the arrivals and a
        // resumed run does not migrate twice.
        if let Some(m) = migration.as_mut()
            && state.generation.is_multiple_of(m.interval)
        {
            run.migrate(&mut state, m.count, &mut *m.transport)?;
        }
    }
}

/// Whether checkpoint `state` is of the run that `config` on data with
/// `num_vars` variables and run `settings` ([`run_settings`]) makes: the same
/// seed, population, settings and data, and programs this run could make.
pub(crate) fn check_resume(
    config: &Config,
    num_vars: usize,
    settings: &[(String, String)],
    state: &RunState,
) -> Result<(), EngineError> {
    let n = config.population_size;
    if state.seed != config.seed || state.population.len() != n {
        return Err(EngineError::Resume(format!(
            "the checkpoint is of a run with seed {} and population {}, this run has seed {} and population {n}",
            state.seed,
            state.population.len(),
            config.seed
        )));
    }
    if !state.settings.is_empty() {
        let changed = differences(&state.settings, settings);
        if !changed.is_empty() {
            return Err(EngineError::Resume(format!(
                "the checkpoint is of a run with other settings or data ({}); resume with those it was started with",
                changed.join("; ")
            )));
        }
    }
    // The settings are the file's word; the programs must also fit the
    // data and the limits, or a damaged file would reach the operators.
    let members = state.population.iter().chain(state.front.members());
    for (i, member) in members.enumerate() {
        fits_the_run(&member.program, num_vars, &config.limits)
            .map_err(|reason| EngineError::Resume(format!("checkpoint program {i}: {reason}")))?;
    }
    Ok(())
}

/// The run settings entry of an island's trading: an island resumes only
/// into the trading it was checkpointed under.
pub(crate) fn migration_setting(interval: usize, count: usize) -> (String, String) {
    (
        "migration".into(),
        format!("every {interval} generations, {count} programs"),
    )
}

/// How an island trades programs: every `interval` generations its best
/// `count` leave through `transport`, and what arrives replaces its worst.
pub(crate) struct Migrants<'a> {
    pub interval: usize,
    pub count: usize,
    pub transport: &'a mut dyn crate::islands::Migration,
}

/// One run's data and the parts that keep state between generations.
struct Run<'a, T> {
    config: &'a Config,
    data: &'a Dataset<T>,
    target: &'a [T],
    started: std::time::Instant,
    evaluator: Evaluator<T>,
    search: Search<'a, T>,
    /// This rank's share of the rows in a data-parallel run.
    shard: Option<&'a Shard<'a>>,
}

impl<T: Real + Into<f64>> Run<'_, T> {
    /// Generation 0: every program from its own stream, improved and scored.
    fn start(&mut self, settings: Vec<(String, String)>) -> Result<RunState, EngineError> {
        let config = self.config;
        let programs: Vec<Program> = (0..config.population_size)
            .into_par_iter()
            .map(|i| {
                creator::initial(
                    &mut individual_rng(config.seed, 0, i as u64),
                    &config.set,
                    &config.limits,
                    config.initialisation,
                    i,
                )
            })
            .collect();
        let programs = self.search.improve(config, programs, 0, 0, self.shard)?;
        let population =
            self.evaluator
                .score(config, self.data, self.target, programs, 0, self.shard)?;
        Ok(RunState {
            seed: config.seed,
            generation: 0,
            population,
            front: ParetoFront::new(),
            // Grown as the run goes: a huge generation count is a budget, not a size.
            history: Vec::with_capacity(config.generations.min(1 << 16) + 1),
            evaluations: 0,
            node_evals: 0,
            node_evals_local_search: 0,
            settings,
        })
    }

    /// A checkpoint's state, once [`check_resume`] shows it is of this run.
    fn resume(
        &mut self,
        state: RunState,
        settings: Vec<(String, String)>,
    ) -> Result<RunState, EngineError> {
        check_resume(self.config, self.data.num_vars(), &settings, &state)?;
        self.evaluator.evaluations = state.evaluations;
        self.evaluator.node_evals = state.node_evals;
        self.search.node_evals = state.node_evals_local_search;
        Ok(RunState { settings, ..state })
    }

    /// Sends `state`'s best `count` programs through `transport` and puts
    /// the arrivals, scored on this island's rows, in place of its worst.
    fn migrate(
        &mut self,
        state: &mut RunState,
        count: usize,
        transport: &mut dyn crate::islands::Migration,
    ) -> Result<(), EngineError> {
        let order = ranking(&state.population);
        let leaving = order[..count.min(order.len())]
            .iter()
            .map(|&i| state.population[i].program.clone())
            .collect();
        let arriving = transport
            .exchange(state.generation, leaving)
            .map_err(EngineError::Migration)?;
        if arriving.len() > order.len() {
            return Err(EngineError::Migration(format!(
                "{} programs arrived for a population of {}",
                arriving.len(),
                order.len()
            )));
        }
        // Another island's programs are checked as a checkpoint's are.
        for (i, program) in arriving.iter().enumerate() {
            fits_the_run(program, self.data.num_vars(), &self.config.limits).map_err(|reason| {
                EngineError::Migration(format!("arriving program {i}: {reason}"))
            })?;
        }
        let scored = self.evaluator.score(
            self.config,
            self.data,
            self.target,
            arriving,
            state.generation as u64,
            self.shard,
        )?;
        for (&slot, individual) in order.iter().rev().zip(scored) {
            state.population[slot] = individual;
        }
        Ok(())
    }

    /// Whether the run ends at `generation`, whose best fitness is `best`:
    /// the generation count, the target fitness, the evaluation budget (the
    /// next generation would exceed it), the time limit or a raised stop.
    fn should_stop(&self, generation: usize, best: f64) -> bool {
        let config = self.config;
        let n = config.population_size as u64;
        generation >= config.generations
            || config.target_fitness.is_some_and(|t| best <= t)
            || config
                .max_evaluations
                .is_some_and(|budget| self.evaluator.evaluations.saturating_add(n) > budget)
            || config
                .time_limit
                .is_some_and(|limit| self.started.elapsed() >= limit)
            || config.stop.raised()
    }

    /// The population of `generation` from its parents (ranked best first
    /// by `order`) under the configured replacement.
    fn step(
        &mut self,
        population: Vec<Individual>,
        order: &[usize],
        generation: u64,
    ) -> Result<Vec<Individual>, EngineError> {
        let config = self.config;
        let ranks: Vec<Rank> = population
            .iter()
            .map(|i| Rank {
                fitness: i.fitness,
                length: i.program.len(),
            })
            .collect();
        if config.replacement != Replacement::Generational {
            let (parents, children) =
                self.children_beside_parents(population, &ranks, generation)?;
            return Ok(match config.replacement {
                Replacement::KeepBest => keep_best(parents, children),
                _ => steady_state_insert(config, parents, children, generation),
            });
        }
        let n = config.population_size;
        let elites = config.elitism.min(n);
        let programs: Vec<Program> = (0..n)
            .into_par_iter()
            .map(|i| {
                if i < elites {
                    return population[order[i]].program.clone();
                }
                breed(config, &population, &ranks, generation, i as u64)
            })
            .collect();
        let programs = self
            .search
            .improve(config, programs, generation, elites, self.shard)?;
        self.evaluator.score(
            config,
            self.data,
            self.target,
            programs,
            generation,
            self.shard,
        )
    }

    /// A full batch of children for keep-best and steady-state replacement,
    /// bred in parallel from the same parents, and the parents, both scored on
    /// the same rows (with `sample_rows` the parents are scored again on this
    /// generation's).
    fn children_beside_parents(
        &mut self,
        population: Vec<Individual>,
        ranks: &[Rank],
        generation: u64,
    ) -> Result<(Vec<Individual>, Vec<Individual>), EngineError> {
        let (config, data, target) = (self.config, self.data, self.target);
        let n = population.len();
        let children: Vec<Program> = (0..n)
            .into_par_iter()
            .map(|i| breed(config, &population, ranks, generation, i as u64))
            .collect();
        let children = self
            .search
            .improve(config, children, generation, 0, self.shard)?;
        if config.sample_rows.is_none() {
            let children = self
                .evaluator
                .score(config, data, target, children, generation, self.shard)?;
            return Ok((population, children));
        }
        let parents = population.into_iter().map(|i| i.program);
        let everyone = parents.chain(children).collect();
        let mut all = self
            .evaluator
            .score(config, data, target, everyone, generation, self.shard)?;
        let children = all.split_off(n);
        Ok((all, children))
    }
}

/// Whether a program read from a checkpoint is one this run could have made:
/// valid for `num_vars` inputs and within `limits`.
fn fits_the_run(program: &Program, num_vars: usize, limits: &Limits) -> Result<(), String> {
    program.validate(num_vars).map_err(|e| e.to_string())?;
    let (length, depth) = (program.len(), gpcal_vm::structure::depth(&program.code));
    if length > limits.max_length || depth > limits.max_depth {
        return Err(format!(
            "length {length} and depth {depth} exceed the run's limits"
        ));
    }
    Ok(())
}
