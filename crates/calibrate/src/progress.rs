//! What a calibration says while it works: which method it fits, and how far
//! the current layer's searches are. Reported through the [`ProgressSink`]
//! the settings carry; it only watches, so results do not depend on it.

use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};

/// One step of a calibration's progress.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FitProgress<'a> {
    /// Method `index` (from 0) of `of` starts fitting.
    Method {
        method: &'a str,
        index: usize,
        of: usize,
    },
    /// Generations `done` of `total` (every output's together) of search
    /// `search` (from 0) of `searches` in the current layer.
    Generations {
        search: usize,
        searches: usize,
        done: usize,
        total: usize,
    },
}

/// Where progress goes (from several threads at once).
#[derive(Clone)]
pub struct ProgressSink(pub Arc<dyn Fn(&FitProgress) + Send + Sync>);

impl std::fmt::Debug for ProgressSink {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("ProgressSink")
    }
}

impl ProgressSink {
    pub fn report(&self, progress: &FitProgress) {
        (self.0)(progress)
    }
}

/// Counts one search's generations across its outputs' parallel runs.
pub(crate) struct GenerationCounter<'a> {
    sink: Option<&'a ProgressSink>,
    done: AtomicUsize,
    search: usize,
    searches: usize,
    total: usize,
}

impl<'a> GenerationCounter<'a> {
    pub(crate) fn new(
        sink: Option<&'a ProgressSink>,
        search: usize,
        searches: usize,
        total: usize,
    ) -> Self {
        GenerationCounter {
            sink,
            done: AtomicUsize::new(0),
            search,
            searches,
            total,
        }
    }

    /// One more generation of one output.
    pub(crate) fn tick(&self) {
        if let Some(sink) = self.sink {
            let done = self.done.fetch_add(1, Ordering::Relaxed) + 1;
            sink.report(&FitProgress::Generations {
                search: self.search,
                searches: self.searches,
                done: done.min(self.total),
                total: self.total,
            });
        }
    }
}
