//! Scoring a generation: every program on the run's rows (or this
//! generation's sample of them), programs with a pole refused, and the
//! run's evaluation counters.

use gpcal_vm::population::{PopulationScratch, evaluate_population_with};
use std::collections::{HashMap, HashSet};
use std::hash::BuildHasherDefault;

use gpcal_vm::{Dataset, Instr, Program, Real, ValidProgram};
use rayon::prelude::*;

use super::fitness::{TargetStats, evaluate_with};
use super::intervals::{Interval, column_ranges, free_of_poles};
use super::sampled_poles::{PolePoints, PoleScratch, pole_terms};
use crate::algorithm::EngineError;
use crate::config::{Config, PoleCheck};
use crate::individual::Individual;
use crate::streams::individual_rng;

/// Scores populations, keeping worker memory and the run's counters between generations.
pub(crate) struct Evaluator<T> {
    scratch: PopulationScratch<T>,
    pub(crate) evaluations: u64,
    /// Sum of program length x rows.
    pub(crate) node_evals: u64,
    /// What the pole check compares against, from the run's whole data
    /// (built once; generations scored on sampled rows keep it).
    poles: Poles<T>,
}

enum Poles<T> {
    Off,
    Box(Vec<Interval>),
    /// The points, and the verdict on every term checked so far in the run:
    /// children share most subtrees with their parents, so most of a
    /// generation's terms were checked before (the verdict depends on the
    /// term alone, so remembering it changes no result).
    Sample(PolePoints<T>, TermMap<bool>),
}

/// A pole term ([`pole_terms`]) as a map key: its code and its constants' bits.
#[derive(Clone, PartialEq, Eq, Hash)]
struct TermKey {
    code: Vec<Instr>,
    constants: Vec<u64>,
}

impl TermKey {
    fn of(term: Program) -> TermKey {
        TermKey {
            constants: term.constants.iter().map(|c| c.to_bits()).collect(),
            code: term.code,
        }
    }

    fn program(&self) -> Program {
        let constants = self.constants.iter().map(|&b| f64::from_bits(b)).collect();
        Program::new(self.code.clone(), constants)
    }
}

/// A multiply-rotate hash (FxHash's) for term keys: std's SipHash guards
/// maps against chosen collisions, which a run's own terms cannot mount, at
/// several times the cost per word.
#[derive(Default)]
struct TermHasher(u64);

impl std::hash::Hasher for TermHasher {
    fn write(&mut self, bytes: &[u8]) {
        for chunk in bytes.chunks(8) {
            let mut word = [0u8; 8];
            word[..chunk.len()].copy_from_slice(chunk);
            self.write_u64(u64::from_le_bytes(word));
        }
    }

    fn write_u64(&mut self, word: u64) {
        self.0 = (self.0.rotate_left(5) ^ word).wrapping_mul(0x517c_c1b7_2722_0a95);
    }

    fn finish(&self) -> u64 {
        self.0
    }
}

type TermMap<V> = HashMap<TermKey, V, BuildHasherDefault<TermHasher>>;

/// Verdicts kept before the memory is cleared: a quarter million terms of a
/// few dozen bytes each.
const MAX_VERDICTS: usize = 1 << 18;

impl<T: Real + Into<f64>> Evaluator<T> {
    /// An evaluator for a run on `data`, its pole check built from all of it.
    pub(crate) fn new(config: &Config, data: &Dataset<T>) -> Self {
        Evaluator {
            scratch: PopulationScratch::new(),
            evaluations: 0,
            node_evals: 0,
            poles: match config.pole_check {
                PoleCheck::Off => Poles::Off,
                PoleCheck::Box => Poles::Box(column_ranges(data.columns())),
                PoleCheck::Sample => Poles::Sample(PolePoints::new(data), TermMap::default()),
            },
        }
    }

