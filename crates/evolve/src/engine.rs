//! The generational loop: tournament selection, elitism, crossover and mutation,
//! parallel evaluation; reproducible for any thread count.

use std::cmp::Ordering;

use gpcal_vm::population::{PopulationScratch, evaluate_population_with};
use gpcal_vm::{Dataset, Program, ProgramError, Real, ValidProgram};
use rand::RngExt;
use rayon::prelude::*;
use thiserror::Error;

use crate::creator::Initialisation;
use crate::fitness::{Metric, TargetStats, evaluate_with};
use crate::front::ParetoFront;
use crate::intervals::{Interval, column_ranges, free_of_poles};
use crate::local_search::{LocalSearch, SearchScratch, optimise_constants_in};
use crate::primitives::{Limits, PrimitiveSet};
use crate::run_settings::{differences, run_settings};
use crate::sampled_poles::{PolePoints, PoleScratch};
use crate::selection::{Rank, tournament};
use crate::streams::individual_rng;
use crate::{creator, crossover, mutation};

/// Settings of one run.
#[derive(Clone, Debug)]
pub struct Config {
    pub set: PrimitiveSet,
    pub limits: Limits,
    pub population_size: usize,
    pub generations: usize,
    pub tournament_size: usize,
    /// The best `elitism` individuals pass unchanged into the next generation.
    pub elitism: usize,
    pub crossover_probability: f64,
    /// Probability that a child is mutated (by one of `mutations`).
    pub mutation_probability: f64,
    /// The mutations a mutated child is given one of, drawn uniformly (in
    /// [`Mutation::ALL`]'s order, so the set, not how it was listed, decides
    /// the run); empty: none.
    pub mutations: Vec<Mutation>,
    pub metric: Metric,
    pub linear_scaling: bool,
    pub seed: u64,
    /// Stop once the best fitness is at or below this.
    pub target_fitness: Option<f64>,
    /// Stop before a generation that would take the evaluation count past this.
    pub max_evaluations: Option<u64>,
    /// Stop after this much wall-clock time (checked between generations). The
    /// only setting that makes a run depend on the machine's speed.
    pub time_limit: Option<std::time::Duration>,
    /// Levenberg-Marquardt on the constants of new individuals (Lamarckian).
    pub local_search: Option<LocalSearch>,
    /// Score each generation on this many rows drawn afresh (seeded by the
    /// generation), instead of every row: large data at a fraction of the cost.
    pub sample_rows: Option<usize>,
    pub replacement: Replacement,
    /// How generation 0 is built.
    pub initialisation: Initialisation,
    /// Give the worst fitness to programs with a pole inside the box the
    /// data spans: protected division answers there with values no row checked.
    pub pole_check: PoleCheck,
}

impl Config {
    /// Defaults in the spirit of Koza's and Operon's: population 1000, 20
    /// generations, tournament 5, crossover 0.9, mutation 0.25, elitism 1, MSE
    /// with linear scaling.
    pub fn new(set: PrimitiveSet, limits: Limits) -> Self {
        Config {
            set,
            limits,
            population_size: 1000,
            generations: 20,
            tournament_size: 5,
            elitism: 1,
            crossover_probability: 0.9,
            mutation_probability: 0.25,
            mutations: Mutation::ALL.to_vec(),
            metric: Metric::Mse,
            linear_scaling: true,
            seed: 1,
            target_fitness: None,
            max_evaluations: None,
            time_limit: None,
            local_search: None,
            sample_rows: None,
            replacement: Replacement::Generational,
            initialisation: Initialisation::RampedHalfAndHalf,
            pole_check: PoleCheck::Off,
        }
    }
}

/// Most Levenberg-Marquardt iterations per program: they converge in tens,
/// and each iteration costs a pass over the rows for every new individual,
/// so more only stalls the run.
pub const MAX_LOCAL_SEARCH_ITERATIONS: usize = 10_000;

/// A setting that cannot make a run: which (by its parameter name, as the
/// command line and the Python package spell it, `max_length`) and why.
#[derive(Clone, Debug, PartialEq, Eq, Error)]
#[error("{field}: {message}")]
pub struct ConfigError {
    pub field: &'static str,
    pub message: String,
}

