//! Scoring programs: the fitness metrics with linear scaling, the
//! generation evaluator, and the two pole checks it can apply (interval
//! arithmetic over the data's box, sampled rows and box points).

pub(crate) mod evaluator;
pub mod exact_sum;
pub mod fitness;
pub mod intervals;
mod pole_verdicts;
pub mod program_log;
pub mod row_totals;
pub mod sampled_poles;
mod staged_totals;

pub use fitness::Metric;
