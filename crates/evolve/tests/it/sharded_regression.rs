//! Regression on a file read in parts by ranks (threads here, MPI ranks in
//! `gpcal regress --distributed data`): every rank ends with the single
//! process's regression on the whole file, to the bit, and a bad cell in
//! one rank's part is every rank's error, naming the file's line.

use std::path::{Path, PathBuf};

use gpcal_evolve::regression::{
    Problem, ProblemShard, ProblemSpec, Regression, RegressionSettings, RowRange, RowSplit, fit,
    fit_sharded, read_problem_shard,
};
use gpcal_evolve::shards::ThreadGroup;
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64Mcg;

fn csv(name: &str, rows: usize, bad: &[(usize, &str)]) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("gpcal-sharded-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    let mut rng = Pcg64Mcg::seed_from_u64(4);
    let mut text = String::from("id,x,z,y\n");
    for i in 0..rows {
        let (x, z): (f64, f64) = (rng.random_range(-2.0..2.0), rng.random_range(0.5..2.0));
        let y = x * z + (0.7 * x).sin() + 0.01 * rng.random_range(-1.0..1.0);
        match bad.iter().find(|(row, _)| *row == i) {
            Some((_, line)) => text += &format!("{line}\n"),
            None => text += &format!("p{i},{x},{z},{y}\n"),
        }
    }
    std::fs::write(&path, text).unwrap();
    path
}

fn settings() -> RegressionSettings {
    let mut s = RegressionSettings {
        generations: 3,
        ..RegressionSettings::default()
    };
    s.search.population = 30;
    s.search.local_search_iterations = 3;
    s
}

fn single(path: &Path, spec: &ProblemSpec) -> (Problem<f64>, Regression) {
    let table = gpcal_table::read_table::<f64>(path).unwrap();
    let problem = Problem::from_table(table, spec).unwrap();
    let s = settings();
    let config = s.config(problem.inputs.len()).unwrap();
    let fitted = fit(&problem, &config, s.selection, None, &mut |_| Ok(())).unwrap();
    (problem, fitted)
}

/// Every rank's outcome of reading `path` in `ranks` parts and fitting.
fn on_ranks(
    path: &Path,
    spec: &ProblemSpec,
    ranks: usize,
) -> Vec<Result<(ProblemShard<f64>, Regression), String>> {
    let group = ThreadGroup::new(ranks);
    std::thread::scope(|s| {
        let handles: Vec<_> = (0..ranks)
            .map(|r| {
                let member = group.member(r);
                s.spawn(move || {
                    let shard = read_problem_shard::<f64>(path, spec, &member)
                        .map_err(|e| e.to_string())?;
                    let settings = settings();
                    let config = settings.config(shard.problem.inputs.len()).unwrap();
                    let fitted = fit_sharded(
                        &shard,
                        &member,
                        &config,
                        settings.selection,
                        None,
                        &mut |_| Ok(()),
                    )
                    .map_err(|e| e.to_string())?;
                    Ok((shard, fitted))
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    })
}

/// What a regression reports, as bits.
fn fingerprint(r: &Regression) -> String {
    let bits = |v: f64| format!("{:016x}", v.to_bits());
    let mut text = format!(
        "{:?} {} {} | train {} {} | test {:?} | gens {} evals {} nodes {} ls {}\n",
        r.model.program,
        bits(r.model.scaling.0),
        bits(r.model.scaling.1),
        bits(r.train_scores.r2),
        bits(r.train_scores.rmse),
        r.test_scores.map(|s| (bits(s.r2), bits(s.rmse))),
        r.summary.generations,
        r.summary.evaluations,
        r.summary.node_evals,
        r.summary.node_evals_local_search,
    );
    for e in &r.front {
        text += &format!(
            "{} {} {:?} {}\n",
            e.length,
            bits(e.mse_train),
            e.mse_test.map(bits),
            bits(e.score)
        );
    }
    text
}

#[test]
fn every_rank_fits_the_single_process_model() {
    let rows = 40_000;
    let path = csv("plain.csv", rows, &[]);
    let specs = [
        ProblemSpec {
            target: "y".into(),
            ..ProblemSpec::default()
        },
        ProblemSpec {
            target: "y".into(),
            split: RowSplit {
                test_rows: Some(RowRange {
                    start: 10_000,
                    end: 21_000,
                }),
                ..RowSplit::default()
            },
            ..ProblemSpec::default()
        },
    ];
    for spec in &specs {
        let (problem, alone) = single(&path, spec);
        for ranks in [2, 3] {
            for (rank, outcome) in on_ranks(&path, spec, ranks).into_iter().enumerate() {
                let (shard, fitted) = outcome.unwrap();
                let what = format!("{ranks} ranks, rank {rank}, {:?}", spec.split);
                assert_eq!(fingerprint(&fitted), fingerprint(&alone), "{what}");
                assert_eq!(shard.problem.inputs, problem.inputs, "{what}");
                assert_eq!(shard.problem.text_columns, ["id"], "{what}");
                assert_eq!(shard.problem.column_bytes, problem.column_bytes, "{what}");
                assert_eq!(shard.train_rows, problem.train.rows(), "{what}");
            }
        }
    }
}

#[test]
fn dropped_rows_are_the_single_process_rows() {
    let rows = 36_000;
    let bad = [(5, "a,1,,2"), (20_000, "b,nan,1,1"), (35_990, "c,1,1,inf")];
    let path = csv("dropped.csv", rows, &bad);
    let spec = ProblemSpec {
        target: "y".into(),
        drop_invalid: true,
        ..ProblemSpec::default()
    };
    let (problem, alone) = single(&path, &spec);
    assert_eq!(problem.dropped_lines, [7, 20_002, 35_992]);
    for (rank, outcome) in on_ranks(&path, &spec, 3).into_iter().enumerate() {
        let (shard, fitted) = outcome.unwrap();
        assert_eq!(fingerprint(&fitted), fingerprint(&alone), "rank {rank}");
        assert_eq!(
            shard.problem.dropped_lines, problem.dropped_lines,
            "rank {rank}"
        );
    }
}

#[test]
fn a_bad_cell_in_one_part_is_every_ranks_error() {
    let path = csv("bad.csv", 30_000, &[(25_000, "q,1,oops,3")]);
    let spec = ProblemSpec {
        target: "y".into(),
        inputs: Some(vec!["x".into(), "z".into()]),
        ..ProblemSpec::default()
    };
    let alone = Problem::<f64>::from_table(gpcal_table::read_table(&path).unwrap(), &spec)
        .err()
        .unwrap()
        .to_string();
    let errors: Vec<String> = on_ranks(&path, &spec, 2)
        .into_iter()
        .map(|o| o.err().unwrap())
        .collect();
    assert_eq!(errors[0], errors[1]);
    assert_eq!(errors[0], format!("rank 1: {alone}"));
    assert!(alone.contains("line 25002"), "{alone}");
}

#[test]
fn a_random_holdout_is_refused_by_name() {
    let path = csv("holdout.csv", 1000, &[]);
    let spec = ProblemSpec {
        target: "y".into(),
        split: RowSplit {
            holdout: Some(0.2),
            ..RowSplit::default()
        },
        ..ProblemSpec::default()
    };
    for outcome in on_ranks(&path, &spec, 2) {
        let error = outcome.err().unwrap();
        assert!(error.contains("holdout"), "{error}");
    }
}