impl Config {
    /// Memory the population takes at most (bytes): parents and children at
    /// their longest, with their constants and scores. For refusing a run that
    /// cannot fit before it starts.
    pub fn population_bytes(&self) -> u128 {
        let program = self.limits.max_length as u128 * (6 + 8) + 128;
        2 * self.population_size as u128 * program
    }

    /// Whether the settings make a run that can do what they say; else what is wrong.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let fail = |field: &'static str, message: String| Err(ConfigError { field, message });
        let n = self.population_size;
        if n == 0 {
            return fail("population", "must be at least 1".into());
        }
        if !(1..=n).contains(&self.tournament_size) {
            return fail(
                "tournament",
                format!(
                    "must be 1 to the population size {n}, got {}",
                    self.tournament_size
                ),
            );
        }
        for (field, p) in [
            ("crossover_probability", self.crossover_probability),
            ("mutation_probability", self.mutation_probability),
        ] {
            if !(0.0..=1.0).contains(&p) {
                return fail(field, format!("must be in [0, 1], got {p}"));
            }
        }
        if let Some(search) = &self.local_search
            && search.iterations > MAX_LOCAL_SEARCH_ITERATIONS
        {
            return fail(
                "local_search_iterations",
                format!(
                    "must be at most {MAX_LOCAL_SEARCH_ITERATIONS}, got {}",
                    search.iterations
                ),
            );
        }
        if let Some(search) = &self.local_search
            && !(0.0..=1.0).contains(&search.probability)
        {
            return fail(
                "local_search_probability",
                format!("must be in [0, 1], got {}", search.probability),
            );
        }
        if !(1..=gpcal_vm::MAX_LENGTH).contains(&self.limits.max_length) {
            return fail(
                "max_length",
                format!("must be 1 to {}", gpcal_vm::MAX_LENGTH),
            );
        }
        // A program's stack is never deeper than its tree, so this bound is what
        // lets every program the operators make pass the VM's validation.
        if !(1..=gpcal_vm::MAX_STACK_DEPTH).contains(&self.limits.max_depth) {
            return fail(
                "max_depth",
                format!(
                    "must be 1 to {} (the VM's stack)",
                    gpcal_vm::MAX_STACK_DEPTH
                ),
            );
        }
        if let Some(budget) = self.max_evaluations
            && budget < n as u64
        {
            return fail(
                "max_evaluations",
                format!(
                    "{budget} is below the population size {n}: generation 0 alone evaluates every individual"
                ),
            );
        }
        if self.sample_rows == Some(0) {
            return fail("sample_rows", "must be at least 1".into());
        }
        if self.target_fitness.is_some_and(f64::is_nan) {
            return fail("target_fitness", "is NaN".into());
        }
        Ok(())
    }
}

/// A mutation operator ([`crate::mutation`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Mutation {
    /// A random subtree replaced by a new one.
    Subtree,
    /// One node changed in place.
    Point,
    /// The program becomes one of its subtrees.
    Hoist,
    /// A function placed above a subtree.
    Insert,
    /// A function node gives way to one of its arguments.
    Remove,
    /// Every constant perturbed by up to 10 % (+0.1).
    Constant,
}

impl Mutation {
    pub const ALL: [Mutation; 6] = [
        Mutation::Subtree,
        Mutation::Point,
        Mutation::Hoist,
        Mutation::Insert,
        Mutation::Remove,
        Mutation::Constant,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Mutation::Subtree => "subtree",
            Mutation::Point => "point",
            Mutation::Hoist => "hoist",
            Mutation::Insert => "insert",
            Mutation::Remove => "remove",
            Mutation::Constant => "constant",
        }
    }

    /// The mutation called `name` ([`Mutation::name`]).
    pub fn parse(name: &str) -> Option<Mutation> {
        Mutation::ALL.into_iter().find(|m| m.name() == name)
    }

    /// `names` as a set in [`Mutation::ALL`]'s order, or the first unknown name.
    pub fn parse_set<'a>(
        names: impl IntoIterator<Item = &'a str>,
    ) -> Result<Vec<Mutation>, String> {
        let mut set = Vec::new();
        for name in names {
            set.push(Mutation::parse(name).ok_or_else(|| name.to_string())?);
        }
        set.sort();
        set.dedup();
        Ok(set)
    }
}

