//! Row weights (scikit-learn's `sample_weight`): every sum a fit makes counts
//! a row by its weight, so weights of one change nothing, a weight of zero
//! removes its row, and an integer weight counts as that many copies.

use gpcal_evolve::fitness::{Metric as FitMetric, TargetStats, evaluate, evaluate_with};
use gpcal_evolve::local_search::{LocalSearch, optimise_constants};
use gpcal_evolve::{Config, Limits, Metric, Model, PrimitiveSet, run, run_resumable};
use gpcal_vm::infix::parse;
use gpcal_vm::{Dataset, Op, Scratch};
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64Mcg;

fn config(local_search: bool) -> Config {
    let mut c = Config::new(
        PrimitiveSet::new(&[Op::Add, Op::Sub, Op::Mul, Op::Div], 1),
        Limits {
            max_length: 40,
            max_depth: 10,
        },
    );
    c.population_size = 300;
    c.generations = 20;
    c.metric = Metric::Mse;
    c.seed = 3;
    if local_search {
        c.local_search = Some(LocalSearch {
            iterations: 5,
            probability: 0.5,
            jacobian_rows: None,
        });
    }
    c
}

/// Koza-1 on `rows` points, then `noise` rows whose target is unrelated.
fn koza1_with_noise(rows: usize, noise: usize) -> (Vec<f64>, Vec<f64>) {
    let mut rng = Pcg64Mcg::seed_from_u64(11);
    let mut x: Vec<f64> = (0..rows + noise)
        .map(|_| rng.random_range(-1.0..1.0))
        .collect();
    let mut y: Vec<f64> = x[..rows]
        .iter()
        .map(|v| v.powi(4) + v.powi(3) + v * v + v)
        .collect();
    y.extend((0..noise).map(|_| rng.random_range(-5.0..5.0)));
    x.truncate(rows + noise);
    (x, y)
}

fn dataset(x: &[f64]) -> Dataset<f64> {
    Dataset::from_columns(vec!["x".into()], vec![x.to_vec()]).unwrap()
}

#[test]
fn weights_of_one_give_the_unweighted_run_bit_for_bit() {
    let (x, y) = koza1_with_noise(150, 0);
    for local_search in [false, true] {
        let config = config(local_search);
        let plain = run(&config, &dataset(&x), &y).unwrap();
        let ones = dataset(&x).with_weights(vec![1.0; x.len()]).unwrap();
        let weighted = run(&config, &ones, &y).unwrap();
        assert_eq!(plain.best, weighted.best, "local search {local_search}");
        assert_eq!(plain.history, weighted.history);
        // f32 too.
        let x32: Vec<f32> = x.iter().map(|&v| v as f32).collect();
        let y32: Vec<f32> = y.iter().map(|&v| v as f32).collect();
        let data32 = Dataset::from_columns(vec!["x".into()], vec![x32]).unwrap();
        let plain = run(&config, &data32, &y32).unwrap();
        let ones = data32.with_weights(vec![1.0f32; x.len()]).unwrap();
        assert_eq!(plain.best, run(&config, &ones, &y32).unwrap().best);
    }
}

#[test]
fn rows_of_weight_zero_do_not_count() {
    let (good, noise) = (200, 200);
    let (x, y) = koza1_with_noise(good, noise);
    let weights: Vec<f64> = (0..good + noise)
        .map(|r| if r < good { 1.0 } else { 0.0 })
        .collect();
    let config = config(true);
    let weighted = run(&config, &dataset(&x).with_weights(weights).unwrap(), &y).unwrap();
    let plain = run(&config, &dataset(&x), &y).unwrap();
    // Scored independently on the good rows alone.
    let mse_on_good = |best: &gpcal_evolve::Individual| {
        let model = Model {
            program: best.program.clone(),
            scaling: best.scaling,
        };
        let predicted = model.predict(&dataset(&x[..good])).unwrap();
        predicted
            .iter()
            .zip(&y[..good])
            .map(|(p, t)| (p - t) * (p - t))
            .sum::<f64>()
            / good as f64
    };
    let (w, p) = (mse_on_good(&weighted.best), mse_on_good(&plain.best));
    assert!(w < 1e-3, "weighted fit's MSE on the weighted rows: {w}");
    assert!(
        p > 10.0 * w,
        "the noise should hurt the unweighted fit: {p} vs {w}"
    );
    // The fitness the weighted run reports is the MSE over the weighted rows.
    assert!(
        (weighted.best.fitness - w).abs() <= 1e-9 * (1.0 + w),
        "{} vs {w}",
        weighted.best.fitness
    );
}

