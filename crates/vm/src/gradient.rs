//! Forward-mode derivatives of a program's output with respect to each of its
//! constants, over the dataset block by block: the Jacobian that local
//! constant optimisation (Levenberg-Marquardt) needs, exact rather than by
//! finite differences.
//!
//! Each stack slot carries a block of values and, per constant, a block of
//! tangents; every operation applies its derivative rule alongside its value.
//! Values use the VM's scalar definitions (`op.rs`), so they equal what the
//! interpreter computes. Where an operation is protected or saturated (a
//! denominator below 0.001, a clamped `exp`), its derivative is that of the
//! branch taken, so a protected constant value is flat, as the function is.

use crate::dataset::Dataset;
use crate::interpreter::BLOCK;
use crate::op::Op;
use crate::real::Real;
use crate::validate::ValidProgram;

/// One stack slot: values and `constants` tangent blocks. `depends` marks the
/// constants the slot's subtree contains: every other tangent is zero and is
/// neither stored nor computed (most subtrees hold a few of a program's constants).
struct Slot {
    value: Vec<f64>,
    tangent: Vec<f64>,
    depends: Vec<bool>,
}

/// Working memory for [`constant_jacobian_with`], reused between calls (local
/// search evaluates the same program many times).
#[derive(Default)]
pub struct GradientScratch {
    stack: Vec<Slot>,
    partials: Vec<f64>,
}

/// Values of `program` on `rows` of `data`, and the derivative of each value
/// with respect to each constant: `jacobian[k * rows.len() + i]` is
/// d value_i / d constant_k.
pub fn constant_jacobian(
    program: &ValidProgram,
    data: &Dataset<f64>,
    rows: std::ops::Range<usize>,
) -> (Vec<f64>, Vec<f64>) {
    let n = rows.len();
    let mut values = vec![0.0; n];
    let mut jacobian = vec![0.0; n * program.constants().len()];
    constant_jacobian_with(
        &mut GradientScratch::default(),
        program,
        data,
        rows,
        &mut values,
        &mut jacobian,
    );
    (values, jacobian)
}

/// [`constant_jacobian`] into caller-owned buffers (`values`: rows; `jacobian`:
/// rows x constants, zero where a value does not depend on a constant).
pub fn constant_jacobian_with(
    scratch: &mut GradientScratch,
    program: &ValidProgram,
    data: &Dataset<f64>,
    rows: std::ops::Range<usize>,
    values: &mut [f64],
    jacobian: &mut [f64],
) {
    let k = program.constants().len();
    let depth = program.stack_depth().max(1);
    let stack = &mut scratch.stack;
    if stack.len() < depth {
        stack.resize_with(depth, || Slot {
            value: vec![0.0; BLOCK],
            tangent: Vec::new(),
            depends: Vec::new(),
        });
    }
    for slot in stack.iter_mut() {
        if slot.tangent.len() < BLOCK * k {
            slot.tangent.resize(BLOCK * k, 0.0);
        }
        slot.depends.resize(k, false);
    }
    scratch.partials.resize(2 * BLOCK, 0.0);
    let (da, db) = scratch.partials.split_at_mut(BLOCK);
    let blocks = Blocks {
        program,
        data,
        rows,
        k,
    };
    match crate::interpreter::SimdLevel::detect() {
        // SAFETY: `detect` found AVX2 and FMA on this CPU. The kernels' fused
        // multiply-adds then compile to instructions instead of libm's software
        // fma (measured: half the local search's time went there).
        #[cfg(target_arch = "x86_64")]
        crate::interpreter::SimdLevel::Avx2 => unsafe {
            blocks_fma(&blocks, stack, da, db, values, jacobian)
        },
        // SAFETY: `detect` found AVX-512 (and AVX2, FMA) on this CPU. Twice the
        // f64 lanes; the kernels give the same bits at any width.
        #[cfg(target_arch = "x86_64")]
        crate::interpreter::SimdLevel::Avx512 => unsafe {
            blocks_avx512(&blocks, stack, da, db, values, jacobian)
        },
        _ => blocks.run(stack, da, db, values, jacobian),
    }
}

