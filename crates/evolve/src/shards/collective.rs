//! What the ranks of a data-parallel run do together: add integers and
//! gather bytes, every rank receiving the result. MPI provides both (an
//! all-reduce with SUM, an all-gather); [`ThreadGroup`] provides them to
//! threads of one process, which is how the library's tests run several
//! ranks at once.

use std::sync::{Condvar, Mutex, MutexGuard};

/// The operations a data-parallel run's ranks perform together. Every rank
/// makes the same calls in the same order; each call returns once every
/// rank has made it.
pub trait Collective {
    /// This rank's number, `0..ranks()`.
    fn rank(&self) -> usize;
    /// How many ranks take part.
    fn ranks(&self) -> usize;
    /// Adds `values` elementwise over all ranks; every rank gets the totals.
    fn sum(&self, values: &mut [i64]);
    /// Every rank's `mine`, in rank order, to every rank.
    fn gather(&self, mine: &[u8]) -> Vec<Vec<u8>>;
    /// `outgoing[r]` to rank `r` (one entry per rank); what each rank sent
    /// this one, in rank order.
    fn exchange(&self, outgoing: Vec<Vec<u8>>) -> Vec<Vec<u8>>;
}

/// One rank alone: sums and gathers of itself. A sharded run on one rank is
/// the plain run.
pub struct Alone;

impl Collective for Alone {
    fn rank(&self) -> usize {
        0
    }
    fn ranks(&self) -> usize {
        1
    }
    fn sum(&self, _: &mut [i64]) {}
    fn gather(&self, mine: &[u8]) -> Vec<Vec<u8>> {
        vec![mine.to_vec()]
    }
    fn exchange(&self, outgoing: Vec<Vec<u8>>) -> Vec<Vec<u8>> {
        outgoing
    }
}

/// Ranks as threads of this process, meeting in shared memory. A rank that
/// panics marks the group broken, and every rank waiting on it panics too
/// rather than wait for ever.
pub struct ThreadGroup {
    ranks: usize,
    state: Mutex<Meeting>,
    changed: Condvar,
}

struct Meeting {
    /// Each rank's contribution to the current call.
    slots: Vec<Option<Vec<u8>>>,
    /// Calls completed; a rank waits for its call's round to fill, then for
    /// every rank to have read it before the slots are reused.
    round: u64,
    read: usize,
    broken: bool,
}

/// A member of a [`ThreadGroup`]: hand one to each thread.
pub struct ThreadRank<'a> {
    group: &'a ThreadGroup,
    rank: usize,
}

impl ThreadGroup {
    pub fn new(ranks: usize) -> ThreadGroup {
        ThreadGroup {
            ranks: ranks.max(1),
            state: Mutex::new(Meeting {
                slots: vec![None; ranks.max(1)],
                round: 0,
                read: 0,
                broken: false,
            }),
            changed: Condvar::new(),
        }
    }

    /// Rank `rank` of the group.
    pub fn member(&self, rank: usize) -> ThreadRank<'_> {
        assert!(rank < self.ranks, "rank {rank} of {}", self.ranks);
        ThreadRank { group: self, rank }
    }

    fn lock(&self) -> MutexGuard<'_, Meeting> {
        self.state.lock().unwrap_or_else(|p| p.into_inner())
    }

    fn wait<'g>(&self, guard: MutexGuard<'g, Meeting>) -> MutexGuard<'g, Meeting> {
        let guard = self.changed.wait(guard).unwrap_or_else(|p| p.into_inner());
        assert!(!guard.broken, "another rank of the group panicked");
        guard
    }
}

impl Drop for ThreadRank<'_> {
    fn drop(&mut self) {
        if std::thread::panicking() {
            self.group.lock().broken = true;
            self.group.changed.notify_all();
        }
    }
}

