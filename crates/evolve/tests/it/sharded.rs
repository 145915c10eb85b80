//! Data-parallel runs: rows split among ranks (threads of this process,
//! meeting through `ThreadGroup`, as MPI ranks would), every rank evaluating
//! each program on its own rows. Each rank ends with the run the single
//! process makes on all the rows, to the bit, for any rank count.

use gpcal_evolve::fitness::SUM_CHUNK;
use gpcal_evolve::local_search::LocalSearch;
use gpcal_evolve::shards::{Shard, ThreadGroup};
use gpcal_evolve::{
    Config, EngineError, Limits, Metric, PoleCheck, PrimitiveSet, Replacement, RunSummary, run,
    run_sharded,
};
use gpcal_vm::{Dataset, Op, Real};
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64Mcg;

/// Rows over three chunks and part of a fourth, two inputs, a noisy target.
fn rows_data<T: Real + Into<f64>>(rows: usize, weighted: bool) -> (Dataset<T>, Vec<T>) {
    let mut rng = Pcg64Mcg::seed_from_u64(11);
    let x: Vec<f64> = (0..rows).map(|_| rng.random_range(-2.0..2.0)).collect();
    let z: Vec<f64> = (0..rows).map(|_| rng.random_range(0.5..3.0)).collect();
    let y: Vec<f64> = x
        .iter()
        .zip(&z)
        .map(|(x, z)| (1.3 * x).sin() * z + x * x / z + 0.01 * rng.random_range(-1.0..1.0))
        .collect();
    let convert = |v: &[f64]| v.iter().map(|&v| T::from_f64(v)).collect::<Vec<T>>();
    let data = Dataset::from_columns(vec!["x".into(), "z".into()], vec![convert(&x), convert(&z)])
        .unwrap();
    let data = if weighted {
        let w: Vec<f64> = (0..rows).map(|i| 0.5 + (i % 7) as f64 * 0.25).collect();
        data.with_weights(convert(&w)).unwrap()
    } else {
        data
    };
    (data, convert(&y))
}

fn config() -> Config {
    let mut c = Config::new(
        PrimitiveSet::new(&[Op::Add, Op::Sub, Op::Mul, Op::Div, Op::Sin], 2),
        Limits {
            max_length: 25,
            max_depth: 8,
        },
    );
    c.population_size = 40;
    c.generations = 4;
    c.metric = Metric::R2;
    c.seed = 3;
    c
}

/// The rows `range` of `data` and `target`.
fn rows_of<T: Real>(
    data: &Dataset<T>,
    target: &[T],
    range: std::ops::Range<usize>,
) -> (Dataset<T>, Vec<T>) {
    let picked: Vec<usize> = range.collect();
    let target = picked.iter().map(|&r| target[r]).collect();
    (data.select_rows(&picked), target)
}

