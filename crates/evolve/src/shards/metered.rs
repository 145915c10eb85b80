//! A [`Collective`] that counts what passes through it: the message sizes a
//! communication cost is reckoned from (`regress --distributed data
//! --report`), measured rather than derived from the engine's internals.

use std::sync::atomic::{AtomicU64, Ordering};

use serde::Serialize;

use super::Collective;

/// What one rank sent through its collective calls.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct Traffic {
    /// Sums over ranks (all-reduces), and the bytes of this rank's values.
    pub sums: u64,
    pub sum_bytes: u64,
    /// Gathers to every rank (all-gathers), and the bytes this rank sent.
    pub gathers: u64,
    pub gather_bytes: u64,
    /// Exchanges (all-to-alls, moving rows between ranks), and the bytes
    /// this rank sent to the others.
    pub exchanges: u64,
    pub exchange_bytes: u64,
}

/// `inner`, its calls and bytes counted.
pub struct Metered<C> {
    inner: C,
    counts: [AtomicU64; 6],
}

impl<C: Collective> Metered<C> {
    pub fn new(inner: C) -> Self {
        Metered {
            inner,
            counts: Default::default(),
        }
    }

    /// What this rank has sent so far.
    pub fn traffic(&self) -> Traffic {
        let [
            sums,
            sum_bytes,
            gathers,
            gather_bytes,
            exchanges,
            exchange_bytes,
        ] = self.counts.each_ref().map(|c| c.load(Ordering::Relaxed));
        Traffic {
            sums,
            sum_bytes,
            gathers,
            gather_bytes,
            exchanges,
            exchange_bytes,
        }
    }

    fn count(&self, calls: usize, bytes: usize) {
        self.counts[calls].fetch_add(1, Ordering::Relaxed);
        self.counts[calls + 1].fetch_add(bytes as u64, Ordering::Relaxed);
    }
}

impl<C: Collective> Collective for Metered<C> {
    fn rank(&self) -> usize {
        self.inner.rank()
    }

    fn ranks(&self) -> usize {
        self.inner.ranks()
    }

    fn sum(&self, values: &mut [i64]) {
        self.count(0, std::mem::size_of_val(values));
        self.inner.sum(values)
    }

    fn gather(&self, mine: &[u8]) -> Vec<Vec<u8>> {
        self.count(2, mine.len());
        self.inner.gather(mine)
    }

    fn exchange(&self, outgoing: Vec<Vec<u8>>) -> Vec<Vec<u8>> {
        let rank = self.inner.rank();
        let sent = outgoing
            .iter()
            .enumerate()
            .filter(|&(r, _)| r != rank)
            .map(|(_, m)| m.len())
            .sum();
        self.count(4, sent);
        self.inner.exchange(outgoing)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shards::Alone;

    #[test]
    fn every_call_and_byte_sent_is_counted() {
        let metered = Metered::new(Alone);
        metered.sum(&mut [1, 2, 3]);
        metered.sum(&mut [4]);
        let _ = metered.gather(b"hello");
        let _ = metered.exchange(vec![b"kept here".to_vec()]);
        assert_eq!(
            metered.traffic(),
            Traffic {
                sums: 2,
                sum_bytes: 32,
                gathers: 1,
                gather_bytes: 5,
                exchanges: 1,
                exchange_bytes: 0,
            }
        );
    }
}
