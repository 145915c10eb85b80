//! Long work off the Python thread: it runs on a thread of its own (holding
//! no Python object), while the calling thread lets other Python threads
//! run and looks for Ctrl-C, which only the main thread sees. Ctrl-C raises
//! the work's stop signal; the work then ends early with what it has. A
//! panic in the work is carried back to the calling thread (pyo3 raises it
//! as `PanicException`) instead of leaving the caller waiting for a result
//! that never comes.

use std::panic::{AssertUnwindSafe, catch_unwind, resume_unwind};
use std::sync::{Condvar, Mutex};
use std::time::Duration;

use gpcal_evolve::StopSignal;
use pyo3::prelude::*;

/// How often the waiting thread looks for Ctrl-C.
const POLL: Duration = Duration::from_millis(20);

/// `work()`'s result, and whether Ctrl-C raised `stop` while it ran.
pub fn run_interruptible<T: Send>(
    py: Python<'_>,
    stop: &StopSignal,
    work: impl FnOnce() -> T + Send,
) -> (T, bool) {
    let outcome = Mutex::new(None);
    let ready = Condvar::new();
    let mut interrupted = false;
    let result = std::thread::scope(|scope| {
        scope.spawn(|| {
            // Unwind safety: `work`'s state is dropped with the thread and
            // the panic is re-raised on the caller, so nothing half-done is seen.
            let result = catch_unwind(AssertUnwindSafe(work));
            *outcome.lock().expect("no panic holds it") = Some(result);
            ready.notify_one();
        });
        loop {
            // Returns the moment the work does; wakes every POLL to look for Ctrl-C.
            let done = py.detach(|| {
                let guard = outcome.lock().expect("no panic holds it");
                let (mut guard, _) = ready
                    .wait_timeout_while(guard, POLL, |o| o.is_none())
                    .expect("no panic holds it");
                guard.take()
            });
            match done {
                Some(Ok(done)) => break done,
                Some(Err(panic)) => resume_unwind(panic),
                None => {}
            }
            if !interrupted && py.check_signals().is_err() {
                interrupted = true;
                stop.raise();
            }
        }
    });
    (result, interrupted)
}