impl Collective for ThreadRank<'_> {
    fn rank(&self) -> usize {
        self.rank
    }

    fn ranks(&self) -> usize {
        self.group.ranks
    }

    fn sum(&self, values: &mut [i64]) {
        let bytes: Vec<u8> = values.iter().flat_map(|v| v.to_le_bytes()).collect();
        let all = self.gather(&bytes);
        values.fill(0);
        for part in &all {
            assert_eq!(part.len(), bytes.len(), "ranks summed different lengths");
            for (v, word) in values.iter_mut().zip(part.chunks_exact(8)) {
                *v = v.wrapping_add(i64::from_le_bytes(word.try_into().unwrap()));
            }
        }
    }

    /// Through [`Collective::gather`]: every rank sees every message, which
    /// costs memory only threads of one process can spare.
    fn exchange(&self, outgoing: Vec<Vec<u8>>) -> Vec<Vec<u8>> {
        assert_eq!(outgoing.len(), self.group.ranks, "a message per rank");
        let mut bytes = Vec::new();
        for message in &outgoing {
            bytes.extend((message.len() as u64).to_le_bytes());
            bytes.extend(message);
        }
        let mut incoming = Vec::with_capacity(outgoing.len());
        for all in self.gather(&bytes) {
            let mut at = 0;
            let mut mine = Vec::new();
            for destination in 0..=self.rank {
                let len = u64::from_le_bytes(all[at..at + 8].try_into().unwrap()) as usize;
                if destination == self.rank {
                    mine = all[at + 8..at + 8 + len].to_vec();
                }
                at += 8 + len;
            }
            incoming.push(mine);
        }
        incoming
    }

    fn gather(&self, mine: &[u8]) -> Vec<Vec<u8>> {
        let group = self.group;
        let mut state = group.lock();
        assert!(!state.broken, "another rank of the group panicked");
        // The previous round's slots are still being read: wait until free.
        while state.slots[self.rank].is_some() || state.read > 0 {
            state = group.wait(state);
        }
        state.slots[self.rank] = Some(mine.to_vec());
        let round = state.round;
        if state.slots.iter().all(Option::is_some) {
            state.round += 1;
            group.changed.notify_all();
        }
        while state.round == round {
            state = group.wait(state);
        }
        let all: Vec<Vec<u8>> = state.slots.iter().map(|s| s.clone().unwrap()).collect();
        state.read += 1;
        if state.read == group.ranks {
            state.read = 0;
            state.slots.iter_mut().for_each(|s| *s = None);
            group.changed.notify_all();
        }
        all
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Many rounds of sums, gathers and exchanges among threads: every rank
    /// sees every rank's contribution of that round, in rank order.
    #[test]
    fn threads_sum_and_gather_round_after_round() {
        let group = ThreadGroup::new(3);
        std::thread::scope(|s| {
            for rank in 0..3 {
                let member = group.member(rank);
                s.spawn(move || {
                    for round in 0..200i64 {
                        let mut v = [round, rank as i64, 1];
                        member.sum(&mut v);
                        assert_eq!(v, [3 * round, 3, 3]);
                        let all = member.gather(&[rank as u8, round as u8]);
                        let expected: Vec<Vec<u8>> =
                            (0..3u8).map(|r| vec![r, round as u8]).collect();
                        assert_eq!(all, expected);
                        let outgoing = (0..3)
                            .map(|to| vec![rank as u8; to + round as usize % 3])
                            .collect();
                        let incoming = member.exchange(outgoing);
                        let expected: Vec<Vec<u8>> = (0..3)
                            .map(|from| vec![from as u8; rank + round as usize % 3])
                            .collect();
                        assert_eq!(incoming, expected);
                    }
                });
            }
        });
    }

    /// A rank that panics does not leave the others waiting.
    #[test]
    fn a_panicking_rank_breaks_the_group() {
        let group = ThreadGroup::new(2);
        let outcomes: Vec<bool> = std::thread::scope(|s| {
            let handles: Vec<_> = (0..2)
                .map(|rank| {
                    let member = group.member(rank);
                    s.spawn(move || {
                        if rank == 1 {
                            panic!("rank 1 fails");
                        }
                        member.gather(&[1]);
                    })
                })
                .collect();
            handles.into_iter().map(|h| h.join().is_err()).collect()
        });
        assert_eq!(outcomes, [true, true]);
    }
}
