//! Cost of each operation in ns per row: a program applying one operation 32
//! times over a dataset of 12,800 rows. Criterion's "elem/s" counts operation-rows
//! (its reciprocal is the ns per row the README quotes).
//!
//! The data are `±[1, 1.1]`, so chains of products neither underflow into
//! subnormals (which x86 handles in slow microcode) nor stay trivially constant.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use gpcal_vm::throughput::random_dataset;
use gpcal_vm::{Dataset, Instr, Op, Program, Real, Scratch};

const APPLICATIONS: usize = 32;

/// `x0 op x1 op x2 ...` for binary ops, `op(op(...op(x0)))` for unary ones.
fn chain(op: Op) -> Program {
    let mut code = vec![Instr::var(0)];
    for i in 0..APPLICATIONS {
        if op.arity() == 2 {
            code.push(Instr::var((i % 3 + 1) as u16));
        }
        code.push(Instr::function(op));
    }
    Program::new(code, vec![])
}

fn per_op<T: Real>(c: &mut Criterion) {
    let uniform = random_dataset::<f64>(12_800, 4, 3);
    let columns = uniform
        .columns()
        .iter()
        .map(|c| {
            c.iter()
                .map(|&u| T::from_f64(u.signum() * (1.0 + 0.1 * u.abs())))
                .collect()
        })
        .collect();
    let data = Dataset::from_unnamed_columns(columns).unwrap();
    let mut group = c.benchmark_group(format!("vm_per_op/{}", T::NAME));
    group.throughput(Throughput::Elements((APPLICATIONS * data.rows()) as u64));
    group.sample_size(10);
    for op in Op::FUNCTIONS {
        let program = chain(op).validate(4).unwrap();
        let mut scratch = Scratch::new();
        let mut out = vec![T::ZERO; data.rows()];
        group.bench_function(op.name(), |b| {
            b.iter(|| program.evaluate(&data, &mut out, &mut scratch).unwrap())
        });
    }
    group.finish();
}

fn ops(c: &mut Criterion) {
    per_op::<f32>(c);
    per_op::<f64>(c);
}

criterion_group!(benches, ops);
criterion_main!(benches);