/// A scored program.
#[derive(Clone, Debug, PartialEq)]
pub struct Individual {
    pub program: Program,
    /// Lower is better (see [`Metric`]).
    pub fitness: f64,
    /// Linear scaling `(slope, intercept)` applied to the program's output.
    pub scaling: (f64, f64),
}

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
    if config.population_size == 0 {
        return Err(EngineError::EmptyPopulation);
    }
    config.validate()?;
    if data.rows() == 0 {
        return Err(EngineError::NoRows);
    }
    if target.len() != data.rows() {
        return Err(EngineError::TargetLength {
            target: target.len(),
            rows: data.rows(),
        });
    }
    let n = config.population_size;
    let started = std::time::Instant::now();
    let mut evaluator = Evaluator {
        scratch: PopulationScratch::new(),
        evaluations: 0,
        node_evals: 0,
        poles: match config.pole_check {
            PoleCheck::Off => Poles::Off,
            PoleCheck::Box => Poles::Box(column_ranges(data.columns())),
            PoleCheck::Sample => Poles::Sample(PolePoints::new(data)),
        },
    };
    let mut search = Search::new(config, data, target);
    let mut settings = run_settings(config, data, target);
    let (mut population, mut generation, mut front, mut history) = match resume {
        Some(state) => {
            if state.seed != config.seed || state.population.len() != n {
                return Err(EngineError::Resume(format!(
                    "the checkpoint is of a run with seed {} and population {}, this run has seed {} and population {n}",
                    state.seed,
                    state.population.len(),
                    config.seed
                )));
            }
            if !state.settings.is_empty() {
                let changed = differences(&state.settings, &settings);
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
                fits_the_run(&member.program, data.num_vars(), &config.limits).map_err(
                    |reason| EngineError::Resume(format!("checkpoint program {i}: {reason}")),
                )?;
            }
            evaluator.evaluations = state.evaluations;
            evaluator.node_evals = state.node_evals;
            search.node_evals = state.node_evals_local_search;
            (
                state.population,
                state.generation,
                state.front,
                state.history,
            )
        }
        None => {
            let programs: Vec<Program> = (0..n)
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
            let programs = search.improve(config, programs, 0, 0)?;
            let population = evaluator.score(config, data, target, programs, 0)?;
            (
                population,
                0,
                ParetoFront::new(),
                // Grown as the run goes: a huge generation count is a budget, not a size.
                Vec::with_capacity(config.generations.min(1 << 16) + 1),
            )
        }
    };
    loop {
        let state = RunState {
            seed: config.seed,
            generation,
            population,
            front,
            history,
            evaluations: evaluator.evaluations,
            node_evals: evaluator.node_evals,
            node_evals_local_search: search.node_evals,
            settings,
        };
        observer(&state).map_err(EngineError::Observer)?;
        RunState {
            population,
            front,
            history,
            settings,
            ..
        } = state;
        let order = ranking(&population);
        for &i in &order {
            front.offer(&population[i]);
        }
        let best = &population[order[0]];
        let mean_length =
            population.iter().map(|i| i.program.len()).sum::<usize>() as f64 / n as f64;
        history.push(GenerationStats {
            generation,
            best_fitness: best.fitness,
            mean_length,
        });
        let reached = config.target_fitness.is_some_and(|t| best.fitness <= t);
        let out_of_evaluations = config
            .max_evaluations
            .is_some_and(|budget| evaluator.evaluations.saturating_add(n as u64) > budget);
        let out_of_time = config
            .time_limit
            .is_some_and(|limit| started.elapsed() >= limit);
        if generation >= config.generations || reached || out_of_evaluations || out_of_time {
            return Ok(RunSummary {
                best: best.clone(),
                generations: generation,
                evaluations: evaluator.evaluations,
                node_evals: evaluator.node_evals,
                node_evals_local_search: search.node_evals,
                history,
                front,
            });
        }
        generation += 1;
        let ranks: Vec<Rank> = population
            .iter()
            .map(|i| Rank {
                fitness: i.fitness,
                length: i.program.len(),
            })
            .collect();
        if config.replacement != Replacement::Generational {
            let (parents, children) = children_beside_parents(
                config,
                data,
                target,
                population,
                &ranks,
                generation as u64,
                &mut evaluator,
                &mut search,
            )?;
            population = match config.replacement {
                Replacement::KeepBest => keep_best(parents, children),
                _ => steady_state_insert(config, parents, children, generation as u64),
            };
            continue;
        }
        let elites = config.elitism.min(n);
        let programs: Vec<Program> = (0..n)
            .into_par_iter()
            .map(|i| {
                if i < elites {
                    return population[order[i]].program.clone();
                }
                breed(config, &population, &ranks, generation as u64, i as u64)
            })
            .collect();
        let programs = search.improve(config, programs, generation as u64, elites)?;
        population = evaluator.score(config, data, target, programs, generation as u64)?;
    }
}

