//! The Pareto front of accuracy against program length, kept over a whole run
//! (like PySR's hall of fame): for each length, the best program seen, as long
//! as no shorter program is at least as accurate.

use crate::individual::Individual;

/// Improvements smaller than this fraction of the fitness do not earn a place.
const RELATIVE_GAIN: f64 = 1e-9;

/// Non-dominated programs, sorted by length (ascending) and so by fitness (descending).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ParetoFront {
    members: Vec<Individual>,
}

impl ParetoFront {
    pub fn new() -> Self {
        ParetoFront {
            members: Vec::new(),
        }
    }

    pub fn members(&self) -> &[Individual] {
        &self.members
    }

    /// A front saved earlier (a checkpoint), exactly as it was: which near-ties
    /// it holds depends on the order candidates came in, so re-offering would
    /// not reproduce it. Members are kept sorted by length.
    pub fn from_members(mut members: Vec<Individual>) -> Self {
        members.sort_by_key(|m| m.program.len());
        ParetoFront { members }
    }

    /// Offer a candidate; it enters if nothing on the front dominates it, and
    /// evicts what it dominates. Returns whether it entered.
    pub fn offer(&mut self, candidate: &Individual) -> bool {
        if !candidate.fitness.is_finite() {
            return false;
        }
        let length = candidate.program.len();
        // A longer program must improve on a shorter one by more than rounding noise.
        let dominated = self.members.iter().any(|m| {
            m.program.len() <= length
                && m.fitness <= candidate.fitness + RELATIVE_GAIN * candidate.fitness.abs()
        });
        if dominated {
            return false;
        }
        self.members
            .retain(|m| !(length <= m.program.len() && candidate.fitness <= m.fitness));
        let at = self.members.partition_point(|m| m.program.len() < length);
        self.members.insert(at, candidate.clone());
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use gpcal_vm::{Instr, Program};

    fn individual(length: usize, fitness: f64) -> Individual {
        Individual {
            program: Program::new(vec![Instr::var(0); length], vec![]),
            fitness,
            scaling: (1.0, 0.0),
        }
    }

    #[test]
    fn keeps_only_non_dominated_programs() {
        let mut front = ParetoFront::new();
        assert!(front.offer(&individual(5, 1.0)));
        assert!(front.offer(&individual(9, 0.5)));
        assert!(
            !front.offer(&individual(7, 1.2)),
            "dominated by the length-5 member"
        );
        assert!(front.offer(&individual(3, 2.0)));
        assert!(front.offer(&individual(6, 0.4)), "dominates length 9");
        let shape: Vec<(usize, f64)> = front
            .members()
            .iter()
            .map(|m| (m.program.len(), m.fitness))
            .collect();
        assert_eq!(shape, [(3, 2.0), (5, 1.0), (6, 0.4)]);
        assert!(!front.offer(&individual(4, f64::INFINITY)));
        assert!(
            !front.offer(&individual(8, 0.4 * (1.0 - 1e-12))),
            "rounding-level gains do not count"
        );
    }
}
