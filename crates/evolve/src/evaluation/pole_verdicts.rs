//! The sampled pole check over a run: each term's verdict is remembered.
//! Children share most subtrees with their parents, so most of a
//! generation's denominators were checked before; the verdict depends on the
//! term alone (its code and constants, [`pole_terms`]), so remembering it
//! changes no result.

use std::collections::{HashMap, HashSet};
use std::hash::BuildHasherDefault;

use gpcal_vm::{Dataset, Instr, Program, Real, ValidProgram};
use rayon::prelude::*;

use super::sampled_poles::{PolePoints, PoleScratch, pole_terms};

/// The run's points and every verdict so far.
pub(crate) struct PoleVerdicts<T> {
    points: PolePoints<T>,
    verdicts: TermMap<bool>,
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

impl<T: Real + Into<f64>> PoleVerdicts<T> {
    /// Checks on `data`'s rows and box ([`PolePoints::new`]).
    pub(crate) fn new(data: &Dataset<T>) -> Self {
        Self::at(PolePoints::new(data))
    }

    pub(crate) fn at(points: PolePoints<T>) -> Self {
        PoleVerdicts {
            points,
            verdicts: TermMap::default(),
        }
    }

    /// Per program, whether a term of it has a pole; only terms not seen
    /// before are evaluated (in parallel, each once).
    pub(crate) fn refused(&mut self, programs: &[ValidProgram]) -> Vec<bool> {
        if self.verdicts.len() > MAX_VERDICTS {
            self.verdicts.clear();
        }
        let terms: Vec<Vec<TermKey>> = programs
            .par_iter()
            .map_init(Vec::new, |lengths, p| {
                let terms = pole_terms(p.program(), lengths);
                terms.into_iter().map(TermKey::of).collect()
            })
            .collect();
        let mut fresh: Vec<&TermKey> = Vec::new();
        let mut seen: HashSet<&TermKey, BuildHasherDefault<TermHasher>> = HashSet::default();
        for key in terms.iter().flatten() {
            if !self.verdicts.contains_key(key) && seen.insert(key) {
                fresh.push(key);
            }
        }
        let points = &self.points;
        let checked: Vec<bool> = fresh
            .par_iter()
            .map_init(PoleScratch::default, |scratch, key| {
                points.term_is_free(&key.program(), scratch)
            })
            .collect();
        for (key, free) in fresh.into_iter().zip(checked) {
            self.verdicts.insert(key.clone(), free);
        }
        terms
            .iter()
            .map(|keys| !keys.iter().all(|k| self.verdicts[k]))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::{Config, PoleCheck};
    use crate::evaluation::evaluator::Evaluator;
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
        let mut evaluator = Evaluator::new(&config, &data, &target, None);
        for round in 0..2 {
            let scored = evaluator
                .score(&config, &data, &target, programs.clone(), round, None)
                .unwrap();
            let refused: Vec<bool> = scored.iter().map(|i| i.fitness == f64::INFINITY).collect();
            assert_eq!(refused, fresh, "round {round}");
        }
    }
}
