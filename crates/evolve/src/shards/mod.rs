//! Data-parallel runs: the rows split among ranks (MPI processes, or
//! threads for tests), each rank evaluating every program on its own rows,
//! and the totals over rows added across ranks exactly, so every rank makes
//! the single process's decisions and the run ends with its model, to the
//! bit, for any rank count.

pub mod collective;
mod metered;
mod shard;

pub use collective::{Alone, Collective, ThreadGroup, ThreadRank};
pub use metered::{Metered, Traffic};
pub(crate) use shard::local_totals;
pub use shard::{Shard, ShardError, rebalance};
