//! The generational loop as a user runs it: it solves a known formula, and the
//! same seed gives the same run on any number of threads.

use gpcal_evolve::{Config, Limits, Metric, Mutation, PoleCheck, PrimitiveSet, run, run_resumable};
use gpcal_vm::{Dataset, Op, Program, Scratch};
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64Mcg;

fn koza1(rows: usize) -> (Dataset<f64>, Vec<f64>) {
    let mut rng = Pcg64Mcg::seed_from_u64(5);
    let x: Vec<f64> = (0..rows).map(|_| rng.random_range(-1.0..1.0)).collect();
    let y = x
        .iter()
        .map(|v| v.powi(4) + v.powi(3) + v * v + v)
        .collect();
    (Dataset::from_columns(vec!["x".into()], vec![x]).unwrap(), y)
}

/// A rayon pool of `threads` workers, to run the same job at several thread counts.
fn pool(threads: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
}

fn config(seed: u64) -> Config {
    let mut c = Config::new(
        PrimitiveSet::new(&[Op::Add, Op::Sub, Op::Mul, Op::Div], 1),
        Limits {
            max_length: 50,
            max_depth: 10,
        },
    );
    c.population_size = 400;
    c.generations = 30;
    c.metric = Metric::R2;
    c.seed = seed;
    c
}

#[test]
fn finds_koza1() {
    let (data, y) = koza1(200);
    let summary = run(&config(7), &data, &y).unwrap();
    // fitness is 1 - R^2.
    assert!(
        summary.best.fitness < 0.01,
        "best 1 - R^2 = {}",
        summary.best.fitness
    );
    assert!(
        summary
            .history
            .windows(2)
            .all(|w| w[1].best_fitness <= w[0].best_fitness),
        "elitism keeps the best"
    );
    // The reported fitness is what the program actually scores.
    let program = summary.best.program.validate(1).unwrap();
    let mut out = vec![0.0; data.rows()];
    program
        .evaluate(&data, &mut out, &mut Scratch::new())
        .unwrap();
    let (a, b) = summary.best.scaling;
    let sse: f64 = out
        .iter()
        .zip(&y)
        .map(|(p, t)| (a * p + b - t).powi(2))
        .sum();
    let mean = y.iter().sum::<f64>() / y.len() as f64;
    let sst: f64 = y.iter().map(|t| (t - mean).powi(2)).sum();
    assert!((sse / sst - summary.best.fitness).abs() < 1e-9);
    assert_eq!(summary.evaluations, 400 * (summary.generations as u64 + 1));
    // The front runs from short and rough to long and accurate, and ends at the best.
    let front = summary.front.members();
    assert!(!front.is_empty());
    assert!(
        front
            .windows(2)
            .all(|w| w[0].program.len() < w[1].program.len() && w[0].fitness > w[1].fitness)
    );
    assert_eq!(front.last().unwrap().fitness, summary.best.fitness);
}

#[test]
fn same_seed_same_run_on_one_and_two_threads() {
    let (data, y) = koza1(100);
    let mut c = config(11);
    c.generations = 8;
    let on = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| run(&c, &data, &y).unwrap())
    };
    let (one, two) = (on(1), on(2));
    assert_eq!(one.best.program, two.best.program);
    assert_eq!(one.best.fitness.to_bits(), two.best.fitness.to_bits());
    assert_eq!(one.history, two.history);
    // And another seed gives another run.
    c.seed = 12;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    let other = pool.install(|| run(&c, &data, &y).unwrap());
    assert_ne!(other.history, one.history);
}

