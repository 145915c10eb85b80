//! The property the operator fuzz target checks, as a plain function (replayed
//! from `fuzz/corpus/operators` by an ordinary test, so CI covers it).

use gpcal_vm::structure::depth;
use gpcal_vm::{Op, Program};
use rand::SeedableRng;
use rand_pcg::Pcg64Mcg;

use crate::{Limits, PrimitiveSet, creator, crossover, mutation};

/// Derive limits, a function set and a random seed from `bytes`, then check
/// that every operator's children are valid and within the limits. Panics on a
/// violation (a fuzzer's finding).
pub fn operators_keep_validity(bytes: &[u8]) {
    if bytes.len() < 4 {
        return;
    }
    let limits = Limits {
        max_length: 1 + bytes[0] as usize % 120,
        max_depth: 1 + bytes[1] as usize % 16,
    };
    let functions: Vec<Op> = Op::FUNCTIONS
        .iter()
        .copied()
        .enumerate()
        .filter(|(i, _)| bytes[2] as u32 >> (i % 8) & 1 == 1)
        .map(|(_, op)| op)
        .collect();
    let set = PrimitiveSet {
        weighted_variables: bytes[3] & 0x80 != 0,
        random_weights: bytes[3] & 0x40 != 0,
        ..PrimitiveSet::new(&functions, bytes[3] as usize % 6)
    };
    let seed = bytes[4..]
        .iter()
        .fold(0u64, |h, &b| h.rotate_left(7) ^ b as u64);
    let mut rng = Pcg64Mcg::seed_from_u64(seed);
    let check = |p: &Program, what: &str| {
        if let Err(e) = p.validate(set.num_vars) {
            panic!("{what}: invalid child {p:?}: {e}");
        }
        assert!(
            p.len() <= limits.max_length,
            "{what}: length {} > {}",
            p.len(),
            limits.max_length
        );
        assert!(
            depth(&p.code) <= limits.max_depth,
            "{what}: depth over {}",
            limits.max_depth
        );
    };
    let population: Vec<Program> = (0..8)
        .map(|i| {
            if i % 2 == 0 {
                creator::ramped(&mut rng, &set, &limits, i)
            } else {
                creator::ptc2(&mut rng, &set, &limits, 1 + i * 7)
            }
        })
        .collect();
    for p in &population {
        check(p, "creator");
    }
    for i in 0..population.len() {
        let (a, b) = (&population[i], &population[(i * 5 + 3) % population.len()]);
        check(&crossover::subtree(&mut rng, a, b, &limits), "crossover");
        check(
            &mutation::subtree(&mut rng, a, &set, &limits),
            "subtree mutation",
        );
        check(&mutation::point(&mut rng, a, &set), "point mutation");
        check(&mutation::hoist(&mut rng, a), "hoist");
        check(
            &mutation::insert(&mut rng, a, &set, &limits),
            "insert mutation",
        );
        check(&mutation::remove(&mut rng, a), "remove mutation");
        check(
            &mutation::perturb_constants(&mut rng, a, 1.0),
            "constant perturbation",
        );
    }
}
