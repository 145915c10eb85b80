//! Checkpoint files: a run's whole state in a versioned binary format
//! (`GPCK`), so a stopped run resumes and ends exactly where it would have.
//!
//! Layout (little-endian): magic `GPCK`, version u32, seed, generation,
//! evaluations, node_evals, node_evals_local_search (u64 each); history (count,
//! then generation u64, best f64, mean length f64); population and front
//! (count, then fitness, slope, intercept f64, encoded program length u64 and
//! the program in the VM's encoding); since version 2, then the run's settings
//! (count, then name and value, each a length u64 and UTF-8 bytes), which a
//! resume checks. Version 1 files (no settings) still decode. Decoding checks
//! every length against the bytes left before allocating.

use gpcal_vm::Program;
use thiserror::Error;

use crate::algorithm::{GenerationStats, RunState};
use crate::front::ParetoFront;
use crate::individual::Individual;

const MAGIC: &[u8; 4] = b"GPCK";
pub const CHECKPOINT_VERSION: u32 = 2;

#[derive(Debug, Error, PartialEq)]
pub enum CheckpointError {
    #[error("not a gpcal checkpoint (no GPCK magic)")]
    Magic,
    #[error(
        "checkpoint version {0} is not supported (this gpcal reads versions 1 to {CHECKPOINT_VERSION})"
    )]
    Version(u32),
    #[error("checkpoint truncated at byte {0}")]
    Truncated(usize),
    #[error("checkpoint text at byte {0} is not UTF-8")]
    Text(usize),
    #[error("checkpoint has {extra} byte(s) after its end at byte {end}")]
    Trailing { end: usize, extra: usize },
    #[error("checkpoint program {index}: {reason}")]
    Program { index: usize, reason: String },
}

/// The state as bytes.
pub fn encode(state: &RunState) -> Vec<u8> {
    let mut out = Vec::new();
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&CHECKPOINT_VERSION.to_le_bytes());
    for v in [
        state.seed,
        state.generation as u64,
        state.evaluations,
        state.node_evals,
        state.node_evals_local_search,
        state.history.len() as u64,
    ] {
        out.extend_from_slice(&v.to_le_bytes());
    }
    for h in &state.history {
        out.extend_from_slice(&(h.generation as u64).to_le_bytes());
        out.extend_from_slice(&h.best_fitness.to_le_bytes());
        out.extend_from_slice(&h.mean_length.to_le_bytes());
    }
    for group in [&state.population[..], state.front.members()] {
        out.extend_from_slice(&(group.len() as u64).to_le_bytes());
        for i in group {
            for v in [i.fitness, i.scaling.0, i.scaling.1] {
                out.extend_from_slice(&v.to_le_bytes());
            }
            let program = i.program.encode();
            out.extend_from_slice(&(program.len() as u64).to_le_bytes());
            out.extend_from_slice(&program);
        }
    }
    out.extend_from_slice(&(state.settings.len() as u64).to_le_bytes());
    for (name, value) in &state.settings {
        for text in [name, value] {
            out.extend_from_slice(&(text.len() as u64).to_le_bytes());
            out.extend_from_slice(text.as_bytes());
        }
    }
    out
}

struct Reader<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl Reader<'_> {
    fn take(&mut self, n: usize) -> Result<&[u8], CheckpointError> {
        let end = self.at.checked_add(n).filter(|&e| e <= self.bytes.len());
        let end = end.ok_or(CheckpointError::Truncated(self.at))?;
        let slice = &self.bytes[self.at..end];
        self.at = end;
        Ok(slice)
    }

    fn u64(&mut self) -> Result<u64, CheckpointError> {
        Ok(u64::from_le_bytes(
            self.take(8)?.try_into().expect("8 bytes"),
        ))
    }

    fn f64(&mut self) -> Result<f64, CheckpointError> {
        Ok(f64::from_bits(self.u64()?))
    }

    fn text(&mut self) -> Result<String, CheckpointError> {
        let at = self.at;
        let length = self.count(1)?;
        String::from_utf8(self.take(length)?.to_vec()).map_err(|_| CheckpointError::Text(at))
    }

    /// A count of items of at least `size` bytes each, checked against what is left.
    fn count(&mut self, size: usize) -> Result<usize, CheckpointError> {
        let at = self.at;
        let n = self.u64()?;
        let left = (self.bytes.len() - self.at) as u64;
        if n > left / size as u64 {
            return Err(CheckpointError::Truncated(at));
        }
        Ok(n as usize)
    }
}

/// The state from bytes written by [`encode`].
pub fn decode(bytes: &[u8]) -> Result<RunState, CheckpointError> {
    let mut r = Reader { bytes, at: 0 };
    if r.take(4).map_err(|_| CheckpointError::Magic)? != MAGIC {
        return Err(CheckpointError::Magic);
    }
    let version = u32::from_le_bytes(r.take(4)?.try_into().expect("4 bytes"));
    if !(1..=CHECKPOINT_VERSION).contains(&version) {
        return Err(CheckpointError::Version(version));
    }
    let seed = r.u64()?;
    let generation = r.u64()? as usize;
    let evaluations = r.u64()?;
    let node_evals = r.u64()?;
    let node_evals_local_search = r.u64()?;
    let history_len = r.count(24)?;
    let mut history = Vec::with_capacity(history_len);
    for _ in 0..history_len {
        history.push(GenerationStats {
            generation: r.u64()? as usize,
            best_fitness: r.f64()?,
            mean_length: r.f64()?,
        });
    }
    let mut groups = Vec::new();
    let mut index = 0;
    for _ in 0..2 {
        let n = r.count(32)?;
        let mut group = Vec::with_capacity(n);
        for _ in 0..n {
            let (fitness, slope, intercept) = (r.f64()?, r.f64()?, r.f64()?);
            let length = r.count(1)?;
            let program =
                Program::decode(r.take(length)?).map_err(|e| CheckpointError::Program {
                    index,
                    reason: e.to_string(),
                })?;
            index += 1;
            group.push(Individual {
                program,
                fitness,
                scaling: (slope, intercept),
            });
        }
        groups.push(group);
    }
    let front = ParetoFront::from_members(groups.pop().expect("two groups"));
    let population = groups.pop().expect("two groups");
    let mut settings = Vec::new();
    if version >= 2 {
        for _ in 0..r.count(16)? {
            settings.push((r.text()?, r.text()?));
        }
    }
    if r.at != bytes.len() {
        return Err(CheckpointError::Trailing {
            end: r.at,
            extra: bytes.len() - r.at,
        });
    }
    Ok(RunState {
        seed,
        generation,
        population,
        front,
        history,
        evaluations,
        node_evals,
        node_evals_local_search,
        settings,
    })
}
