//! The `gpcal` binary as a user runs it.

use std::path::Path;

use super::common::*;

#[test]
fn eval_writes_one_column_per_program() {
    let dir = scratch("eval");
    let out = dir.join("out.csv");
    let data = workspace().join("data/koza1.csv");
    let programs = workspace().join("data/koza1-programs.txt");
    let run = gpcal(&[
        "eval",
        "--programs",
        programs.to_str().unwrap(),
        "--data",
        data.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let text = std::fs::read_to_string(&out).unwrap();
    let input = std::fs::read_to_string(&data).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next().unwrap(),
        "x^4 + x^3 + x^2 + x,x * (1 + x * (1 + x * (1 + x))),sin(x) + x^2"
    );
    for (row, input_row) in lines.zip(input.lines().skip(1)) {
        let values: Vec<f64> = row.split(',').map(|v| v.parse().unwrap()).collect();
        let x: f64 = input_row.split(',').next().unwrap().parse().unwrap();
        let koza = x.powi(4) + x.powi(3) + x * x + x;
        assert!((values[0] - koza).abs() < 1e-12);
        assert!((values[1] - koza).abs() < 1e-12);
        assert!((values[2] - (x.sin() + x * x)).abs() < 1e-12);
    }
    // Nothing but the output is left behind.
    assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 1);
}

#[test]
fn bad_input_fails_with_a_message_naming_the_place() {
    let dir = scratch("eval-bad");
    let data = dir.join("d.csv");
    std::fs::write(&data, "a,b\n1,2\n3,oops\n").unwrap();
    let programs = dir.join("p.txt");
    std::fs::write(&programs, "a + b\n").unwrap();
    let out = dir.join("never.csv");
    let args = |d: &Path, p: &Path| {
        vec![
            "eval".to_string(),
            "--programs".into(),
            p.to_str().unwrap().into(),
            "--data".into(),
            d.to_str().unwrap().into(),
            "-o".into(),
            out.to_str().unwrap().into(),
        ]
    };
    let run_with = |a: Vec<String>| gpcal(&a.iter().map(String::as_str).collect::<Vec<_>>());

    let run = run_with(args(&data, &programs));
    assert!(!run.status.success());
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(
        stderr.contains("line 3, column `b`: `oops` is not a number"),
        "{stderr}"
    );

    std::fs::write(&data, "a,b\n1,2\n").unwrap();
    std::fs::write(&programs, "a + b\nsin(a\n").unwrap();
    let run = run_with(args(&data, &programs));
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(!run.status.success());
    assert!(
        stderr.contains("p.txt, line 2: column 6: expected `)`"),
        "{stderr}"
    );

    std::fs::write(&programs, "a + c\n").unwrap();
    let run = run_with(args(&data, &programs));
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(
        stderr.contains("unknown variable `c` (known: a, b)"),
        "{stderr}"
    );

    let run = run_with(args(&dir.join("absent.csv"), &programs));
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(stderr.contains("absent.csv: No such file"), "{stderr}");
    assert!(!out.exists(), "no output is written on failure");
}

#[test]
fn bench_vm_json_reports_the_protocol_fields() {
    let run = gpcal(&[
        "bench",
        "vm",
        "--rows",
        "1000",
        "--count",
        "50",
        "--repeats",
        "1",
        "--threads",
        "1",
        "--json",
    ]);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let report: serde_json::Value = serde_json::from_slice(&run.stdout).unwrap();
    for key in [
        "gpops",
        "programs",
        "rows",
        "threads",
        "precision",
        "set",
        "seconds",
    ] {
        assert!(report.get(key).is_some(), "missing {key}: {report}");
    }
    assert_eq!(report["programs"], 50);
    assert_eq!(report["rows"], 1000);
    assert_eq!(report["threads"], 1);
    assert_eq!(report["precision"], "f32");
    assert_eq!(report["set"], "arith");
    assert!(report["gpops"].as_f64().unwrap() > 0.0);
}

#[test]
fn bench_vm_times_given_programs() {
    let data = workspace().join("data/koza1.csv");
    let programs = workspace().join("data/koza1-programs.txt");
    let run = gpcal(&[
        "bench",
        "vm",
        "--programs",
        programs.to_str().unwrap(),
        "--data",
        data.to_str().unwrap(),
        "--precision",
        "f64",
        "--repeats",
        "1",
        "--json",
    ]);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let report: serde_json::Value = serde_json::from_slice(&run.stdout).unwrap();
    assert_eq!(report["programs"], 3);
    assert_eq!(report["rows"], 200);
    assert_eq!(report["set"], "given");
}

#[test]
fn bench_run_times_a_whole_run_against_the_interpreter_on_its_programs() {
    let data = workspace().join("data/koza1.csv");
    let base = [
        "bench",
        "run",
        "--data",
        data.to_str().unwrap(),
        "--target",
        "y",
        "--population",
        "50",
        "--generations",
        "3",
        "--repeats",
        "1",
        "--threads",
        "1",
    ];
    let mut args = base.to_vec();
    args.push("--json");
    let run = gpcal(&args);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let report: serde_json::Value = serde_json::from_slice(&run.stdout).unwrap();
    // Generation 0 and three generations of children (keep-best).
    assert_eq!(report["programs"], 200);
    assert_eq!(report["rows"], 200);
    let share = report["share"].as_f64().unwrap();
    assert!(share > 0.0 && share.is_finite(), "{report}");
    let (run_gpops, vm_gpops) = (
        report["run_gpops"].as_f64().unwrap(),
        report["vm_gpops"].as_f64().unwrap(),
    );
    assert!(
        (run_gpops / vm_gpops - share).abs() < 1e-9 * share,
        "{report}"
    );

    // It writes nothing: an output flag is refused before any work.
    let dir = scratch("bench-run");
    let out = dir.join("model.json");
    let mut args = base.to_vec();
    args.extend(["-o", out.to_str().unwrap()]);
    let run = gpcal(&args);
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(
        !run.status.success() && stderr.contains("--output"),
        "{stderr}"
    );
    assert!(!out.exists());
}
