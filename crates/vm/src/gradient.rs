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
struct Slot<T> {
    value: Vec<T>,
    tangent: Vec<T>,
    depends: Vec<bool>,
}

/// Working memory for [`constant_jacobian_with`], reused between calls (local
/// search evaluates the same program many times).
pub struct GradientScratch<T> {
    stack: Vec<Slot<T>>,
    partials: Vec<T>,
}

impl<T> Default for GradientScratch<T> {
    fn default() -> Self {
        GradientScratch {
            stack: Vec::new(),
            partials: Vec::new(),
        }
    }
}

/// Values of `program` on `rows` of `data`, and the derivative of each value
/// with respect to each constant: `jacobian[k * rows.len() + i]` is
/// d value_i / d constant_k.
pub fn constant_jacobian<T: Real>(
    program: &ValidProgram,
    data: &Dataset<T>,
    rows: std::ops::Range<usize>,
) -> (Vec<T>, Vec<T>) {
    let n = rows.len();
    let mut values = vec![T::ZERO; n];
    let mut jacobian = vec![T::ZERO; n * program.constants().len()];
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
pub fn constant_jacobian_with<T: Real>(
    scratch: &mut GradientScratch<T>,
    program: &ValidProgram,
    data: &Dataset<T>,
    rows: std::ops::Range<usize>,
    values: &mut [T],
    jacobian: &mut [T],
) {
    let n = rows.len();
    let k = program.constants().len();
    let mut into = IntoBuffers {
        values,
        jacobian,
        n,
        k,
    };
    constant_jacobian_blocks(scratch, program, data, rows, &mut into);
}

/// Receives a Jacobian pass block by block, while the block is still in L1:
/// a consumer that reduces it at once (local search's normal equations) never
/// stores the rows x constants Jacobian.
pub trait JacobianSink<T> {
    /// Called once per block, in row order. Implementations should be
    /// `#[inline(always)]`: they are then compiled inside the pass's
    /// CPU-specific loop (fused multiply-adds, wide vectors).
    fn block(&mut self, block: JacobianBlock<'_, T>);
}

/// Rows `offset..offset + values.len()` of the requested range: their values
/// and, per constant, their derivatives.
pub struct JacobianBlock<'a, T> {
    pub offset: usize,
    pub values: &'a [T],
    tangents: &'a [T],
    depends: &'a [bool],
}

impl<'a, T> JacobianBlock<'a, T> {
    /// d value / d constant `c` for this block's rows; `None` where the
    /// program's value does not depend on that constant (all zeros).
    #[inline(always)]
    pub fn column(&self, c: usize) -> Option<&'a [T]> {
        let len = self.values.len();
        self.depends[c].then(|| &self.tangents[c * BLOCK..c * BLOCK + len])
    }
}

/// The sink behind [`constant_jacobian_with`]: copies every block out.
struct IntoBuffers<'a, T> {
    values: &'a mut [T],
    jacobian: &'a mut [T],
    n: usize,
    k: usize,
}

impl<T: Real> JacobianSink<T> for IntoBuffers<'_, T> {
    #[inline(always)]
    fn block(&mut self, block: JacobianBlock<'_, T>) {
        let (offset, len) = (block.offset, block.values.len());
        self.values[offset..offset + len].copy_from_slice(block.values);
        for c in 0..self.k {
            let out = &mut self.jacobian[c * self.n + offset..c * self.n + offset + len];
            match block.column(c) {
                Some(column) => out.copy_from_slice(column),
                None => out.fill(T::ZERO),
            }
        }
    }
}

