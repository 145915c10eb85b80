//! `mpirun -n P gpcal regress --distributed islands` (feature `mpi`): one
//! island per rank (`gpcal_evolve::islands`), trading on a ring.
//!
//! Every rank reads the data and plans the run; the ranks agree that all
//! did (and that a resumed checkpoint fits every island) before any waits
//! on another. Then each evolves its island; the islands agree every
//! generation whether to stop, so every exchange has its partner. Rank 0
//! gathers the islands' checkpoints into one file and, at the end, their
//! runs, and gives the model of the merged run. A rank that fails mid-run
//! aborts the job, naming itself and the cause.

use std::path::Path;
use std::time::Instant;

use anyhow::{Context, Result, anyhow, bail};
use gpcal_evolve::islands::{self, Migration, island_seed};
use gpcal_evolve::persistence::islands_file;
use gpcal_evolve::regression::IslandsReport;
use gpcal_evolve::{RunState, checkpoint};
use gpcal_vm::Program;
use mpi::collective::SystemOperation;
use mpi::point_to_point::{send_receive_into_with_tags, send_receive_with_tags};
use mpi::topology::SimpleCommunicator;
use mpi::traits::*;

use super::Precision;
use super::mpi_job::{abort_with, agree};
use super::regress::{Distribution, conclude, fit_error, prepare};
use super::regress_args::RegressArgs;
use crate::output::write_now;

const LENGTH: mpi::Tag = 50;
const PROGRAMS: mpi::Tag = 51;
const CHECKPOINT: mpi::Tag = 52;
const SUMMARY: mpi::Tag = 53;
const RESUME: mpi::Tag = 54;

/// Most bytes one island's migrants may take: far beyond any population's
/// best few, so only a damaged length is refused.
const MAX_MIGRANT_BYTES: u64 = 1 << 32;

pub fn run(args: RegressArgs) -> Result<()> {
    let universe = super::mpi_job::start_printing_on_rank_0()?;
    let world = universe.world();
    match args.precision {
        Precision::F64 => islands_in::<f64>(&world, &args),
        Precision::F32 => islands_in::<f32>(&world, &args),
    }
}

fn islands_in<T: gpcal_vm::Real + Into<f64>>(
    world: &SimpleCommunicator,
    args: &RegressArgs,
) -> Result<()> {
    let started = Instant::now();
    let (rank, size) = (world.rank() as usize, world.size() as usize);
    let settings = args.island_settings();
    let setup = prepare::<T>(args).and_then(|mut prepared| {
        prepared.config.seed = island_seed(args.search.seed, rank);
        settings
            .check(&prepared.config)
            .map_err(super::flag_error)?;
        // Rank 0 reads the checkpoint and hands each island its part.
        let saved = match (&args.resume, rank) {
            (Some(path), 0) => Some(read_islands(path, size)?),
            _ => None,
        };
        Ok((prepared, saved))
    });
    let (mut prepared, saved) = agree(world, setup)?;
    let resume = match &args.resume {
        Some(path) => {
            let mine = hand_out(world, saved);
            let checked = checkpoint::decode(&mine)
                .map_err(|e| anyhow!("{e}"))
                .and_then(|state| {
                    let problem = &prepared.problem;
                    islands::check_resume(
                        &prepared.config,
                        &problem.train,
                        &problem.train_target,
                        settings,
                        &state,
                    )
                    .map_err(|e| fit_error(e.into(), None))?;
                    Ok(state)
                })
                .with_context(|| format!("{}: island {rank}", path.display()));
            Some(agree(world, checked)?)
        }
        None => None,
    };
    let every = args.checkpoint_every.max(1);
    let progress =
        super::progress::Progress::new(crate::output::quiet(), prepared.config.generations);
    let mut observer = |state: &RunState| -> Result<(), String> {
        progress.show(state);
        if let Some(path) = &args.checkpoint
            && state.generation.is_multiple_of(every)
        {
            let all = gather(world, checkpoint::encode(state), CHECKPOINT);
            if let Some(all) = all {
                write_now(path, &islands_file::encode(&all)).map_err(|e| format!("{e:#}"))?;
            }
        }
        Ok(())
    };
    let mut ring = Ring::new(world);
    let fit_started = Instant::now();
    let problem = &prepared.problem;
    let island = islands::run_island(
        &prepared.config,
        &problem.train,
        &problem.train_target,
        resume,
        &mut observer,
        settings,
        &mut ring,
    );
    // The other ranks wait on this one from here on: a failure ends the job.
    let island = island.unwrap_or_else(|e| abort_with(world, &e.into()));
    progress.finish();
    let Some(runs) = gather(world, islands_file::encode_summary(&island), SUMMARY) else {
        return Ok(());
    };
    let runs = runs
        .iter()
        .map(|bytes| islands_file::decode_summary(bytes))
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| anyhow!("an island's run came back damaged: {e}"))?;
    let merged = islands::merge(runs).expect("a job has at least one rank");
    // The model file keeps the run's own seed, which island 0 has.
    prepared.config.seed = args.search.seed;
    let traded = IslandsReport {
        ranks: size,
        migration_interval: settings.interval,
        migrants: settings.migrants,
        migrations: ring.migrations,
        bytes_sent: ring.bytes_sent,
    };
    let result = gpcal_evolve::regression::Regression::from_run(
        &prepared.problem,
        merged,
        prepared.settings.choice(),
    )
    .map_err(|e| fit_error(e, None))?;
    conclude(
        args,
        prepared,
        result,
        started,
        fit_started,
        Distribution::Islands(traded),
    )
}

