//! `gpcal regress` and `gpcal predict` as a user runs them.

use std::path::{Path, PathBuf};

use super::common::*;

fn demo() -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../data/koza1.csv")
        .to_str()
        .unwrap()
        .to_string()
}

fn read_json(path: &Path) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(path).unwrap()).unwrap()
}

/// `gpcal regress` on the demo data with `args`, writing the model to `model`
/// (which is returned, parsed).
fn fit_demo(model: &Path, args: &[&str]) -> serde_json::Value {
    let demo_path = demo();
    let mut all = vec![
        "regress",
        "--data",
        &demo_path,
        "--target",
        "y",
        "--quiet",
        "-o",
        model.to_str().unwrap(),
    ];
    all.extend_from_slice(args);
    gpcal_ok(&all);
    read_json(model)
}

#[test]
fn regress_fits_koza1_and_predict_reproduces_the_model() {
    let d = scratch("fit");
    let (model, report) = (d.join("m.json"), d.join("r.json"));
    gpcal_ok(&[
        "regress",
        "--data",
        &demo(),
        "--target",
        "y",
        "--holdout",
        "0.25",
        "--population",
        "300",
        "--generations",
        "20",
        "--seed",
        "3",
        "--threads",
        "2",
        "-o",
        model.to_str().unwrap(),
        "--report",
        report.to_str().unwrap(),
    ]);
    let report: serde_json::Value = read_json(&report);
    for key in [
        "wall_s",
        "fit_s",
        "generations",
        "evaluations",
        "node_evals",
        "node_evals_local_search",
        "gpops",
        "r2_train",
        "r2_test",
        "rmse_train",
        "rmse_test",
        "model",
        "model_length",
        "threads",
        "seed",
    ] {
        assert!(report.get(key).is_some(), "report lacks {key}");
    }
    assert!(report["r2_train"].as_f64().unwrap() > 0.99, "{report}");
    assert!(report["r2_test"].as_f64().unwrap() > 0.99, "{report}");
    // The fit is part of the command, and the throughput is over the fit's time.
    let (wall, fit) = (
        report["wall_s"].as_f64().unwrap(),
        report["fit_s"].as_f64().unwrap(),
    );
    assert!(fit > 0.0 && fit <= wall, "{report}");
    let gpops = report["node_evals"].as_f64().unwrap() / fit / 1e9;
    assert!(
        (report["gpops"].as_f64().unwrap() - gpops).abs() <= 1e-9 * gpops,
        "{report}"
    );

    // predict on the same CSV reproduces the fit: R^2 over all rows is as good.
    let out = gpcal_ok(&[
        "predict",
        "--model",
        model.to_str().unwrap(),
        "--data",
        &demo(),
    ]);
    let text = String::from_utf8(out.stdout).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next().unwrap(), "y_predicted");
    let predicted: Vec<f64> = lines.map(|l| l.parse().unwrap()).collect();
    let input = std::fs::read_to_string(demo()).unwrap();
    let y: Vec<f64> = input
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(1).unwrap().parse().unwrap())
        .collect();
    let mean = y.iter().sum::<f64>() / y.len() as f64;
    let sse: f64 = predicted.iter().zip(&y).map(|(p, t)| (p - t).powi(2)).sum();
    let sst: f64 = y.iter().map(|t| (t - mean).powi(2)).sum();
    assert!(1.0 - sse / sst > 0.99);

    // The same seed gives the same model, on one thread as on two.
    let again = d.join("m1.json");
    let run = gpcal(&[
        "regress",
        "--data",
        &demo(),
        "--target",
        "y",
        "--holdout",
        "0.25",
        "--population",
        "300",
        "--generations",
        "20",
        "--seed",
        "3",
        "--threads",
        "1",
        "-o",
        again.to_str().unwrap(),
    ]);
    assert!(run.status.success());
    let a = read_json(&model);
    let b = read_json(&again);
    assert_eq!(a["bytecode_hex"], b["bytecode_hex"]);
    assert_eq!(a["slope"], b["slope"]);
}

