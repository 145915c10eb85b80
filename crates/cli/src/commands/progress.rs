//! A run's progress on standard error, for long commands.

use std::time::Instant;

/// Per-generation progress on standard error: generation, best fitness, front
/// size, GPops/s and ETA; one self-rewriting line on a terminal.
pub struct Progress {
    enabled: bool,
    terminal: bool,
    generations: usize,
    started: Instant,
}

impl Progress {
    pub fn new(quiet: bool, generations: usize) -> Progress {
        use std::io::IsTerminal;
        Progress {
            enabled: !quiet,
            terminal: std::io::stderr().is_terminal(),
            generations,
            started: Instant::now(),
        }
    }

    pub fn show(&self, state: &gpcal_evolve::RunState) {
        if !self.enabled {
            return;
        }
        let elapsed = self.started.elapsed().as_secs_f64().max(1e-9);
        let best = state
            .population
            .iter()
            .map(|i| i.fitness)
            .fold(f64::INFINITY, f64::min);
        let done = state.generation.max(1) as f64;
        let eta = elapsed / done * (self.generations.saturating_sub(state.generation)) as f64;
        let line = format!(
            "generation {}/{}  best {best:.6e}  front {}  {:.2} GPops/s  ETA {eta:.1} s",
            state.generation,
            self.generations,
            state.front.members().len(),
            state.node_evals as f64 / elapsed / 1e9
        );
        if self.terminal {
            use std::io::Write as _;
            let _ = write!(std::io::stderr(), "\r{line}\x1b[K");
        } else {
            note!("{line}");
        }
    }

    pub fn finish(&self) {
        if self.enabled && self.terminal {
            note!();
        }
    }
}
