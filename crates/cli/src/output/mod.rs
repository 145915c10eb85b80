//! Everything the CLI puts out: standard output that never panics, messages on
//! standard error, and output files planned before any work and written only
//! when the whole run succeeded.

mod files;
mod stdout;

pub use files::{Outputs, stage_or_print, write_now};
#[cfg(feature = "mpi")]
pub use stdout::captured;
pub use stdout::print;

use std::sync::atomic::{AtomicBool, Ordering};

/// Set by `--quiet`: progress and notes stay off standard error.
static QUIET: AtomicBool = AtomicBool::new(false);

pub fn set_quiet(quiet: bool) {
    QUIET.store(quiet, Ordering::Relaxed);
}

/// Whether `--quiet` was given, or this process is [`silent`].
pub fn quiet() -> bool {
    QUIET.load(Ordering::Relaxed) || silent()
}

/// Set on the MPI ranks that do not speak for a distributed job: rank 0
/// prints its results, notes and errors once, not once per rank.
static SILENT: AtomicBool = AtomicBool::new(false);

#[cfg(feature = "mpi")]
pub fn silenced() {
    SILENT.store(true, Ordering::Relaxed);
}

pub fn silent() -> bool {
    SILENT.load(Ordering::Relaxed)
}

/// An error that another MPI rank has reported for the whole job: this
/// process exits failing without repeating it.
#[derive(Debug, thiserror::Error)]
#[error("reported by another rank")]
pub struct ReportedElsewhere;

/// The error and its causes on one line, each cause said once: library errors
/// often repeat their cause in their own message.
pub fn one_line(error: &anyhow::Error) -> String {
    let mut text = String::new();
    for cause in error.chain() {
        let part = cause.to_string();
        let part = part.split_whitespace().collect::<Vec<_>>().join(" ");
        if part.is_empty() || text.contains(&part) {
            continue;
        }
        if !text.is_empty() {
            text.push_str(": ");
        }
        text.push_str(&part);
    }
    text
}

/// A line on standard error that `--quiet` silences (progress, notes). A
/// standard error that cannot be written to is no reason to stop the work,
/// so failures are ignored.
macro_rules! note {
    ($($arg:tt)*) => {{
        if !$crate::output::quiet() {
            use std::io::Write as _;
            let _ = writeln!(std::io::stderr(), $($arg)*);
        }
    }};
}

/// A line on standard error that is always shown: errors and warnings (a
/// result the user must know is partial or not what they asked for).
macro_rules! warn {
    ($($arg:tt)*) => {{
        if !$crate::output::silent() {
            use std::io::Write as _;
            let _ = writeln!(std::io::stderr(), $($arg)*);
        }
    }};
}

/// Text on standard output, as [`print`](fn@print); `?`-propagates a write error.
macro_rules! say {
    ($($arg:tt)*) => {
        $crate::output::print(&format!("{}\n", format_args!($($arg)*)))?
    };
}