#[test]
fn bad_regress_input_is_explained() {
    let d = scratch("regress-bad");
    let constant = d.join("c.csv");
    std::fs::write(&constant, "x,y\n1,5\n2,5\n3,5\n").unwrap();
    let cases: Vec<(Vec<String>, &str)> = vec![
        (
            vec!["--data".into(), demo(), "--target".into(), "z".into()],
            "no column `z`",
        ),
        (
            vec![
                "--data".into(),
                demo(),
                "--target".into(),
                "y".into(),
                "--inputs".into(),
                "x,q".into(),
            ],
            "no column `q`",
        ),
        (
            vec![
                "--data".into(),
                demo(),
                "--target".into(),
                "y".into(),
                "--functions".into(),
                "add,pow".into(),
            ],
            "unknown function `pow`",
        ),
        (
            vec![
                "--data".into(),
                demo(),
                "--target".into(),
                "y".into(),
                "--test-rows".into(),
                "50:10".into(),
            ],
            "not a non-empty range",
        ),
        (
            vec![
                "--data".into(),
                demo(),
                "--target".into(),
                "y".into(),
                "--crossover-probability".into(),
                "1.5".into(),
            ],
            "--crossover-probability: must be in [0, 1], got 1.5",
        ),
        (
            vec![
                "--data".into(),
                demo(),
                "--target".into(),
                "y".into(),
                "--mutation-probability=-0.1".into(),
            ],
            "--mutation-probability: must be in [0, 1], got -0.1",
        ),
        (
            vec![
                "--data".into(),
                demo(),
                "--target".into(),
                "y".into(),
                "--mutations".into(),
                "subtree,swap".into(),
            ],
            "--mutations: unknown mutation `swap`",
        ),
        (
            vec![
                "--data".into(),
                demo(),
                "--target".into(),
                "y".into(),
                "--constants".into(),
                "normal:0,-2".into(),
            ],
            "--constants <CONSTANTS>': the standard deviation -2 is negative",
        ),
        (
            vec![
                "--data".into(),
                constant.to_str().unwrap().into(),
                "--target".into(),
                "y".into(),
            ],
            "is constant",
        ),
        (
            vec![
                "--data".into(),
                d.join("none.csv").to_str().unwrap().into(),
                "--target".into(),
                "y".into(),
            ],
            "cannot read",
        ),
        (
            vec![
                "--data".into(),
                demo(),
                "--target".into(),
                "y".into(),
                "--select".into(),
                "shortest".into(),
            ],
            "unknown selection `shortest` (expected one of: best, accuracy, score)",
        ),
    ];
    for (args, fragment) in cases {
        let mut all = vec!["regress".to_string()];
        all.extend(args);
        all.extend([
            "-o".to_string(),
            d.join("never.json").to_str().unwrap().to_string(),
        ]);
        let run = gpcal(&all.iter().map(String::as_str).collect::<Vec<_>>());
        assert!(!run.status.success(), "{all:?}");
        let stderr = String::from_utf8_lossy(&run.stderr);
        assert!(stderr.contains(fragment), "{all:?}: {stderr}");
    }
    assert!(!d.join("never.json").exists());
}

#[test]
fn export_prints_the_best_model_as_source() {
    for (language, marker) in [
        ("c", "double model(const double *x)"),
        ("rust", "pub fn model(x: &[f64]) -> f64"),
        ("sympy", "*"),
    ] {
        let out = gpcal_ok(&[
            "regress",
            "--data",
            &demo(),
            "--target",
            "y",
            "--population",
            "60",
            "--generations",
            "3",
            "--export",
            language,
        ]);
        let text = String::from_utf8(out.stdout).unwrap();
        let export = text
            .split("export (")
            .nth(1)
            .unwrap_or_else(|| panic!("{text}"));
        assert!(export.contains(marker), "{language}: {export}");
    }
}

