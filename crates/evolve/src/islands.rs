//! The island model: several populations evolving apart, each from its own
//! seed, trading their best programs every few generations. The engine
//! only asks a [`Migration`] to carry programs; what carries them (threads
//! in one process, MPI ranks on a ring) is the caller's. Arrivals are
//! checked as a checkpoint's programs are and scored on the island's own
//! rows, so an island's run depends only on its seed and on what arrives:
//! the same islands with the same transport give the same runs.

use gpcal_vm::{Dataset, Program, Real};

use crate::algorithm::{
    EngineError, GenerationStats, Migrants, RunState, RunSummary,
    check_resume as check_resume_of_run, migration_setting, run_with,
};
use crate::config::{Config, ConfigError};
use crate::front::ParetoFront;
use crate::individual::ranking;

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

    /// Whether the islands stop at this generation, given whether this one
    /// would (`mine`): every island must get the same answer, true when any
    /// island's criteria are met, so all take the same steps and every
    /// exchange has its partner.
    fn agree_to_stop(&mut self, mine: bool) -> Result<bool, String>;
}

/// How often islands trade and how much.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct IslandSettings {
    /// Generations between migrations (at generations interval, 2 interval, ...).
    pub interval: usize,
    /// Programs each island sends at a migration: its best.
    pub migrants: usize,
}

/// Rare enough migrations that islands explore apart, often enough that a
/// good find spreads; a few programs, their best.
impl Default for IslandSettings {
    fn default() -> Self {
        IslandSettings {
            interval: 10,
            migrants: 5,
        }
    }
}

impl IslandSettings {
    /// Refused unless islands of `config`'s population can trade this way,
    /// naming the setting as the command line does (`migration_interval`).
    pub fn check(&self, config: &Config) -> Result<(), ConfigError> {
        if self.interval == 0 {
            return Err(ConfigError {
                field: "migration_interval",
                message: "the migration interval must be at least 1 generation".into(),
            });
        }
        if self.migrants > config.population_size {
            return Err(ConfigError {
                field: "migrants",
                message: format!(
                    "{} migrants from a population of {}",
                    self.migrants, config.population_size
                ),
            });
        }
        Ok(())
    }
}

/// Whether checkpoint `state` resumes island `config` (its seed the
/// island's) trading as `settings` say on `data`: what [`run_island`]
/// checks before its first generation, asked up front so that every island
/// can agree to start before any waits on another.
pub fn check_resume<T: Real + Into<f64>>(
    config: &Config,
    data: &Dataset<T>,
    target: &[T],
    settings: IslandSettings,
    state: &RunState,
) -> Result<(), EngineError> {
    let mut expected = crate::run_settings::run_settings(config, data, target);
    expected.push(migration_setting(settings.interval, settings.migrants));
    check_resume_of_run(config, data.num_vars(), &expected, state)
}

/// Programs as bytes for another island: a count, then each program's
/// length and its VM encoding (little-endian u64s).
pub fn encode_programs(programs: &[Program]) -> Vec<u8> {
    let mut out = (programs.len() as u64).to_le_bytes().to_vec();
    for program in programs {
        let bytes = program.encode();
        out.extend_from_slice(&(bytes.len() as u64).to_le_bytes());
        out.extend_from_slice(&bytes);
    }
    out
}

/// The programs [`encode_programs`] wrote; each checked only as bytes (the
/// engine checks arrivals against the run before using them).
pub fn decode_programs(bytes: &[u8]) -> Result<Vec<Program>, String> {
    let word = |at: usize| -> Result<u64, String> {
        let w = bytes
            .get(at..at + 8)
            .ok_or_else(|| format!("programs truncated at byte {at}"))?;
        Ok(u64::from_le_bytes(w.try_into().expect("8 bytes")))
    };
    let count = word(0)?;
    let mut at = 8;
    let mut programs = Vec::new();
    for i in 0..count {
        let length = word(at)? as usize;
        at += 8;
        let code = bytes
            .get(at..at.saturating_add(length))
            .ok_or_else(|| format!("program {i} truncated at byte {at}"))?;
        programs.push(Program::decode(code).map_err(|e| format!("program {i}: {e}"))?);
        at += length;
    }
    if at != bytes.len() {
        return Err(format!(
            "{} byte(s) after the last program",
            bytes.len() - at
        ));
    }
    Ok(programs)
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
    settings.check(config)?;
    let migrants = Migrants {
        interval: settings.interval,
        count: settings.migrants,
        transport: migration,
    };
    run_with(config, data, target, resume, observer, Some(migrants), None)
}

