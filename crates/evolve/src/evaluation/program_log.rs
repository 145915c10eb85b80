//! A record of every program a run evaluates, in order, for benchmarks that
//! time the interpreter alone on exactly a run's work ([`crate::throughput`]).

use std::sync::{Arc, Mutex};

use gpcal_vm::Program;

/// Shared by every clone of a config, like its stop signal. Recording does
/// not touch any random stream, so a logged run evolves what an unlogged one
/// does.
#[derive(Clone, Debug, Default)]
pub struct ProgramLog(Arc<Mutex<Vec<Program>>>);

impl ProgramLog {
    pub(crate) fn record(&self, programs: impl Iterator<Item = Program>) {
        self.0
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner())
            .extend(programs);
    }

    /// The programs recorded so far, emptying the log.
    pub fn take(&self) -> Vec<Program> {
        std::mem::take(
            &mut *self
                .0
                .lock()
                .unwrap_or_else(|poisoned| poisoned.into_inner()),
        )
    }
}