/// The Jacobian pass over `rows`, handed to `sink` one block at a time.
pub fn constant_jacobian_blocks<T: Real, S: JacobianSink<T>>(
    scratch: &mut GradientScratch<T>,
    program: &ValidProgram,
    data: &Dataset<T>,
    rows: std::ops::Range<usize>,
    sink: &mut S,
) {
    let k = program.constants().len();
    let depth = program.stack_depth().max(1);
    let stack = &mut scratch.stack;
    if stack.len() < depth {
        stack.resize_with(depth, || Slot {
            value: vec![T::ZERO; BLOCK],
            tangent: Vec::new(),
            depends: Vec::new(),
        });
    }
    for slot in stack.iter_mut() {
        if slot.tangent.len() < BLOCK * k {
            slot.tangent.resize(BLOCK * k, T::ZERO);
        }
        slot.depends.resize(k, false);
    }
    scratch.partials.resize(2 * BLOCK, T::ZERO);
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
        crate::interpreter::SimdLevel::Avx2 => unsafe { blocks_fma(&blocks, stack, da, db, sink) },
        // SAFETY: `detect` found AVX-512 (and AVX2, FMA) on this CPU. Twice the
        // f64 lanes; the kernels give the same bits at any width.
        #[cfg(target_arch = "x86_64")]
        crate::interpreter::SimdLevel::Avx512 => unsafe {
            blocks_avx512(&blocks, stack, da, db, sink)
        },
        _ => blocks.run(stack, da, db, sink),
    }
}

/// The block loop's inputs.
struct Blocks<'a, T> {
    program: &'a ValidProgram,
    data: &'a Dataset<T>,
    rows: std::ops::Range<usize>,
    k: usize,
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn blocks_fma<T: Real, S: JacobianSink<T>>(
    blocks: &Blocks<T>,
    stack: &mut [Slot<T>],
    da: &mut [T],
    db: &mut [T],
    sink: &mut S,
) {
    blocks.run(stack, da, db, sink)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512vl,avx512dq,avx512bw,avx2,fma")]
unsafe fn blocks_avx512<T: Real, S: JacobianSink<T>>(
    blocks: &Blocks<T>,
    stack: &mut [Slot<T>],
    da: &mut [T],
    db: &mut [T],
    sink: &mut S,
) {
    blocks.run(stack, da, db, sink)
}

impl<T: Real> Blocks<'_, T> {
    #[inline(always)]
    fn run<S: JacobianSink<T>>(
        &self,
        stack: &mut [Slot<T>],
        da: &mut [T],
        db: &mut [T],
        sink: &mut S,
    ) {
        let Blocks {
            program,
            data,
            ref rows,
            k,
        } = *self;
        let mut start = rows.start;
        while start < rows.end {
            let len = BLOCK.min(rows.end - start);
            let top = run_block(program, data, start, len, k, stack, da, db);
            let result = &stack[top];
            sink.block(JacobianBlock {
                offset: start - rows.start,
                values: &result.value[..len],
                tangents: &result.tangent,
                depends: &result.depends,
            });
            start += len;
        }
    }
}

/// Evaluates one block; returns the index of the result slot.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn run_block<T: Real>(
    program: &ValidProgram,
    data: &Dataset<T>,
    start: usize,
    len: usize,
    k: usize,
    stack: &mut [Slot<T>],
    da: &mut [T],
    db: &mut [T],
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
                // The interpreter's conversion of the pool, so values match it.
                slot.value[..len].fill(T::from_f64(program.constants()[index]));
                slot.depends.fill(false);
                slot.depends[index] = true;
                slot.tangent[index * BLOCK..index * BLOCK + len].fill(T::ONE);
                sp += 1;
            }
            Op::Weighted => {
                let column = &data.column(instr.arg as usize)[start..start + len];
                let index = instr.weight as usize;
                let weight = T::from_f64(program.constants()[index]);
                let slot = &mut stack[sp];
                // d(c x)/dc = x: the tangent is the column itself.
                for (v, &x) in slot.value[..len].iter_mut().zip(column) {
                    *v = T::op_mul(weight, x);
                }
                slot.depends.fill(false);
                slot.depends[index] = true;
                slot.tangent[index * BLOCK..index * BLOCK + len].copy_from_slice(column);
                sp += 1;
            }
            op if op.arity() == 2 => {
                let (lower, upper) = stack.split_at_mut(sp - 1);
                let a = &mut lower[sp - 2];
                let b = &upper[0];
                sp -= 1;
                if matches!(op, Op::Add | Op::Sub) {
                    sum_block(op == Op::Sub, a, b, k, len);
                    continue;
                }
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
                                *t = *t * *d;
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
            }
            op => {
                let a = &mut stack[sp - 1];
                unary_block(op, &mut a.value[..len], &mut da[..len]);
                for c in (0..k).filter(|&c| a.depends[c]) {
                    for (t, d) in a.tangent[c * BLOCK..c * BLOCK + len]
                        .iter_mut()
                        .zip(&da[..len])
                    {
                        *t = *t * *d;
                    }
                }
            }
        }
    }
    sp - 1
}

