//! Tournament selection with lexicographic parsimony.

use rand::{Rng, RngExt};

/// What selection compares: fitness first (lower is better), then length (shorter wins ties).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rank {
    pub fitness: f64,
    pub length: usize,
}

impl Rank {
    /// Whether `self` beats `other` (NaN never occurs: fitness maps it to infinity).
    pub fn better_than(&self, other: &Rank) -> bool {
        self.fitness < other.fitness
            || (self.fitness == other.fitness && self.length < other.length)
    }
}

/// Index of the best of `size` individuals drawn uniformly with replacement.
pub fn tournament<R: Rng + ?Sized>(rng: &mut R, ranks: &[Rank], size: usize) -> usize {
    let mut best = rng.random_range(0..ranks.len());
    for _ in 1..size.max(1) {
        let other = rng.random_range(0..ranks.len());
        if ranks[other].better_than(&ranks[best]) {
            best = other;
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn larger_tournaments_pick_better_individuals() {
        let ranks: Vec<Rank> = (0..100)
            .map(|i| Rank {
                fitness: i as f64,
                length: 1,
            })
            .collect();
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(1);
        let mut mean = |size| {
            (0..2000)
                .map(|_| tournament(&mut rng, &ranks, size))
                .sum::<usize>() as f64
                / 2000.0
        };
        let (one, seven) = (mean(1), mean(7));
        assert!((one - 49.5).abs() < 5.0, "{one}");
        assert!(seven < 20.0, "{seven}");
        // Ties go to the shorter program.
        let tied = [
            Rank {
                fitness: 1.0,
                length: 9,
            },
            Rank {
                fitness: 1.0,
                length: 3,
            },
        ];
        assert!(tied[1].better_than(&tied[0]) && !tied[0].better_than(&tied[1]));
    }
}
