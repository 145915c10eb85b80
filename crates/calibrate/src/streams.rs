//! Independent random streams, named by a seed and a purpose: the
//! simulator's parts, the holdout split and the layers' selection poses each
//! draw from their own, so changing one leaves the others' draws alone.

use rand::SeedableRng;
use rand_pcg::Pcg64Mcg;

/// The stream for `purpose` under `seed`.
pub fn stream(seed: u64, purpose: u64) -> Pcg64Mcg {
    Pcg64Mcg::seed_from_u64(seed ^ purpose.wrapping_mul(0x9E37_79B9_7F4A_7C15))
}
