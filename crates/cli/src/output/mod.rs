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

/// Whether `--quiet` was given.
pub fn quiet() -> bool {
    QUIET.load(Ordering::Relaxed)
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
        use std::io::Write as _;
        let _ = writeln!(std::io::stderr(), $($arg)*);
    }};
}

/// Text on standard output, as [`print`](fn@print); `?`-propagates a write error.
macro_rules! say {
    ($($arg:tt)*) => {
        $crate::output::print(&format!("{}\n", format_args!($($arg)*)))?
    };
}