/// The block loop's inputs.
struct Blocks<'a> {
    program: &'a ValidProgram,
    data: &'a Dataset<f64>,
    rows: std::ops::Range<usize>,
    k: usize,
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn blocks_fma(
    blocks: &Blocks,
    stack: &mut [Slot],
    da: &mut [f64],
    db: &mut [f64],
    values: &mut [f64],
    jacobian: &mut [f64],
) {
    blocks.run(stack, da, db, values, jacobian)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512vl,avx512dq,avx512bw,avx2,fma")]
unsafe fn blocks_avx512(
    blocks: &Blocks,
    stack: &mut [Slot],
    da: &mut [f64],
    db: &mut [f64],
    values: &mut [f64],
    jacobian: &mut [f64],
) {
    blocks.run(stack, da, db, values, jacobian)
}

impl Blocks<'_> {
    #[inline(always)]
    fn run(
        &self,
        stack: &mut [Slot],
        da: &mut [f64],
        db: &mut [f64],
        values: &mut [f64],
        jacobian: &mut [f64],
    ) {
        let Blocks {
            program,
            data,
            ref rows,
            k,
        } = *self;
        let n = rows.len();
        let mut start = rows.start;
        while start < rows.end {
            let len = BLOCK.min(rows.end - start);
            let top = run_block(program, data, start, len, k, stack, da, db);
            let offset = start - rows.start;
            let result = &stack[top];
            values[offset..offset + len].copy_from_slice(&result.value[..len]);
            for c in 0..k {
                let out = &mut jacobian[c * n + offset..c * n + offset + len];
                if result.depends[c] {
                    out.copy_from_slice(&result.tangent[c * BLOCK..c * BLOCK + len]);
                } else {
                    out.fill(0.0);
                }
            }
            start += len;
        }
    }
}

/// Evaluates one block; returns the index of the result slot.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn run_block(
    program: &ValidProgram,
    data: &Dataset<f64>,
    start: usize,
    len: usize,
    k: usize,
    stack: &mut [Slot],
    da: &mut [f64],
    db: &mut [f64],
) -> usize {
    let mut sp = 0usize;
    for instr in program.code() {
        match instr.op {
            Op::Var => {
                let column = &data.column(instr.arg as usize)[start..start + len];
                let slot = &mut stack[sp];
                slot.value[..len].copy_from_slice(column);
                slot.depends.fill(false);
                sp += 1;
            }
            Op::Const => {
                let index = instr.arg as usize;
                let slot = &mut stack[sp];
                slot.value[..len].fill(program.constants()[index]);
                slot.depends.fill(false);
                slot.depends[index] = true;
                slot.tangent[index * BLOCK..index * BLOCK + len].fill(1.0);
                sp += 1;
            }
            op if op.arity() == 2 => {
                let (lower, upper) = stack.split_at_mut(sp - 1);
                let a = &mut lower[sp - 2];
                let b = &upper[0];
                binary_block(
                    op,
                    &mut a.value[..len],
                    &b.value[..len],
                    &mut da[..len],
                    &mut db[..len],
                );
                for c in 0..k {
                    let block = c * BLOCK..c * BLOCK + len;
                    match (a.depends[c], b.depends[c]) {
                        (true, true) => {
                            let (ta, tb) = (&mut a.tangent[block.clone()], &b.tangent[block]);
                            for i in 0..len {
                                ta[i] = da[i] * ta[i] + db[i] * tb[i];
                            }
                        }
                        (true, false) => {
                            for (t, d) in a.tangent[block].iter_mut().zip(&da[..len]) {
                                *t *= d;
                            }
                        }
                        (false, true) => {
                            let (ta, tb) = (&mut a.tangent[block.clone()], &b.tangent[block]);
                            for i in 0..len {
                                ta[i] = db[i] * tb[i];
                            }
                            a.depends[c] = true;
                        }
                        (false, false) => {}
                    }
                }
                sp -= 1;
            }
            op => {
                let a = &mut stack[sp - 1];
                unary_block(op, &mut a.value[..len], &mut da[..len]);
                for c in (0..k).filter(|&c| a.depends[c]) {
                    for (t, d) in a.tangent[c * BLOCK..c * BLOCK + len]
                        .iter_mut()
                        .zip(&da[..len])
                    {
                        *t *= d;
                    }
                }
            }
        }
    }
    sp - 1
}

