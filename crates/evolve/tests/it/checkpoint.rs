//! A run stopped at a checkpoint and resumed ends exactly where the
//! uninterrupted run ends; damaged checkpoints are refused, never a panic.

use gpcal_evolve::checkpoint::{CheckpointError, decode, encode};
use gpcal_evolve::local_search::LocalSearch;
use gpcal_evolve::primitives::{Constants, Limits, PrimitiveSet};
use gpcal_evolve::{Config, run, run_resumable};
use gpcal_vm::{Dataset, Op};

fn problem() -> (Config, Dataset<f64>, Vec<f64>) {
    let x: Vec<f64> = (0..200).map(|i| i as f64 / 100.0 - 1.0).collect();
    let y: Vec<f64> = x.iter().map(|v| v * v * v + 0.5 * v.sin()).collect();
    let data = Dataset::from_columns(vec!["x".into()], vec![x]).unwrap();
    let mut config = Config::new(
        PrimitiveSet::new(&[Op::Add, Op::Sub, Op::Mul, Op::Sin], 1),
        Limits {
            max_length: 30,
            max_depth: 8,
        },
    );
    config.population_size = 120;
    config.generations = 9;
    config.local_search = Some(LocalSearch {
        iterations: 3,
        probability: 0.3,
        jacobian_rows: None,
    });
    (config, data, y)
}

#[test]
fn resumed_run_equals_the_uninterrupted_run() {
    let (config, data, y) = problem();
    let whole = run(&config, &data, &y).unwrap();
    for stop_at in [0, 4, 9] {
        let mut saved = None;
        run_resumable(&config, &data, &y, None, &mut |state| {
            if state.generation == stop_at {
                saved = Some(encode(state));
            }
            Ok(())
        })
        .unwrap();
        let state = decode(&saved.unwrap()).unwrap();
        assert_eq!(state.generation, stop_at);
        let resumed = run_resumable(&config, &data, &y, Some(state), &mut |_| Ok(())).unwrap();
        assert_eq!(resumed.best, whole.best, "stopped at {stop_at}");
        assert_eq!(resumed.history, whole.history);
        assert_eq!(resumed.front, whole.front);
        assert_eq!(resumed.evaluations, whole.evaluations);
        assert_eq!(resumed.node_evals, whole.node_evals);
        assert_eq!(
            resumed.node_evals_local_search,
            whole.node_evals_local_search
        );
    }
}

#[test]
fn damaged_checkpoints_are_refused() {
    let (config, data, y) = problem();
    let mut saved = Vec::new();
    run_resumable(&config, &data, &y, None, &mut |state| {
        if state.generation == 2 {
            saved = encode(state);
        }
        Ok(())
    })
    .unwrap();
    assert_eq!(decode(b"nope").unwrap_err(), CheckpointError::Magic);
    let mut future = saved.clone();
    future[4] = 9;
    assert_eq!(decode(&future).unwrap_err(), CheckpointError::Version(9));
    for cut in (0..saved.len()).step_by(97) {
        assert!(decode(&saved[..cut]).is_err(), "cut at {cut}");
    }
    let mut longer = saved.clone();
    longer.extend_from_slice(b"more");
    assert_eq!(
        decode(&longer).unwrap_err(),
        CheckpointError::Trailing {
            end: saved.len(),
            extra: 4
        }
    );
    // Another run's checkpoint does not resume this one.
    let state = decode(&saved).unwrap();
    let mut other = config.clone();
    other.seed = 99;
    let error = run_resumable(&other, &data, &y, Some(state), &mut |_| Ok(())).unwrap_err();
    assert!(error.to_string().contains("seed 1"), "{error}");
}

/// The checkpoint of `config`'s run at generation `at`.
fn checkpoint_at(config: &Config, data: &Dataset<f64>, y: &[f64], at: usize) -> Vec<u8> {
    let mut saved = Vec::new();
    run_resumable(config, data, y, None, &mut |state| {
        if state.generation == at {
            saved = encode(state);
        }
        Ok(())
    })
    .unwrap();
    saved
}

