//! Writes the seed corpus under `fuzz/corpus/` (run from the workspace root):
//! `cargo run -p gpcal-vm --example make_fuzz_corpus`.

use std::fs;
use std::path::Path;

use gpcal_vm::checks::FUZZ_VARS;
use gpcal_vm::random::{RandomSpec, random_program};
use gpcal_vm::{Op, infix};
use rand::SeedableRng;
use rand_pcg::Pcg64Mcg;

fn main() -> std::io::Result<()> {
    let root = Path::new("fuzz/corpus");
    let spec = RandomSpec {
        num_vars: FUZZ_VARS,
        functions: &Op::FUNCTIONS,
        max_length: 40,
        constant_range: (-3.0, 3.0),
        variable_probability: 0.6,
        weighted_probability: 0.0,
    };
    let mut rng = Pcg64Mcg::seed_from_u64(2026);
    let programs: Vec<_> = (0..24).map(|_| random_program(&mut rng, &spec)).collect();
    // Weighted leaves (encoding version 2), from their own stream so the
    // seeds above stay what they were.
    let weighted_spec = RandomSpec {
        weighted_probability: 0.5,
        ..spec.clone()
    };
    let mut rng = Pcg64Mcg::seed_from_u64(2027);
    let weighted: Vec<_> = (0..12)
        .map(|_| random_program(&mut rng, &weighted_spec))
        .collect();
    for target in ["decode_evaluate", "print_parse", "vm_reference"] {
        let dir = root.join(target);
        fs::create_dir_all(&dir)?;
        for (i, p) in programs.iter().enumerate() {
            fs::write(dir.join(format!("seed-{i:02}")), p.encode())?;
        }
        for (i, p) in weighted.iter().enumerate() {
            fs::write(dir.join(format!("weighted-{i:02}")), p.encode())?;
        }
    }
    let dir = root.join("parse");
    fs::create_dir_all(&dir)?;
    for (i, p) in programs.iter().enumerate() {
        fs::write(dir.join(format!("seed-{i:02}")), infix::print(p, &[]))?;
    }
    for (i, text) in [
        "sin(x1)*2.5 - x3/x2",
        "x0^2",
        "-(a + b)^3 / aq(c, 1e-7)",
        "((x0",
        "2 - -3",
    ]
    .iter()
    .enumerate()
    {
        fs::write(dir.join(format!("formula-{i}")), text)?;
    }
    Ok(())
}
