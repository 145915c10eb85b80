//! Exported C and Rust compile and compute what the VM computes.

use std::path::PathBuf;
use std::process::Command;

use gpcal_vm::export::{Language, function, helpers};
use gpcal_vm::infix::parse;
use gpcal_vm::{Dataset, Scratch};

const FORMULAS: [&str; 3] = [
    "sin(x1) * 2.5 - x3 / x2 + aq(x1, x3)",
    "exp(0.3 * x1) + log(x2 * 1.1) + sqrt(x3 - 0.4) - tanh(x1 * x2)",
    "square(cos(x1) - 1.2) + abs(x3 - 0.3) + -(0.9 * x2) / (x1 - x1)",
];

fn inputs() -> Vec<[f64; 3]> {
    (0..50)
        .map(|i| {
            let t = i as f64;
            [
                (t * 0.37).sin() * 3.0,
                (t * 0.11).cos() * 2.0 - 0.5,
                t * 0.05 - 1.0,
            ]
        })
        .collect()
}

fn expected(text: &str, names: &[String]) -> Vec<f64> {
    let rows = inputs();
    let columns = (0..3)
        .map(|k| rows.iter().map(|r| r[k]).collect())
        .collect();
    let data = Dataset::from_columns(names.to_vec(), columns).unwrap();
    let program = parse(text, names).unwrap().validate(3).unwrap();
    let mut out = vec![0.0; rows.len()];
    program
        .evaluate(&data, &mut out, &mut Scratch::new())
        .unwrap();
    out.iter().map(|v| 1.5 * v - 0.25).collect()
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("gpcal-export-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn compare(printed: &str, want: &[f64], what: &str) {
    let got: Vec<f64> = printed.lines().map(|l| l.trim().parse().unwrap()).collect();
    assert_eq!(got.len(), want.len(), "{what}");
    for (g, w) in got.iter().zip(want) {
        // libm's sin/exp against the VM's kernels: a few ulps.
        assert!(
            (g - w).abs() <= 1e-12 * (1.0 + w.abs()),
            "{what}: {g} vs {w}"
        );
    }
}

fn input_literal(open: &str, close: &str) -> String {
    inputs()
        .iter()
        .map(|r| format!("{open}{:?}, {:?}, {:?}{close}", r[0], r[1], r[2]))
        .collect::<Vec<_>>()
        .join(",\n")
}

#[test]
fn c_export_matches_the_vm() {
    let names: Vec<String> = ["x1", "x2", "x3"].map(String::from).to_vec();
    let dir = scratch("c");
    for (k, text) in FORMULAS.iter().enumerate() {
        let program = parse(text, &names).unwrap();
        let source = format!(
            "{}\n{}\n#include <stdio.h>\nstatic const double INPUTS[][3] = {{\n{}\n}};\nint main(void) {{\n    for (unsigned i = 0; i < sizeof INPUTS / sizeof INPUTS[0]; i++) printf(\"%.17g\\n\", model(INPUTS[i]));\n    return 0;\n}}\n",
            helpers(Language::C),
            function(&program, &names, Language::C, "model", (1.5, -0.25)),
            input_literal("{", "}")
        );
        let (file, binary) = (dir.join(format!("m{k}.c")), dir.join(format!("m{k}")));
        std::fs::write(&file, source).unwrap();
        let cc = std::env::var("CC").unwrap_or_else(|_| "cc".into());
        let Ok(status) = Command::new(&cc)
            .args(["-O2", "-Wall", "-Werror", "-o"])
            .arg(&binary)
            .arg(&file)
            .arg("-lm")
            .status()
        else {
            eprintln!("skipped: no C compiler (`{cc}`) on this machine");
            return;
        };
        assert!(status.success(), "{text}: C compile failed");
        let out = Command::new(&binary).output().unwrap();
        compare(
            &String::from_utf8(out.stdout).unwrap(),
            &expected(text, &names),
            text,
        );
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn rust_export_matches_the_vm() {
    let names: Vec<String> = ["x1", "x2", "x3"].map(String::from).to_vec();
    let dir = scratch("rust");
    for (k, text) in FORMULAS.iter().enumerate() {
        let program = parse(text, &names).unwrap();
        let source = format!(
            "{}\n{}\nconst INPUTS: &[[f64; 3]] = &[\n{}\n];\nfn main() {{\n    for x in INPUTS {{\n        println!(\"{{:?}}\", model(x));\n    }}\n}}\n",
            helpers(Language::Rust),
            function(&program, &names, Language::Rust, "model", (1.5, -0.25)),
            input_literal("[", "]")
        );
        let (file, binary) = (dir.join(format!("m{k}.rs")), dir.join(format!("m{k}")));
        std::fs::write(&file, source).unwrap();
        let rustc = std::env::var("RUSTC").unwrap_or_else(|_| "rustc".into());
        let status = Command::new(&rustc)
            .args(["--edition", "2021", "-O", "-D", "warnings", "-o"])
            .arg(&binary)
            .arg(&file)
            .status()
            .expect("rustc runs (cargo is running this test)");
        assert!(status.success(), "{text}: Rust compile failed");
        let out = Command::new(&binary).output().unwrap();
        compare(
            &String::from_utf8(out.stdout).unwrap(),
            &expected(text, &names),
            text,
        );
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
