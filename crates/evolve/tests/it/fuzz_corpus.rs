//! Replays the engine's fuzz corpora through the fuzz targets' checks on stable.

use std::fs;
use std::path::Path;

fn replay(target: &str, check: fn(&[u8])) {
    let corpus = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fuzz/corpus");
    gpcal_vm::checks::replay_corpus(&corpus.join(target), check);
}

#[test]
fn operators_corpus() {
    replay("operators", gpcal_evolve::checks::operators_keep_validity);
}

#[test]
fn regression_model_corpus() {
    replay("regression_model", gpcal_evolve::checks::regression_model);
}

#[test]
fn checkpoint_corpus() {
    replay(
        "checkpoint",
        gpcal_evolve::checks::checkpoint_decode_and_resume,
    );
}

/// The corpus's seeds are checkpoints of the fixture run, so the target
/// reaches the resumed loop, not only the decoder: each seed resumes to the
/// uninterrupted run's result.
#[test]
fn checkpoint_corpus_seeds_resume_the_fixture_run() {
    let (config, data, y) = gpcal_evolve::checks::checkpoint_fixture();
    let whole = gpcal_evolve::run(&config, &data, &y).unwrap();
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fuzz/corpus/checkpoint");
    for name in ["v1-generation-1", "v2-generation-0", "v2-generation-2"] {
        let state = gpcal_evolve::checkpoint::decode(&fs::read(dir.join(name)).unwrap()).unwrap();
        let resumed =
            gpcal_evolve::run_resumable(&config, &data, &y, Some(state), &mut |_| Ok(())).unwrap();
        assert_eq!(resumed.best, whole.best, "{name}");
    }
}