/// A run checkpointed at generation 3 and resumed to 6 ends where a run of 6
/// generations ends; a damaged checkpoint, or one of other settings, is refused.
#[test]
fn checkpoint_and_resume_end_where_the_uninterrupted_run_ends() {
    let dir = scratch("checkpoint");
    let (checkpoint, whole, resumed) = (
        dir.join("run.gpck"),
        dir.join("whole.json"),
        dir.join("resumed.json"),
    );
    let common = [
        "regress",
        "--data",
        &demo(),
        "--target",
        "y",
        "--population",
        "80",
        "--local-search-iterations",
        "2",
    ];
    let run = |extra: &[&str]| {
        let mut args: Vec<&str> = common.to_vec();
        args.extend_from_slice(extra);
        gpcal_ok(&args);
    };
    run(&[
        "--generations",
        "6",
        "--quiet",
        "--report",
        whole.to_str().unwrap(),
    ]);
    run(&[
        "--generations",
        "3",
        "--checkpoint",
        checkpoint.to_str().unwrap(),
        "--checkpoint-every",
        "3",
    ]);
    run(&[
        "--generations",
        "6",
        "--resume",
        checkpoint.to_str().unwrap(),
        "--report",
        resumed.to_str().unwrap(),
    ]);
    let read = |p: &PathBuf| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
    };
    let (a, b) = (read(&whole), read(&resumed));
    for key in [
        "model",
        "generations",
        "evaluations",
        "node_evals",
        "node_evals_local_search",
        "r2_train",
    ] {
        assert_eq!(a[key], b[key], "{key}");
    }
    // Other settings than the checkpoint's are refused, by name.
    let out = gpcal(
        &[
            &common[..],
            &[
                "--generations",
                "6",
                "--tournament",
                "3",
                "--resume",
                checkpoint.to_str().unwrap(),
            ],
        ]
        .concat(),
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(
        stderr.contains("run.gpck") && stderr.contains("tournament: 5 -> 3"),
        "{stderr}"
    );
    std::fs::write(&checkpoint, b"GPCK\x01\x00\x00\x00short").unwrap();
    let out = gpcal(&[&common[..], &["--resume", checkpoint.to_str().unwrap()]].concat());
    assert!(!out.status.success());
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("truncated"),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// NaN and infinite cells are refused with their place, or dropped and counted.
#[test]
fn invalid_cells_are_refused_or_dropped_on_request() {
    let d = scratch("nan");
    let file = d.join("nan.csv");
    std::fs::write(&file, "x,y\n1,2\n2,NaN\n3,6\ninf,1\n4,8\n5,10\n6,12\n").unwrap();
    let base = [
        "regress",
        "--data",
        file.to_str().unwrap(),
        "--target",
        "y",
        "--population",
        "30",
        "--generations",
        "2",
        "--quiet",
    ];
    let refused = gpcal(&base);
    assert!(!refused.status.success());
    assert!(
        String::from_utf8_lossy(&refused.stderr)
            .contains("line 3, column `y`: `NaN` is not finite")
    );
    let dropped = gpcal_ok(&[&base[..], &["--drop-invalid"]].concat());
    assert!(String::from_utf8_lossy(&dropped.stderr).contains(
        "dropped 2 row(s) with an empty, NaN, infinite or out-of-range cell (lines 3, 5)"
    ));
    std::fs::remove_dir_all(&d).unwrap();
}

/// Large data: the columns are read straight into the evolution's precision and
/// split without copies, so the whole run peaks under twice the column data.
#[test]
fn a_large_file_fits_in_less_than_twice_its_column_memory() {
    use std::io::Write;
    let d = scratch("large");
    let (data, report) = (d.join("big.csv"), d.join("r.json"));
    let rows = 2_000_000;
    let mut out = std::io::BufWriter::new(std::fs::File::create(&data).unwrap());
    writeln!(out, "x0,x1,x2,x3,x4,x5,x6,x7,x8,y").unwrap();
    let mut state: u64 = 7;
    let mut next = || {
        state = state
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1);
        (state >> 11) as f64 / (1u64 << 53) as f64 * 6.0 - 3.0
    };
    for _ in 0..rows {
        let x: Vec<f64> = (0..9).map(|_| next()).collect();
        let y = x[0].sin() * x[1].cos() + x[2] * x[3] - 0.5 * x[4] * x[4];
        let cells: Vec<String> = x.iter().chain([&y]).map(|v| format!("{v:.6}")).collect();
        writeln!(out, "{}", cells.join(",")).unwrap();
    }
    out.flush().unwrap();
    drop(out);
    gpcal_ok(&[
        "regress",
        "--data",
        data.to_str().unwrap(),
        "--target",
        "y",
        "--precision",
        "f32",
        "--population",
        "20",
        "--generations",
        "2",
        "--holdout",
        "0.25",
        "--quiet",
        "--report",
        report.to_str().unwrap(),
    ]);
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&report).unwrap()).unwrap();
    let columns = report["column_bytes"].as_u64().unwrap();
    assert_eq!(columns, rows as u64 * 10 * 4);
    assert!(report["r2_test"].as_f64().unwrap().is_finite());
    match report["peak_memory_bytes"].as_u64() {
        Some(peak) => assert!(
            peak < 2 * columns,
            "peak {peak} bytes for {columns} bytes of columns"
        ),
        None => eprintln!("skipped the memory bound: no /proc/self/status on this system"),
    }
    std::fs::remove_dir_all(&d).unwrap();
}

