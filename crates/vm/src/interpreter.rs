//! The batched interpreter: a validated plan run over the dataset block by block.
//!
//! Rows are processed in blocks of [`block_rows`] rows. For each block the plan's
//! steps run in order; each step is one tight loop over the block, in chunks of
//! [`CHUNK`] lanes that LLVM turns into packed SIMD. Operands come from scratch
//! slots (intermediate results), straight from the dataset column (variables,
//! never copied except for the last, partial block) or as a broadcast scalar
//! (constants). The loop body is compiled three times, for AVX-512, AVX2+FMA
//! and baseline x86-64, and the best one the CPU supports is picked at run time.
//! Steps whose saturating clamp the dataset's magnitude bounds prove idle
//! (`bounds.rs`) run without it: the same bits, two vector operations fewer.

use std::ops::Range;
use std::sync::OnceLock;

use crate::bounds::unsaturated_steps;
use crate::dataset::Dataset;
use crate::error::EvalError;
use crate::op::Op;
use crate::real::Real;
use crate::validate::{Source, Step, ValidProgram};

/// Bytes per scratch slot and dataset run: a block is 512 rows of f32 or 256
/// of f64, which keeps a length-64 program's live slots inside L1 while each
/// instruction's dispatch is paid once per block (`gpcal bench vm` chose it
/// against the halved and doubled sizes).
pub const BLOCK_BYTES: usize = 2048;
/// Rows per block of the forward-mode gradient evaluator (`gradient.rs`).
pub const BLOCK: usize = 256;
/// Lanes per inner-loop chunk: two AVX-512 registers of f32, four of f64.
pub const CHUNK: usize = 32;

/// Rows per interpreter block for values of type `T`.
pub const fn block_rows<T>() -> usize {
    BLOCK_BYTES / std::mem::size_of::<T>()
}
const _: () = assert!(block_rows::<f32>().is_multiple_of(CHUNK));
const _: () = assert!(block_rows::<f64>().is_multiple_of(CHUNK));

/// Reusable evaluation memory: one per thread, grown on first use, then reused.
#[derive(Debug, Default)]
pub struct Scratch<T> {
    slots: Vec<T>,
    tail_columns: Vec<T>,
    constants: Vec<T>,
    /// Per plan step: its clamp is proven a no-op on this dataset (`bounds.rs`).
    unclamped: Vec<bool>,
}

impl<T: Real> Scratch<T> {
    pub fn new() -> Self {
        Scratch {
            slots: Vec::new(),
            tail_columns: Vec::new(),
            constants: Vec::new(),
            unclamped: Vec::new(),
        }
    }

    fn prepare(&mut self, program: &ValidProgram, data: &Dataset<T>) {
        let slots = program.stack_depth().max(1) * block_rows::<T>();
        if self.slots.len() < slots {
            self.slots.resize(slots, T::ZERO);
        }
        let tail = program.highest_var().map_or(0, |v| v + 1) * block_rows::<T>();
        if self.tail_columns.len() < tail {
            self.tail_columns.resize(tail, T::ZERO);
        }
        self.constants.clear();
        self.constants
            .extend(program.constants().iter().map(|&c| T::from_f64(c)));
        unsaturated_steps::<T>(program, data.magnitudes(), &mut self.unclamped);
    }
}

/// Which compiled version of the loop runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SimdLevel {
    Baseline,
    Avx2,
    Avx512,
}

impl SimdLevel {
    pub fn name(self) -> &'static str {
        match self {
            SimdLevel::Baseline => "baseline",
            SimdLevel::Avx2 => "avx2+fma",
            SimdLevel::Avx512 => "avx512",
        }
    }

    /// The best level this CPU supports.
    pub fn detect() -> SimdLevel {
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx512f")
                && std::arch::is_x86_feature_detected!("avx512vl")
                && std::arch::is_x86_feature_detected!("avx512dq")
                && std::arch::is_x86_feature_detected!("avx512bw")
            {
                return SimdLevel::Avx512;
            }
            if std::arch::is_x86_feature_detected!("avx2")
                && std::arch::is_x86_feature_detected!("fma")
            {
                return SimdLevel::Avx2;
            }
        }
        SimdLevel::Baseline
    }

    /// Every level this CPU can run, lowest first (for tests that compare them).
    pub fn available() -> Vec<SimdLevel> {
        let best = SimdLevel::detect();
        [SimdLevel::Baseline, SimdLevel::Avx2, SimdLevel::Avx512]
            .into_iter()
            .filter(|l| *l as u8 <= best as u8)
            .collect()
    }
}

