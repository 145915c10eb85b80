//! The library's ranks' operations (`gpcal_evolve::shards::Collective`) on
//! MPI (feature `mpi`): sums are an all-reduce over 64-bit integers, gathers
//! and exchanges MPI's variable-count all-gather and all-to-all.
//!
//! MPI counts and offsets are C ints, so a call moves less than 2 GiB: long
//! messages go in rounds, each rank sending at most `ROUND_BYTES / ranks`
//! of each message per round, as many rounds as the longest needs.

use gpcal_evolve::shards::Collective;
use mpi::Count;
use mpi::collective::SystemOperation;
use mpi::datatype::{Partition, PartitionMut};
use mpi::topology::SimpleCommunicator;
use mpi::traits::*;

/// Bytes one rank receives in one round, at most (below `Count::MAX`).
const ROUND_BYTES: usize = 1 << 30;

/// Where an empty buffer points instead of an empty `Vec`'s dangling
/// address: that is 1 for bytes, which Open MPI reads as `MPI_IN_PLACE`.
static NOWHERE: [u8; 1] = [0];

/// `bytes`, or an empty slice at a real address when there are none.
fn sendable(bytes: &[u8]) -> &[u8] {
    if bytes.is_empty() {
        &NOWHERE[..0]
    } else {
        bytes
    }
}

/// A receive buffer of `len` bytes, never at a dangling address.
fn receive_buffer(len: usize) -> Vec<u8> {
    vec![0u8; len.max(1)]
}

/// The ranks of `MPI_COMM_WORLD`.
pub struct MpiRanks<'a>(pub &'a SimpleCommunicator);

impl MpiRanks<'_> {
    /// Every rank's `value`, in rank order.
    fn all_lengths(&self, value: u64) -> Vec<u64> {
        let mut all = vec![0u64; self.ranks()];
        self.0.all_gather_into(&value, &mut all[..]);
        all
    }

    /// The largest of every rank's `value`.
    fn max(&self, value: u64) -> u64 {
        let mut out = 0u64;
        self.0
            .all_reduce_into(&value, &mut out, SystemOperation::max());
        out
    }
}

/// `len` bytes sent `piece` at a time: the range of round `round`.
fn round_range(len: usize, piece: usize, round: usize) -> std::ops::Range<usize> {
    (round * piece).min(len)..((round + 1) * piece).min(len)
}

fn displacements(counts: &[Count]) -> Vec<Count> {
    counts
        .iter()
        .scan(0, |at, &c| {
            let start = *at;
            *at += c;
            Some(start)
        })
        .collect()
}

impl Collective for MpiRanks<'_> {
    fn rank(&self) -> usize {
        self.0.rank() as usize
    }

    fn ranks(&self) -> usize {
        self.0.size() as usize
    }

    fn sum(&self, values: &mut [i64]) {
        // The same length on every rank, so every rank skips alike.
        if values.is_empty() {
            return;
        }
        let mine = values.to_vec();
        self.0
            .all_reduce_into(&mine[..], values, SystemOperation::sum());
    }

    fn gather(&self, mine: &[u8]) -> Vec<Vec<u8>> {
        let lengths = self.all_lengths(mine.len() as u64);
        let piece = ROUND_BYTES / self.ranks();
        let rounds = lengths
            .iter()
            .map(|&l| (l as usize).div_ceil(piece))
            .max()
            .unwrap_or(0);
        let mut all: Vec<Vec<u8>> = lengths
            .iter()
            .map(|&l| Vec::with_capacity(l as usize))
            .collect();
        for round in 0..rounds {
            let counts: Vec<Count> = lengths
                .iter()
                .map(|&l| round_range(l as usize, piece, round).len() as Count)
                .collect();
            let displs = displacements(&counts);
            let mut buffer = receive_buffer(counts.iter().map(|&c| c as usize).sum());
            let send = sendable(&mine[round_range(mine.len(), piece, round)]);
            let mut partition = PartitionMut::new(&mut buffer[..], &counts[..], &displs[..]);
            self.0.all_gather_varcount_into(send, &mut partition);
            for ((part, &at), &count) in all.iter_mut().zip(&displs).zip(&counts) {
                part.extend_from_slice(&buffer[at as usize..(at + count) as usize]);
            }
        }
        all
    }

    fn exchange(&self, outgoing: Vec<Vec<u8>>) -> Vec<Vec<u8>> {
        let ranks = self.ranks();
        assert_eq!(outgoing.len(), ranks, "a message per rank");
        // Every rank learns what each sends it, then the bytes follow in rounds.
        let sizes: Vec<u64> = outgoing.iter().map(|m| m.len() as u64).collect();
        let mut incoming_sizes = vec![0u64; ranks];
        self.0.all_to_all_into(&sizes[..], &mut incoming_sizes[..]);
        let piece = ROUND_BYTES / ranks;
        let longest = sizes
            .iter()
            .chain(&incoming_sizes)
            .copied()
            .max()
            .unwrap_or(0);
        let rounds = self.max((longest as usize).div_ceil(piece) as u64) as usize;
        let mut incoming: Vec<Vec<u8>> = incoming_sizes
            .iter()
            .map(|&s| Vec::with_capacity(s as usize))
            .collect();
        for round in 0..rounds {
            let send_counts: Vec<Count> = sizes
                .iter()
                .map(|&s| round_range(s as usize, piece, round).len() as Count)
                .collect();
            let receive_counts: Vec<Count> = incoming_sizes
                .iter()
                .map(|&s| round_range(s as usize, piece, round).len() as Count)
                .collect();
            let send: Vec<u8> = outgoing
                .iter()
                .flat_map(|m| m[round_range(m.len(), piece, round)].iter().copied())
                .collect();
            let (send_displs, receive_displs) =
                (displacements(&send_counts), displacements(&receive_counts));
            let mut buffer = receive_buffer(receive_counts.iter().map(|&c| c as usize).sum());
            let sending = Partition::new(sendable(&send), &send_counts[..], &send_displs[..]);
            let mut receiving =
                PartitionMut::new(&mut buffer[..], &receive_counts[..], &receive_displs[..]);
            self.0.all_to_all_varcount_into(&sending, &mut receiving);
            for ((part, &at), &count) in incoming
                .iter_mut()
                .zip(&receive_displs)
                .zip(&receive_counts)
            {
                part.extend_from_slice(&buffer[at as usize..(at + count) as usize]);
            }
        }
        incoming
    }
}