#[test]
fn a_checkpoint_resumes_only_the_settings_and_data_it_was_written_with() {
    let (config, data, y) = problem();
    let saved = checkpoint_at(&config, &data, &y, 3);
    let resume = |config: &Config, data: &Dataset<f64>, y: &[f64]| {
        run_resumable(config, data, y, Some(decode(&saved).unwrap()), &mut |_| {
            Ok(())
        })
    };

    let mut other = config.clone();
    other.mutation_probability = 0.5;
    let error = resume(&other, &data, &y).unwrap_err().to_string();
    assert!(
        error
            .contains("probabilities: crossover 0.9, mutation 0.25 -> crossover 0.9, mutation 0.5"),
        "{error}"
    );

    let mut other = config.clone();
    other.local_search = None;
    let error = resume(&other, &data, &y).unwrap_err().to_string();
    assert!(error.contains("local_search: Some("), "{error}");
    assert!(!error.contains("probabilities"), "{error}");

    // Uniform constants keep the entry checkpoints had before the
    // distribution was a setting; another distribution is named as one.
    let mut other = config.clone();
    other.set.constants = Constants::Normal { mean: 0.0, sd: 1.0 };
    let error = resume(&other, &data, &y).unwrap_err().to_string();
    assert!(
        error.contains("constant_range: (-1.0, 1.0) -> (none)"),
        "{error}"
    );
    assert!(
        error.contains("constants: (none) -> Normal { mean: 0.0, sd: 1.0 }"),
        "{error}"
    );

    let mut shifted = y.clone();
    shifted[17] += 1.0;
    let error = resume(&config, &data, &shifted).unwrap_err().to_string();
    assert!(
        error.contains("data: 200 rows x 1 columns, digest"),
        "{error}"
    );

    // More generations continue the same run: the stopping criteria are not
    // part of the settings.
    let mut longer = config.clone();
    longer.generations = 12;
    let resumed = resume(&longer, &data, &y).unwrap();
    let whole = run(&longer, &data, &y).unwrap();
    assert_eq!(resumed.best, whole.best);
    assert_eq!(resumed.history, whole.history);
}

#[test]
fn version_1_checkpoints_still_resume() {
    // Version 1 is version 2 without the settings block at the end.
    let (config, data, y) = problem();
    let saved = checkpoint_at(&config, &data, &y, 4);
    let state = decode(&saved).unwrap();
    let settings_bytes: usize = 8 + state
        .settings
        .iter()
        .map(|(n, v)| 16 + n.len() + v.len())
        .sum::<usize>();
    let mut v1 = saved[..saved.len() - settings_bytes].to_vec();
    v1[4..8].copy_from_slice(&1u32.to_le_bytes());
    let old = decode(&v1).unwrap();
    assert!(old.settings.is_empty());
    assert_eq!(old.population, state.population);
    let resumed = run_resumable(&config, &data, &y, Some(old), &mut |_| Ok(())).unwrap();
    assert_eq!(resumed.best, run(&config, &data, &y).unwrap().best);
}

#[test]
fn an_unchecked_checkpoint_whose_programs_do_not_fit_the_data_is_refused() {
    // A version 1 file carries no settings; its programs are still checked
    // against the data before any operator sees them.
    let (config, _, _) = gpcal_evolve::checks::checkpoint_fixture();
    let v1 = std::fs::read(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../fuzz/corpus/checkpoint/v1-generation-1"),
    )
    .unwrap();
    let state = decode(&v1).unwrap();
    let (_, one_column, y) = problem();
    let error = run_resumable(&config, &one_column, &y, Some(state), &mut |_| Ok(()))
        .unwrap_err()
        .to_string();
    assert!(error.contains("checkpoint program"), "{error}");
}
