//! Everything the CLI puts out: standard output that never panics, messages on
//! standard error, and output files planned before any work and written only
//! when the whole run succeeded.

mod files;
mod stdout;

pub use files::{Outputs, stage_or_print, write_now};
pub use stdout::print;

/// A line on standard error (progress, notes, warnings). A standard error that
/// cannot be written to is no reason to stop the work, so failures are ignored.
macro_rules! note {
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