/// `--pole-check box` and `sample` refuse what divides by a term that crosses
/// zero: `1 / x` on a grid that skips the axis is found exactly without
/// them; with either, the model stays bounded between the grid's points
/// (where `1 / x` is not), however well it fits them.
#[test]
fn pole_check_refuses_division_by_a_range_holding_zero() {
    let d = scratch("poles");
    let csv = d.join("reciprocal.csv");
    let mut text = String::from("x,y\n");
    for i in 0..26 {
        let x = -5.0 + 0.4 * i as f64;
        text.push_str(&format!("{x},{}\n", 1.0 / x));
    }
    std::fs::write(&csv, text).unwrap();
    let fit = |check: &str| -> serde_json::Value {
        let (model, report) = (d.join(format!("m-{check}.json")), d.join("r.json"));
        gpcal_ok(&[
            "regress",
            "--data",
            csv.to_str().unwrap(),
            "--target",
            "y",
            "--functions",
            "add,sub,mul,div",
            "--population",
            "300",
            "--generations",
            "10",
            "--pole-check",
            check,
            "--quiet",
            "-o",
            model.to_str().unwrap(),
            "--report",
            report.to_str().unwrap(),
        ]);
        let model: serde_json::Value = read_json(&model);
        assert_eq!(model["settings"]["pole_check"], check, "{model}");
        read_json(&report)
    };
    // Between the grid's points, through the axis the grid skips.
    let fine = d.join("fine.csv");
    let mut text = String::from("x\n");
    for i in 0..=2000 {
        text.push_str(&format!("{}\n", -5.0 + 0.005 * i as f64));
    }
    std::fs::write(&fine, text).unwrap();
    let largest = |check: &str| -> f64 {
        let model = d.join(format!("m-{check}.json"));
        let out = gpcal_ok(&[
            "predict",
            "--model",
            model.to_str().unwrap(),
            "--data",
            fine.to_str().unwrap(),
        ]);
        String::from_utf8(out.stdout)
            .unwrap()
            .lines()
            .skip(1)
            .map(|l| l.parse::<f64>().unwrap().abs())
            .fold(0.0, f64::max)
    };
    let off = fit("off");
    assert!(off["r2_train"].as_f64().unwrap() > 0.9999, "{off}");
    // The data's largest |y| is 5 (x = +-0.2); 1 / x reaches 200 at x = 0.005.
    assert!(largest("off") > 100.0);
    for check in ["box", "sample"] {
        let on = fit(check);
        let peak = largest(check);
        assert!(
            peak < 20.0,
            "{check}: |model| reaches {peak} between the rows: {on}"
        );
    }
}

#[test]
fn without_crossover_or_mutation_a_run_keeps_generation_zeros_best() {
    // Children are then copies of their parents, so keep-best replacement
    // can only keep the best of generation 0: the flags reach the engine.
    let d = scratch("no-variation");
    let fit = |generations: &str, extra: &[&str]| {
        let args = [
            "--population",
            "200",
            "--generations",
            generations,
            "--seed",
            "5",
        ];
        fit_demo(
            &d.join(format!("m{generations}.json")),
            &[&args[..], extra].concat(),
        )
    };
    let start = fit("0", &[]);
    let frozen = fit(
        "5",
        &[
            "--crossover-probability",
            "0",
            "--mutation-probability",
            "0",
        ],
    );
    let evolved = fit("5", &[]);
    assert_eq!(frozen["infix"], start["infix"]);
    assert_eq!(frozen["settings"]["crossover_probability"], 0.0);
    assert_ne!(evolved["infix"], start["infix"]);
    // The mutation set is recorded as a set, in the engine's order.
    let hoist_only = fit("1", &["--mutations", "hoist,point,hoist"]);
    assert_eq!(
        hoist_only["settings"]["mutations"],
        serde_json::json!(["point", "hoist"])
    );
    assert_eq!(
        evolved["settings"]["mutations"],
        serde_json::json!(["subtree", "point", "hoist", "insert", "remove", "constant"])
    );
}