/// With local search in f32 (the run's own precision), with its Jacobians on
/// all rows or on a sample of them, the run is still the same on one and two
/// threads.
#[test]
fn local_search_in_f32_is_the_same_on_one_and_two_threads() {
    let (data, y) = koza1(150);
    let columns: Vec<Vec<f32>> = vec![data.column(0).iter().map(|&v| v as f32).collect()];
    let data32 = Dataset::from_columns(vec!["x".into()], columns).unwrap();
    let y32: Vec<f32> = y.iter().map(|&v| v as f32).collect();
    let mut local_search_evals = Vec::new();
    for jacobian_rows in [None, Some(60)] {
        let mut c = config(21);
        c.population_size = 120;
        c.generations = 4;
        c.linear_scaling = true;
        c.local_search = Some(gpcal_evolve::local_search::LocalSearch {
            iterations: 5,
            probability: 0.5,
            jacobian_rows,
        });
        let on = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            pool.install(|| run(&c, &data32, &y32).unwrap())
        };
        let (one, two) = (on(1), on(2));
        assert!(one.node_evals_local_search > 0);
        assert_eq!(one.best.program, two.best.program);
        assert_eq!(one.best.fitness.to_bits(), two.best.fitness.to_bits());
        assert_eq!(one.history, two.history);
        local_search_evals.push(one.node_evals_local_search);
    }
    // The sample's Jacobian passes are cheaper.
    assert!(local_search_evals[1] < local_search_evals[0]);
}

#[test]
fn bad_runs_are_errors() {
    let (data, y) = koza1(10);
    let mut c = config(1);
    assert!(run(&c, &data, &y[..5]).is_err());
    c.population_size = 0;
    assert!(run(&c, &data, &y).is_err());
}

#[test]
fn budgets_and_targets_stop_the_run() {
    let (data, y) = koza1(100);
    let mut c = config(2);
    c.generations = 50;
    c.max_evaluations = Some(400 * 5 + 399);
    let summary = run(&c, &data, &y).unwrap();
    assert_eq!(
        summary.evaluations,
        400 * 5,
        "stops before exceeding the budget"
    );
    c.max_evaluations = None;
    c.target_fitness = Some(0.5);
    let summary = run(&c, &data, &y).unwrap();
    assert!(summary.best.fitness <= 0.5 && summary.generations < 50);
    c.target_fitness = None;
    c.time_limit = Some(std::time::Duration::ZERO);
    assert_eq!(run(&c, &data, &y).unwrap().generations, 0);
    // A stop raised before the run starts (Ctrl-C during setup) still ends it.
    c.time_limit = None;
    c.stop.raise();
    assert_eq!(run(&c, &data, &y).unwrap().generations, 0);
}

#[test]
fn time_limits_a_clock_cannot_count_are_refused() {
    assert_eq!(
        gpcal_evolve::time_limit(1.5),
        Ok(std::time::Duration::from_millis(1500))
    );
    for bad in [0.0, -1.0, f64::NAN, f64::INFINITY, 1e-12] {
        assert!(gpcal_evolve::time_limit(bad).is_err(), "{bad}");
    }
    let huge = gpcal_evolve::time_limit(1e300).unwrap_err();
    assert!(huge.contains("1e300") && huge.contains("clock"), "{huge}");
}

/// Scoring on a fresh sample of rows each generation still finds the formula,
/// costs the sampled rows only, and stays reproducible across thread counts.
#[test]
fn sampled_rows_are_cheaper_and_reproducible() {
    let (data, y) = koza1(2000);
    let mut sampled = config(7);
    sampled.sample_rows = Some(200);
    sampled.generations = 15;
    let one = pool(1).install(|| run(&sampled, &data, &y)).unwrap();
    let two = pool(2).install(|| run(&sampled, &data, &y)).unwrap();
    assert_eq!(one.best, two.best);
    assert_eq!(one.node_evals, two.node_evals);
    let mut full = sampled.clone();
    full.sample_rows = None;
    let whole = run(&full, &data, &y).unwrap();
    assert!(
        one.node_evals * 5 < whole.node_evals,
        "{} vs {}",
        one.node_evals,
        whole.node_evals
    );
    assert!(one.best.fitness < 0.05, "{}", one.best.fitness);
}