/// The islands' runs as one result: the best program over all islands
/// (ranked as a population is: fitness, then length, then island order),
/// every island's front offered to one front in island order, the work
/// summed, and per generation the best fitness over the islands and their
/// mean length. `None` for no islands.
pub fn merge(islands: Vec<RunSummary>) -> Option<RunSummary> {
    let bests: Vec<_> = islands.iter().map(|i| i.best.clone()).collect();
    let best = bests.get(*ranking(&bests).first()?)?.clone();
    let mut front = ParetoFront::new();
    for island in &islands {
        for member in island.front.members() {
            front.offer(member);
        }
    }
    let generations = islands.iter().map(|i| i.generations).max()?;
    let longest = islands.iter().map(|i| i.history.len()).max()?;
    let history = (0..longest)
        .map(|g| {
            let at: Vec<&GenerationStats> =
                islands.iter().filter_map(|i| i.history.get(g)).collect();
            GenerationStats {
                generation: at[0].generation,
                best_fitness: at
                    .iter()
                    .map(|s| s.best_fitness)
                    .fold(f64::INFINITY, f64::min),
                mean_length: at.iter().map(|s| s.mean_length).sum::<f64>() / at.len() as f64,
            }
        })
        .collect();
    let total = |work: fn(&RunSummary) -> u64| islands.iter().map(work).sum();
    Some(RunSummary {
        best,
        generations,
        evaluations: total(|i| i.evaluations),
        node_evals: total(|i| i.node_evals),
        node_evals_local_search: total(|i| i.node_evals_local_search),
        history,
        front,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::primitives::{Limits, PrimitiveSet};
    use gpcal_vm::Op;
    use std::sync::mpsc::{Receiver, Sender, channel};
    use std::sync::{Arc, Barrier, Mutex};

    /// One island's end of an in-process ring: sends to the next island,
    /// receives from the previous; remembers what it sent when.
    struct Ring {
        next: Sender<Vec<Program>>,
        previous: Receiver<Vec<Program>>,
        sent: Vec<(usize, Vec<Program>)>,
        /// Every island's stop votes by call, and the barrier they meet at.
        votes: Arc<(Mutex<Vec<bool>>, Barrier)>,
        calls: usize,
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

        fn agree_to_stop(&mut self, mine: bool) -> Result<bool, String> {
            let (votes, barrier) = &*self.votes;
            {
                let mut votes = votes.lock().unwrap();
                if votes.len() <= self.calls {
                    votes.push(false);
                }
                votes[self.calls] |= mine;
            }
            barrier.wait();
            let agreed = votes.lock().unwrap()[self.calls];
            self.calls += 1;
            Ok(agreed)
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
        islands_until(count, settings, None)
    }

    /// [`islands`], each island's run ending once any reaches `target`.
    fn islands_until(count: usize, settings: IslandSettings, goal: Option<f64>) -> Vec<Outcome> {
        let (data, target) = problem();
        let (senders, receivers): (Vec<_>, Vec<_>) = (0..count).map(|_| channel()).unzip();
        let votes = Arc::new((Mutex::new(Vec::new()), Barrier::new(count)));
        let mut receivers: Vec<Option<Receiver<Vec<Program>>>> =
            receivers.into_iter().map(Some).collect();
        let rings: Vec<Ring> = (0..count)
            .map(|i| Ring {
                next: senders[(i + 1) % count].clone(),
                previous: receivers[i].take().unwrap(),
                sent: Vec::new(),
                votes: votes.clone(),
                calls: 0,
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
                        let mut config = config(island_seed(5, i));
                        config.target_fitness = goal;
                        let summary = run_island(
                            &config,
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

            fn agree_to_stop(&mut self, mine: bool) -> Result<bool, String> {
                Ok(mine)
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

    #[test]
    fn an_island_that_meets_its_target_stops_them_all() {
        let (data, target) = problem();
        // Without migrations each island is its plain run: the first
        // generation where any island's best meets the target is where all stop.
        let plain: Vec<RunSummary> = (0..3)
            .map(|i| crate::run(&config(island_seed(5, i)), &data, &target).unwrap())
            .collect();
        let goal = plain[1].history[4].best_fitness;
        let first = plain
            .iter()
            .filter_map(|p| p.history.iter().position(|h| h.best_fitness <= goal))
            .min()
            .unwrap();
        let settings = IslandSettings {
            interval: 100,
            migrants: 2,
        };
        for (i, (summary, _, _)) in islands_until(3, settings, Some(goal)).iter().enumerate() {
            assert_eq!(summary.generations, first, "island {i}");
        }
    }

    #[test]
    fn merged_islands_keep_the_best_and_every_front() {
        let settings = IslandSettings {
            interval: 3,
            migrants: 4,
        };
        let runs: Vec<RunSummary> = islands(3, settings).into_iter().map(|o| o.0).collect();
        let merged = merge(runs.clone()).unwrap();
        let best = runs
            .iter()
            .map(|r| r.best.fitness)
            .fold(f64::INFINITY, f64::min);
        assert_eq!(merged.best.fitness.to_bits(), best.to_bits());
        assert_eq!(
            merged.evaluations,
            runs.iter().map(|r| r.evaluations).sum::<u64>()
        );
        // Nothing on any island's front beats the merged front at its length or shorter.
        for member in runs.iter().flat_map(|r| r.front.members()) {
            assert!(merged.front.members().iter().any(|m| m.program.len() <= member.program.len()
                && m.fitness <= member.fitness));
        }
        for (g, stats) in merged.history.iter().enumerate() {
            let best = runs
                .iter()
                .map(|r| r.history[g].best_fitness)
                .fold(f64::INFINITY, f64::min);
            assert_eq!(
                stats.best_fitness.to_bits(),
                best.to_bits(),
                "generation {g}"
            );
        }
        assert!(merge(Vec::new()).is_none());
    }

    #[test]
    fn islands_files_and_summaries_round_trip_and_refuse_damage() {
        use crate::persistence::islands_file::{self, IslandsFileError};
        let settings = IslandSettings {
            interval: 3,
            migrants: 4,
        };
        let runs: Vec<RunSummary> = islands(2, settings).into_iter().map(|o| o.0).collect();
        for run in &runs {
            let back = islands_file::decode_summary(&islands_file::encode_summary(run)).unwrap();
            assert_eq!(back.best.program, run.best.program);
            assert_eq!(back.front, run.front);
            assert_eq!(back.history, run.history);
            assert_eq!(
                (back.generations, back.evaluations),
                (run.generations, run.evaluations)
            );
        }
        let states: Vec<Vec<u8>> = runs.iter().map(islands_file::encode_summary).collect();
        let file = islands_file::encode(&states);
        assert!(islands_file::is_islands(&file));
        assert_eq!(islands_file::decode(&file).unwrap(), states);
        assert!(matches!(
            islands_file::decode(&file[..file.len() - 3]),
            Err(IslandsFileError::Truncated(_) | IslandsFileError::Island { island: 1, .. })
        ));
        let mut longer = file.clone();
        longer.push(0);
        assert_eq!(
            islands_file::decode(&longer),
            Err(IslandsFileError::Trailing(1))
        );
        let mut damaged = file.clone();
        damaged[16 + 8] = b'X';
        assert!(matches!(
            islands_file::decode(&damaged),
            Err(IslandsFileError::Island { island: 0, .. })
        ));
        assert_eq!(
            islands_file::decode(&states[0]),
            Err(IslandsFileError::Magic)
        );
        let mut huge = file;
        huge[8..16].copy_from_slice(&u64::MAX.to_le_bytes());
        assert!(matches!(
            islands_file::decode(&huge),
            Err(IslandsFileError::Truncated(_))
        ));
    }

    #[test]
    fn migrants_travel_as_bytes_and_damage_is_refused() {
        let settings = IslandSettings {
            interval: 3,
            migrants: 4,
        };
        let runs = islands(2, settings);
        let programs: Vec<Program> = runs[0]
            .0
            .front
            .members()
            .iter()
            .map(|m| m.program.clone())
            .collect();
        let bytes = encode_programs(&programs);
        assert_eq!(decode_programs(&bytes).unwrap(), programs);
        assert_eq!(
            decode_programs(&encode_programs(&[])).unwrap(),
            Vec::<Program>::new()
        );
        assert!(
            decode_programs(&bytes[..bytes.len() - 1])
                .unwrap_err()
                .contains("truncated")
        );
        let mut longer = bytes.clone();
        longer.push(7);
        assert!(
            decode_programs(&longer)
                .unwrap_err()
                .contains("after the last program")
        );
        let mut huge = bytes;
        huge[..8].copy_from_slice(&u64::MAX.to_le_bytes());
        assert!(decode_programs(&huge).is_err());
    }

    #[test]
    fn a_checkpoint_resumes_only_the_island_and_trading_it_came_from() {
        let (data, target) = problem();
        let settings = IslandSettings {
            interval: 3,
            migrants: 4,
        };
        let mut states = Vec::new();
        let mut ring = Ring {
            next: channel().0,
            previous: channel().1,
            sent: Vec::new(),
            votes: Arc::new((Mutex::new(Vec::new()), Barrier::new(1))),
            calls: 0,
        };
        // An island alone, stopped before its first migration.
        let mut lone = config(island_seed(5, 1));
        lone.generations = 2;
        run_island(
            &lone,
            &data,
            &target,
            None,
            &mut |s| {
                states.push(s.clone());
                Ok(())
            },
            settings,
            &mut ring,
        )
        .unwrap();
        let state = states.pop().unwrap();
        let island = config(island_seed(5, 1));
        check_resume(&island, &data, &target, settings, &state).unwrap();
        let other = IslandSettings {
            interval: 4,
            ..settings
        };
        let error = check_resume(&island, &data, &target, other, &state)
            .unwrap_err()
            .to_string();
        assert!(
            error.contains("migration: every 3 generations, 4 programs -> every 4"),
            "{error}"
        );
        let error = check_resume(&config(island_seed(5, 2)), &data, &target, settings, &state)
            .unwrap_err()
            .to_string();
        assert!(error.contains("seed"), "{error}");
    }
}