/// Which programs are refused for a pole between the training rows (where
/// protected division and log answer with constants no row checked).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PoleCheck {
    Off,
    /// A denominator or log argument whose interval over the box the data
    /// spans holds zero (Keijzer's interval arithmetic; strict: intervals
    /// over-estimate, so some programs without a pole are refused too).
    Box,
    /// A denominator or log argument that changes sign between, or comes
    /// within the protection threshold of zero at, the training rows and
    /// random points of their box ([`crate::sampled_poles`]; a sign change
    /// is a proven zero).
    Sample,
}

/// How children enter the population.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Replacement {
    /// Children replace the whole population (but the elites).
    Generational,
    /// Each child replaces the loser of a tournament among the current
    /// population, if it is better: a batch of `population_size` children per
    /// "generation", bred in parallel from the same parents and inserted one
    /// after another in index order (so the result does not depend on threads).
    SteadyState,
    /// Parents and children compete: the best `population_size` of both
    /// survive (a (mu + lambda) strategy; Operon's `keep-best` reinserter).
    KeepBest,
}

/// A full batch of children for keep-best and steady-state replacement, bred
/// in parallel from the same parents, and the parents, both scored on the same
/// rows (with `sample_rows` the parents are scored again on this generation's).
#[allow(clippy::too_many_arguments)]
fn children_beside_parents<T: Real + Into<f64>>(
    config: &Config,
    data: &Dataset<T>,
    target: &[T],
    population: Vec<Individual>,
    ranks: &[Rank],
    generation: u64,
    evaluator: &mut Evaluator<T>,
    search: &mut Search<T>,
) -> Result<(Vec<Individual>, Vec<Individual>), EngineError> {
    let n = population.len();
    let children: Vec<Program> = (0..n)
        .into_par_iter()
        .map(|i| breed(config, &population, ranks, generation, i as u64))
        .collect();
    let children = search.improve(config, children, generation, 0)?;
    if config.sample_rows.is_none() {
        let children = evaluator.score(config, data, target, children, generation)?;
        return Ok((population, children));
    }
    let parents = population.into_iter().map(|i| i.program);
    let mut all = evaluator.score(
        config,
        data,
        target,
        parents.chain(children).collect(),
        generation,
    )?;
    let children = all.split_off(n);
    Ok((all, children))
}

/// Keep-best replacement: the best `parents.len()` of parents and children by
/// fitness, length and index, in their order.
fn keep_best(parents: Vec<Individual>, children: Vec<Individual>) -> Vec<Individual> {
    let n = parents.len();
    let mut all = parents;
    all.extend(children);
    let order = ranking(&all);
    let mut keep = vec![false; all.len()];
    for &i in &order[..n] {
        keep[i] = true;
    }
    let mut kept = keep.into_iter();
    all.retain(|_| kept.next().unwrap_or(false));
    all
}

/// Steady-state replacement: each child, in index order, replaces the loser of
/// a tournament among the population if it is better.
fn steady_state_insert(
    config: &Config,
    mut population: Vec<Individual>,
    children: Vec<Individual>,
    generation: u64,
) -> Vec<Individual> {
    let n = population.len();
    let salt = config.seed ^ 0x5354_4541_4459_5354;
    for (i, child) in children.into_iter().enumerate() {
        let mut rng = individual_rng(salt, generation, i as u64);
        let mut loser = rng.random_range(0..n);
        for _ in 1..config.tournament_size.max(1) {
            let other = rng.random_range(0..n);
            if worse(&population[other], &population[loser]) {
                loser = other;
            }
        }
        if worse(&population[loser], &child) {
            population[loser] = child;
        }
    }
    population
}

