//! Exported correction layers (C, Rust, Python) compute what gpcal computes:
//! the same features (gravity torques and per-joint geometric sensitivities
//! included) and the same corrections.

use std::path::PathBuf;
use std::process::Command;

use gpcal_calibrate::export::export;
use gpcal_calibrate::gp_fit::GpSettings;
use gpcal_calibrate::methods::{Correction, Method, fit};
use gpcal_calibrate::model_file::CalibrationModel;
use gpcal_calibrate::parametric::ParametricOptions;
use gpcal_calibrate::simulate::{ErrorKinds, SimulationOptions, Simulator, sample_joints, stream};
use gpcal_kinematics::builtin;
use gpcal_vm::export::Language;

struct Case {
    model: CalibrationModel,
    poses: Vec<(Vec<f64>, Vec<f64>)>,
    features: Vec<Vec<f64>>,
    corrections: Vec<Vec<f64>>,
}

fn case(method: Method) -> Case {
    let nominal = builtin("irb140").unwrap();
    let options = SimulationOptions {
        errors: ErrorKinds::parse("geometric,gear,compliance").unwrap(),
        seed: 2,
        ..Default::default()
    };
    let twin = Simulator::new(&nominal, &options);
    let joints = sample_joints(&nominal, 120, &mut stream(2, 1)).unwrap();
    let set = twin.measure(&joints, &vec![21.0; joints.len()], 2).unwrap();
    let mut gp = GpSettings::sized(200, 10);
    // Every input kind, so the exported features are all exercised.
    gp.inputs.deflection = true;
    let fitted = fit(method, &nominal, &set, &ParametricOptions::default(), &gp).unwrap();
    let poses: Vec<(Vec<f64>, Vec<f64>)> = joints[..8]
        .iter()
        .map(|q| (q.clone(), vec![23.5]))
        .collect();
    let (features, corrections) = match fitted.correction.as_ref().unwrap() {
        Correction::Inverse(layer) => (
            poses
                .iter()
                .map(|(q, e)| {
                    let mut r = Vec::new();
                    layer.features.row(q, e, &mut r);
                    r
                })
                .collect(),
            poses.iter().map(|(q, e)| layer.correction(q, e)).collect(),
        ),
        Correction::Forward(layer) => (
            poses
                .iter()
                .map(|(q, e)| {
                    let mut r = Vec::new();
                    layer.features.row(q, e, &mut r);
                    r
                })
                .collect(),
            poses
                .iter()
                .map(|(q, e)| {
                    let world = layer.error_at(q, e);
                    (layer.base.base.matrix3.transpose() * world)
                        .to_array()
                        .to_vec()
                })
                .collect(),
        ),
    };
    Case {
        model: CalibrationModel::new(&fitted, &nominal, set.len(), None),
        poses,
        features,
        corrections,
    }
}