#[test]
fn integer_weights_count_as_copies() {
    let p = [1.0, 2.5, -0.5, 4.0, 3.0, 0.25];
    let t = [1.5, 2.0, 0.0, 3.0, 3.5, -1.0];
    let w = [2.0, 1.0, 3.0, 0.0, 1.0, 4.0];
    let (mut pc, mut tc) = (Vec::new(), Vec::new());
    for i in 0..p.len() {
        for _ in 0..w[i] as usize {
            pc.push(p[i]);
            tc.push(t[i]);
        }
    }
    let stats = TargetStats::weighted(&t, Some(&w));
    for metric in [
        FitMetric::Mse,
        FitMetric::Rmse,
        FitMetric::Mae,
        FitMetric::Nmse,
        FitMetric::R2,
    ] {
        for scaling in [false, true] {
            let (weighted, line) = evaluate_with(&p, &t, Some(&w), &stats, metric, scaling);
            let (copies, copies_line) = evaluate(&pc, &tc, metric, scaling);
            assert!(
                (weighted - copies).abs() < 1e-12,
                "{metric:?} {scaling}: {weighted} vs {copies}"
            );
            assert!(
                (line.0 - copies_line.0).abs() < 1e-12 && (line.1 - copies_line.1).abs() < 1e-12
            );
        }
    }
    // Scores of a model: weighted R^2 and RMSE equal those over the copies.
    let model = Model {
        program: parse("x", &["x".to_string()]).unwrap(),
        scaling: (1.0, 0.0),
    };
    let weighted = Dataset::from_columns(vec!["x".into()], vec![p.to_vec()])
        .unwrap()
        .with_weights(w.to_vec())
        .unwrap();
    let copies = Dataset::from_columns(vec!["x".into()], vec![pc.clone()]).unwrap();
    let (a, b) = (
        model.score(&weighted, &t).unwrap(),
        model.score(&copies, &tc).unwrap(),
    );
    assert!(
        (a.r2 - b.r2).abs() < 1e-12 && (a.rmse - b.rmse).abs() < 1e-12,
        "{a:?} vs {b:?}"
    );
}

#[test]
fn local_search_fits_the_weighted_rows() {
    // y = 1.7 sin(x) + 0.3 on the rows that count; the rest is corrupt and weighted zero.
    let names = vec!["x".to_string()];
    let x: Vec<f64> = (0..300).map(|i| i as f64 / 50.0 - 3.0).collect();
    let weights: Vec<f64> = (0..300)
        .map(|i| {
            if i % 3 == 0 {
                0.0
            } else {
                0.5 + (i % 7) as f64
            }
        })
        .collect();
    let target: Vec<f64> = x
        .iter()
        .enumerate()
        .map(|(i, v)| {
            if i % 3 == 0 {
                100.0
            } else {
                1.7 * v.sin() + 0.3
            }
        })
        .collect();
    let data = Dataset::from_columns(names.clone(), vec![x])
        .unwrap()
        .with_weights(weights)
        .unwrap();
    let start = parse("1.0 * sin(x) + 0.0", &names)
        .unwrap()
        .validate(1)
        .unwrap();
    let found = optimise_constants(&start, &data, &target, 30, false).program;
    let constants = &found.constants;
    assert!(
        (constants[0] - 1.7).abs() < 1e-7 && (constants[1] - 0.3).abs() < 1e-7,
        "{constants:?}"
    );
    // With the scaling fitted too, the corrupt rows still do not pull the line.
    let found = optimise_constants(&start, &data, &target, 30, true).program;
    let valid = found.validate(1).unwrap();
    let mut values = vec![0.0; data.rows()];
    valid
        .evaluate(&data, &mut values, &mut Scratch::new())
        .unwrap();
    let worst = (0..data.rows())
        .filter(|i| i % 3 != 0)
        .map(|i| (values[i] - target[i]).abs())
        .fold(0.0, f64::max);
    // The program's own output need not equal the target (its scaling is
    // refitted by the run); an affine map of it must.
    let (a, b) = gpcal_evolve::local_search::least_squares_line(
        &(0..data.rows())
            .filter(|i| i % 3 != 0)
            .map(|i| values[i])
            .collect::<Vec<_>>(),
        &(0..data.rows())
            .filter(|i| i % 3 != 0)
            .map(|i| target[i])
            .collect::<Vec<_>>(),
    );
    let residual = (0..data.rows())
        .filter(|i| i % 3 != 0)
        .map(|i| (a * values[i] + b - target[i]).abs())
        .fold(0.0, f64::max);
    assert!(residual < 1e-6, "affine residual {residual} (raw {worst})");
}

#[test]
fn a_checkpoint_is_refused_for_other_weights() {
    let (x, y) = koza1_with_noise(100, 0);
    let mut config = config(false);
    config.generations = 3;
    let data = dataset(&x).with_weights(vec![1.0; 100]).unwrap();
    let mut saved = None;
    run_resumable(&config, &data, &y, None, &mut |state| {
        saved = Some(state.clone());
        Ok(())
    })
    .unwrap();
    let other: Vec<f64> = (0..100).map(|r| 1.0 + (r % 2) as f64).collect();
    let data = dataset(&x).with_weights(other).unwrap();
    let err = run_resumable(&config, &data, &y, saved, &mut |_| Ok(())).unwrap_err();
    assert!(err.to_string().contains("data"), "{err}");
}