/// Whether `a` ranks below `b`: higher fitness, then longer.
fn worse(a: &Individual, b: &Individual) -> bool {
    match a.fitness.partial_cmp(&b.fitness) {
        Some(Ordering::Greater) => true,
        Some(Ordering::Less) => false,
        _ => a.program.len() > b.program.len(),
    }
}

/// Local search over the run's own data (in its precision: no copy), with the
/// target widened to f64 once for the whole run, and the fixed row sample
/// its Jacobians are taken on when `jacobian_rows` asks for one.
struct Search<'a, T> {
    data: Option<(&'a Dataset<T>, Vec<f64>)>,
    sample: Option<(Dataset<T>, Vec<f64>)>,
    node_evals: u64,
}

impl<'a, T: Real + Into<f64>> Search<'a, T> {
    fn new(config: &Config, data: &'a Dataset<T>, target: &[T]) -> Self {
        let Some(search) = config
            .local_search
            .filter(|s| s.iterations > 0 && s.probability > 0.0)
        else {
            return Search {
                data: None,
                sample: None,
                node_evals: 0,
            };
        };
        let target: Vec<f64> = target.iter().map(|&t| t.into()).collect();
        let sample = search
            .jacobian_rows
            .filter(|&k| k > 0 && k < data.rows())
            .map(|k| {
                // One sample for the whole run, from the seed alone, so any
                // thread count and a resumed run see the same rows.
                let mut rng = individual_rng(config.seed ^ 0x4a41_4353_414d_504c, 0, 0);
                let mut rows = rand::seq::index::sample(&mut rng, data.rows(), k).into_vec();
                rows.sort_unstable();
                let sample_target = rows.iter().map(|&r| target[r]).collect();
                (data.select_rows(&rows), sample_target)
            });
        Search {
            data: Some((data, target)),
            sample,
            node_evals: 0,
        }
    }