/// `a + b` (`a - b` when `subtract`) over a block, values and tangents. The
/// partials are exactly 1 and -1, so they are neither stored nor multiplied
/// (the general rule's products by them give these bits), and a constant only
/// `a` depends on is left as it is. In a chain of `+` over
/// weighted leaves (a constant per leaf) the general rule made a pass over
/// every tangent accumulated so far at each `+`, work quadratic in the number
/// of leaves; this makes it linear (a small share of a calibration's time:
/// the Gram sums dominate there).
#[inline(always)]
fn sum_block<T: Real>(subtract: bool, a: &mut Slot<T>, b: &Slot<T>, k: usize, len: usize) {
    let values = a.value[..len].iter_mut().zip(&b.value[..len]);
    if subtract {
        values.for_each(|(x, &y)| *x = T::op_sub(*x, y));
    } else {
        values.for_each(|(x, &y)| *x = T::op_add(*x, y));
    }
    for c in (0..k).filter(|&c| b.depends[c]) {
        let block = c * BLOCK..c * BLOCK + len;
        let (ta, tb) = (&mut a.tangent[block.clone()], &b.tangent[block]);
        match (a.depends[c], subtract) {
            (true, false) => ta.iter_mut().zip(tb).for_each(|(t, &u)| *t = *t + u),
            (true, true) => ta.iter_mut().zip(tb).for_each(|(t, &u)| *t = *t - u),
            (false, false) => ta.copy_from_slice(tb),
            (false, true) => ta.iter_mut().zip(tb).for_each(|(t, &u)| *t = -u),
        }
        a.depends[c] = true;
    }
}

/// `binary` over a block (`Mul`, `Div`, `Aq`; sums take `sum_block`), with
/// the operation chosen once outside the loop: each
/// arm is its own loop over a known operation, so it vectorises (a match per
/// element kept the loop scalar and took half the local search's time).
#[inline(always)]
fn binary_block<T: Real>(op: Op, a: &mut [T], b: &[T], da: &mut [T], db: &mut [T]) {
    #[inline(always)]
    fn each<T: Real>(
        a: &mut [T],
        b: &[T],
        da: &mut [T],
        db: &mut [T],
        f: impl Fn(T, T) -> (T, T, T),
    ) {
        for (((x, &y), dx), dy) in a.iter_mut().zip(b).zip(da.iter_mut()).zip(db.iter_mut()) {
            (*x, *dx, *dy) = f(*x, y);
        }
    }
    match op {
        Op::Mul => each(a, b, da, db, |x, y| binary(Op::Mul, x, y)),
        Op::Div => each(a, b, da, db, |x, y| binary(Op::Div, x, y)),
        _ => each(a, b, da, db, |x, y| binary(Op::Aq, x, y)),
    }
}