/// The run on `ranks` ranks, each holding whole chunks of the rows but the
/// last (`chunks` per rank; ranks past the rows hold none), as every rank returned it.
fn sharded<T: Real + Into<f64>>(
    config: &Config,
    data: &Dataset<T>,
    target: &[T],
    ranks: usize,
    chunks: &[usize],
) -> Vec<Result<RunSummary, EngineError>> {
    let group = ThreadGroup::new(ranks);
    let mut bounds = vec![0];
    for r in 0..ranks {
        let end = match chunks.get(r) {
            Some(&c) if r + 1 < ranks => (bounds[r] + c * SUM_CHUNK).min(data.rows()),
            _ => data.rows(),
        };
        bounds.push(end);
    }
    std::thread::scope(|s| {
        let handles: Vec<_> = (0..ranks)
            .map(|r| {
                let member = group.member(r);
                let (mine, mine_target) = rows_of(data, target, bounds[r]..bounds[r + 1]);
                s.spawn(move || {
                    let shard = Shard::new(mine.rows(), &member).unwrap();
                    run_sharded(config, &mine, &mine_target, &shard, None, &mut |_| Ok(()))
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    })
}

/// Everything a run reports, as bits: best program and fitness, scaling,
/// history, front and counters.
fn fingerprint(summary: &RunSummary) -> String {
    let bits = |v: f64| format!("{:016x}", v.to_bits());
    let mut text = format!(
        "{:?} {} {} {} | gens {} evals {} nodes {} ls {}\n",
        summary.best.program,
        bits(summary.best.fitness),
        bits(summary.best.scaling.0),
        bits(summary.best.scaling.1),
        summary.generations,
        summary.evaluations,
        summary.node_evals,
        summary.node_evals_local_search
    );
    for g in &summary.history {
        text += &format!(
            "{} {} {}\n",
            g.generation,
            bits(g.best_fitness),
            bits(g.mean_length)
        );
    }
    for m in summary.front.members() {
        text += &format!("{:?} {}\n", m.program, bits(m.fitness));
    }
    text
}

fn assert_same_as_alone<T: Real + Into<f64>>(
    what: &str,
    config: &Config,
    data: &Dataset<T>,
    target: &[T],
    layouts: &[(usize, &[usize])],
) {
    let alone = fingerprint(&run(config, data, target).unwrap());
    for &(ranks, chunks) in layouts {
        for (rank, outcome) in sharded(config, data, target, ranks, chunks)
            .iter()
            .enumerate()
        {
            let got = fingerprint(outcome.as_ref().unwrap());
            assert_eq!(got, alone, "{what}: {ranks} ranks {chunks:?}, rank {rank}");
        }
    }
}

const ROWS: usize = 3 * SUM_CHUNK + 777;

#[test]
fn every_rank_ends_with_the_single_process_run() {
    let (data, target) = rows_data::<f64>(ROWS, false);
    let layouts: &[(usize, &[usize])] =
        &[(1, &[]), (2, &[1]), (2, &[3]), (3, &[1, 2]), (3, &[2, 1])];
    assert_same_as_alone("f64", &config(), &data, &target, layouts);
}

#[test]
fn local_search_weights_and_f32_keep_the_bits() {
    let mut c = config();
    c.local_search = Some(LocalSearch {
        iterations: 4,
        probability: 0.5,
        jacobian_rows: None,
    });
    c.generations = 3;
    let layouts: &[(usize, &[usize])] = &[(2, &[2]), (3, &[1, 1])];
    let (data, target) = rows_data::<f64>(ROWS, true);
    assert_same_as_alone("f64, weights, local search", &c, &data, &target, layouts);
    let (data, target) = rows_data::<f32>(ROWS, false);
    assert_same_as_alone("f32, local search", &c, &data, &target, layouts);
    // A sampled Jacobian: the same rows, by global index, on every rank.
    c.local_search = c.local_search.map(|s| LocalSearch {
        jacobian_rows: Some(300),
        ..s
    });
    let (data, target) = rows_data::<f64>(ROWS, false);
    assert_same_as_alone("f64, sampled Jacobian", &c, &data, &target, layouts);
}

/// Rows sampled per generation are drawn by global index, so every rank
/// scores the single process's sample.
#[test]
fn rows_sampled_per_generation_keep_the_bits() {
    let mut c = config();
    c.sample_rows = Some(500);
    let (data, target) = rows_data::<f64>(ROWS, false);
    let layouts: &[(usize, &[usize])] = &[(2, &[1]), (3, &[1, 2])];
    assert_same_as_alone("sample_rows", &c, &data, &target, layouts);
    c.replacement = Replacement::KeepBest;
    assert_same_as_alone("sample_rows, keep-best", &c, &data, &target, layouts);
}

#[test]
fn pole_checks_metrics_and_replacements_keep_the_bits() {
    let (data, target) = rows_data::<f64>(2 * SUM_CHUNK + 5, false);
    let layouts: &[(usize, &[usize])] = &[(2, &[1]), (3, &[1, 1])];
    for (pole_check, metric, replacement, scaling) in [
        (
            PoleCheck::Box,
            Metric::Mse,
            Replacement::Generational,
            false,
        ),
        (PoleCheck::Sample, Metric::Mae, Replacement::KeepBest, true),
        (PoleCheck::Off, Metric::Nmse, Replacement::SteadyState, true),
    ] {
        let mut c = config();
        c.pole_check = pole_check;
        c.metric = metric;
        c.replacement = replacement;
        c.linear_scaling = scaling;
        let what = format!("{pole_check:?} {metric:?} {replacement:?}");
        assert_same_as_alone(&what, &c, &data, &target, layouts);
    }
}

/// Fewer rows than one chunk: the first rank holds them all, the others
/// none, and every rank still ends with the single process's run.
#[test]
fn ranks_without_rows_take_part() {
    let (data, target) = rows_data::<f64>(900, false);
    assert_same_as_alone("900 rows", &config(), &data, &target, &[(3, &[1, 1])]);
}

#[test]
fn shards_of_partial_chunks_are_refused_by_rank() {
    let group = ThreadGroup::new(2);
    let errors: Vec<String> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..2)
            .map(|r| {
                let member = group.member(r);
                s.spawn(move || Shard::new(1000 + r, &member).err().unwrap().to_string())
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    assert_eq!(errors[0], errors[1]);
    assert!(
        errors[0].starts_with("rank 0 holds 1000 rows"),
        "{}",
        errors[0]
    );
}

/// A bad input on one rank is refused on every rank, naming the rank,
/// before any rank waits on another.
#[test]
fn one_ranks_bad_input_is_every_ranks_error() {
    let (data, target) = rows_data::<f64>(2 * SUM_CHUNK, false);
    let group = ThreadGroup::new(2);
    let errors: Vec<String> = std::thread::scope(|s| {
        let handles: Vec<_> =
            (0..2)
                .map(|r| {
                    let member = group.member(r);
                    let (mine, mut mine_target) =
                        rows_of(&data, &target, r * SUM_CHUNK..(r + 1) * SUM_CHUNK);
                    if r == 1 {
                        mine_target.pop();
                    }
                    s.spawn(move || {
                        let shard = Shard::new(mine.rows(), &member).unwrap();
                        let outcome =
                            run_sharded(&config(), &mine, &mine_target, &shard, None, &mut |_| {
                                Ok(())
                            });
                        outcome.err().unwrap().to_string()
                    })
                })
                .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    assert_eq!(errors[0], errors[1]);
    assert!(
        errors[0].starts_with("rank 1: the target has"),
        "{}",
        errors[0]
    );
}
