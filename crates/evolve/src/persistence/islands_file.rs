//! Checkpoints of an island run (`GPIS`): every island's state, in island
//! order, so the job resumes with each island where it stood. Also the
//! bytes an island's finished run travels in to the rank that merges them.
//!
//! Layout (little-endian): magic `GPIS`, version u32, island count u64, then
//! per island a length u64 and that island's `GPCK` checkpoint.

use thiserror::Error;

use super::checkpoint::{self, CheckpointError};
use crate::algorithm::{RunState, RunSummary};

const MAGIC: &[u8; 4] = b"GPIS";
const VERSION: u32 = 1;

#[derive(Debug, Error, PartialEq)]
pub enum IslandsFileError {
    #[error("not a checkpoint of islands (no GPIS magic)")]
    Magic,
    #[error("islands checkpoint version {0} is not supported (this gpcal reads version {VERSION})")]
    Version(u32),
    #[error("islands checkpoint truncated at byte {0}")]
    Truncated(usize),
    #[error("islands checkpoint has {0} byte(s) after its last island")]
    Trailing(usize),
    #[error("island {island}: {error}")]
    Island {
        island: usize,
        error: CheckpointError,
    },
}

/// Whether `bytes` are an islands checkpoint (rather than one run's `GPCK`).
pub fn is_islands(bytes: &[u8]) -> bool {
    bytes.starts_with(MAGIC)
}

/// One file of the islands' states, given each as [`checkpoint::encode`]d bytes.
pub fn encode(islands: &[Vec<u8>]) -> Vec<u8> {
    let mut out = Vec::with_capacity(16 + islands.iter().map(|i| i.len() + 8).sum::<usize>());
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&VERSION.to_le_bytes());
    out.extend_from_slice(&(islands.len() as u64).to_le_bytes());
    for island in islands {
        out.extend_from_slice(&(island.len() as u64).to_le_bytes());
        out.extend_from_slice(island);
    }
    out
}

/// Each island's checkpoint bytes from a file [`encode`] wrote, each decoded
/// once to check it (a damaged island is refused by number before any run starts).
pub fn decode(bytes: &[u8]) -> Result<Vec<Vec<u8>>, IslandsFileError> {
    if !is_islands(bytes) {
        return Err(IslandsFileError::Magic);
    }
    let word = |at: usize, n: usize| bytes.get(at..at + n).ok_or(IslandsFileError::Truncated(at));
    let version = u32::from_le_bytes(word(4, 4)?.try_into().expect("4 bytes"));
    if version != VERSION {
        return Err(IslandsFileError::Version(version));
    }
    let count = u64::from_le_bytes(word(8, 8)?.try_into().expect("8 bytes"));
    let mut at = 16;
    // Each island takes at least its length word: a count beyond that is damage.
    if count > ((bytes.len() - at) / 8) as u64 {
        return Err(IslandsFileError::Truncated(8));
    }
    let mut islands = Vec::with_capacity(count as usize);
    for island in 0..count as usize {
        let length = u64::from_le_bytes(word(at, 8)?.try_into().expect("8 bytes"));
        at += 8;
        let length = usize::try_from(length)
            .ok()
            .filter(|&n| n <= bytes.len() - at)
            .ok_or(IslandsFileError::Truncated(at - 8))?;
        let state = &bytes[at..at + length];
        checkpoint::decode(state).map_err(|error| IslandsFileError::Island { island, error })?;
        islands.push(state.to_vec());
        at += length;
    }
    if at != bytes.len() {
        return Err(IslandsFileError::Trailing(bytes.len() - at));
    }
    Ok(islands)
}

/// A finished island's run as bytes: a checkpoint whose population is the
/// run's best alone (the rest of a summary is what a checkpoint holds).
pub fn encode_summary(summary: &RunSummary) -> Vec<u8> {
    checkpoint::encode(&RunState {
        seed: 0,
        generation: summary.generations,
        population: vec![summary.best.clone()],
        front: summary.front.clone(),
        history: summary.history.clone(),
        evaluations: summary.evaluations,
        node_evals: summary.node_evals,
        node_evals_local_search: summary.node_evals_local_search,
        settings: Vec::new(),
    })
}

/// The run [`encode_summary`] wrote.
pub fn decode_summary(bytes: &[u8]) -> Result<RunSummary, CheckpointError> {
    let state = checkpoint::decode(bytes)?;
    let [best] = <[_; 1]>::try_from(state.population).map_err(|p| CheckpointError::Program {
        index: 0,
        reason: format!("an island's summary holds {} best programs, not 1", p.len()),
    })?;
    Ok(RunSummary {
        best,
        generations: state.generation,
        evaluations: state.evaluations,
        node_evals: state.node_evals,
        node_evals_local_search: state.node_evals_local_search,
        history: state.history,
        front: state.front,
    })
}