/// `unary` over a block, the operation chosen outside the loop (as `binary_block`).
#[inline(always)]
fn unary_block<T: Real>(op: Op, a: &mut [T], da: &mut [T]) {
    #[inline(always)]
    fn each<T: Real>(a: &mut [T], da: &mut [T], f: impl Fn(T) -> (T, T)) {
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
fn binary<T: Real>(op: Op, a: T, b: T) -> (T, T, T) {
    match op {
        Op::Mul => (T::op_mul(a, b), b, a),
        Op::Div => {
            // Branch-free, so the block loop if-converts: both sides are computed
            // on a safe denominator and the protected lanes take zeros.
            let safe = b.abs() > T::PROTECT;
            let inverse = T::ONE / if safe { b } else { T::ONE };
            let value = T::op_div(a, b);
            if safe {
                (value, inverse, -(a * inverse) * inverse)
            } else {
                (value, T::ZERO, T::ZERO)
            }
        }
        _ => {
            let q = T::ONE + b * b;
            let root = q.sqrt();
            (T::op_aq(a, b), T::ONE / root, -a * b / (q * root))
        }
    }
}

/// Value and derivative of a unary operation.
#[inline(always)]
fn unary<T: Real>(op: Op, a: T) -> (T, T) {
    match op {
        Op::Neg => (-a, -T::ONE),
        Op::Square => (T::op_square(a), T::TWO * a),
        Op::Abs => (a.abs(), sign(a)),
        Op::Sin => (T::op_sin(a), T::op_cos(a)),
        Op::Cos => (T::op_cos(a), -T::op_sin(a)),
        Op::Tanh => {
            let t = T::op_tanh(a);
            (t, T::ONE - t * t)
        }
        Op::Exp => {
            let v = T::op_exp(a);
            let inside = a > T::EXP_LO && a < T::EXP_HI;
            (v, if inside { v } else { T::ZERO })
        }
        Op::Log => {
            let v = T::op_log(a);
            (
                v,
                if a.abs() > T::PROTECT {
                    T::ONE / a
                } else {
                    T::ZERO
                },
            )
        }
        _ => {
            let v = T::op_sqrt(a);
            (
                v,
                if v > T::ZERO {
                    sign(a) / (T::TWO * v)
                } else {
                    T::ZERO
                },
            )
        }
    }
}

#[inline(always)]
fn sign<T: Real>(a: T) -> T {
    let positive = if a > T::ZERO { T::ONE } else { T::ZERO };
    let negative = if a < T::ZERO { T::ONE } else { T::ZERO };
    positive - negative
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::infix::parse;
    use crate::interpreter::Scratch;

    /// Derivatives against central differences of the VM itself, and values
    /// against the interpreter, for formulas using every operation (each also
    /// with its `c * x` products as weighted leaves).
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
            let parsed = parse(text, &names).unwrap();
            let folded = parsed.fold_weighted_leaves();
            assert!(folded.len() < parsed.len(), "{text} has weighted leaves");
            for program in [parsed, folded] {
                let program = program.validate(2).unwrap();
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

    /// In f32 the values are the interpreter's bits too, and the derivatives
    /// agree with the f64 pass to f32 precision.
    #[test]
    fn f32_values_match_the_interpreter_and_derivatives_match_f64() {
        let names: Vec<String> = vec!["x".into()];
        let x: Vec<f64> = (0..600).map(|i| (i as f64) * 0.011 - 3.0).collect();
        let x32: Vec<f32> = x.iter().map(|&v| v as f32).collect();
        let data = Dataset::from_columns(names.clone(), vec![x]).unwrap();
        let data32 = Dataset::from_columns(names.clone(), vec![x32]).unwrap();
        let text = "0.7 * x + sin(1.3 * x) / (x * 0.4 + 2.1) + exp(0.2 * x) * tanh(x - 0.5)";
        let program = parse(text, &names)
            .unwrap()
            .fold_weighted_leaves()
            .validate(1)
            .unwrap();
        let n = data.rows();
        let (values, jacobian) = constant_jacobian(&program, &data32, 0..n);
        let mut vm = vec![0.0f32; n];
        program
            .evaluate(&data32, &mut vm, &mut Scratch::new())
            .unwrap();
        assert_eq!(values, vm);
        let (_, wide) = constant_jacobian(&program, &data, 0..n);
        for (narrow, wide) in jacobian.iter().zip(&wide) {
            assert!(
                (f64::from(*narrow) - wide).abs() < 1e-4 * (1.0 + wide.abs()),
                "{narrow} vs {wide}"
            );
        }
    }
}
