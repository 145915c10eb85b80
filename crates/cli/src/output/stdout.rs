//! Standard output that ends quietly when its reader has gone (`| head`) and
//! fails with a message, instead of a panic, when it cannot be written (a full disk).

use std::cell::RefCell;
use std::io::{self, Write};
use std::sync::atomic::{AtomicBool, Ordering};

use anyhow::{Context, Result};

/// Set once a write found the pipe closed: later output is dropped, and the
/// work (and the files it writes) still completes.
static CLOSED: AtomicBool = AtomicBool::new(false);

thread_local! {
    /// Where this thread's output goes instead of standard output, while
    /// [`captured`] runs.
    static CAPTURE: RefCell<Option<String>> = const { RefCell::new(None) };
}

/// Runs `f` with what it prints on this thread collected instead of shown:
/// a fleet's cell calibrated on another MPI rank is printed by rank 0, in
/// the fleet's order.
#[cfg(feature = "mpi")]
pub fn captured<R>(f: impl FnOnce() -> R) -> (R, String) {
    let outer = CAPTURE.with(|c| c.replace(Some(String::new())));
    let result = f();
    let text = CAPTURE.with(|c| c.replace(outer)).unwrap_or_default();
    (result, text)
}

/// Write `text` to standard output and flush it, so an error surfaces here.
pub fn print(text: &str) -> Result<()> {
    let held = CAPTURE.with(|c| {
        c.borrow_mut()
            .as_mut()
            .map(|buffer| buffer.push_str(text))
            .is_some()
    });
    if held || CLOSED.load(Ordering::Relaxed) || super::silent() {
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
