//! The island model: several populations evolving apart, each from its own
//! seed, trading their best programs every few generations. The engine
//! only asks a [`Migration`] to carry programs; what carries them (threads
//! in one process, MPI ranks on a ring) is the caller's. Arrivals are
//! checked as a checkpoint's programs are and scored on the island's own
//! rows, so an island's run depends only on its seed and on what arrives:
//! the same islands with the same transport give the same runs.

use gpcal_vm::{Dataset, Program, Real};

use crate::algorithm::{EngineError, Migrants, RunState, RunSummary, run_with};
use crate::config::Config;

/// Carries programs between islands.
pub trait Migration {
    /// Sends this island's best programs `leaving` (best first) at
    /// `generation` and returns those arriving from its neighbour (at most
    /// a population's worth), or why it could not.
    fn exchange(
        &mut self,
        generation: usize,
        leaving: Vec<Program>,
    ) -> Result<Vec<Program>, String>;
}

/// How often islands trade and how much.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct IslandSettings {
    /// Generations between migrations (at generations interval, 2 interval, ...).
    pub interval: usize,
    /// Programs each island sends at a migration: its best.
    pub migrants: usize,
}

/// The seed of island `island` of a run seeded `seed`: island 0 keeps the
/// run's own, so one island is the plain run.
pub fn island_seed(seed: u64, island: usize) -> u64 {
    if island == 0 {
        seed
    } else {
        crate::streams::mix(seed ^ 0x1514_4e44 ^ (island as u64).rotate_left(32))
    }
}