/// `binary` over a block, with the operation chosen once outside the loop: each
/// arm is its own loop over a known operation, so it vectorises (a match per
/// element kept the loop scalar and took half the local search's time).
#[inline(always)]
fn binary_block(op: Op, a: &mut [f64], b: &[f64], da: &mut [f64], db: &mut [f64]) {
    #[inline(always)]
    fn each(
        a: &mut [f64],
        b: &[f64],
        da: &mut [f64],
        db: &mut [f64],
        f: impl Fn(f64, f64) -> (f64, f64, f64),
    ) {
        for (((x, &y), dx), dy) in a.iter_mut().zip(b).zip(da.iter_mut()).zip(db.iter_mut()) {
            (*x, *dx, *dy) = f(*x, y);
        }
    }
    match op {
        Op::Add => each(a, b, da, db, |x, y| binary(Op::Add, x, y)),
        Op::Sub => each(a, b, da, db, |x, y| binary(Op::Sub, x, y)),
        Op::Mul => each(a, b, da, db, |x, y| binary(Op::Mul, x, y)),
        Op::Div => each(a, b, da, db, |x, y| binary(Op::Div, x, y)),
        _ => each(a, b, da, db, |x, y| binary(Op::Aq, x, y)),
    }
}

/// `unary` over a block, the operation chosen outside the loop (as `binary_block`).
#[inline(always)]
fn unary_block(op: Op, a: &mut [f64], da: &mut [f64]) {
    #[inline(always)]
    fn each(a: &mut [f64], da: &mut [f64], f: impl Fn(f64) -> (f64, f64)) {
        for (x, d) in a.iter_mut().zip(da.iter_mut()) {
            (*x, *d) = f(*x);
        }
    }
    match op {
        Op::Neg => each(a, da, |x| unary(Op::Neg, x)),
        Op::Square => each(a, da, |x| unary(Op::Square, x)),
        Op::Abs => each(a, da, |x| unary(Op::Abs, x)),
        Op::Sin => each(a, da, |x| unary(Op::Sin, x)),
        Op::Cos => each(a, da, |x| unary(Op::Cos, x)),
        Op::Tanh => each(a, da, |x| unary(Op::Tanh, x)),
        Op::Exp => each(a, da, |x| unary(Op::Exp, x)),
        Op::Log => each(a, da, |x| unary(Op::Log, x)),
        _ => each(a, da, |x| unary(Op::Sqrt, x)),
    }
}

/// Value and partial derivatives of a binary operation.
#[inline(always)]
fn binary(op: Op, a: f64, b: f64) -> (f64, f64, f64) {
    match op {
        Op::Add => (f64::op_add(a, b), 1.0, 1.0),
        Op::Sub => (f64::op_sub(a, b), 1.0, -1.0),
        Op::Mul => (f64::op_mul(a, b), b, a),
        Op::Div => {
            // Branch-free, so the block loop if-converts: both sides are computed
            // on a safe denominator and the protected lanes take zeros.
            let safe = b.abs() > f64::PROTECT;
            let inverse = 1.0 / if safe { b } else { 1.0 };
            let value = f64::op_div(a, b);
            if safe {
                (value, inverse, -(a * inverse) * inverse)
            } else {
                (value, 0.0, 0.0)
            }
        }
        _ => {
            let q = 1.0 + b * b;
            let root = q.sqrt();
            (f64::op_aq(a, b), 1.0 / root, -a * b / (q * root))
        }
    }
}