/// Steady-state replacement solves the same problem, reproducibly.
#[test]
fn steady_state_finds_koza1_on_any_thread_count() {
    let (data, y) = koza1(200);
    let mut steady = config(7);
    steady.replacement = gpcal_evolve::Replacement::SteadyState;
    let one = pool(1).install(|| run(&steady, &data, &y)).unwrap();
    let two = pool(2).install(|| run(&steady, &data, &y)).unwrap();
    assert_eq!(one.best, two.best);
    assert!(one.best.fitness < 0.01, "{}", one.best.fitness);
    // The best never gets worse: a child only replaces a loser when better.
    assert!(
        one.history
            .windows(2)
            .all(|w| w[1].best_fitness <= w[0].best_fitness)
    );
}

/// Keep-best replacement (parents and children compete) solves it too,
/// reproducibly, and without elites the best still never gets worse.
#[test]
fn keep_best_finds_koza1_on_any_thread_count() {
    let (data, y) = koza1(200);
    let mut keep = config(7);
    keep.replacement = gpcal_evolve::Replacement::KeepBest;
    keep.elitism = 0;
    let one = pool(1).install(|| run(&keep, &data, &y)).unwrap();
    let two = pool(2).install(|| run(&keep, &data, &y)).unwrap();
    assert_eq!(one.best, two.best);
    assert!(one.best.fitness < 0.01, "{}", one.best.fitness);
    assert!(
        one.history
            .windows(2)
            .all(|w| w[1].best_fitness <= w[0].best_fitness)
    );
}

#[test]
fn ptc2_initialisation_starts_small_and_finds_koza1_on_any_thread_count() {
    let (data, y) = koza1(200);
    let mut small = config(7);
    small.replacement = gpcal_evolve::Replacement::KeepBest;
    small.elitism = 0;
    small.initialisation = gpcal_evolve::Initialisation::Ptc2 { max_length: 20 };
    let one = pool(1).install(|| run(&small, &data, &y)).unwrap();
    let two = pool(2).install(|| run(&small, &data, &y)).unwrap();
    assert_eq!(one.best, two.best);
    assert!(one.best.fitness < 0.01, "{}", one.best.fitness);
    // Generation 0: lengths uniform in 1..=20 average about 10; ramped
    // half-and-half at depth limit 10 starts most programs near 50.
    let ramped = run(
        &Config {
            generations: 0,
            ..config(7)
        },
        &data,
        &y,
    )
    .unwrap();
    let start = one.history[0].mean_length;
    assert!(start <= 12.0, "{start}");
    assert!(ramped.history[0].mean_length > 2.0 * start);
}

/// `1 / x` on a grid that never meets the axis (as Pagie-1's): a free run
/// fits it with a pole between the rows; with poles refused, nothing the
/// run keeps divides by a range that holds zero inside the data's box.
#[test]
fn refusing_poles_keeps_every_kept_program_free_of_them() {
    use gpcal_evolve::intervals::{column_ranges, free_of_poles};
    let x: Vec<f64> = (0..26).map(|i| -5.0 + 0.4 * i as f64).collect();
    let y: Vec<f64> = x.iter().map(|v| 1.0 / v).collect();
    let data = Dataset::from_columns(vec!["x".into()], vec![x]).unwrap();
    let ranges = column_ranges(data.columns());
    let mut stack = Vec::new();
    let free = run(&config(3), &data, &y).unwrap();
    assert!(free.best.fitness < 1e-6, "1 - R^2 = {}", free.best.fitness);
    assert!(!free_of_poles(&free.best.program, &ranges, &mut stack));
    let mut c = config(3);
    c.pole_check = PoleCheck::Box;
    let summary = run(&c, &data, &y).unwrap();
    assert!(summary.best.fitness.is_finite());
    assert!(free_of_poles(&summary.best.program, &ranges, &mut stack));
    for member in summary.front.members() {
        assert!(
            !member.fitness.is_finite() || free_of_poles(&member.program, &ranges, &mut stack),
            "{:?}",
            member.program
        );
    }
}

