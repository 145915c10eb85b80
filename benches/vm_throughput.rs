//! Operon's protocol for {arith, full} x {f32, f64} x {1 thread, all threads}.
//! Criterion's "elem/s" here is node evaluations per second (GPops/s x 1e9).

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use gpcal_benches::{node_rows, operon_protocol};
use gpcal_vm::population::evaluate_population;
use gpcal_vm::{Op, Real};

fn protocol<T: Real>(c: &mut Criterion, set: &str, functions: &[Op]) {
    let (programs, data) = operon_protocol::<T>(functions);
    let mut group = c.benchmark_group(format!("vm_throughput/{set}/{}", T::NAME));
    group.throughput(Throughput::Elements(node_rows(&programs, &data)));
    group.sample_size(10);
    let cores = rayon::current_num_threads();
    for threads in [1, cores] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        group.bench_function(format!("{threads}_threads"), |b| {
            b.iter(|| {
                pool.install(|| {
                    evaluate_population(&programs, &data, 0..data.rows(), |_, v| v[0].to_f64())
                        .unwrap()
                })
            })
        });
    }
    group.finish();
}

fn throughput(c: &mut Criterion) {
    protocol::<f32>(c, "arith", &Op::ARITHMETIC);
    protocol::<f64>(c, "arith", &Op::ARITHMETIC);
    protocol::<f32>(c, "full", &Op::FUNCTIONS);
    protocol::<f64>(c, "full", &Op::FUNCTIONS);
}

criterion_group!(benches, throughput);
criterion_main!(benches);
