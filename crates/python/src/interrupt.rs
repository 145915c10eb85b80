//! Long work off the Python thread: it runs on a thread of its own (holding
//! no Python object), while the calling thread lets other Python threads
//! run and looks for Ctrl-C, which only the main thread sees. Ctrl-C raises
//! the work's stop signal; the work then ends early with what it has.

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
            let result = work();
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
            if let Some(done) = done {
                break done;
            }
            if !interrupted && py.check_signals().is_err() {
                interrupted = true;
                stop.raise();
            }
        }
    });
    (result, interrupted)
}