    pub(crate) fn score(
        &mut self,
        config: &Config,
        data: &Dataset<T>,
        target: &[T],
        programs: Vec<Program>,
        generation: u64,
    ) -> Result<Vec<Individual>, EngineError> {
        if let Some(k) = config.sample_rows.filter(|&k| k > 0 && k < data.rows()) {
            // Every individual of a generation is scored on the same rows, so
            // the ranking is fair; the next generation draws new ones.
            let mut rng = individual_rng(config.seed ^ 0x5a4d_504c_4552_4f57, generation, 0);
            let mut rows = rand::seq::index::sample(&mut rng, data.rows(), k).into_vec();
            rows.sort_unstable();
            let subset = data.select_rows(&rows);
            let subset_target: Vec<T> = rows.iter().map(|&r| target[r]).collect();
            let config = Config {
                sample_rows: None,
                ..config.clone()
            };
            return self.score(&config, &subset, &subset_target, programs, generation);
        }
        let valid: Vec<ValidProgram> = programs
            .into_par_iter()
            .map(|p| ValidProgram::new(p, data.num_vars()))
            .collect::<Result<_, _>>()?;
        let refused: Option<Vec<bool>> = match &mut self.poles {
            Poles::Off => None,
            Poles::Box(ranges) => Some(
                valid
                    .par_iter()
                    .map_init(Vec::new, |stack, p| {
                        !free_of_poles(p.program(), ranges, stack)
                    })
                    .collect(),
            ),
            Poles::Sample(points, verdicts) => {
                if verdicts.len() > MAX_VERDICTS {
                    verdicts.clear();
                }
                let terms: Vec<Vec<TermKey>> = valid
                    .par_iter()
                    .map_init(Vec::new, |lengths, p| {
                        let terms = pole_terms(p.program(), lengths);
                        terms.into_iter().map(TermKey::of).collect()
                    })
                    .collect();
                let mut fresh: Vec<&TermKey> = Vec::new();
                let mut seen: HashSet<&TermKey, BuildHasherDefault<TermHasher>> =
                    HashSet::default();
                for key in terms.iter().flatten() {
                    if !verdicts.contains_key(key) && seen.insert(key) {
                        fresh.push(key);
                    }
                }
                let checked: Vec<bool> = fresh
                    .par_iter()
                    .map_init(PoleScratch::default, |scratch, key| {
                        points.term_is_free(&key.program(), scratch)
                    })
                    .collect();
                for (key, free) in fresh.into_iter().zip(checked) {
                    verdicts.insert(key.clone(), free);
                }
                Some(
                    terms
                        .iter()
                        .map(|keys| !keys.iter().all(|k| verdicts[k]))
                        .collect(),
                )
            }
        };
        let weights = data.weights();
        let stats = TargetStats::weighted(target, weights);
        let scores = evaluate_population_with(
            &mut self.scratch,
            &valid,
            data,
            0..data.rows(),
            |i, predictions| {
                if refused.as_ref().is_some_and(|r| r[i]) {
                    return (f64::INFINITY, (1.0, 0.0));
                }
                evaluate_with(
                    predictions,
                    target,
                    weights,
                    &stats,
                    config.metric,
                    config.linear_scaling,
                )
            },
        )?;
        if let Some(log) = &config.program_log {
            log.record(valid.iter().map(|p| p.program().clone()));
        }
        // Saturating: a resumed checkpoint's counters are the file's word.
        self.evaluations = self.evaluations.saturating_add(valid.len() as u64);
        let nodes = valid.iter().map(|p| p.len() as u64).sum::<u64>() * data.rows() as u64;
        self.node_evals = self.node_evals.saturating_add(nodes);
        Ok(valid
            .into_iter()
            .zip(scores)
            .map(|(p, (fitness, scaling))| Individual {
                program: p.into_program(),
                fitness,
                scaling,
            })
            .collect())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::primitives::PrimitiveSet;
    use gpcal_vm::Op;

    /// Remembered verdicts refuse exactly what a fresh check of each program
    /// refuses, the second time round too, for shared terms at other pool places.
    #[test]
    fn remembered_pole_verdicts_are_the_fresh_checks() {
        let names: Vec<String> = vec!["x".into(), "y".into()];
        let x: Vec<f64> = (0..200).map(|i| i as f64 / 50.0 - 2.0).collect();
        let y: Vec<f64> = x.iter().map(|v| v * 0.5 + 3.0).collect();
        let target: Vec<f64> = x.iter().map(|v| v * v).collect();
        let data = Dataset::from_columns(names.clone(), vec![x, y]).unwrap();
        let texts = [
            "1 / x",
            "x / y",
            "2.5 * x + 1 / (y - 1.5)",
            "sin(x) / (y - 1.5) + 1 / (y * 0.5)",
            "log(y) * x",
            "log(x * x + 0.5) / (x + 9)",
            "x * 3 / (x - 1)",
        ];
        let programs: Vec<Program> = texts
            .iter()
            .map(|t| gpcal_vm::infix::parse(t, &names).unwrap())
            .collect();
        let mut config = Config::regression(PrimitiveSet::new(&[Op::Add, Op::Div], 2));
        config.pole_check = PoleCheck::Sample;
        let points = PolePoints::new(&data);
        let fresh: Vec<bool> = programs
            .iter()
            .map(|p| !points.free_of_poles(p, &mut PoleScratch::default()))
            .collect();
        assert!(fresh.iter().any(|r| *r) && fresh.iter().any(|r| !*r));
        let mut evaluator = Evaluator::new(&config, &data);
        for round in 0..2 {
            let scored = evaluator
                .score(&config, &data, &target, programs.clone(), round)
                .unwrap();
            let refused: Vec<bool> = scored.iter().map(|i| i.fitness == f64::INFINITY).collect();
            assert_eq!(refused, fresh, "round {round}");
        }
    }
}