#[test]
fn auto_weights_and_constants_are_one_and_uniform_with_local_search_and_random_and_normal_without()
{
    let d = scratch("initial-weights");
    let fit = |name: &str, extra: &[&str]| {
        let args = ["--population", "60", "--generations", "2", "--seed", "4"];
        fit_demo(
            &d.join(format!("{name}.json")),
            &[&args[..], extra].concat(),
        )
    };
    let lm = ["--local-search-iterations", "2"];
    let auto_lm = fit("auto-lm", &lm);
    let one_lm = fit(
        "one-lm",
        &[
            &lm[..],
            &["--initial-weights", "one", "--constants", "uniform:-1,1"],
        ]
        .concat(),
    );
    let random_lm = fit(
        "random-lm",
        &[&lm[..], &["--initial-weights", "random"]].concat(),
    );
    assert_eq!(auto_lm["settings"]["random_weights"], false);
    assert_eq!(auto_lm["settings"]["constants"], "uniform:-1,1");
    assert_eq!(auto_lm["bytecode_hex"], one_lm["bytecode_hex"]);
    assert_ne!(auto_lm["bytecode_hex"], random_lm["bytecode_hex"]);

    let auto = fit("auto", &[]);
    let random = fit(
        "random",
        &["--initial-weights", "random", "--constants", "normal:0,1"],
    );
    let uniform = fit("uniform", &["--constants", "uniform:-1,1"]);
    assert_eq!(auto["settings"]["random_weights"], true);
    assert_eq!(auto["settings"]["constants"], "normal:0,1");
    assert_eq!(auto["bytecode_hex"], random["bytecode_hex"]);
    assert_ne!(auto["bytecode_hex"], uniform["bytecode_hex"]);
}

/// A generation count is a budget: a huge one with a time limit runs until
/// the limit, instead of reserving memory for every generation up front.
#[test]
fn a_huge_generation_count_is_a_budget_not_an_allocation() {
    let d = scratch("huge-generations");
    let model = d.join("m.json");
    let m = fit_demo(
        &model,
        &[
            "--generations",
            "99999999999",
            "--time-limit",
            "0.5",
            "--population",
            "20",
        ],
    );
    assert_eq!(m["format"], "gpcal-model");
}

/// The hall of fame a run writes beside its model: one row per front member,
/// the chosen one marked, each formula (scaling folded in) reproducing its
/// MSE when evaluated as written; `--select` chooses the model from it.
#[test]
fn the_front_is_written_as_formulas_that_compute_their_errors() {
    let d = scratch("front");
    let fit = |select: &str| {
        let (model, front) = (
            d.join(format!("{select}.json")),
            d.join(format!("{select}.csv")),
        );
        let printed = gpcal_ok(&[
            "regress",
            "--data",
            &demo(),
            "--target",
            "y",
            "--population",
            "200",
            "--generations",
            "10",
            "--seed",
            "2",
            "--quiet",
            "--select",
            select,
            "-o",
            s(&model),
            "--front",
            s(&front),
        ]);
        (
            read_json(&model),
            std::fs::read_to_string(&front).unwrap(),
            ok(&printed),
        )
    };
    let (model, csv, printed) = fit("accuracy");
    assert_eq!(model["settings"]["selection"], "accuracy");
    let mut lines = csv.lines();
    assert_eq!(
        lines.next().unwrap(),
        "length,mse_train,mse_test,score,chosen,formula"
    );
    let rows: Vec<Vec<String>> = lines
        .map(|l| {
            let (head, formula) = l.split_once(",\"").unwrap();
            let mut cells: Vec<String> = head.split(',').map(String::from).collect();
            cells.push(formula.trim_end_matches('"').replace("\"\"", "\""));
            cells
        })
        .collect();
    assert!(rows.len() >= 2, "{csv}");
    assert_eq!(rows.iter().filter(|r| r[4] == "1").count(), 1, "{csv}");
    // `accuracy` chose the lowest error, the last (longest) member.
    assert_eq!(rows.last().unwrap()[4], "1", "{csv}");
    let data = std::fs::read_to_string(demo()).unwrap();
    let points: Vec<(f64, f64)> = data
        .lines()
        .skip(1)
        .map(|l| {
            let (x, y) = l.split_once(',').unwrap();
            (x.parse().unwrap(), y.parse().unwrap())
        })
        .collect();
    let names = vec!["x".to_string()];
    for row in &rows {
        let program = gpcal_vm::infix::parse(&row[5], &names)
            .unwrap()
            .validate(1)
            .unwrap();
        let column = gpcal_vm::Dataset::from_columns(
            names.clone(),
            vec![points.iter().map(|p| p.0).collect()],
        )
        .unwrap();
        let mut out = vec![0.0; points.len()];
        program
            .evaluate(&column, &mut out, &mut gpcal_vm::Scratch::new())
            .unwrap();
        let mse = out
            .iter()
            .zip(&points)
            .map(|(p, q)| (p - q.1).powi(2))
            .sum::<f64>()
            / points.len() as f64;
        let reported: f64 = row[1].parse().unwrap();
        assert!(
            (mse - reported).abs() <= 1e-9 * reported.max(1e-12),
            "{}: {mse} vs {reported}",
            row[5]
        );
    }
    // The screen shows the same front, the chosen member starred.
    assert!(printed.contains("chosen by `accuracy`"), "{printed}");
    assert_eq!(
        printed
            .lines()
            .filter(|l| l.trim_start().starts_with('*'))
            .count(),
        1
    );
    // The default rule is PySR's: within 1.5x of the lowest error, the best score.
    let (model, csv, _) = fit("best");
    assert_eq!(model["settings"]["selection"], "best");
    let chosen = csv
        .lines()
        .skip(1)
        .find(|l| l.split(',').nth(4) == Some("1"))
        .unwrap();
    let lowest = rows
        .iter()
        .map(|r| r[1].parse::<f64>().unwrap())
        .fold(f64::INFINITY, f64::min);
    let chosen_mse: f64 = chosen.split(',').nth(1).unwrap().parse().unwrap();
    assert!(chosen_mse <= 1.5 * lowest, "{csv}");
}

