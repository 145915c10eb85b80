//! The properties the engine's fuzz targets check, as plain functions
//! (replayed from `fuzz/corpus/operators` and `fuzz/corpus/checkpoint` by
//! ordinary tests, so CI covers them).

use gpcal_vm::structure::depth;
use gpcal_vm::{Op, Program};
use rand::SeedableRng;
use rand_pcg::Pcg64Mcg;

use crate::{Config, Constants, Limits, PrimitiveSet, checkpoint, creator, crossover, mutation};

/// Derive limits, a function set and a random seed from `bytes`, then check
/// that every operator's children are valid and within the limits. Panics on a
/// violation (a fuzzer's finding).
pub fn operators_keep_validity(bytes: &[u8]) {
    if bytes.len() < 4 {
        return;
    }
    let limits = Limits {
        max_length: 1 + bytes[0] as usize % 120,
        max_depth: 1 + bytes[1] as usize % 16,
    };
    let functions: Vec<Op> = Op::FUNCTIONS
        .iter()
        .copied()
        .enumerate()
        .filter(|(i, _)| bytes[2] as u32 >> (i % 8) & 1 == 1)
        .map(|(_, op)| op)
        .collect();
    let set = PrimitiveSet {
        weighted_variables: bytes[3] & 0x80 != 0,
        random_weights: bytes[3] & 0x40 != 0,
        constants: if bytes[3] & 0x20 != 0 {
            Constants::OPERON
        } else {
            Constants::KOZA
        },
        ..PrimitiveSet::new(&functions, bytes[3] as usize % 6)
    };
    let seed = bytes[4..]
        .iter()
        .fold(0u64, |h, &b| h.rotate_left(7) ^ b as u64);
    let mut rng = Pcg64Mcg::seed_from_u64(seed);
    let check = |p: &Program, what: &str| {
        if let Err(e) = p.validate(set.num_vars) {
            panic!("{what}: invalid child {p:?}: {e}");
        }
        assert!(
            p.len() <= limits.max_length,
            "{what}: length {} > {}",
            p.len(),
            limits.max_length
        );
        assert!(
            depth(&p.code) <= limits.max_depth,
            "{what}: depth over {}",
            limits.max_depth
        );
    };
    let population: Vec<Program> = (0..8)
        .map(|i| {
            if i % 2 == 0 {
                creator::ramped(&mut rng, &set, &limits, i)
            } else {
                creator::ptc2(&mut rng, &set, &limits, 1 + i * 7)
            }
        })
        .collect();
    for p in &population {
        check(p, "creator");
    }
    for i in 0..population.len() {
        let (a, b) = (&population[i], &population[(i * 5 + 3) % population.len()]);
        check(&crossover::subtree(&mut rng, a, b, &limits), "crossover");
        check(
            &mutation::subtree(&mut rng, a, &set, &limits),
            "subtree mutation",
        );
        check(&mutation::point(&mut rng, a, &set), "point mutation");
        check(&mutation::hoist(&mut rng, a), "hoist");
        check(
            &mutation::insert(&mut rng, a, &set, &limits),
            "insert mutation",
        );
        check(&mutation::remove(&mut rng, a), "remove mutation");
        check(
            &mutation::perturb_constants(&mut rng, a, 1.0),
            "constant perturbation",
        );
    }
}

/// The small run [`checkpoint_decode_and_resume`] resumes on: its
/// checkpoints (with this population size and seed) resume in full, so the
/// corpus starts from them.
pub fn checkpoint_fixture() -> (Config, gpcal_vm::Dataset<f64>, Vec<f64>) {
    let x: Vec<f64> = (0..24).map(|i| i as f64 / 8.0 - 1.5).collect();
    let z: Vec<f64> = x.iter().map(|v| v.cos()).collect();
    let y: Vec<f64> = x.iter().zip(&z).map(|(a, b)| a * a - b).collect();
    let data = gpcal_vm::Dataset::from_columns(vec!["x".into(), "z".into()], vec![x, z])
        .expect("two columns of equal length");
    let mut config = Config::new(
        PrimitiveSet {
            weighted_variables: true,
            ..PrimitiveSet::new(&[Op::Add, Op::Sub, Op::Mul, Op::Div, Op::Sin], 2)
        },
        Limits {
            max_length: 40,
            max_depth: 10,
        },
    );
    config.population_size = 12;
    config.generations = 3;
    (config, data, y)
}

/// Decode arbitrary bytes as a checkpoint and, when they decode, resume a
/// generation from them on a small dataset: an error or a result, never a
/// panic; and the re-encoded state decodes to the same bytes again.
pub fn checkpoint_decode_and_resume(bytes: &[u8]) {
    let Ok(state) = checkpoint::decode(bytes) else {
        return;
    };
    let encoded = checkpoint::encode(&state);
    let again = checkpoint::decode(&encoded).expect("a re-encoded checkpoint decodes");
    assert_eq!(
        checkpoint::encode(&again),
        encoded,
        "re-encoding is not stable"
    );

    let (mut config, data, y) = checkpoint_fixture();
    config.population_size = state.population.len().max(1);
    config.seed = state.seed;
    config.generations = state.generation.saturating_add(1);
    let _ = crate::run_resumable(&config, &data, &y, Some(state), &mut |_| Ok(()));
}

/// Arbitrary bytes as a regression model file: never panics; a file that
/// loads writes back to itself, and its model predicts numbers on the fuzz data.
pub fn regression_model(bytes: &[u8]) {
    use crate::model_file::ModelFile;
    let text = String::from_utf8_lossy(bytes);
    let Ok((file, model)) = ModelFile::load(&text, "fuzz.json") else {
        return;
    };
    let written = file.to_json();
    let (back, again) = ModelFile::load(&written, "back.json")
        .unwrap_or_else(|e| panic!("written model does not read back: {e}\n{written}"));
    assert_eq!(back, file);
    assert_eq!(again, model);
    let columns: Vec<Vec<f64>> = (0..file.inputs.len())
        .map(|k| {
            (0..50)
                .map(|r| (r as f64 - 25.0) * 0.1 * (k as f64 + 1.0))
                .collect()
        })
        .collect();
    let data =
        gpcal_vm::Dataset::from_columns(file.inputs.clone(), columns).expect("distinct inputs");
    // The VM's output is finite on finite data and the scaling is finite, so
    // a prediction may overflow to an infinity but is never NaN.
    let predictions = model.predict(&data).expect("validated for its inputs");
    assert!(predictions.iter().all(|p| !p.is_nan()), "{}", file.infix);
}
