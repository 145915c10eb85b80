//! Standard output that ends quietly when its reader has gone (`| head`) and
//! fails with a message, instead of a panic, when it cannot be written (a full disk).

use std::io::{self, Write};
use std::sync::atomic::{AtomicBool, Ordering};

use anyhow::{Context, Result};

/// Set once a write found the pipe closed: later output is dropped, and the
/// work (and the files it writes) still completes.
static CLOSED: AtomicBool = AtomicBool::new(false);

/// Write `text` to standard output and flush it, so an error surfaces here.
pub fn print(text: &str) -> Result<()> {
    if CLOSED.load(Ordering::Relaxed) {
        return Ok(());
    }
    let mut out = io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == io::ErrorKind::BrokenPipe => {
            CLOSED.store(true, Ordering::Relaxed);
            Ok(())
        }
        Err(e) => Err(e).context("cannot write to standard output"),
    }
}
