//! Held-out validation: which poses fit and which only judge.

use crate::streams::stream;
use rand::seq::SliceRandom;

/// Splits `0..n` into (fitting, validation) indices with a `fraction` of the
/// poses held out, shuffled by `seed`; both lists are sorted.
pub fn holdout(n: usize, fraction: f64, seed: u64) -> (Vec<usize>, Vec<usize>) {
    let mut indices: Vec<usize> = (0..n).collect();
    indices.shuffle(&mut stream(seed, 6));
    let held = ((n as f64) * fraction.clamp(0.0, 1.0)).round() as usize;
    let (validation, fitting) = indices.split_at(held.min(n));
    let (mut fitting, mut validation) = (fitting.to_vec(), validation.to_vec());
    fitting.sort_unstable();
    validation.sort_unstable();
    (fitting, validation)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn holdout_partitions_and_is_seeded() {
        let (fit, val) = holdout(100, 0.5, 7);
        assert_eq!((fit.len(), val.len()), (50, 50));
        let mut all: Vec<usize> = fit.iter().chain(&val).copied().collect();
        all.sort_unstable();
        assert_eq!(all, (0..100).collect::<Vec<_>>());
        assert_eq!(holdout(100, 0.5, 7), (fit, val.clone()));
        assert_ne!(holdout(100, 0.5, 8).1, val);
    }
}
