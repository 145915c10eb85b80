//! `calibrate`'s progress on standard error: the method it fits and how far
//! the current layer's searches are, with an estimate of their time left.
//! One self-rewriting line on a terminal; otherwise a line per method and
//! per quarter of each search.

use std::io::IsTerminal;
use std::sync::{Arc, Mutex};
use std::time::Instant;

use gpcal_calibrate::progress::{FitProgress, ProgressSink};

struct State {
    method: String,
    search_started: Instant,
    last_quarter: usize,
    last_search: Option<usize>,
}

/// The sink `calibrate` hands the library (`None` with `--quiet`).
pub fn sink(quiet: bool) -> Option<ProgressSink> {
    if quiet {
        return None;
    }
    let terminal = std::io::stderr().is_terminal();
    let state = Mutex::new(State {
        method: String::new(),
        search_started: Instant::now(),
        last_quarter: 0,
        last_search: None,
    });
    Some(ProgressSink(Arc::new(move |progress: &FitProgress| {
        let Ok(mut state) = state.lock() else { return };
        match *progress {
            FitProgress::Method { method, index, of } => {
                state.method = format!("{method} ({}/{of})", index + 1);
                state.last_search = None;
                if terminal {
                    eprint!("\r\x1b[Kfitting {}", state.method);
                } else {
                    eprintln!("fitting {}", state.method);
                }
            }
            FitProgress::Generations {
                search,
                searches,
                done,
                total,
            } => {
                if state.last_search != Some(search) || done <= 1 {
                    state.search_started = Instant::now();
                    state.last_quarter = 0;
                    state.last_search = Some(search);
                }
                let elapsed = state.search_started.elapsed().as_secs_f64();
                let left = elapsed / done.max(1) as f64 * total.saturating_sub(done) as f64;
                let line = format!(
                    "fitting {}: search {} of {searches}, {:.0} % of its generations, about {left:.0} s left",
                    state.method,
                    search + 1,
                    100.0 * done as f64 / total.max(1) as f64
                );
                let quarter = 4 * done / total.max(1);
                if terminal {
                    eprint!("\r\x1b[K{line}");
                } else if quarter > state.last_quarter {
                    state.last_quarter = quarter;
                    eprintln!("{line}");
                }
            }
        }
    })))
}

/// Ends the self-rewriting line before the results print.
pub fn finish(quiet: bool) {
    if !quiet && std::io::stderr().is_terminal() {
        eprint!("\r\x1b[K");
    }
}
