//! The GP engine's two inner costs per individual, on Koza-1 data (10,000
//! rows, f32 and f64): scoring one program's predictions (fitness with linear
//! scaling) and 10 Levenberg-Marquardt iterations on a program's constants;
//! and the local search at a calibration layer's size (150 rows of joint
//! features, a correction with 19 constants), where its per-step costs (the
//! normal equations, the damped step) rather than evaluation dominate.
//! `cargo bench -p gpcal-benches --bench engine`.

use criterion::{Criterion, criterion_group, criterion_main};
use gpcal_evolve::fitness::{Metric, TargetStats, evaluate_with};
use gpcal_evolve::local_search::optimise_constants;
use gpcal_vm::infix::parse;
use gpcal_vm::{Dataset, Real, Scratch};

const ROWS: usize = 10_000;
/// A typical evolved shape: 9 constants under sin, cos, products and a quotient.
const PROGRAM: &str =
    "sin(0.9 * x + 0.2) * (1.3 * x * x + 0.4) + cos(0.7 * x - 0.1) / (x * 0.5 + 2.2) - 0.3 * x";

fn koza1() -> (Vec<f64>, Vec<f64>) {
    let x: Vec<f64> = (0..ROWS)
        .map(|i| (i as f64 * 0.618_033_988_75).fract() * 2.0 - 1.0)
        .collect();
    let y = x
        .iter()
        .map(|v| v.powi(4) + v.powi(3) + v * v + v)
        .collect();
    (x, y)
}

fn bench_precision<T: Real + Into<f64>>(c: &mut Criterion, label: &str, narrow: fn(f64) -> T) {
    let (x, y) = koza1();
    let names = vec!["x".to_string()];
    let data =
        Dataset::from_columns(names.clone(), vec![x.iter().map(|&v| narrow(v)).collect()]).unwrap();
    let target: Vec<T> = y.iter().map(|&v| narrow(v)).collect();
    let program = parse(PROGRAM, &names).unwrap().validate(1).unwrap();
    let mut predictions = vec![T::ZERO; ROWS];
    program
        .evaluate(&data, &mut predictions, &mut Scratch::new())
        .unwrap();
    let mut group = c.benchmark_group("engine");
    // The target's statistics are computed once per population, as the engine does.
    let stats = TargetStats::new(&target);
    group.bench_function(format!("fitness_10k_rows/{label}"), |b| {
        b.iter(|| evaluate_with(&predictions, &target, None, &stats, Metric::Mse, true))
    });
    group.sample_size(20);
    group.bench_function(
        format!("local_search_10_iterations_10k_rows/{label}"),
        |b| b.iter(|| optimise_constants(&program, &data, &y, 10, true)),
    );
    group.finish();
}

/// A correction as calibration layers evolve them: trigonometric terms of
/// joint angles times gravity torques and their sines and cosines.
const CORRECTION: &str = "sin(1.1 * q2 + 0.3) * (0.8 * tau2 + 0.2 * cos_q3) \
    + cos(0.7 * q3 - 0.4 * q2) * (1.3 * sin_q2 - 0.5 * tau3) + 0.6 * q1 * cos_q1 \
    + sin(0.9 * q5) * (0.4 * tau2) - 0.2 * temperature * sin_q2 + 0.05 * q4 \
    + 0.3 * tau4 * cos_q4 - 0.15 * sin_q5 * tau5 + 0.7 * cos(0.5 * q6) * (1.2 * sin_q6) + 0.01";
const CALIBRATION_ROWS: usize = 150;

/// Joint angles, their sines and cosines, torque-like inputs and a
/// temperature over `CALIBRATION_ROWS` poses (a deterministic spread).
fn joint_features() -> (Vec<String>, Vec<Vec<f64>>) {
    let spread = |i: usize, k: usize| ((i * (7 + 6 * k)) as f64 * 0.618_033_988_75).fract();
    let mut names = Vec::new();
    let mut columns = Vec::new();
    let q: Vec<Vec<f64>> = (0..6)
        .map(|k| {
            (0..CALIBRATION_ROWS)
                .map(|i| 4.0 * spread(i, k) - 2.0)
                .collect()
        })
        .collect();
    for (k, angles) in q.iter().enumerate() {
        names.push(format!("q{}", k + 1));
        columns.push(angles.clone());
    }
    for (k, angles) in q.iter().enumerate() {
        names.push(format!("sin_q{}", k + 1));
        columns.push(angles.iter().map(|a| a.sin()).collect());
        names.push(format!("cos_q{}", k + 1));
        columns.push(angles.iter().map(|a| a.cos()).collect());
    }
    for k in 0..6 {
        names.push(format!("tau{}", k + 1));
        let next = &q[(k + 1) % 6];
        columns.push(
            q[k].iter()
                .zip(next)
                .map(|(a, b)| 30.0 * (a + 0.5 * b).cos())
                .collect(),
        );
    }
    names.push("temperature".into());
    columns.push(
        (0..CALIBRATION_ROWS)
            .map(|i| 20.0 + 10.0 * spread(i, 9))
            .collect(),
    );
    (names, columns)
}

fn calibration_sized<T: Real + Into<f64>>(c: &mut Criterion, label: &str, narrow: fn(f64) -> T) {
    let (names, columns) = joint_features();
    let start = parse(CORRECTION, &names).unwrap().fold_weighted_leaves();
    // The target: the same shape with other constants (a child near, not at,
    // its optimum), as a correction in radians.
    let mut truth = start.clone();
    for (i, c) in truth.constants.iter_mut().enumerate() {
        *c *= 1.0 + 0.2 * ((i as f64) * 1.7).sin();
    }
    let wide = Dataset::from_columns(names.clone(), columns.clone()).unwrap();
    let truth = truth.validate(names.len()).unwrap();
    let mut target = vec![0.0; CALIBRATION_ROWS];
    truth
        .evaluate(&wide, &mut target, &mut Scratch::new())
        .unwrap();
    let target: Vec<f64> = target.iter().map(|t| t * 1e-4).collect();
    let narrowed = columns
        .iter()
        .map(|c| c.iter().map(|&v| narrow(v)).collect())
        .collect();
    let data = Dataset::from_columns(names.clone(), narrowed).unwrap();
    let program = start.validate(names.len()).unwrap();
    let mut group = c.benchmark_group("engine");
    group.bench_function(
        format!(
            "local_search_10_iterations_calibration_{}_constants/{label}",
            program.constants().len()
        ),
        |b| b.iter(|| optimise_constants(&program, &data, &target, 10, true)),
    );
    group.finish();
}

fn engine(c: &mut Criterion) {
    bench_precision::<f32>(c, "f32", |v| v as f32);
    bench_precision::<f64>(c, "f64", |v| v);
    calibration_sized::<f32>(c, "f32", |v| v as f32);
    calibration_sized::<f64>(c, "f64", |v| v);
}

criterion_group!(benches, engine);
criterion_main!(benches);
