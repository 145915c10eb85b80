//! Random streams that make runs reproducible for any thread count.
//!
//! Every random decision about individual `i` of generation `g` draws from a
//! generator seeded by `(seed, g, i)` alone, never from a generator shared
//! between threads, so the schedule of the thread pool cannot change a result.

use rand::SeedableRng;
use rand_pcg::Pcg64Mcg;

/// SplitMix64's finaliser: decorrelates nearby inputs.
pub(crate) fn mix(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// The generator for individual `index` of `generation` in the run seeded `seed`.
pub fn individual_rng(seed: u64, generation: u64, index: u64) -> Pcg64Mcg {
    let key = mix(mix(mix(seed) ^ generation.wrapping_mul(0x9e37_79b9_7f4a_7c15)) ^ index);
    Pcg64Mcg::seed_from_u64(key)
}

/// The seed of target `index` in a multi-target call seeded `seed`.
pub fn target_seed(seed: u64, index: u64) -> u64 {
    mix(mix(seed ^ 0x5851_f42d_4c95_7f2d) ^ index)
}