/// The level used by default: the best the CPU has, unless `GPCAL_SIMD`
/// (`baseline`, `avx2`, `avx512`) asks for a lower one.
pub fn default_simd_level() -> SimdLevel {
    static LEVEL: OnceLock<SimdLevel> = OnceLock::new();
    *LEVEL.get_or_init(|| {
        let best = SimdLevel::detect();
        let asked = match std::env::var("GPCAL_SIMD").as_deref() {
            Ok("baseline") => SimdLevel::Baseline,
            Ok("avx2") => SimdLevel::Avx2,
            _ => best,
        };
        if asked as u8 <= best as u8 {
            asked
        } else {
            best
        }
    })
}

impl ValidProgram {
    /// Evaluate over every row into `out` (length = rows).
    pub fn evaluate<T: Real>(
        &self,
        data: &Dataset<T>,
        out: &mut [T],
        scratch: &mut Scratch<T>,
    ) -> Result<(), EvalError> {
        self.evaluate_rows(data, 0..data.rows(), out, scratch)
    }

    /// Evaluate over `rows` into `out` (length = `rows.len()`).
    pub fn evaluate_rows<T: Real>(
        &self,
        data: &Dataset<T>,
        rows: Range<usize>,
        out: &mut [T],
        scratch: &mut Scratch<T>,
    ) -> Result<(), EvalError> {
        if out.len() != rows.len() {
            return Err(EvalError::OutputLength {
                got: out.len(),
                want: rows.len(),
            });
        }
        let first = rows.start;
        self.evaluate_blocks(data, rows, scratch, |start, values| {
            out[start - first..start - first + values.len()].copy_from_slice(values);
        })
    }

    /// Evaluate over `rows`, handing each block's results to `sink(first_row, values)`.
    ///
    /// This is the allocation-free form fitness functions use: nothing the size
    /// of the dataset is materialised.
    pub fn evaluate_blocks<T: Real, F: FnMut(usize, &[T])>(
        &self,
        data: &Dataset<T>,
        rows: Range<usize>,
        scratch: &mut Scratch<T>,
        sink: F,
    ) -> Result<(), EvalError> {
        self.evaluate_blocks_at(default_simd_level(), data, rows, scratch, sink)
    }