/// Each island's checkpoint from the islands file at `path`, which must
/// hold one per rank.
fn read_islands(path: &Path, ranks: usize) -> Result<Vec<Vec<u8>>> {
    let bytes = gpcal_table::files::read_bytes(path, 1 << 34)
        .with_context(|| format!("cannot read {}", path.display()))?;
    if !islands_file::is_islands(&bytes) {
        bail!(
            "{}: a checkpoint of one run, not of islands: resume it without --distributed",
            path.display()
        );
    }
    let islands = islands_file::decode(&bytes).map_err(|e| anyhow!("{}: {e}", path.display()))?;
    if islands.len() != ranks {
        bail!(
            "{}: holds {} islands but the job has {ranks} ranks: resume it with mpirun -n {}",
            path.display(),
            islands.len(),
            islands.len()
        );
    }
    Ok(islands)
}

/// This rank's part of what rank 0 read (`saved`, on rank 0 only).
fn hand_out(world: &SimpleCommunicator, saved: Option<Vec<Vec<u8>>>) -> Vec<u8> {
    match saved {
        Some(mut parts) => {
            for (rank, part) in parts.iter().enumerate().skip(1) {
                world
                    .process_at_rank(rank as i32)
                    .send_with_tag(&part[..], RESUME);
            }
            parts.swap_remove(0)
        }
        None => world.process_at_rank(0).receive_vec_with_tag(RESUME).0,
    }
}

/// Every rank's `mine` in rank order, on rank 0 (`None` elsewhere).
fn gather(world: &SimpleCommunicator, mine: Vec<u8>, tag: mpi::Tag) -> Option<Vec<Vec<u8>>> {
    if world.rank() != 0 {
        world.process_at_rank(0).send_with_tag(&mine[..], tag);
        return None;
    }
    let mut all = vec![mine];
    for rank in 1..world.size() {
        all.push(world.process_at_rank(rank).receive_vec_with_tag(tag).0);
    }
    Some(all)
}

/// This rank's place on the ring of islands: it sends to the next rank and
/// receives from the previous one, both at once (no rank waits on a send).
struct Ring<'a> {
    world: &'a SimpleCommunicator,
    next: i32,
    previous: i32,
    migrations: usize,
    bytes_sent: u64,
}

impl<'a> Ring<'a> {
    fn new(world: &'a SimpleCommunicator) -> Self {
        let (rank, size) = (world.rank(), world.size());
        Ring {
            world,
            next: (rank + 1) % size,
            previous: (rank + size - 1) % size,
            migrations: 0,
            bytes_sent: 0,
        }
    }
}

impl Migration for Ring<'_> {
    fn exchange(
        &mut self,
        _generation: usize,
        leaving: Vec<Program>,
    ) -> Result<Vec<Program>, String> {
        if self.world.size() == 1 {
            // A lone island has no neighbour: its run is the plain one.
            return Ok(Vec::new());
        }
        let bytes = islands::encode_programs(&leaving);
        self.migrations += 1;
        self.bytes_sent += 8 + bytes.len() as u64;
        let (next, previous) = (
            self.world.process_at_rank(self.next),
            self.world.process_at_rank(self.previous),
        );
        let (length, _): (u64, _) =
            send_receive_with_tags(&(bytes.len() as u64), &next, LENGTH, &previous, LENGTH);
        if length > MAX_MIGRANT_BYTES {
            return Err(format!(
                "rank {} announced {length} bytes of migrants",
                self.previous
            ));
        }
        let mut arriving = vec![0u8; length as usize];
        send_receive_into_with_tags(
            &bytes[..],
            &next,
            PROGRAMS,
            &mut arriving[..],
            &previous,
            PROGRAMS,
        );
        islands::decode_programs(&arriving).map_err(|e| format!("from rank {}: {e}", self.previous))
    }

    fn agree_to_stop(&mut self, mine: bool) -> Result<bool, String> {
        let mut any = 0u8;
        self.world
            .all_reduce_into(&u8::from(mine), &mut any, SystemOperation::max());
        Ok(any != 0)
    }
}
