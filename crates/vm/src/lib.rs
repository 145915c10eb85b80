//! # gpcal-vm: GP programs as flat postfix bytecode, run over whole datasets
//!
//! The foundation of gpcal. A [`Program`] is a postfix array of 6-byte
//! [`Instr`]uctions plus an `f64` constant pool, never a boxed tree. Data flows
//! one way:
//!
//! ```text
//! infix text ──parse──▶ Program ◀──decode── bytes
//!                          │ validate (once)
//!                          ▼
//!                    ValidProgram ──evaluate──▶ one value per dataset row
//! ```
//!
//! Leaves are variables, pool constants and weighted variables (`c * x` as
//! one node, Operon's weighted leaf). [`ValidProgram`] is the only type the
//! interpreter accepts: validation proves
//! stack depth and every index, so the hot loop runs without checks. The
//! interpreter walks the dataset in blocks of [`block_rows`] rows; each instruction
//! is one SIMD loop over the block, compiled for AVX-512, AVX2 and baseline
//! x86-64 and picked at run time. Every operation is total on finite inputs
//! (see [`Op`] for the exact semantics), so valid programs on finite data
//! always produce finite results.
//!
//! Not here: evolution (`gpcal-evolve`), kinematics, calibration.
//!
//! ```
//! use gpcal_vm::{Dataset, Scratch, infix};
//!
//! let data = Dataset::<f64>::from_columns(
//!     vec!["x".into(), "y".into()],
//!     vec![vec![0.0, 1.0, 2.0], vec![3.0, 4.0, 5.0]],
//! ).unwrap();
//! let program = infix::parse("x * 2.5 - y", data.names()).unwrap().validate(data.num_vars()).unwrap();
//! let mut out = vec![0.0; data.rows()];
//! program.evaluate(&data, &mut out, &mut Scratch::new()).unwrap();
//! assert_eq!(out, [-3.0, -1.5, 0.0]);
//! assert_eq!(infix::print(program.program(), data.names()), "x * 2.5 - y");
//! ```

mod bounds;
#[cfg(any(test, feature = "testing"))]
pub mod checks;
pub mod dataset;
pub mod encoding;
pub mod error;
pub mod export;
mod fold;
pub mod gradient;
pub mod infix;
pub mod interpreter;
pub mod math;
pub mod op;
pub mod population;
pub mod program;
#[cfg(any(test, feature = "testing"))]
pub mod random;
pub mod real;
#[cfg(any(test, feature = "testing"))]
pub mod reference;
mod simplify;
pub mod structure;
#[cfg(any(test, feature = "testing"))]
pub mod throughput;
pub mod timing;
pub mod validate;

pub use dataset::{Dataset, DatasetError};
pub use error::{EvalError, ProgramError};
pub use interpreter::{BLOCK, BLOCK_BYTES, Scratch, SimdLevel, block_rows};
pub use op::Op;
pub use program::{Instr, Program};
pub use real::Real;
pub use validate::{MAX_LENGTH, MAX_STACK_DEPTH, ValidProgram};