    /// [`evaluate_blocks`](Self::evaluate_blocks) with an explicit SIMD level
    /// (clamped to what the CPU supports).
    pub fn evaluate_blocks_at<T: Real, F: FnMut(usize, &[T])>(
        &self,
        level: SimdLevel,
        data: &Dataset<T>,
        rows: Range<usize>,
        scratch: &mut Scratch<T>,
        mut sink: F,
    ) -> Result<(), EvalError> {
        if let Some(v) = self.highest_var()
            && v >= data.num_vars()
        {
            return Err(EvalError::MissingVariable {
                needed_index: v,
                num_vars: data.num_vars(),
            });
        }
        if rows.start > rows.end || rows.end > data.rows() {
            return Err(EvalError::RowRange {
                start: rows.start,
                end: rows.end,
                rows: data.rows(),
            });
        }
        scratch.prepare(self, data);
        let level = if level as u8 <= SimdLevel::detect() as u8 {
            level
        } else {
            SimdLevel::detect()
        };
        match level {
            // SAFETY: `detect` found these features on this CPU.
            #[cfg(target_arch = "x86_64")]
            SimdLevel::Avx512 => unsafe { run_avx512(self, data, rows, scratch, &mut sink) },
            // SAFETY: as above.
            #[cfg(target_arch = "x86_64")]
            SimdLevel::Avx2 => unsafe { run_avx2(self, data, rows, scratch, &mut sink) },
            _ => run_blocks(self, data, rows, scratch, &mut sink),
        }
        Ok(())
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512vl,avx512dq,avx512bw,avx2,fma,bmi1,bmi2,popcnt")]
unsafe fn run_avx512<T: Real, F: FnMut(usize, &[T])>(
    program: &ValidProgram,
    data: &Dataset<T>,
    rows: Range<usize>,
    scratch: &mut Scratch<T>,
    sink: &mut F,
) {
    run_blocks(program, data, rows, scratch, sink)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma,bmi1,bmi2,popcnt")]
unsafe fn run_avx2<T: Real, F: FnMut(usize, &[T])>(
    program: &ValidProgram,
    data: &Dataset<T>,
    rows: Range<usize>,
    scratch: &mut Scratch<T>,
    sink: &mut F,
) {
    run_blocks(program, data, rows, scratch, sink)
}

/// An operand for one block: a run of `block_rows` readable values, or a scalar.
#[derive(Clone, Copy)]
enum Operand<T> {
    Run(*const T),
    Splat(T),
}

#[inline(always)]
fn run_blocks<T: Real, F: FnMut(usize, &[T])>(
    program: &ValidProgram,
    data: &Dataset<T>,
    rows: Range<usize>,
    scratch: &mut Scratch<T>,
    sink: &mut F,
) {
    let Scratch {
        slots,
        tail_columns,
        constants,
        unclamped,
    } = scratch;
    let slots = slots.as_mut_ptr();
    let block = block_rows::<T>();
    let columns = data.columns();
    let mut start = rows.start;
    while start < rows.end {
        let n = block.min(rows.end - start);
        // Chunks cover `padded` lanes; the lanes past `n` compute on padding and are never read.
        let padded = n.next_multiple_of(CHUNK);
        let partial = padded != n;
        if partial {
            // The last block: copy the tails of the columns the program reads into
            // zero-padded runs so full chunks never read past the end of a column.
            // Only those: a calibration layer's dataset has dozens of columns and
            // each program reads a few, and on its ~200 rows every block is a
            // last block (a column read twice is copied twice, which costs less
            // than tracking it).
            for instr in program.code() {
                if matches!(instr.op, Op::Var | Op::Weighted) {
                    let k = instr.arg as usize;
                    // Chunks read `padded` lanes, so only those past `n` need zeros.
                    let run = &mut tail_columns[k * block..k * block + padded];
                    run[..n].copy_from_slice(&columns[k][start..start + n]);
                    run[n..].fill(T::ZERO);
                }
            }
        }
        let tail = tail_columns.as_ptr();
        let operand = |source: Source| -> Operand<T> {
            match source {
                // SAFETY: validation proved slot < stack_depth, and `prepare` sized
                // `slots` to stack_depth * block.
                Source::Slot(s) => Operand::Run(unsafe { slots.add(s as usize * block) }),
                // SAFETY: validation proved k <= highest_var < num_vars (checked against
                // the dataset above); a full block has `block` rows left in the column,
                // a partial one reads the padded copy sized in `prepare`.
                Source::Var(k) if partial => Operand::Run(unsafe { tail.add(k as usize * block) }),
                Source::Var(k) => {
                    Operand::Run(unsafe { columns.get_unchecked(k as usize).as_ptr().add(start) })
                }
                // SAFETY: validation proved k < pool length; `prepare` converted the pool.
                Source::Const(k) => Operand::Splat(unsafe { *constants.get_unchecked(k as usize) }),
            }
        };
        for (step, &unclamped) in program.plan.iter().zip(unclamped.iter()) {
            // SAFETY: dst < stack_depth (validation), so the run is inside `slots`;
            // operands are runs of at least `padded` readable values (see `operand`).
            unsafe {
                let dst = slots.add(step.dst as usize * block);
                let (a, b) = (operand(step.a), operand(step.b));
                apply_step(step, unclamped, dst, a, b, padded);
            }
        }
        match operand(program.result) {
            // SAFETY: a run holds at least `n` initialised values.
            Operand::Run(p) => sink(start, unsafe { std::slice::from_raw_parts(p, n) }),
            Operand::Splat(c) => {
                // SAFETY: slot 0 exists (`prepare` keeps at least one) and holds block >= n values.
                let run = unsafe { std::slice::from_raw_parts_mut(slots, n) };
                run.fill(c);
                sink(start, run);
            }
        }
        start += n;
    }
}

/// Run one step over `lanes` values; `unclamped`: its saturation is proven a
/// no-op, so the cheaper loop without it gives the same bits.
///
/// # Safety
/// `dst` is valid for `lanes` writes; every `Run` operand for `lanes` reads.
/// `dst` may equal an operand's run (an in-place update) but never overlaps it
/// otherwise: a slot's run is either the same or disjoint.
#[inline(always)]
unsafe fn apply_step<T: Real>(
    step: &Step,
    unclamped: bool,
    dst: *mut T,
    a: Operand<T>,
    b: Operand<T>,
    lanes: usize,
) {
    unsafe {
        match step.op {
            Op::Add if unclamped => binary(dst, a, b, lanes, |x, y| x + y),
            Op::Sub if unclamped => binary(dst, a, b, lanes, |x, y| x - y),
            Op::Mul if unclamped => binary(dst, a, b, lanes, |x, y| x * y),
            Op::Div if unclamped => binary(dst, a, b, lanes, T::op_div_unclamped),
            Op::Square if unclamped => unary(dst, a, lanes, |x| x * x),
            Op::Exp if unclamped => unary(dst, a, lanes, T::op_exp_unclamped),
            Op::Sin if unclamped => unary(dst, a, lanes, T::op_sin_unclamped),
            Op::Cos if unclamped => unary(dst, a, lanes, T::op_cos_unclamped),
            Op::Add => binary(dst, a, b, lanes, T::op_add),
            Op::Sub => binary(dst, a, b, lanes, T::op_sub),
            Op::Mul => binary(dst, a, b, lanes, T::op_mul),
            Op::Div => binary(dst, a, b, lanes, T::op_div),
            Op::Aq => binary(dst, a, b, lanes, T::op_aq),
            Op::Neg => unary(dst, a, lanes, T::op_neg),
            Op::Square => unary(dst, a, lanes, T::op_square),
            Op::Abs => unary(dst, a, lanes, T::op_abs),
            Op::Sin => unary(dst, a, lanes, T::op_sin),
            Op::Cos => unary(dst, a, lanes, T::op_cos),
            Op::Tanh => unary(dst, a, lanes, T::op_tanh),
            Op::Exp => unary(dst, a, lanes, T::op_exp),
            Op::Log => unary(dst, a, lanes, T::op_log),
            Op::Sqrt => unary(dst, a, lanes, T::op_sqrt),
            // Validation never puts a leaf in the plan (a weighted leaf is a `Mul` step).
            Op::Var | Op::Const | Op::Weighted => {}
        }
    }
}

/// `dst[i] = f(a[i], b[i])` over `lanes` values.
///
/// The slices built here are sound because of how slots are laid out: every
/// run is either exactly `dst` (an in-place update, which only `a` can be, as
/// it sits at the result's stack position) or disjoint from it. Handing LLVM
/// non-aliasing slices lets it vectorize without runtime overlap checks, which
/// would otherwise send every in-place update down the scalar fallback.
#[inline(always)]
unsafe fn binary<T: Real>(
    dst: *mut T,
    a: Operand<T>,
    b: Operand<T>,
    lanes: usize,
    f: impl Fn(T, T) -> T,
) {
    unsafe {
        let out = std::slice::from_raw_parts_mut(dst, lanes);
        match (a, b) {
            (Operand::Run(a), Operand::Run(b)) => {
                let b = std::slice::from_raw_parts(b, lanes);
                if a == dst.cast_const() {
                    out.iter_mut().zip(b).for_each(|(o, &y)| *o = f(*o, y));
                } else {
                    let a = std::slice::from_raw_parts(a, lanes);
                    out.iter_mut()
                        .zip(a.iter().zip(b))
                        .for_each(|(o, (&x, &y))| *o = f(x, y));
                }
            }
            (Operand::Run(a), Operand::Splat(y)) => {
                if a == dst.cast_const() {
                    out.iter_mut().for_each(|o| *o = f(*o, y));
                } else {
                    let a = std::slice::from_raw_parts(a, lanes);
                    out.iter_mut().zip(a).for_each(|(o, &x)| *o = f(x, y));
                }
            }
            (Operand::Splat(x), Operand::Run(b)) => {
                let b = std::slice::from_raw_parts(b, lanes);
                out.iter_mut().zip(b).for_each(|(o, &y)| *o = f(x, y));
            }
            (Operand::Splat(x), Operand::Splat(y)) => out.fill(f(x, y)),
        }
    }
}

/// `dst[i] = f(a[i])`; the same aliasing rule as [`binary`].
#[inline(always)]
unsafe fn unary<T: Real>(dst: *mut T, a: Operand<T>, lanes: usize, f: impl Fn(T) -> T) {
    unsafe {
        let out = std::slice::from_raw_parts_mut(dst, lanes);
        match a {
            Operand::Run(a) if a == dst.cast_const() => out.iter_mut().for_each(|o| *o = f(*o)),
            Operand::Run(a) => {
                let a = std::slice::from_raw_parts(a, lanes);
                out.iter_mut().zip(a).for_each(|(o, &x)| *o = f(x));
            }
            Operand::Splat(x) => out.fill(f(x)),
        }
    }
}
