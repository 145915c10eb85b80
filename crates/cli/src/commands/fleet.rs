//! `gpcal calibrate --fleet FLEET.toml`: every cell of a fleet file
//! (`gpcal_calibrate::fleet`) calibrated in turn, each from the options its
//! own `calibrate` would take and through the same code, so its files are
//! the bytes that command writes. Every cell's options and files are
//! checked before the first fit, and nothing is written unless all succeed.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, anyhow};
use clap::Parser;
use gpcal_calibrate::fleet::{FleetCell, read_fleet};
use gpcal_calibrate::methods::Method;

use super::calibrate::{CalibrateArgs, calibrate_into};
use crate::output::Outputs;

/// One cell's options, parsed as `calibrate`'s flags.
#[derive(Parser)]
#[command(name = "calibrate")]
struct CellCommand {
    #[command(flatten)]
    args: CalibrateArgs,
}

/// A cell ready to run: what it is called, its flags and methods.
pub(super) struct Planned {
    name: String,
    label: String,
    args: CalibrateArgs,
    methods: Vec<Method>,
}

/// A saved model: its path and method.
pub(super) type Saved = (PathBuf, &'static str);

pub fn run_fleet(path: &Path) -> Result<()> {
    #[cfg(not(feature = "mpi"))]
    if let Some(ranks) = super::launcher::launched_ranks().filter(|&n| n > 1) {
        anyhow::bail!(
            "--fleet: started as {ranks} MPI ranks, but this gpcal was built without the `mpi` feature: every rank would calibrate every cell (build with `--features mpi`, or run one process)"
        );
    }
    let (cells, mut outputs) = plan_fleet(path)?;
    #[cfg(feature = "mpi")]
    if super::launcher::launched() {
        return super::fleet_mpi::run(&cells, outputs);
    }
    let mut saved = Vec::new();
    for i in 0..cells.len() {
        saved.extend(run_cell(&cells, i, &mut outputs, true)?);
    }
    outputs.commit()?;
    note_saved(&saved);
    Ok(())
}

/// Every cell of the fleet file at `path` parsed, and every file they read
/// and write planned (all inputs first, so one cell's output that is
/// another's input is refused).
fn plan_fleet(path: &Path) -> Result<(Vec<Planned>, Outputs)> {
    let label = path.display().to_string();
    let text = super::read_text(path)?;
    let folder = path.parent().unwrap_or(Path::new(""));
    let cells: Vec<Planned> = read_fleet(&text, &label, folder)?
        .iter()
        .enumerate()
        .map(|(i, cell)| plan(cell, i, &label))
        .collect::<Result<_>>()?;
    let mut outputs = Outputs::new();
    outputs.input("--fleet", path);
    for cell in &cells {
        cell.args
            .plan_inputs(&mut outputs)
            .with_context(|| cell.label.clone())?;
    }
    for cell in &cells {
        cell.args
            .plan_outputs(&mut outputs, &cell.methods)
            .with_context(|| cell.label.clone())?;
    }
    Ok((cells, outputs))
}

/// Calibrates cell `i` of `cells` (its table on standard output under a
/// header), staging its files in `outputs`; `progress`: show the fit's.
pub(super) fn run_cell(
    cells: &[Planned],
    i: usize,
    outputs: &mut Outputs,
    progress: bool,
) -> Result<Option<Saved>> {
    let cell = &cells[i];
    say!("== {} of {}: {}", i + 1, cells.len(), cell.name);
    calibrate_into(&cell.args, &cell.methods, outputs, progress).with_context(|| cell.label.clone())
}

pub(super) fn note_saved(saved: &[Saved]) {
    for (path, method) in saved {
        note!("saved the {method} model -> {}", path.display());
    }
}

/// Cell `i`'s flags parsed and its methods read, errors naming the file and cell.
fn plan(cell: &FleetCell, i: usize, fleet: &str) -> Result<Planned> {
    let label = format!("{fleet}: cell {} (`{}`)", i + 1, cell.name);
    let words = std::iter::once("calibrate".to_string()).chain(cell.arguments());
    let args = CellCommand::try_parse_from(words)
        .map_err(|e| anyhow!("{label}: {}", clap_message(&e)))?
        .args;
    let methods = args.methods().with_context(|| label.clone())?;
    Ok(Planned {
        name: cell.name.clone(),
        label,
        args,
        methods,
    })
}

/// Clap's complaint in one line, flags spelt as the fleet file's keys are.
fn clap_message(e: &clap::Error) -> String {
    let text = e.render().to_string();
    let first = text.lines().next().unwrap_or("").trim();
    first.strip_prefix("error: ").unwrap_or(first).to_string()
}