/// Value and derivative of a unary operation.
#[inline(always)]
fn unary(op: Op, a: f64) -> (f64, f64) {
    match op {
        Op::Neg => (-a, -1.0),
        Op::Square => (f64::op_square(a), 2.0 * a),
        Op::Abs => (a.abs(), sign(a)),
        Op::Sin => (f64::op_sin(a), f64::op_cos(a)),
        Op::Cos => (f64::op_cos(a), -f64::op_sin(a)),
        Op::Tanh => {
            let t = f64::op_tanh(a);
            (t, 1.0 - t * t)
        }
        Op::Exp => {
            let v = f64::op_exp(a);
            let inside = a > f64::EXP_LO && a < f64::EXP_HI;
            (v, if inside { v } else { 0.0 })
        }
        Op::Log => {
            let v = f64::op_log(a);
            (v, if a.abs() > f64::PROTECT { 1.0 / a } else { 0.0 })
        }
        _ => {
            let v = f64::op_sqrt(a);
            (v, if v > 0.0 { sign(a) / (2.0 * v) } else { 0.0 })
        }
    }
}

#[inline(always)]
fn sign(a: f64) -> f64 {
    let positive = if a > 0.0 { 1.0 } else { 0.0 };
    let negative = if a < 0.0 { 1.0 } else { 0.0 };
    positive - negative
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::infix::parse;
    use crate::interpreter::Scratch;

    /// Derivatives against central differences of the VM itself, and values
    /// against the interpreter, for formulas using every operation.
    #[test]
    fn matches_the_interpreter_and_finite_differences() {
        let names: Vec<String> = vec!["x".into(), "y".into()];
        let x: Vec<f64> = (0..700).map(|i| (i as f64) * 0.013 - 4.0).collect();
        let y: Vec<f64> = (0..700)
            .map(|i| ((i * 7) % 13) as f64 * 0.31 - 2.0)
            .collect();
        let data = Dataset::from_columns(names.clone(), vec![x, y]).unwrap();
        for text in [
            "0.7 * x + sin(1.3 * y) - cos(x * 0.4) * 2.1",
            "x / (y + 1.7) + aq(x, 0.6 * y) - tanh(0.8 * x)",
            "exp(0.3 * x) + log(x * 1.1 + 0.2) + sqrt(y * 2.2 - 0.4)",
            "square(0.5 * x - 1.2) + abs(y - 0.3) + -(0.9 * y)",
        ] {
            let program = parse(text, &names).unwrap().validate(2).unwrap();
            let n = data.rows();
            let (values, jacobian) = constant_jacobian(&program, &data, 0..n);
            let mut vm = vec![0.0; n];
            program
                .evaluate(&data, &mut vm, &mut Scratch::new())
                .unwrap();
            assert_eq!(values, vm, "{text}");
            for c in 0..program.constants().len() {
                let h = 1e-6;
                let shifted = |delta: f64| {
                    let mut p = program.clone();
                    let mut constants = p.constants().to_vec();
                    constants[c] += delta;
                    p.set_constants(&constants).unwrap();
                    let mut out = vec![0.0; n];
                    p.evaluate(&data, &mut out, &mut Scratch::new()).unwrap();
                    out
                };
                let (up, down) = (shifted(h), shifted(-h));
                for i in 0..n {
                    let numeric = (up[i] - down[i]) / (2.0 * h);
                    let exact = jacobian[c * n + i];
                    assert!(
                        (numeric - exact).abs() < 1e-5 * (1.0 + exact.abs()),
                        "{text}: constant {c}, row {i}: {exact} vs {numeric}"
                    );
                }
            }
        }
    }
}