/// [`crate::run_resumable`] as one island: `config` (its seed the island's,
/// [`island_seed`]) evolves its population and trades through `migration`
/// as `settings` say.
pub fn run_island<T: Real + Into<f64>>(
    config: &Config,
    data: &Dataset<T>,
    target: &[T],
    resume: Option<RunState>,
    observer: &mut dyn FnMut(&RunState) -> Result<(), String>,
    settings: IslandSettings,
    migration: &mut dyn Migration,
) -> Result<RunSummary, EngineError> {
    if settings.interval == 0 {
        return Err(EngineError::Migration(
            "the migration interval must be at least 1 generation".into(),
        ));
    }
    if settings.migrants > config.population_size {
        return Err(EngineError::Migration(format!(
            "{} migrants from a population of {}",
            settings.migrants, config.population_size
        )));
    }
    let migrants = Migrants {
        interval: settings.interval,
        count: settings.migrants,
        transport: migration,
    };
    run_with(config, data, target, resume, observer, Some(migrants))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::primitives::{Limits, PrimitiveSet};
    use gpcal_vm::Op;
    use std::sync::mpsc::{Receiver, Sender, channel};

    /// One island's end of an in-process ring: sends to the next island,
    /// receives from the previous; remembers what it sent when.
    struct Ring {
        next: Sender<Vec<Program>>,
        previous: Receiver<Vec<Program>>,
        sent: Vec<(usize, Vec<Program>)>,
    }

    impl Migration for Ring {
        fn exchange(
            &mut self,
            generation: usize,
            leaving: Vec<Program>,
        ) -> Result<Vec<Program>, String> {
            self.sent.push((generation, leaving.clone()));
            self.next.send(leaving).map_err(|e| e.to_string())?;
            self.previous.recv().map_err(|e| e.to_string())
        }
    }

    fn problem() -> (Dataset<f64>, Vec<f64>) {
        let x: Vec<f64> = (0..200).map(|i| i as f64 / 40.0 - 2.5).collect();
        let y = x
            .iter()
            .map(|v| v * v * v - 0.5 * v + (2.0 * v).sin())
            .collect();
        (Dataset::from_columns(vec!["x".into()], vec![x]).unwrap(), y)
    }

    fn config(seed: u64) -> Config {
        let mut config = Config::new(
            PrimitiveSet::new(&[Op::Add, Op::Sub, Op::Mul, Op::Sin], 1),
            Limits {
                max_length: 30,
                max_depth: 8,
            },
        );
        config.population_size = 60;
        config.generations = 9;
        config.seed = seed;
        config
    }

    /// Each island's summary and, per generation, its population's programs.
    type Outcome = (RunSummary, Vec<Vec<Program>>, Vec<(usize, Vec<Program>)>);

    fn islands(count: usize, settings: IslandSettings) -> Vec<Outcome> {
        let (data, target) = problem();
        let (senders, receivers): (Vec<_>, Vec<_>) = (0..count).map(|_| channel()).unzip();
        let mut receivers: Vec<Option<Receiver<Vec<Program>>>> =
            receivers.into_iter().map(Some).collect();
        let rings: Vec<Ring> = (0..count)
            .map(|i| Ring {
                next: senders[(i + 1) % count].clone(),
                previous: receivers[i].take().unwrap(),
                sent: Vec::new(),
            })
            .collect();
        std::thread::scope(|scope| {
            let runs: Vec<_> = rings
                .into_iter()
                .enumerate()
                .map(|(i, mut ring)| {
                    let (data, target) = (&data, &target);
                    scope.spawn(move || {
                        let mut seen = Vec::new();
                        let summary = run_island(
                            &config(island_seed(5, i)),
                            data,
                            target,
                            None,
                            &mut |state| {
                                seen.push(
                                    state.population.iter().map(|m| m.program.clone()).collect(),
                                );
                                Ok(())
                            },
                            settings,
                            &mut ring,
                        )
                        .unwrap();
                        (summary, seen, ring.sent)
                    })
                })
                .collect();
            runs.into_iter().map(|r| r.join().unwrap()).collect()
        })
    }

    #[test]
    fn islands_trade_their_best_and_reproduce() {
        let settings = IslandSettings {
            interval: 3,
            migrants: 4,
        };
        let first = islands(3, settings);
        let again = islands(3, settings);
        for (i, (a, b)) in first.iter().zip(&again).enumerate() {
            assert_eq!(a.0.best.program, b.0.best.program, "island {i}");
            assert_eq!(
                a.0.best.fitness.to_bits(),
                b.0.best.fitness.to_bits(),
                "island {i}"
            );
        }
        for (i, (_, seen, sent)) in first.iter().enumerate() {
            let generations: Vec<usize> = sent.iter().map(|(g, _)| *g).collect();
            assert_eq!(generations, [3, 6, 9], "island {i}");
            // What the previous island sent at g is in this one's population at g.
            let (_, _, from_previous) = &first[(i + 2) % 3];
            for (g, programs) in from_previous {
                assert_eq!(programs.len(), 4);
                for p in programs {
                    assert!(
                        seen[*g].contains(p),
                        "island {i}, generation {g}: an arrival is missing"
                    );
                }
            }
        }
    }

    #[test]
    fn without_migrations_an_island_is_the_plain_run() {
        let (data, target) = problem();
        let lonely = islands(
            2,
            IslandSettings {
                interval: 100,
                migrants: 4,
            },
        );
        for (i, (summary, _, sent)) in lonely.iter().enumerate() {
            assert!(sent.is_empty());
            let plain = crate::run(&config(island_seed(5, i)), &data, &target).unwrap();
            assert_eq!(summary.best.program, plain.best.program, "island {i}");
            assert_eq!(summary.best.fitness.to_bits(), plain.best.fitness.to_bits());
        }
        assert_eq!(island_seed(5, 0), 5);
        assert_ne!(island_seed(5, 1), island_seed(5, 2));
    }

    #[test]
    fn bad_settings_and_bad_arrivals_are_refused() {
        let (data, target) = problem();
        struct Garbage;
        impl Migration for Garbage {
            fn exchange(&mut self, _: usize, _: Vec<Program>) -> Result<Vec<Program>, String> {
                Ok(vec![Program {
                    code: vec![gpcal_vm::Instr::var(7)],
                    constants: vec![],
                }])
            }
        }
        let run = |settings| {
            run_island(
                &config(1),
                &data,
                &target,
                None,
                &mut |_| Ok(()),
                settings,
                &mut Garbage,
            )
            .unwrap_err()
            .to_string()
        };
        let error = run(IslandSettings {
            interval: 2,
            migrants: 1,
        });
        assert!(
            error.starts_with("migration: arriving program 0:"),
            "{error}"
        );
        let error = run(IslandSettings {
            interval: 0,
            migrants: 1,
        });
        assert!(error.contains("interval must be at least 1"), "{error}");
        let error = run(IslandSettings {
            interval: 2,
            migrants: 61,
        });
        assert!(
            error.contains("61 migrants from a population of 60"),
            "{error}"
        );
    }
}