fn scratch(name: &str) -> PathBuf {
    let dir =
        std::env::temp_dir().join(format!("gpcal-layer-export-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn check(case: &Case, printed: &str, what: &str) {
    let lines: Vec<Vec<f64>> = printed
        .lines()
        .map(|l| l.split_whitespace().map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(lines.len(), 2 * case.poses.len(), "{what}: {printed}");
    for (k, (features, corrections)) in case.features.iter().zip(&case.corrections).enumerate() {
        for (got, want) in lines[2 * k].iter().zip(features) {
            assert!(
                (got - want).abs() <= 1e-9 * (1.0 + want.abs()),
                "{what} pose {k} feature: {got} vs {want}"
            );
        }
        for (got, want) in lines[2 * k + 1].iter().zip(corrections) {
            assert!(
                (got - want).abs() <= 1e-12 + 1e-9 * want.abs(),
                "{what} pose {k} correction: {got} vs {want}"
            );
        }
    }
}

fn literal(case: &Case, open: &str, close: &str) -> (String, String) {
    let q = case
        .poses
        .iter()
        .map(|(q, _)| {
            format!(
                "{open}{}{close}",
                q.iter()
                    .map(|v| format!("{v:?}"))
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        })
        .collect::<Vec<_>>()
        .join(", ");
    let e = case
        .poses
        .iter()
        .map(|(_, e)| format!("{open}{:?}{close}", e[0]))
        .collect::<Vec<_>>()
        .join(", ");
    (q, e)
}

#[test]
fn exported_layers_compile_and_agree() {
    for method in [Method::GpInverse, Method::Hybrid, Method::HybridForward] {
        let case = case(method);
        if method == Method::GpInverse {
            // Its programs read per-joint sensitivities: the exported ones are exercised.
            let record = case.model.correction.as_ref().unwrap();
            assert!(record.inputs.iter().any(|n| n.starts_with("g_j")));
            assert!(
                record.programs.iter().any(|p| p.infix.contains("g_")),
                "no program reads a sensitivity"
            );
        }
        let outputs = case.corrections[0].len();
        let width = case.features[0].len();
        let dir = scratch(method.name());

        // SymPy: one clamped expression per output, reading only the inputs.
        let sympy = export(&case.model, Language::Sympy, "m.json").unwrap();
        let record = case.model.correction.as_ref().unwrap();
        let lines: Vec<&str> = sympy.lines().filter(|l| !l.starts_with('#')).collect();
        assert_eq!(lines.len(), outputs, "{sympy}");
        const FUNCTIONS: [&str; 9] = [
            "Min",
            "Max",
            "Piecewise",
            "Abs",
            "sin",
            "cos",
            "tanh",
            "exp",
            "True",
        ];
        for (line, p) in lines.iter().zip(&record.programs) {
            let (name, rhs) = line.split_once(" = ").unwrap();
            assert_eq!(
                name,
                format!("correction_{}", gpcal_vm::export::identifier(&p.output))
            );
            assert!(rhs.starts_with("Min(Max(") && rhs.ends_with(&format!(", {:?})", p.clamp[1])));
            let words = rhs.split(|c: char| !(c.is_alphanumeric() || c == '_'));
            for word in words.filter(|w| w.starts_with(|c: char| c.is_alphabetic())) {
                let known = FUNCTIONS.contains(&word)
                    || ["log", "sqrt", "e"].contains(&word)
                    || record.inputs.iter().any(|n| n == word);
                assert!(known, "{word} in {rhs}");
            }
        }

        // C
        let (q, e) = literal(&case, "{", "}");
        let c = format!(
            "{}\n#include <stdio.h>\nstatic const double Q[][6] = {{{q}}};\nstatic const double E[][1] = {{{e}}};\nint main(void) {{\n  for (int p = 0; p < {n}; p++) {{\n    double x[{width}], out[{outputs}];\n    gpcal_features(Q[p], E[p], x);\n    for (int k = 0; k < {width}; k++) printf(\"%.17g \", x[k]);\n    printf(\"\\n\");\n    gpcal_correction(Q[p], E[p], out);\n    for (int k = 0; k < {outputs}; k++) printf(\"%.17g \", out[k]);\n    printf(\"\\n\");\n  }}\n  return 0;\n}}\n",
            export(&case.model, Language::C, "m.json").unwrap(),
            n = case.poses.len()
        );
        std::fs::write(dir.join("layer.c"), c).unwrap();
        let compiled = Command::new(std::env::var("CC").unwrap_or_else(|_| "cc".into()))
            .args(["-O2", "-Wall", "-Werror", "-o"])
            .arg(dir.join("layer_c"))
            .arg(dir.join("layer.c"))
            .arg("-lm")
            .status();
        match compiled {
            Ok(status) => {
                assert!(status.success(), "{}: C does not compile", method.name());
                let out = Command::new(dir.join("layer_c")).output().unwrap();
                check(&case, &String::from_utf8(out.stdout).unwrap(), "C");
            }
            Err(_) => eprintln!("skipped C: no C compiler on this machine"),
        }

        // Rust
        let (q, e) = literal(&case, "&[", "]");
        let rust = format!(
            "{}\nfn main() {{\n    let q: &[&[f64]] = &[{q}];\n    let e: &[&[f64]] = &[{e}];\n    for p in 0..q.len() {{\n        let mut x = [0.0; {width}];\n        gpcal_features(q[p], e[p], &mut x);\n        println!(\"{{}}\", x.iter().map(|v| format!(\"{{v:?}}\")).collect::<Vec<_>>().join(\" \"));\n        let mut out = [0.0; {outputs}];\n        gpcal_correction(q[p], e[p], &mut out);\n        println!(\"{{}}\", out.iter().map(|v| format!(\"{{v:?}}\")).collect::<Vec<_>>().join(\" \"));\n    }}\n}}\n",
            export(&case.model, Language::Rust, "m.json").unwrap()
        );
        std::fs::write(dir.join("layer.rs"), rust).unwrap();
        let status = Command::new(std::env::var("RUSTC").unwrap_or_else(|_| "rustc".into()))
            .args(["--edition", "2021", "-O", "-D", "warnings", "-o"])
            .arg(dir.join("layer_rs"))
            .arg(dir.join("layer.rs"))
            .status()
            .unwrap();
        assert!(status.success(), "{}: Rust does not compile", method.name());
        let out = Command::new(dir.join("layer_rs")).output().unwrap();
        check(&case, &String::from_utf8(out.stdout).unwrap(), "Rust");

        // Python, when there is one.
        let (q, e) = literal(&case, "[", "]");
        let python = format!(
            "{}\nfor q, e in zip([{q}], [{e}]):\n    print(' '.join(repr(v) for v in gpcal_features(q, e)))\n    print(' '.join(repr(v) for v in gpcal_correction(q, e)))\n",
            export(&case.model, Language::Python, "m.json").unwrap()
        );
        std::fs::write(dir.join("layer.py"), python).unwrap();
        match Command::new("python3").arg(dir.join("layer.py")).output() {
            Ok(out) if out.status.success() => {
                check(&case, &String::from_utf8(out.stdout).unwrap(), "Python")
            }
            Ok(out) => panic!(
                "Python export fails: {}",
                String::from_utf8_lossy(&out.stderr)
            ),
            Err(_) => eprintln!("skipped Python: no python3 on this machine"),
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
