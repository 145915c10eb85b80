//! Exported C, Rust and Python compile and compute what the VM computes;
//! the code generator's every construct computes the same in each language.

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

#[test]
fn python_export_matches_the_vm() {
    let names: Vec<String> = ["x1", "x2", "x3"].map(String::from).to_vec();
    let dir = scratch("python");
    for (k, text) in FORMULAS.iter().enumerate() {
        let program = parse(text, &names).unwrap();
        let source = format!(
            "{}\n{}\nfor x in [\n{}\n]:\n    print(repr(model(x)))\n",
            helpers(Language::Python),
            function(&program, &names, Language::Python, "model", (1.5, -0.25)),
            input_literal("[", "]")
        );
        let file = dir.join(format!("m{k}.py"));
        std::fs::write(&file, source).unwrap();
        let Ok(out) = Command::new("python3").arg(&file).output() else {
            eprintln!("skipped: no python3 on this machine");
            return;
        };
        assert!(
            out.status.success(),
            "{text}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        compare(
            &String::from_utf8(out.stdout).unwrap(),
            &expected(text, &names),
            text,
        );
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Every statement and expression kind of the code generator, printed in
/// C, Rust and Python, run, and compared with the same computation in Rust.
mod generator {
    use super::*;
    use gpcal_vm::export::ir::build::*;
    use gpcal_vm::export::ir::{
        Arg, BinOp, Expr, Function, Item, MathFn, Output, ParamKind, Stmt, Table, Ty,
    };
    use gpcal_vm::export::{emit, emitter};

    fn table(name: &str, ty: Ty, values: &[f64]) -> Item {
        Item::Table(Table {
            name: name.into(),
            doc: format!("{name} */ with a comment closer"),
            ty,
            values: values.to_vec(),
            row: 2,
        })
    }

    fn items() -> Vec<Item> {
        let x = |k: usize| at("x", int(k));
        let scale = Function {
            name: "gp_scale".into(),
            doc: "v times k.".into(),
            public: false,
            params: vec![param("v", ParamKind::Array), param("k", ParamKind::Real)],
            output: Output::Array(3),
            body: vec![for_in(
                "i",
                int(0),
                int(3),
                vec![set(at("out", var("i")), mul(at("v", var("i")), var("k")))],
            )],
        };
        let scalar = Function {
            name: "gp_wave".into(),
            doc: "A scalar function.".into(),
            public: false,
            params: vec![param("x", ParamKind::Array)],
            output: Output::Real,
            body: vec![Stmt::Return(Some(add(
                math(MathFn::Sqrt, math(MathFn::Abs, x(2))),
                mul(math(MathFn::Sin, x(0)), math(MathFn::Cos, x(1))),
            )))],
        };
        let i = || var("i");
        let in_range = bin(
            BinOp::And,
            bin(BinOp::Gt, x(1), num(0.5)),
            Expr::Not(Box::new(bin(BinOp::Gt, x(1), num(2.0)))),
        );
        let body = vec![
            Stmt::If {
                cond: bin(BinOp::Gt, x(0), num(100.0)),
                then: vec![
                    set(at("out", int(0)), num(-1.0)),
                    set(at("out", int(1)), num(-1.0)),
                    set(at("out", int(2)), num(-1.0)),
                    set(at("out", int(3)), num(-1.0)),
                    Stmt::Return(None),
                ],
                otherwise: Vec::new(),
            },
            local("acc", 3),
            fill(
                "gp_scale",
                vec![part("T", int(3), int(3)), Arg::Value(x(0))],
                "acc",
            ),
            local_init("c", vec![num(0.0), num(0.0), num(0.0)]),
            Stmt::Copy {
                from: "acc".into(),
                to: "c".into(),
            },
            Stmt::Let {
                name: "total".into(),
                ty: Ty::Real,
                value: num(0.0),
                mutable: true,
            },
            for_in(
                "i",
                int(0),
                int(3),
                vec![
                    index("j", at("I", i())),
                    Stmt::If {
                        cond: at("B", i()),
                        then: vec![set(var("total"), add(var("total"), at("c", var("j"))))],
                        otherwise: vec![set(
                            var("total"),
                            sub(
                                var("total"),
                                at("c", bin(BinOp::Rem, add(i(), int(1)), int(3))),
                            ),
                        )],
                    },
                ],
            ),
            set(at("out", int(0)), var("total")),
            set(
                at("out", int(1)),
                select(
                    in_range,
                    sub(x(1), sub(x(0), x(2))),
                    Expr::Neg(Box::new(x(1))),
                ),
            ),
            set(
                at("out", int(2)),
                div(mul(add(x(0), x(1)), x(2)), sub(x(0), num(-1.5))),
            ),
            set(
                at("out", int(3)),
                Expr::Call("gp_wave".into(), vec![array("x")]),
            ),
        ];
        let calc = Function {
            name: "calc".into(),
            doc: "Everything at once.".into(),
            public: true,
            params: vec![param("x", ParamKind::Array)],
            output: Output::Array(4),
            body,
        };
        vec![
            Item::Comment("generated */ by a test".into()),
            table("T", Ty::Real, &[1.0, 2.0, 3.0, 4.0, 5.0, 6.0]),
            table("B", Ty::Bool, &[1.0, 0.0, 1.0]),
            table("I", Ty::Index, &[2.0, 0.0, 1.0]),
            Item::Function(scale),
            Item::Function(scalar),
            Item::Function(calc),
        ]
    }

    /// What `calc` computes, written directly.
    fn calc(x: [f64; 3]) -> [f64; 4] {
        if x[0] > 100.0 {
            return [-1.0; 4];
        }
        let c = [4.0 * x[0], 5.0 * x[0], 6.0 * x[0]];
        let total = 0.0 + c[2] - c[2] + c[1];
        // Written as the generated code has it (`!(a > b)` is not `a <= b` for NaN).
        #[allow(clippy::neg_cmp_op_on_partial_ord)]
        let in_range = x[1] > 0.5 && !(x[1] > 2.0);
        [
            total,
            if in_range {
                x[1] - (x[0] - x[2])
            } else {
                -x[1]
            },
            (x[0] + x[1]) * x[2] / (x[0] - -1.5),
            x[2].abs().sqrt() + x[0].sin() * x[1].cos(),
        ]
    }

    fn points() -> Vec<[f64; 3]> {
        let mut p: Vec<[f64; 3]> = inputs()
            .into_iter()
            .map(|r| [r[0], r[1] + 0.6, r[2]])
            .collect();
        p.push([101.0, 1.0, 1.0]);
        p
    }

    fn check(printed: &str, what: &str) {
        let lines: Vec<&str> = printed.lines().collect();
        let points = points();
        assert_eq!(lines.len(), points.len(), "{what}: {printed}");
        for (line, x) in lines.iter().zip(points) {
            let got: Vec<f64> = line
                .split_whitespace()
                .map(|v| v.parse().unwrap())
                .collect();
            for (g, w) in got.iter().zip(calc(x)) {
                assert!(
                    (g - w).abs() <= 1e-12 * (1.0 + w.abs()),
                    "{what} at {x:?}: {g} vs {w}"
                );
            }
        }
    }

    fn literal(open: &str, close: &str) -> String {
        points()
            .iter()
            .map(|r| format!("{open}{:?}, {:?}, {:?}{close}", r[0], r[1], r[2]))
            .collect::<Vec<_>>()
            .join(",\n")
    }

    #[test]
    fn every_statement_kind_computes_the_same_in_each_language() {
        let dir = scratch("generator");
        let code = |language| emit(emitter(language), &items());

        let c = format!(
            "{}\n#include <stdio.h>\nstatic const double P[][3] = {{\n{}\n}};\nint main(void) {{\n    double out[4];\n    for (unsigned i = 0; i < sizeof P / sizeof P[0]; i++) {{\n        calc(P[i], out);\n        printf(\"%.17g %.17g %.17g %.17g\\n\", out[0], out[1], out[2], out[3]);\n    }}\n    return 0;\n}}\n",
            code(Language::C),
            literal("{", "}")
        );
        std::fs::write(dir.join("g.c"), c).unwrap();
        let cc = std::env::var("CC").unwrap_or_else(|_| "cc".into());
        match Command::new(&cc)
            .args(["-O2", "-Wall", "-Werror", "-o"])
            .arg(dir.join("g_c"))
            .arg(dir.join("g.c"))
            .arg("-lm")
            .status()
        {
            Ok(status) => {
                assert!(status.success(), "C does not compile");
                let out = Command::new(dir.join("g_c")).output().unwrap();
                check(&String::from_utf8(out.stdout).unwrap(), "C");
            }
            Err(_) => eprintln!("skipped C: no C compiler (`{cc}`) on this machine"),
        }

        let rust = format!(
            "{}\nconst P: &[[f64; 3]] = &[\n{}\n];\nfn main() {{\n    for x in P {{\n        let mut out = [0.0; 4];\n        calc(x, &mut out);\n        println!(\"{{:?}} {{:?}} {{:?}} {{:?}}\", out[0], out[1], out[2], out[3]);\n    }}\n}}\n",
            code(Language::Rust),
            literal("[", "]")
        );
        std::fs::write(dir.join("g.rs"), rust).unwrap();
        let rustc = std::env::var("RUSTC").unwrap_or_else(|_| "rustc".into());
        let status = Command::new(&rustc)
            .args(["--edition", "2021", "-O", "-D", "warnings", "-o"])
            .arg(dir.join("g_rs"))
            .arg(dir.join("g.rs"))
            .status()
            .expect("rustc runs (cargo is running this test)");
        assert!(status.success(), "Rust does not compile");
        let out = Command::new(dir.join("g_rs")).output().unwrap();
        check(&String::from_utf8(out.stdout).unwrap(), "Rust");

        let python = format!(
            "{}\nfor x in [\n{}\n]:\n    print(' '.join(repr(v) for v in calc(x)))\n",
            code(Language::Python),
            literal("[", "]")
        );
        std::fs::write(dir.join("g.py"), python).unwrap();
        match Command::new("python3").arg(dir.join("g.py")).output() {
            Ok(out) => {
                assert!(
                    out.status.success(),
                    "{}",
                    String::from_utf8_lossy(&out.stderr)
                );
                check(&String::from_utf8(out.stdout).unwrap(), "Python");
            }
            Err(_) => eprintln!("skipped Python: no python3 on this machine"),
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
