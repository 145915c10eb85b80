//! `mpirun -n P gpcal calibrate --fleet FLEET.toml` (feature `mpi`): the
//! fleet's cells shared among the ranks through a queue that rank 0 keeps.
//!
//! Every rank reads and plans the whole fleet (so all refuse a bad file
//! alike, before any work), then asks rank 0 for a cell, calibrates it with
//! its own threads and asks again, handing in the cell's printed table; rank
//! 0 prints the tables in the fleet's order. A failed cell stops the queue:
//! ranks finish the cell in hand, and nothing is written anywhere unless
//! every cell succeeded (the ranks agree on that before any rank commits).
//! A panic on any rank aborts the job instead of leaving the others waiting.

use anyhow::{Result, anyhow};
use mpi::collective::SystemOperation;
use mpi::topology::{Rank, SimpleCommunicator};
use mpi::traits::*;

use super::fleet::{Planned, note_saved, run_cell};
use crate::output::{Outputs, captured, print};

/// A worker's request for a cell, carrying the last one's outcome.
const REQUEST: mpi::Tag = 1;
/// Rank 0's answer: a cell index, or [`NO_MORE`].
const ASSIGN: mpi::Tag = 2;
const NO_MORE: u64 = u64::MAX;

/// What a request says about the worker's previous cell.
const FIRST: u8 = 0;
const SUCCEEDED: u8 = 1;
const FAILED: u8 = 2;

pub(super) fn run(cells: &[Planned], mut outputs: Outputs) -> Result<()> {
    // Rank 0's queue answers on its own thread while its main thread fits.
    let universe = super::mpi_job::start()?;
    let world = universe.world();
    let rank = world.rank();
    let size = world.size();
    let mut work = || work_through(&world, cells, &mut outputs);
    let (failure, saved) = if rank == 0 {
        std::thread::scope(|scope| {
            let queue = scope.spawn(|| keep_queue(cells.len(), size));
            let done = work();
            let printed = queue.join();
            (
                done.0.or(printed
                    .err()
                    .map(|_| anyhow!("the queue's thread panicked"))),
                done.1,
            )
        })
    } else {
        work()
    };
    // Nothing is written unless every rank's cells all succeeded.
    let mine = i32::from(failure.is_none());
    let mut all = 0i32;
    world.all_reduce_into(&mine, &mut all, SystemOperation::min());
    if all == 0 {
        // The failed ranks say why; the others only that the job failed.
        let message =
            failure.map(|error| crate::output::one_line(&error.context(format!("rank {rank}"))));
        return Err(super::mpi_job::report_then_fail(&world, message));
    }
    outputs.commit()?;
    note_saved(&saved);
    Ok(())
}

/// This rank's share of the cells: asks rank 0 for one until there are no
/// more, calibrating each (its table captured for rank 0 to print). The
/// first failure, if any, and the models saved.
fn work_through(
    world: &SimpleCommunicator,
    cells: &[Planned],
    outputs: &mut Outputs,
) -> (Option<anyhow::Error>, Vec<super::fleet::Saved>) {
    let root = world.process_at_rank(0);
    let mut report = vec![FIRST];
    let (mut failure, mut saved) = (None, Vec::new());
    loop {
        root.send_with_tag(&report[..], REQUEST);
        let (cell, _) = root.receive_with_tag::<u64>(ASSIGN);
        if cell == NO_MORE {
            break;
        }
        let i = cell as usize;
        let (result, text) = captured(|| run_cell(cells, i, outputs, false));
        let outcome = match result {
            Ok(model) => {
                saved.extend(model);
                SUCCEEDED
            }
            Err(error) => {
                failure = Some(error);
                FAILED
            }
        };
        report = vec![outcome];
        report.extend(cell.to_le_bytes());
        report.extend(text.into_bytes());
    }
    (failure, saved)
}

/// Rank 0's queue: hands out the cells in order, one per request, until a
/// cell fails or none is left, then tells each rank there are no more;
/// prints each cell's table as soon as those before it are printed.
fn keep_queue(cells: usize, size: Rank) {
    let world = SimpleCommunicator::world();
    let (mut next, mut stopped, mut finished) = (0usize, false, 0);
    let mut tables: Vec<Option<String>> = vec![None; cells];
    let mut printed = 0;
    while finished < size {
        let (message, status) = next_request(&world);
        if let Some((&outcome, rest)) = message.split_first()
            && outcome != FIRST
            && rest.len() >= 8
        {
            let (index, text) = rest.split_at(8);
            let index = u64::from_le_bytes(index.try_into().expect("eight bytes")) as usize;
            stopped |= outcome == FAILED;
            if let Some(slot) = tables.get_mut(index) {
                *slot = Some(String::from_utf8_lossy(text).into_owned());
            }
            while let Some(Some(table)) = tables.get(printed) {
                // A closed pipe or a full disk on rank 0's terminal stops no fit.
                let _ = print(table);
                printed += 1;
            }
        }
        let answer = if stopped || next >= cells {
            finished += 1;
            NO_MORE
        } else {
            next += 1;
            (next - 1) as u64
        };
        world
            .process_at_rank(status.source_rank())
            .send_with_tag(&answer, ASSIGN);
    }
    // After a failure, what the other ranks finished is still shown.
    for table in tables.iter().skip(printed).flatten() {
        let _ = print(table);
    }
}

/// How long rank 0's queue sleeps between looks for a request: short beside
/// any cell's fit, and it keeps the queue's thread off the cores the fits use
/// (a blocking MPI receive spins on a core until its message comes).
const QUEUE_NAP: std::time::Duration = std::time::Duration::from_millis(2);

/// The next request from any rank, and who sent it.
fn next_request(world: &SimpleCommunicator) -> (Vec<u8>, mpi::point_to_point::Status) {
    loop {
        if let Some(request) = world
            .any_process()
            .immediate_matched_probe_with_tag(REQUEST)
        {
            return request.matched_receive_vec::<u8>();
        }
        std::thread::sleep(QUEUE_NAP);
    }
}
