//! `mpirun -n P gpcal regress --distributed data` (feature `mpi`): the rows
//! shared among ranks (`gpcal_evolve::regression::read_problem_shard`), each
//! rank reading only its part of the file and evaluating every program on
//! its rows; the totals over rows are added across ranks exactly, so the
//! model is the one `gpcal regress` makes in one process, to the bit.
//!
//! The library agrees every step among the ranks (an error on one rank is
//! every rank's), so rank 0 says it once and every rank exits; a failure
//! only one rank sees mid-run (rank 0 writing a checkpoint) aborts the job,
//! naming the rank. Rank 0 prints and writes every output.

use std::time::Instant;

use anyhow::Result;
use gpcal_evolve::regression::{fit_sharded, read_problem_shard};
use gpcal_evolve::shards::Metered;
use mpi::topology::SimpleCommunicator;
use mpi::traits::*;

use super::Precision;
use super::mpi_collective::MpiRanks;
use super::mpi_job::{abort_with, agree, report_then_fail};
use super::regress::{
    Distribution, Prepared, conclude, fit_error, note_left_out, outputs_of, problem_error,
    read_checkpoint,
};
use super::regress_args::RegressArgs;
use crate::output::{one_line, write_now};

pub fn run(args: RegressArgs) -> Result<()> {
    let universe = super::mpi_job::start_printing_on_rank_0()?;
    let world = universe.world();
    match args.precision {
        Precision::F64 => data_in::<f64>(&world, &args),
        Precision::F32 => data_in::<f32>(&world, &args),
    }
}

/// An error every rank has alike: rank 0 says it, every rank fails.
fn everyone_failed(world: &SimpleCommunicator, error: anyhow::Error) -> anyhow::Error {
    report_then_fail(world, (world.rank() == 0).then(|| one_line(&error)))
}

fn data_in<T: gpcal_vm::Real + Into<f64>>(
    world: &SimpleCommunicator,
    args: &RegressArgs,
) -> Result<()> {
    let started = Instant::now();
    let ranks = Metered::new(MpiRanks(world));
    let setup = args
        .no_migration_flags()
        .and_then(|()| outputs_of(args))
        .and_then(|outputs| Ok((outputs, args.settings()?)));
    let (outputs, settings) = agree(world, setup)?;
    let shard = read_problem_shard::<T>(&args.data, &args.spec(), &ranks)
        .map_err(|e| everyone_failed(world, problem_error(e)))?;
    note_left_out(args, &shard.problem);
    let config = settings
        .config(shard.problem.inputs.len())
        .map_err(|e| everyone_failed(world, super::flag_error(e)))?;
    super::check_fits(
        &format!(
            "--population {} x --max-length {}",
            args.search.population, args.search.max_length
        ),
        config.population_bytes(),
    )
    .map_err(|e| everyone_failed(world, e))?;
    let resume = agree(
        world,
        args.resume.as_deref().map(read_checkpoint).transpose(),
    )?;
    let every = args.checkpoint_every.max(1);
    let progress = super::progress::Progress::new(crate::output::quiet(), config.generations);
    let is_root = world.rank() == 0;
    let mut observer = |state: &gpcal_evolve::RunState| -> Result<(), String> {
        progress.show(state);
        if let Some(path) = &args.checkpoint
            && is_root
            && state.generation.is_multiple_of(every)
        {
            // Every rank holds the same state; rank 0 writes it. The
            // others would wait on it for ever: a failure ends the job.
            if let Err(e) = write_now(path, &gpcal_evolve::checkpoint::encode(state)) {
                abort_with(world, &e);
            }
        }
        Ok(())
    };
    let fit_started = Instant::now();
    let result = fit_sharded(
        &shard,
        &ranks,
        &config,
        settings.choice(),
        resume,
        &mut observer,
    )
    .map_err(|e| everyone_failed(world, fit_error(e, args.resume.as_deref())))?;
    progress.finish();
    let shared = shard.data_parallel_report(&ranks, ranks.traffic());
    if !is_root {
        return Ok(());
    }
    let prepared = Prepared {
        outputs,
        settings,
        problem: shard.problem,
        config,
    };
    conclude(
        args,
        prepared,
        result,
        started,
        fit_started,
        Distribution::Data(shared),
    )
}
