//! What every distributed command shares (feature `mpi`): starting MPI,
//! aborting the job on a panic, and agreeing that every rank's setup
//! succeeded before any rank waits on another.

use anyhow::{Result, anyhow, bail};
use mpi::Threading;
use mpi::environment::Universe;
use mpi::topology::SimpleCommunicator;
use mpi::traits::*;

use crate::output::{ReportedElsewhere, one_line};

/// Rank 0 collects the ranks' setup outcomes under this tag.
const OUTCOME: mpi::Tag = 40;

/// MPI started for a job whose MPI calls may come from any one thread at a
/// time (the command runs on a pool thread, rank 0's fleet queue on its own).
pub fn start() -> Result<Universe> {
    let (universe, threading) = mpi::initialize_with_threading(Threading::Multiple)
        .ok_or_else(|| anyhow!("MPI: already initialised"))?;
    let rank = universe.world().rank();
    if threading != Threading::Multiple {
        // Every rank sees the same library, so every rank stops here alike.
        bail!("rank {rank}: MPI offers {threading:?} threading; gpcal's jobs need Multiple");
    }
    abort_on_panic();
    Ok(universe)
}

/// MPI started for a job whose rank 0 alone prints ([`start`], then every
/// other rank's output silenced).
pub fn start_printing_on_rank_0() -> Result<Universe> {
    let universe = start()?;
    if universe.world().rank() != 0 {
        crate::output::silenced();
    }
    Ok(universe)
}

/// A panic anywhere (a fitting thread included) aborts every rank: the
/// others would otherwise wait for this one forever.
fn abort_on_panic() {
    let previous = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        previous(info);
        SimpleCommunicator::world().abort(101);
    }));
}

/// Ends the job from a rank that failed where the others may be waiting
/// on it (mid-run): says which rank and why, then aborts every rank.
pub fn abort_with(world: &SimpleCommunicator, error: &anyhow::Error) -> ! {
    use std::io::Write as _;
    let _ = writeln!(
        std::io::stderr(),
        "error: rank {}: {}",
        world.rank(),
        one_line(error)
    );
    world.abort(1)
}

/// Every rank's `outcome`, agreed: `Ok` on every rank when all succeeded;
/// otherwise rank 0's error names each failing rank and its cause (ranks
/// that failed alike in one line, so a bad file is said once), and the
/// other ranks' error is [`ReportedElsewhere`]. A collective call: every
/// rank must make it.
pub fn agree<T>(world: &SimpleCommunicator, outcome: Result<T>) -> Result<T> {
    let mine = match &outcome {
        Ok(_) => String::new(),
        Err(e) => one_line(e),
    };
    let root = world.process_at_rank(0);
    let mut verdict = Vec::new();
    if world.rank() == 0 {
        let mut causes: Vec<(String, Vec<i32>)> = Vec::new();
        let mut note = |rank: i32, cause: String| {
            if cause.is_empty() {
                return;
            }
            match causes.iter_mut().find(|(c, _)| *c == cause) {
                Some((_, ranks)) => ranks.push(rank),
                None => causes.push((cause, vec![rank])),
            }
        };
        note(0, mine);
        for rank in 1..world.size() {
            let (bytes, _) = world
                .process_at_rank(rank)
                .receive_vec_with_tag::<u8>(OUTCOME);
            note(rank, String::from_utf8_lossy(&bytes).into_owned());
        }
        let lines: Vec<String> = causes
            .iter()
            .map(|(cause, ranks)| match world.size() {
                1 => cause.clone(),
                size => format!("{}: {cause}", ranks_named(ranks, size)),
            })
            .collect();
        verdict = lines.join("; ").into_bytes();
    } else {
        root.send_with_tag(mine.as_bytes(), OUTCOME);
    }
    let mut length = verdict.len() as u64;
    root.broadcast_into(&mut length);
    if length == 0 {
        return outcome;
    }
    let message = (world.rank() == 0).then(|| String::from_utf8_lossy(&verdict).into_owned());
    Err(report_then_fail(world, message))
}

/// A failed job's end, in order: this rank's `message` (if it has one) is
/// printed, then every rank meets, so that no rank exits (and has the
/// launcher kill the rest) before the error is out. A collective call.
pub fn report_then_fail(world: &SimpleCommunicator, message: Option<String>) -> anyhow::Error {
    if let Some(message) = message {
        use std::io::Write as _;
        let _ = writeln!(std::io::stderr(), "error: {message}");
    }
    world.barrier();
    ReportedElsewhere.into()
}

/// `rank 2`, `ranks 0, 3`, or `every rank`.
fn ranks_named(ranks: &[i32], size: i32) -> String {
    match ranks {
        [one] => format!("rank {one}"),
        _ if ranks.len() == size as usize => "every rank".into(),
        _ => {
            let list: Vec<String> = ranks.iter().map(i32::to_string).collect();
            format!("ranks {}", list.join(", "))
        }
    }
}
