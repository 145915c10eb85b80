//! The variation operators and what they are built from: generation 0
//! (`creator`), subtree crossover, the six mutations and their enum,
//! tournament selection, and the slice splices every operator shares.

pub mod creator;
pub mod crossover;
pub mod mutation;
pub mod selection;
mod splice;