/// The same grid with the sampled check: the free run's exact fit is refused,
/// and every kept program's denominators keep one sign, clear of the
/// protection threshold, on the rows (evaluated here independently, by the
/// reference interpreter row by row).
#[test]
fn refusing_sampled_poles_keeps_every_kept_denominator_of_one_sign() {
    use gpcal_evolve::sampled_poles::{PolePoints, PoleScratch};
    use gpcal_vm::reference::{Kernels, evaluate_row};
    use gpcal_vm::structure::subtree_lengths;
    let x: Vec<f64> = (0..26).map(|i| -5.0 + 0.4 * i as f64).collect();
    let y: Vec<f64> = x.iter().map(|v| 1.0 / v).collect();
    let data = Dataset::from_columns(vec!["x".into()], vec![x.clone()]).unwrap();
    let free = run(&config(3), &data, &y).unwrap();
    assert!(free.best.fitness < 1e-6, "1 - R^2 = {}", free.best.fitness);
    let points = PolePoints::new(&data);
    assert!(!points.free_of_poles(&free.best.program, &mut PoleScratch::default()));
    let mut c = config(3);
    c.pole_check = PoleCheck::Sample;
    let summary = run(&c, &data, &y).unwrap();
    assert!(summary.best.fitness.is_finite());
    let one_signed = |p: &Program| {
        let mut lengths = Vec::new();
        subtree_lengths(&p.code, &mut lengths);
        p.code.iter().enumerate().all(|(at, i)| {
            if i.op != Op::Div {
                return true;
            }
            let start = at - lengths[at - 1] as usize;
            let term = Program {
                code: p.code[start..at].to_vec(),
                constants: p.constants.clone(),
            };
            let values: Vec<f64> = x
                .iter()
                .map(|&v| evaluate_row(&term, &[v], Kernels::Std))
                .collect();
            values.iter().all(|&v| v > 1e-3) || values.iter().all(|&v| v < -1e-3)
        })
    };
    assert!(
        one_signed(&summary.best.program),
        "{:?}",
        summary.best.program
    );
    for member in summary.front.members() {
        assert!(
            !member.fitness.is_finite() || one_signed(&member.program),
            "{:?}",
            member.program
        );
    }
}

#[test]
fn with_only_constant_mutation_every_program_keeps_a_generation_zero_shape() {
    // No crossover, and a mutation that moves constants only: every program
    // of every generation has the code of one of generation 0, while its
    // constants drift (the set reaches the engine, and the others stay out).
    let (data, y) = koza1(200);
    let mut c = config(3);
    c.population_size = 100;
    c.generations = 4;
    c.crossover_probability = 0.0;
    c.mutation_probability = 1.0;
    c.mutations = vec![Mutation::Constant];
    let mut shapes = Vec::new();
    let mut start = Vec::new();
    let mut last = Vec::new();
    run_resumable(&c, &data, &y, None, &mut |state| {
        if state.generation == 0 {
            shapes = state
                .population
                .iter()
                .map(|i| i.program.code.clone())
                .collect();
            start = state.population.iter().map(|i| i.program.clone()).collect();
        }
        for individual in &state.population {
            assert!(
                shapes.contains(&individual.program.code),
                "a new shape in generation {}",
                state.generation
            );
        }
        last = state.population.iter().map(|i| i.program.clone()).collect();
        Ok(())
    })
    .unwrap();
    assert!(last.iter().any(|p| !start.contains(p)), "no constant moved");
}

#[test]
fn a_mutation_set_is_parsed_as_a_set_in_the_engines_order() {
    assert_eq!(
        Mutation::parse_set(["constant", "subtree", "constant"]),
        Ok(vec![Mutation::Subtree, Mutation::Constant])
    );
    assert_eq!(
        Mutation::parse_set(["point", "swap"]),
        Err("unknown mutation `swap` (known: subtree,point,hoist,insert,remove,constant)".into())
    );
    let names: Vec<&str> = Mutation::ALL.iter().map(|m| m.name()).collect();
    assert_eq!(Mutation::parse_set(names), Ok(Mutation::ALL.to_vec()));
}
