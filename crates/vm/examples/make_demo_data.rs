//! Writes `data/koza1.csv`, the demo regression data (run from the workspace root):
//! `cargo run -p gpcal-vm --example make_demo_data`.
//!
//! Koza-1, y = x^4 + x^3 + x^2 + x, 200 rows with x uniform in [-1, 1].

use std::fmt::Write as _;

use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64Mcg;

fn main() -> std::io::Result<()> {
    let mut rng = Pcg64Mcg::seed_from_u64(1);
    let mut csv = String::from("x,y\n");
    for _ in 0..200 {
        let x: f64 = rng.random_range(-1.0..1.0);
        let y = x.powi(4) + x.powi(3) + x * x + x;
        writeln!(csv, "{x},{y}").expect("writing to a String");
    }
    std::fs::create_dir_all("data")?;
    std::fs::write("data/koza1.csv", csv)
}
