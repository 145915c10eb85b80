//! Every initialiser and variation operator yields valid programs within the limits.

use gpcal_evolve::{Constants, Limits, PrimitiveSet, creator, crossover, mutation};
use gpcal_vm::structure::depth;
use gpcal_vm::{Op, Program};
use proptest::prelude::*;
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64Mcg;

fn check(program: &Program, set: &PrimitiveSet, limits: &Limits, what: &str) {
    let valid = program.validate(set.num_vars);
    assert!(valid.is_ok(), "{what}: {:?} for {program:?}", valid.err());
    assert!(
        program.len() <= limits.max_length,
        "{what}: length {} > {}",
        program.len(),
        limits.max_length
    );
    let d = depth(&program.code);
    assert!(
        d <= limits.max_depth,
        "{what}: depth {d} > {}",
        limits.max_depth
    );
    assert!(
        program.constants.iter().all(|c| c.is_finite()),
        "{what}: non-finite constant"
    );
}

fn sets() -> Vec<PrimitiveSet> {
    vec![
        PrimitiveSet::new(&Op::ARITHMETIC, 3),
        PrimitiveSet::new(&Op::FUNCTIONS, 5),
        PrimitiveSet::new(&[Op::Sin, Op::Exp], 1),
        PrimitiveSet {
            variable_probability: 0.0,
            ..PrimitiveSet::new(&[Op::Add, Op::Aq, Op::Neg], 0)
        },
        PrimitiveSet {
            weighted_variables: true,
            ..PrimitiveSet::new(&Op::ARITHMETIC, 3)
        },
        PrimitiveSet {
            weighted_variables: true,
            random_weights: true,
            variable_probability: 1.0,
            ..PrimitiveSet::new(&[Op::Sin, Op::Add], 2)
        },
        PrimitiveSet {
            weighted_variables: true,
            random_weights: true,
            constants: Constants::OPERON,
            ..PrimitiveSet::new(&Op::FUNCTIONS, 3)
        },
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    #[test]
    fn initialisers_respect_the_limits(seed in any::<u64>(), max_length in 1usize..80, max_depth in 1usize..12) {
        let limits = Limits { max_length, max_depth };
        let mut rng = Pcg64Mcg::seed_from_u64(seed);
        for set in sets() {
            for p in creator::ramped_half_and_half(&mut rng, &set, &limits, 20) {
                check(&p, &set, &limits, "ramped half-and-half");
            }
            for target in [1, max_length / 2, max_length] {
                check(&creator::ptc2(&mut rng, &set, &limits, target), &set, &limits, "ptc2");
            }
        }
    }

    #[test]
    fn variation_keeps_children_valid_and_within_limits(seed in any::<u64>(), max_length in 1usize..80, max_depth in 1usize..12) {
        let limits = Limits { max_length, max_depth };
        let mut rng = Pcg64Mcg::seed_from_u64(seed);
        for set in sets() {
            let population = creator::ramped_half_and_half(&mut rng, &set, &limits, 16);
            for _ in 0..40 {
                let a = &population[rng.random_range(0..population.len())];
                let b = &population[rng.random_range(0..population.len())];
                let child = crossover::subtree(&mut rng, a, b, &limits);
                check(&child, &set, &limits, "subtree crossover");
                // The pool holds exactly the constants the code reads.
                let reads = child
                    .code
                    .iter()
                    .filter(|i| matches!(i.op, Op::Const | Op::Weighted))
                    .count();
                prop_assert_eq!(child.constants.len(), reads);
                check(&mutation::subtree(&mut rng, a, &set, &limits), &set, &limits, "subtree mutation");
                check(&mutation::point(&mut rng, a, &set), &set, &limits, "point mutation");
                check(&mutation::hoist(&mut rng, a), &set, &limits, "hoist mutation");
                check(&mutation::insert(&mut rng, a, &set, &limits), &set, &limits, "insert mutation");
                check(&mutation::remove(&mut rng, a), &set, &limits, "remove mutation");
                check(&mutation::perturb_constants(&mut rng, a, 0.1), &set, &limits, "constant perturbation");
            }
        }
    }
}

#[test]
fn ptc2_hits_its_target_length_on_average() {
    let set = PrimitiveSet::new(&Op::ARITHMETIC, 2);
    let limits = Limits {
        max_length: 100,
        max_depth: 30,
    };
    let mut rng = Pcg64Mcg::seed_from_u64(3);
    let mean = (0..500)
        .map(|_| creator::ptc2(&mut rng, &set, &limits, 41).len())
        .sum::<usize>() as f64
        / 500.0;
    // Binary functions only: lengths are odd and land at or just below the target.
    assert!((39.0..=41.0).contains(&mean), "{mean}");
}

#[test]
fn point_mutation_and_perturbation_keep_the_shape() {
    let set = PrimitiveSet::new(&Op::FUNCTIONS, 3);
    let limits = Limits {
        max_length: 40,
        max_depth: 10,
    };
    let mut rng = Pcg64Mcg::seed_from_u64(4);
    for _ in 0..200 {
        let p = creator::ptc2(&mut rng, &set, &limits, 25);
        let q = mutation::point(&mut rng, &p, &set);
        assert_eq!(q.len(), p.len());
        assert!(
            p.code
                .iter()
                .zip(&q.code)
                .all(|(a, b)| a.op.arity() == b.op.arity())
        );
        let r = mutation::perturb_constants(&mut rng, &p, 0.05);
        assert_eq!(r.code, p.code);
    }
}

#[test]
fn same_seed_same_programs() {
    let set = PrimitiveSet::new(&Op::FUNCTIONS, 3);
    let limits = Limits {
        max_length: 50,
        max_depth: 9,
    };
    let run = || {
        let mut rng = Pcg64Mcg::seed_from_u64(99);
        let pop = creator::ramped_half_and_half(&mut rng, &set, &limits, 50);
        let child = crossover::subtree(&mut rng, &pop[3], &pop[7], &limits);
        (pop, child)
    };
    assert_eq!(run(), run());
}