    /// Optimises each program after the first `skip` (the elites, already
    /// optimised) with the configured probability, from its own random stream.
    fn improve(
        &mut self,
        config: &Config,
        programs: Vec<Program>,
        generation: u64,
        skip: usize,
    ) -> Result<Vec<Program>, EngineError> {
        let (Some((data, target)), Some(search)) = (&self.data, config.local_search) else {
            return Ok(programs);
        };
        let sample = self.sample.as_ref().map(|(d, t)| (d, &t[..]));
        // A stream apart from breeding's, so turning the search on leaves breeding's draws alone.
        let salt = config.seed ^ 0x4c4d_5f53_4541_5243;
        let results: Vec<(Program, u64)> = programs
            .into_par_iter()
            .enumerate()
            .map_init(SearchScratch::default, |scratch, (i, program)| {
                let chosen = i >= skip
                    && individual_rng(salt, generation, i as u64)
                        .random_bool(search.probability.clamp(0.0, 1.0));
                if !chosen {
                    return Ok((program, 0));
                }
                let valid = ValidProgram::new(program, data.num_vars())?;
                let found = optimise_constants_in(
                    scratch,
                    &valid,
                    data,
                    target,
                    sample,
                    search.iterations,
                    config.linear_scaling,
                );
                Ok((found.program, found.node_evals))
            })
            .collect::<Result<_, EngineError>>()?;
        // Saturating: a resumed checkpoint's counters are the file's word.
        self.node_evals = self
            .node_evals
            .saturating_add(results.iter().map(|(_, n)| n).sum::<u64>());
        Ok(results.into_iter().map(|(p, _)| p).collect())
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

/// One child, from its own random stream.
fn breed(
    config: &Config,
    population: &[Individual],
    ranks: &[Rank],
    generation: u64,
    index: u64,
) -> Program {
    let mut rng = individual_rng(config.seed, generation, index);
    let mother = &population[tournament(&mut rng, ranks, config.tournament_size)].program;
    let mut child = if rng.random_bool(config.crossover_probability.clamp(0.0, 1.0)) {
        let father = &population[tournament(&mut rng, ranks, config.tournament_size)].program;
        crossover::subtree(&mut rng, mother, father, &config.limits)
    } else {
        mother.clone()
    };
    let kinds = &config.mutations;
    if rng.random_bool(config.mutation_probability.clamp(0.0, 1.0)) && !kinds.is_empty() {
        // A u32 draw: the same stream as the fixed six-way draw before the set.
        child = match kinds[rng.random_range(0..kinds.len() as u32) as usize] {
            Mutation::Subtree => mutation::subtree(&mut rng, &child, &config.set, &config.limits),
            Mutation::Point => mutation::point(&mut rng, &child, &config.set),
            Mutation::Hoist => mutation::hoist(&mut rng, &child),
            Mutation::Insert => mutation::insert(&mut rng, &child, &config.set, &config.limits),
            Mutation::Remove => mutation::remove(&mut rng, &child),
            Mutation::Constant => mutation::perturb_constants(&mut rng, &child, 0.1),
        };
    }
    child
}

/// Indices from best to worst: fitness, then length, then index (a total, stable order).
fn ranking(population: &[Individual]) -> Vec<usize> {
    let mut order: Vec<usize> = (0..population.len()).collect();
    order.sort_by(|&a, &b| {
        let (x, y) = (&population[a], &population[b]);
        x.fitness
            .partial_cmp(&y.fitness)
            .unwrap_or(Ordering::Equal)
            .then(x.program.len().cmp(&y.program.len()))
            .then(a.cmp(&b))
    });
    order
}

/// Scores populations, keeping worker memory and the run's counters between generations.
struct Evaluator<T> {
    scratch: PopulationScratch<T>,
    evaluations: u64,
    /// Sum of program length x rows.
    node_evals: u64,
    /// What the pole check compares against, from the run's whole data
    /// (built once; generations scored on sampled rows keep it).
    poles: Poles<T>,
}

enum Poles<T> {
    Off,
    Box(Vec<Interval>),
    Sample(PolePoints<T>),
}

impl<T: Real + Into<f64>> Evaluator<T> {
    fn score(
        &mut self,
        config: &Config,
        data: &Dataset<T>,
        target: &[T],
        programs: Vec<Program>,
        generation: u64,
    ) -> Result<Vec<Individual>, EngineError> {
        if let Some(k) = config.sample_rows.filter(|&k| k > 0 && k < data.rows()) {
            // Every individual of a generation is scored on the same rows, so
            // the ranking is fair; the next generation draws new ones.
            let mut rng = individual_rng(config.seed ^ 0x5a4d_504c_4552_4f57, generation, 0);
            let mut rows = rand::seq::index::sample(&mut rng, data.rows(), k).into_vec();
            rows.sort_unstable();
            let subset = data.select_rows(&rows);
            let subset_target: Vec<T> = rows.iter().map(|&r| target[r]).collect();
            let config = Config {
                sample_rows: None,
                ..config.clone()
            };
            return self.score(&config, &subset, &subset_target, programs, generation);
        }
        let valid: Vec<ValidProgram> = programs
            .into_iter()
            .map(|p| ValidProgram::new(p, data.num_vars()))
            .collect::<Result<_, _>>()?;
        let refused: Option<Vec<bool>> = match &self.poles {
            Poles::Off => None,
            Poles::Box(ranges) => Some(
                valid
                    .par_iter()
                    .map_init(Vec::new, |stack, p| {
                        !free_of_poles(p.program(), ranges, stack)
                    })
                    .collect(),
            ),
            Poles::Sample(points) => Some(
                valid
                    .par_iter()
                    .map_init(PoleScratch::default, |scratch, p| {
                        !points.free_of_poles(p.program(), scratch)
                    })
                    .collect(),
            ),
        };
        let stats = TargetStats::new(target);
        let scores = evaluate_population_with(
            &mut self.scratch,
            &valid,
            data,
            0..data.rows(),
            |i, predictions| {
                if refused.as_ref().is_some_and(|r| r[i]) {
                    return (f64::INFINITY, (1.0, 0.0));
                }
                evaluate_with(
                    predictions,
                    target,
                    &stats,
                    config.metric,
                    config.linear_scaling,
                )
            },
        )?;
        // Saturating: a resumed checkpoint's counters are the file's word.
        self.evaluations = self.evaluations.saturating_add(valid.len() as u64);
        let nodes = valid.iter().map(|p| p.len() as u64).sum::<u64>() * data.rows() as u64;
        self.node_evals = self.node_evals.saturating_add(nodes);
        Ok(valid
            .into_iter()
            .zip(scores)
            .map(|(p, (fitness, scaling))| Individual {
                program: p.into_program(),
                fitness,
                scaling,
            })
            .collect())
    }
}
