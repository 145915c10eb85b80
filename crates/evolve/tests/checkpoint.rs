//! A run stopped at a checkpoint and resumed ends exactly where the
//! uninterrupted run ends; damaged checkpoints are refused, never a panic.

use gpcal_evolve::checkpoint::{CheckpointError, decode, encode};
use gpcal_evolve::local_search::LocalSearch;
use gpcal_evolve::primitives::{Limits, PrimitiveSet};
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
    // Another run's checkpoint does not resume this one.
    let state = decode(&saved).unwrap();
    let mut other = config.clone();
    other.seed = 99;
    let error = run_resumable(&other, &data, &y, Some(state), &mut |_| Ok(())).unwrap_err();
    assert!(error.to_string().contains("seed 1"), "{error}");
}
