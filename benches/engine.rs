//! The GP engine's two inner costs per individual, on Koza-1 data (10,000
//! rows, f32 and f64): scoring one program's predictions (fitness with linear
//! scaling) and 10 Levenberg-Marquardt iterations on a program's constants.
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

fn engine(c: &mut Criterion) {
    bench_precision::<f32>(c, "f32", |v| v as f32);
    bench_precision::<f64>(c, "f64", |v| v);
}

criterion_group!(benches, engine);
criterion_main!(benches);