/// With local search an exact fit carries terms that do nothing; the chosen
/// model comes out pruned of them (the report and the model file say how
/// many nodes went), scoring as the evolved member does, and `--no-prune`
/// keeps the member as evolved.
#[test]
fn the_chosen_model_is_pruned_of_what_changes_nothing() {
    let d = scratch("prune");
    let data = d.join("exact.csv");
    let mut csv = String::from("x0,x1,x2,y\n");
    for i in 0..500usize {
        let a = 1.0 + 4.0 * ((i * 7) % 97) as f64 / 97.0;
        let b = 1.0 + 4.0 * ((i * 11) % 89) as f64 / 89.0;
        let c = 1.0 + 4.0 * ((i * 13) % 83) as f64 / 83.0;
        csv += &format!("{a:?},{b:?},{c:?},{:?}\n", 1.5 * a * b / c + a.sin());
    }
    std::fs::write(&data, csv).unwrap();
    let fit = |name: &str, extra: &[&str]| {
        let (model, report) = (
            d.join(format!("{name}.json")),
            d.join(format!("{name}-report.json")),
        );
        let mut args = vec![
            "regress",
            "--data",
            s(&data),
            "--target",
            "y",
            "--functions",
            "add,sub,mul,div,sin",
            "--local-search-iterations",
            "10",
            "--population",
            "200",
            "--generations",
            "10",
            "--seed",
            "1",
            "--quiet",
            "-o",
            s(&model),
            "--report",
            s(&report),
        ];
        args.extend_from_slice(extra);
        let printed = ok(&gpcal_ok(&args));
        (read_json(&model), read_json(&report), printed)
    };
    let (pruned, pruned_report, printed) = fit("pruned", &[]);
    let (kept, kept_report, _) = fit("kept", &["--no-prune"]);
    let nodes = pruned["settings"]["pruned_nodes"].as_u64().unwrap();
    assert!(nodes > 0, "nothing pruned: {pruned}");
    assert_eq!(pruned_report["pruned_nodes"].as_u64(), Some(nodes));
    assert!(
        printed.contains(&format!("{nodes} nodes that changed nothing pruned")),
        "{printed}"
    );
    assert_eq!(kept["settings"]["pruned_nodes"].as_u64(), Some(0));
    let length = |r: &serde_json::Value| r["model_length"].as_u64().unwrap();
    assert_eq!(length(&pruned_report) + nodes, length(&kept_report));
    let r2 = |m: &serde_json::Value| m["scores"]["r2_train"].as_f64().unwrap();
    assert!(
        r2(&pruned) >= r2(&kept) - 1e-12,
        "{} against {}",
        r2(&pruned),
        r2(&kept)
    );
}
