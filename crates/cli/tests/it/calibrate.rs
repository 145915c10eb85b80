//! `gpcal simulate`, `import`, `calibrate` and `evaluate` as a user runs them.

use std::path::Path;

use super::common::*;

fn rms_of(method: &serde_json::Value) -> f64 {
    method["val_rms_mm"].as_f64().unwrap()
}

#[test]
fn simulate_calibrate_evaluate_round_trip() {
    let dir = scratch("round-trip");
    let (fit, val, truth) = (
        dir.join("fit.csv"),
        dir.join("val.csv"),
        dir.join("truth.toml"),
    );
    ok(&gpcal(&[
        "simulate",
        "--robot",
        "irb120",
        "--poses",
        "80",
        "--seed",
        "2",
        "--save-truth",
        s(&truth),
        "-o",
        s(&fit),
    ]));
    ok(&gpcal(&[
        "simulate",
        "--truth",
        s(&truth),
        "--poses",
        "300",
        "--seed",
        "3",
        "--mm",
        "--degrees",
        "-o",
        s(&val),
    ]));
    assert!(
        std::fs::read_to_string(&val)
            .unwrap()
            .starts_with("q1_deg,")
    );
    let (model, report, robot_file, plots) = (
        dir.join("model.json"),
        dir.join("report.json"),
        dir.join("cal.toml"),
        dir.join("plots"),
    );
    let table = ok(&gpcal(&[
        "calibrate",
        "--robot",
        "irb120",
        "--data",
        s(&fit),
        "--validate",
        s(&val),
        "--truth",
        s(&truth),
        "--population",
        "200",
        "--generations",
        "8",
        "-o",
        s(&model),
        "--report",
        s(&report),
        "--robot-out",
        s(&robot_file),
        "--plots",
        s(&plots),
    ]));
    assert!(
        table.contains("nominal") && table.contains("parametric"),
        "{table}"
    );
    assert!(table.contains("compensation: exact"), "{table}");

    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&report).unwrap()).unwrap();
    let methods = report["methods"].as_array().unwrap();
    assert_eq!(methods.len(), 6);
    for key in [
        "val_mean_mm",
        "val_rms_mm",
        "val_p95_mm",
        "val_max_mm",
        "train_mean_mm",
        "fit_s",
    ] {
        assert!(methods.iter().all(|m| m[key].as_f64().is_some()), "{key}");
    }
    // Where the time goes: base, layer and scoring add up to what was spent.
    for m in methods {
        let part = |k: &str| m["time_s"][k].as_f64().unwrap();
        assert!((part("base") + part("layer") - m["fit_s"].as_f64().unwrap()).abs() < 1e-9);
        assert!(part("scoring") >= 0.0);
    }
    let rms = |k: usize| rms_of(&methods[k]);
    let (nominal_rms, parametric_rms) = (rms(0), rms(1));
    assert!(
        parametric_rms < 0.03 && nominal_rms > 10.0 * parametric_rms,
        "{nominal_rms} {parametric_rms}"
    );
    // Every GP method reports its programs and a finite score; the hybrids stay
    // near the parametric model they correct (the evolution budget here is tiny).
    for (k, method) in methods.iter().enumerate().skip(2) {
        let outputs = method["programs"]["outputs"].as_array().unwrap();
        assert!(!outputs.is_empty() && outputs.iter().all(|p| p["infix"].as_str().is_some()));
        assert!(rms(k).is_finite(), "{}: {}", method["method"], rms(k));
    }
    assert!(rms(4) < 2.0 * parametric_rms && rms(5) < 2.0 * parametric_rms);
    assert!(
        methods[1]["fixed"]
            .as_array()
            .unwrap()
            .iter()
            .any(|f| f == "j1.d")
    );
    // The identified parameters are on screen as the report holds them: each
    // deviation and standard error (mm or mrad), the fixed ones named.
    for parameter in methods[1]["parameters"].as_array().unwrap() {
        let name = parameter["name"].as_str().unwrap();
        let row = table
            .lines()
            .find(|l| l.split_whitespace().next() == Some(name))
            .unwrap_or_else(|| panic!("no row for {name}:\n{table}"));
        let words: Vec<&str> = row.split_whitespace().collect();
        if parameter["fixed"].as_bool().unwrap() {
            assert_eq!(words[3], "fixed", "{row}");
        } else {
            let shown = |k: usize| words[k].parse::<f64>().unwrap();
            let mm = |key: &str| parameter[key].as_f64().unwrap() * 1e3;
            assert!((shown(3) - mm("delta")).abs() <= 5e-5, "{row}");
            assert!((shown(4) - mm("sigma")).abs() <= 5e-5, "{row}");
        }
    }
    check_plots(&plots, methods);

    // The saved model scores the same on the same poses, and its robot works with fk.
    let scores = ok(&gpcal(&[
        "evaluate",
        "--model",
        s(&model),
        "--data",
        s(&val),
        "--truth",
        s(&truth),
    ]));
    // The saved model is the most accurate method's, programs included.
    let best = (0..6).min_by(|&a, &b| rms(a).total_cmp(&rms(b))).unwrap();
    let best_name = methods[best]["method"].as_str().unwrap();
    assert!(
        scores.contains(&format!("{best_name} model on 300 poses")),
        "{scores}"
    );
    let rms: f64 = scores
        .lines()
        .find(|l| l.starts_with("forward"))
        .unwrap()
        .split_whitespace()
        .nth(4)
        .unwrap()
        .parse()
        .unwrap();
    assert!(
        (rms - rms_of(&methods[best])).abs() < 1e-3,
        "{rms} vs {}",
        methods[best]
    );
    ok(&gpcal(&[
        "fk",
        "--robot",
        s(&robot_file),
        "--joints",
        "0,0,0,0,0.5,0",
    ]));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bad_inputs_are_named_and_nothing_is_written() {
    let dir = scratch("calibrate-bad");
    let out = dir.join("out.json");
    let semicolons = dir.join("semi.csv");
    std::fs::write(&semicolons, "q1_rad;q2_rad\n1;2\n").unwrap();
    let error = fails(&gpcal(&[
        "calibrate",
        "--robot",
        "puma560",
        "--data",
        s(&semicolons),
        "-o",
        s(&out),
    ]));
    assert!(
        error.contains("semi.csv") && error.contains("separated by `;`"),
        "{error}"
    );

    let short = dir.join("short.csv");
    std::fs::write(&short, "q1_rad,q2_rad,x_m,y_m,z_m\n1,2,3,4,5\n").unwrap();
    let error = fails(&gpcal(&[
        "calibrate",
        "--robot",
        "puma560",
        "--data",
        s(&short),
    ]));
    assert!(
        error.contains("no column for joint 3 of 6 (`q3_rad` or `q3_deg`)"),
        "{error}"
    );

    let nan = dir.join("nan.csv");
    std::fs::write(
        &nan,
        "q1_rad,q2_rad,q3_rad,q4_rad,q5_rad,q6_rad,x_m,y_m,z_m\n0,0,0,0,0,0,1,NaN,3\n",
    )
    .unwrap();
    let error = fails(&gpcal(&[
        "calibrate",
        "--robot",
        "puma560",
        "--data",
        s(&nan),
    ]));
    assert!(error.contains("line 2, column `y_m`"), "{error}");

    let outside = dir.join("outside.csv");
    let mut text = String::from("q1_rad,q2_rad,q3_rad,q4_rad,q5_rad,q6_rad,x_m,y_m,z_m\n");
    for _ in 0..10 {
        text.push_str("3.0,0,0,0,0,0,1,2,3\n");
    }
    std::fs::write(&outside, text).unwrap();
    let error = fails(&gpcal(&[
        "calibrate",
        "--robot",
        "puma560",
        "--data",
        s(&outside),
    ]));
    assert!(error.contains("line 2: joint 1 = 3 is outside"), "{error}");

    let error = fails(&gpcal(&[
        "simulate",
        "--robot",
        "puma560",
        "--errors",
        "geometric,wobble",
        "-o",
        s(&dir.join("x.csv")),
    ]));
    assert!(error.contains("unknown error kind `wobble`"), "{error}");
    let error = fails(&gpcal(&[
        "simulate",
        "--robot",
        "puma560",
        "--noise-mm=-1",
        "-o",
        s(&dir.join("x.csv")),
    ]));
    assert!(error.contains("--noise-mm"), "{error}");
    let error = fails(&gpcal(&[
        "evaluate",
        "--model",
        s(&semicolons),
        "--data",
        s(&short),
    ]));
    assert!(error.contains("not JSON"), "{error}");
    let error = fails(&gpcal(&["import", "ipa", s(&short), "-o", s(&out)]));
    assert!(error.contains("no `;` in the header"), "{error}");
    assert!(!out.exists() && !dir.join("x.csv").exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn import_ipa_series_when_present() {
    let file = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../../shared/data/ipa-ur10/Series_D/measurements_iso_cubes.csv");
    if !file.exists() {
        eprintln!("skipped: {} is absent", file.display());
        return;
    }
    let dir = scratch("ipa");
    let out = dir.join("d.csv");
    ok(&gpcal(&["import", "ipa", s(&file), "--mm", "-o", s(&out)]));
    let text = std::fs::read_to_string(&out).unwrap();
    assert!(text.starts_with("q1_rad,q2_rad,q3_rad,q4_rad,q5_rad,q6_rad,x_mm,y_mm,z_mm,std_x_mm,std_y_mm,std_z_mm,temperature_c\n"));
    assert_eq!(text.lines().count(), 633);
    let table = ok(&gpcal(&[
        "calibrate",
        "--robot",
        "ur10",
        "--data",
        s(&out),
        "--holdout",
        "0.5",
        "--method",
        "parametric",
    ]));
    assert!(table.contains("first-order estimate"), "{table}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Same text, numbers equal to 1e-12 relative (another platform's libm may
/// round a sine differently in the last bit).
fn assert_same_numbers(a: &str, b: &str, what: &str) {
    let tokens = |t: &str| -> Vec<String> {
        t.split([',', '\n', ' ', '[', ']'])
            .filter(|w| !w.is_empty())
            .map(str::to_string)
            .collect()
    };
    let (ta, tb) = (tokens(a), tokens(b));
    assert_eq!(ta.len(), tb.len(), "{what}: different length");
    for (x, y) in ta.iter().zip(&tb) {
        match (x.parse::<f64>(), y.parse::<f64>()) {
            (Ok(u), Ok(v)) => assert!(
                (u - v).abs() <= 1e-12 * (1.0 + u.abs()),
                "{what}: {x} vs {y}"
            ),
            _ => assert_eq!(x, y, "{what}"),
        }
    }
}

/// `data/` holds what `gpcal simulate` makes (data/README.md gives the command).
#[test]
fn demo_measurements_regenerate() {
    let dir = scratch("demo");
    let (csv, truth) = (dir.join("m.csv"), dir.join("t.toml"));
    ok(&gpcal(&[
        "simulate",
        "--robot",
        "puma560",
        "--errors",
        "geometric,compliance,gear,thermal",
        "--poses",
        "300",
        "--seed",
        "1",
        "--save-truth",
        s(&truth),
        "-o",
        s(&csv),
    ]));
    let data = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../data");
    let read = |p: &Path| std::fs::read_to_string(p).unwrap();
    assert_same_numbers(
        &read(&csv),
        &read(&data.join("puma560-measurements.csv")),
        "measurements",
    );
    assert_same_numbers(
        &read(&truth),
        &read(&data.join("puma560-truth.toml")),
        "truth",
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `apply` inverts the model: targets made by the calibrated robot's fk come
/// back as joints whose fk is the target; an unreachable target gets an error
/// row while the others are written.
#[test]
fn apply_turns_targets_into_joints_the_model_reaches() {
    let dir = scratch("apply");
    let (fit, truth) = (dir.join("fit.csv"), dir.join("truth.toml"));
    ok(&gpcal(&[
        "simulate",
        "--robot",
        "kr6r700",
        "--poses",
        "60",
        "--seed",
        "8",
        "--save-truth",
        s(&truth),
        "-o",
        s(&fit),
    ]));
    let (model, robot) = (dir.join("model.json"), dir.join("cal.toml"));
    ok(&gpcal(&[
        "calibrate",
        "--robot",
        "kr6r700",
        "--data",
        s(&fit),
        "--method",
        "parametric",
        "-o",
        s(&model),
        "--robot-out",
        s(&robot),
    ]));
    let joints = dir.join("joints.csv");
    std::fs::write(
        &joints,
        "q1,q2,q3,q4,q5,q6\n0.1,0.2,0.3,0.4,0.5,0.6\n-0.5,0.4,-0.3,1.0,-0.8,0.2\n",
    )
    .unwrap();
    let poses = ok(&gpcal(&["fk", "--robot", s(&robot), "--data", s(&joints)]));
    let mut targets = String::from("x,y,z,roll,pitch,yaw\n");
    for line in poses.lines().skip(1) {
        let cells: Vec<&str> = line.split(',').collect();
        targets.push_str(&cells[6..12].join(","));
        targets.push('\n');
    }
    targets.push_str("100,100,100,0,0,0\n");
    let targets_file = dir.join("targets.csv");
    std::fs::write(&targets_file, targets).unwrap();
    let out = dir.join("commands.csv");
    ok(&gpcal(&[
        "apply",
        "--model",
        s(&model),
        "--targets",
        s(&targets_file),
        "-o",
        s(&out),
    ]));
    let text = std::fs::read_to_string(&out).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 4, "{text}");
    assert!(
        lines[3].contains("nominal model: target is out of reach"),
        "{text}"
    );
    assert_eq!(lines[3].split(',').count(), 14, "one error cell: {text}");
    let mut reached = String::from("q1,q2,q3,q4,q5,q6\n");
    for line in &lines[1..3] {
        let cells: Vec<&str> = line.split(',').collect();
        reached.push_str(&cells[7..13].join(","));
        reached.push('\n');
    }
    let reached_file = dir.join("reached.csv");
    std::fs::write(&reached_file, reached).unwrap();
    let again = ok(&gpcal(&[
        "fk",
        "--robot",
        s(&robot),
        "--data",
        s(&reached_file),
    ]));
    for (a, b) in poses.lines().skip(1).zip(again.lines().skip(1)) {
        let p = |l: &str| -> Vec<f64> {
            l.split(',')
                .skip(6)
                .take(3)
                .map(|v| v.parse().unwrap())
                .collect()
        };
        let (pa, pb) = (p(a), p(b));
        assert!(
            pa.iter().zip(&pb).all(|(x, y)| (x - y).abs() < 1e-9),
            "{a} vs {b}"
        );
    }
    // A model with an evolved layer reading temperature needs that column.
    let hybrid = dir.join("hybrid.json");
    ok(&gpcal(&[
        "calibrate",
        "--robot",
        "kr6r700",
        "--data",
        s(&fit),
        "--method",
        "hybrid",
        "--population",
        "50",
        "--generations",
        "2",
        "-o",
        s(&hybrid),
    ]));
    let error = fails(&gpcal(&[
        "apply",
        "--model",
        s(&hybrid),
        "--targets",
        s(&targets_file),
        "-o",
        s(&dir.join("h.csv")),
    ]));
    assert!(error.contains("reads column `temperature_c`"), "{error}");
    assert!(!dir.join("h.csv").exists());
    // Its layer exports; the parametric model has none to export.
    let source = ok(&gpcal(&["export", "--model", s(&hybrid), "--lang", "c"]));
    assert!(
        source.contains("void gpcal_correction(const double *q, const double *extra, double *out)")
    );
    let error = fails(&gpcal(&["export", "--model", s(&model), "--lang", "rust"]));
    assert!(error.contains("no evolved layer"), "{error}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Targets are read in the units their header names: a file in millimetres
/// and degrees gives the same joint commands as one in metres and radians.
#[test]
fn apply_reads_targets_in_their_units() {
    let dir = scratch("apply-units");
    let fit = dir.join("fit.csv");
    ok(&gpcal(&[
        "simulate",
        "--robot",
        "irb120",
        "--poses",
        "40",
        "--seed",
        "5",
        "-o",
        s(&fit),
    ]));
    let model = dir.join("model.json");
    ok(&gpcal(&[
        "calibrate",
        "--robot",
        "irb120",
        "--data",
        s(&fit),
        "--method",
        "parametric",
        "-o",
        s(&model),
    ]));
    let (si, mm) = (dir.join("si.csv"), dir.join("mm.csv"));
    std::fs::write(
        &si,
        "x_m,y_m,z_m,roll_rad,pitch_rad,yaw_rad\n0.35,0.05,0.45,3.0,0.2,0.1\n",
    )
    .unwrap();
    let (r, p, w) = (
        3.0f64.to_degrees(),
        0.2f64.to_degrees(),
        0.1f64.to_degrees(),
    );
    std::fs::write(
        &mm,
        format!("yaw_deg,x_mm,y_mm,z_mm,roll_deg,pitch_deg\n{w},350,50,450,{r},{p}\n"),
    )
    .unwrap();
    let command = |targets: &std::path::Path, out: &str| {
        let path = dir.join(out);
        ok(&gpcal(&[
            "apply",
            "--model",
            s(&model),
            "--targets",
            s(targets),
            "-o",
            s(&path),
        ]));
        let text = std::fs::read_to_string(path).unwrap();
        let cells: Vec<f64> = text
            .lines()
            .nth(1)
            .unwrap()
            .split(',')
            .filter_map(|c| c.parse().ok())
            .collect();
        cells[7..13].to_vec()
    };
    let (a, b) = (command(&si, "a.csv"), command(&mm, "b.csv"));
    for k in 0..6 {
        assert!((a[k] - b[k]).abs() < 1e-9, "{a:?} vs {b:?}");
    }
}

/// `gpcal plan` writes the chosen joint vectors in the units asked for,
/// ready for `gpcal fk` (or a robot program), and says how they condition
/// the calibration against random poses.
#[test]
fn plan_writes_the_chosen_poses_in_their_units() {
    let dir = scratch("plan");
    let poses = dir.join("poses.csv");
    let out = gpcal_ok(&[
        "plan",
        "--robot",
        "irb140",
        "--count",
        "25",
        "--pool",
        "500",
        "--degrees",
        "-o",
        s(&poses),
    ]);
    let said = String::from_utf8_lossy(&out.stderr).to_string();
    assert!(
        said.contains("planned 25 of 500 candidate poses: condition number"),
        "{said}"
    );
    let text = std::fs::read_to_string(&poses).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next(),
        Some("q1_deg,q2_deg,q3_deg,q4_deg,q5_deg,q6_deg")
    );
    assert_eq!(lines.count(), 25);
    let fk = ok(&gpcal_ok(&["fk", "--robot", "irb140", "--data", s(&poses)]));
    assert_eq!(fk.lines().count(), 26, "{fk}");
    // Too few poses for the parameters: named, nothing written.
    let again = dir.join("few.csv");
    let error = fails(&gpcal(&[
        "plan",
        "--robot",
        "irb140",
        "--count",
        "4",
        "-o",
        s(&again),
    ]));
    assert!(
        error.contains("--count: 4 poses cannot identify"),
        "{error}"
    );
    assert!(!again.exists());
}

/// A robot file with a 120 mm tool, measured through a marker elsewhere on
/// the flange: the calibrated robot keeps the tool and the description's
/// frame, and `apply` reads targets as tool poses unless told otherwise.
#[test]
fn the_calibrated_robot_keeps_the_users_tool_and_frame() {
    let dir = scratch("tool-cell");
    let shown = ok(&gpcal(&["robot", "show", "puma560"]));
    let with_tool = shown.replacen(
        "\n[[joint]]",
        "\n[tool]\nxyz = [0.0, 0.0, 0.12]\nrpy = [0.0, 0.3, 0.0]\n\n[[joint]]",
        1,
    );
    let robot_file = dir.join("puma_tool.toml");
    std::fs::write(&robot_file, &with_tool).unwrap();
    let fit = dir.join("fit.csv");
    ok(&gpcal(&[
        "simulate",
        "--robot",
        s(&robot_file),
        "--poses",
        "60",
        "--seed",
        "4",
        "--marker-mm",
        "40,-30,20",
        "-o",
        s(&fit),
    ]));
    let (model, calibrated) = (dir.join("model.json"), dir.join("cal.toml"));
    let printed = ok(&gpcal(&[
        "calibrate",
        "--robot",
        s(&robot_file),
        "--data",
        s(&fit),
        "--method",
        "parametric",
        "--marker-mm",
        "40,-30,20",
        "-o",
        s(&model),
        "--robot-out",
        s(&calibrated),
    ]));
    assert!(
        printed.contains("marker on the flange: xyz [40."),
        "{printed}"
    );
    let text = std::fs::read_to_string(&calibrated).unwrap();
    let robot = gpcal_kinematics::Robot::from_toml(&text, "cal.toml").unwrap();
    let given = gpcal_kinematics::Robot::from_toml(&with_tool, "puma_tool.toml").unwrap();
    assert!(robot.tool.abs_diff_eq(given.tool, 1e-12), "{text}");
    assert_eq!(robot.tool.translation.z, 0.12, "{text}");
    assert_eq!(
        robot.base,
        glam::DAffine3::IDENTITY,
        "the tracker frame stays out: {text}"
    );

    // Tool targets (what `fk` answers for the calibrated robot) are reached
    // by the commands `apply` gives; read as marker targets they are not.
    let joints = dir.join("joints.csv");
    std::fs::write(&joints, "q1,q2,q3,q4,q5,q6\n0.1,0.3,-0.2,0.4,0.5,0.6\n").unwrap();
    let poses = ok(&gpcal(&[
        "fk",
        "--robot",
        s(&calibrated),
        "--data",
        s(&joints),
    ]));
    let pose_line = poses.lines().nth(1).unwrap();
    let cells: Vec<&str> = pose_line.split(',').collect();
    let targets = dir.join("targets.csv");
    std::fs::write(
        &targets,
        format!("x,y,z,roll,pitch,yaw\n{}\n", cells[6..12].join(",")),
    )
    .unwrap();
    let command = |point: &str| -> Vec<f64> {
        let out = dir.join(format!("q-{point}.csv"));
        ok(&gpcal(&[
            "apply",
            "--model",
            s(&model),
            "--targets",
            s(&targets),
            "--point",
            point,
            "--near",
            "0.1,0.3,-0.2,0.4,0.5,0.6",
            "-o",
            s(&out),
        ]));
        let text = std::fs::read_to_string(out).unwrap();
        let row: Vec<&str> = text.lines().nth(1).unwrap().split(',').collect();
        row[7..13].iter().map(|v| v.parse().unwrap()).collect()
    };
    let tool_q = command("tool");
    for (got, want) in tool_q.iter().zip([0.1, 0.3, -0.2, 0.4, 0.5, 0.6]) {
        assert!((got - want).abs() < 1e-6, "{tool_q:?}");
    }
    let marker_q = command("marker");
    let apart: f64 = marker_q
        .iter()
        .zip(&tool_q)
        .map(|(a, b)| (a - b).abs())
        .sum();
    assert!(apart > 0.01, "{marker_q:?} against {tool_q:?}");
}

/// Gravity terms come from the description's masses: without any, calibrate
/// says they are off (and still calibrates), simulate refuses compliance, and
/// a payload is a mass with a centre of mass.
#[test]
fn gravity_terms_follow_the_descriptions_masses() {
    let dir = scratch("masses");
    let shown = ok(&gpcal(&["robot", "show", "ur10"]));
    let bare: String = shown
        .lines()
        .filter(|l| !l.starts_with("mass_kg") && !l.starts_with("com ="))
        .map(|l| format!("{l}\n"))
        .collect();
    assert_ne!(bare, shown);
    let robot = dir.join("bare.toml");
    std::fs::write(&robot, &bare).unwrap();
    let e = fails(&gpcal(&[
        "simulate",
        "--robot",
        s(&robot),
        "--errors",
        "compliance",
        "--poses",
        "20",
        "-o",
        s(&dir.join("never.csv")),
    ]));
    assert!(
        e.contains("no link masses") && e.contains("bare.toml"),
        "{e}"
    );
    assert!(!dir.join("never.csv").exists());

    let data = dir.join("m.csv");
    ok(&gpcal(&[
        "simulate",
        "--robot",
        s(&robot),
        "--poses",
        "40",
        "-o",
        s(&data),
    ]));
    let report = dir.join("report.json");
    let out = gpcal(&[
        "calibrate",
        "--robot",
        s(&robot),
        "--data",
        s(&data),
        "--method",
        "parametric",
        "--report",
        s(&report),
    ]);
    ok(&out);
    let said = String::from_utf8_lossy(&out.stderr);
    assert!(said.contains("gravity terms off"), "{said}");
    let text = std::fs::read_to_string(&report).unwrap();
    let value: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert!(
        value["gravity"].as_str().unwrap().starts_with("off"),
        "{text}"
    );

    for (flags, message) in [
        (
            vec!["--payload-kg", "-2", "--payload-com-mm", "0,0,50"],
            "is not a mass",
        ),
        (
            vec!["--payload-kg", "2", "--payload-com-mm", "0,50"],
            "--payload-com-mm",
        ),
    ] {
        let mut args = vec![
            "calibrate",
            "--robot",
            s(&robot),
            "--data",
            s(&data),
            "--method",
            "parametric",
        ];
        args.extend(flags.iter().copied());
        let e = fails(&gpcal(&args));
        assert!(e.contains(message), "{e}");
    }
    let e = fails(&gpcal(&[
        "calibrate",
        "--robot",
        s(&robot),
        "--data",
        s(&data),
        "--payload-kg",
        "2",
    ]));
    assert!(e.contains("--payload-com-mm"), "{e}");
    // With a payload the gravity terms are on.
    let out = gpcal(&[
        "calibrate",
        "--robot",
        s(&robot),
        "--data",
        s(&data),
        "--method",
        "parametric",
        "--payload-kg",
        "2",
        "--payload-com-mm",
        "0,0,50",
    ]);
    ok(&out);
    assert!(!String::from_utf8_lossy(&out.stderr).contains("gravity terms off"));
}

/// `--robot-out x.urdf` of a robot given as URDF writes into that URDF: its
/// names, meshes and limits stay, the kinematics are the calibrated ones.
#[test]
fn a_urdf_robot_calibrates_into_its_own_urdf() {
    let dir = scratch("urdf-out");
    let plain = ok(&gpcal(&["robot", "show", "--urdf", "ur5"]));
    let dressed = plain
        .replace("<link name=\"link_3\">", "<link name=\"link_3\"><visual><geometry><mesh filename=\"package://ur5/meshes/forearm.dae\"/></geometry></visual>")
        .replace("effort=\"0\" velocity=\"0\"", "effort=\"150\" velocity=\"3.15\"");
    assert!(
        dressed.contains("forearm.dae") && dressed.contains("3.15"),
        "{dressed}"
    );
    let nominal = dir.join("ur5.urdf");
    std::fs::write(&nominal, &dressed).unwrap();
    let data = dir.join("m.csv");
    ok(&gpcal(&[
        "simulate",
        "--robot",
        s(&nominal),
        "--poses",
        "60",
        "--seed",
        "3",
        "-o",
        s(&data),
    ]));
    let calibrate = |out: &std::path::Path| {
        ok(&gpcal(&[
            "calibrate",
            "--robot",
            s(&nominal),
            "--data",
            s(&data),
            "--method",
            "parametric",
            "--robot-out",
            s(out),
        ]))
    };
    let (urdf, toml) = (dir.join("cal.urdf"), dir.join("cal.toml"));
    calibrate(&urdf);
    calibrate(&toml);
    let written = std::fs::read_to_string(&urdf).unwrap();
    assert!(
        written.contains("package://ur5/meshes/forearm.dae"),
        "{written}"
    );
    assert!(
        written.contains("effort=\"150\"") && written.contains("velocity=\"3.15\""),
        "{written}"
    );
    assert_eq!(
        written.matches("<joint ").count(),
        dressed.matches("<joint ").count()
    );
    let joints = dir.join("q.csv");
    std::fs::write(
        &joints,
        "q1,q2,q3,q4,q5,q6\n0.1,0.2,0.3,0.4,0.5,0.6\n-1,0.5,1.2,-0.3,0.8,2\n",
    )
    .unwrap();
    let fk =
        |robot: &std::path::Path| ok(&gpcal(&["fk", "--robot", s(robot), "--data", s(&joints)]));
    let (a, b) = (fk(&urdf), fk(&toml));
    for (la, lb) in a.lines().skip(1).zip(b.lines().skip(1)) {
        let values = |l: &str| -> Vec<f64> { l.split(',').map(|v| v.parse().unwrap()).collect() };
        for (x, y) in values(la).iter().zip(values(lb)) {
            assert!((x - y).abs() < 1e-9, "{la} vs {lb}");
        }
    }
    let nominal_fk = fk(&nominal);
    assert_ne!(nominal_fk, a, "the URDF holds the calibrated kinematics");
}

/// A long calibration says what it is doing on standard error (a line per
/// method and per quarter of a search when not on a terminal); `--quiet`
/// says nothing of it; the results on standard output are the same.
#[test]
fn calibrate_shows_progress_unless_quiet() {
    let data = workspace().join("data/puma560-measurements.csv");
    let args = [
        "calibrate",
        "--robot",
        "puma560",
        "--data",
        s(&data),
        "--method",
        "parametric,hybrid",
        "--population",
        "60",
        "--generations",
        "4",
    ];
    let loud = gpcal(&args);
    let said = String::from_utf8_lossy(&loud.stderr).to_string();
    assert!(
        said.contains("fitting parametric (1/2)") && said.contains("fitting hybrid (2/2)"),
        "{said}"
    );
    assert!(said.contains("100 % of its generations"), "{said}");
    let mut quiet_args = args.to_vec();
    quiet_args.push("--quiet");
    let quiet = gpcal(&quiet_args);
    let hushed = String::from_utf8_lossy(&quiet.stderr).to_string();
    assert!(
        !hushed.contains("fitting hybrid") && !hushed.contains("% of its"),
        "{hushed}"
    );
    // The same results (the table's last column is the fit's wall time;
    // columns are padded to the widest time, so spacing is not compared).
    let results = |o: &std::process::Output| -> Vec<String> {
        ok(o)
            .lines()
            .map(|l| {
                let mut words: Vec<&str> = l.split_whitespace().collect();
                if l.contains(" | ") {
                    words.pop();
                }
                words.join(" ")
            })
            .collect()
    };
    assert_eq!(results(&loud), results(&quiet));
}

/// Without a twin, evaluate estimates compensation to first order: with the
/// file's std columns (or --noise-mm) the noise is taken out and the figure
/// is close to the exact one; without either it says it is an upper bound.
#[test]
fn evaluate_takes_the_stated_noise_out_of_its_estimate() {
    let dir = scratch("noise-estimate");
    let (fit, truth, val) = (
        dir.join("fit.csv"),
        dir.join("truth.toml"),
        dir.join("val.csv"),
    );
    ok(&gpcal(&[
        "simulate",
        "--robot",
        "puma560",
        "--errors",
        "geometric,gear",
        "--poses",
        "200",
        "--seed",
        "5",
        "--save-truth",
        s(&truth),
        "-o",
        s(&fit),
    ]));
    ok(&gpcal(&[
        "simulate",
        "--truth",
        s(&truth),
        "--poses",
        "200",
        "--seed",
        "6",
        "-o",
        s(&val),
    ]));
    let model = dir.join("model.json");
    ok(&gpcal(&[
        "calibrate",
        "--robot",
        "puma560",
        "--data",
        s(&fit),
        "--method",
        "hybrid",
        "--population",
        "200",
        "--generations",
        "10",
        "--quiet",
        "-o",
        s(&model),
    ]));
    // The same poses without their std columns.
    let text = std::fs::read_to_string(&val).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let keep: Vec<usize> = (0..header.len())
        .filter(|&i| !header[i].starts_with("std_"))
        .collect();
    let bare: String = text
        .lines()
        .map(|l| {
            let cells: Vec<&str> = l.split(',').collect();
            keep.iter().map(|&i| cells[i]).collect::<Vec<_>>().join(",") + "\n"
        })
        .collect();
    let bare_file = dir.join("bare.csv");
    std::fs::write(&bare_file, bare).unwrap();
    let compensation_rms = |out: &str| -> f64 {
        let line = out
            .lines()
            .find(|l| l.starts_with("compensation mean"))
            .unwrap();
        let words: Vec<&str> = line.split_whitespace().collect();
        words[words.iter().position(|w| *w == "rms").unwrap() + 1]
            .parse()
            .unwrap()
    };
    let evaluate = |data: &Path, extra: &[&str]| {
        let mut args = vec!["evaluate", "--model", s(&model), "--data", s(data)];
        args.extend_from_slice(extra);
        ok(&gpcal(&args))
    };
    let exact = compensation_rms(&evaluate(&val, &["--truth", s(&truth)]));
    let with_std = evaluate(&val, &[]);
    let bound = evaluate(&bare_file, &[]);
    let stated = evaluate(&bare_file, &["--noise-mm", "0.01"]);
    assert!(bound.contains("upper bound"), "{bound}");
    assert!(
        with_std.contains("taken out") && stated.contains("taken out"),
        "{stated}"
    );
    for (what, out) in [("std columns", &with_std), ("--noise-mm", &stated)] {
        let got = compensation_rms(out);
        assert!(
            (got - exact).abs() <= 0.2 * exact,
            "{what}: {got} mm against exact {exact} mm"
        );
    }
    assert!(compensation_rms(&bound) > 1.2 * exact, "{bound}");
    // The same scores on any thread count.
    let one = evaluate(&bare_file, &["--noise-mm", "0.01", "--threads", "1"]);
    let two = evaluate(&bare_file, &["--noise-mm", "0.01", "--threads", "2"]);
    assert_eq!(one, two);
    let e = fails(&gpcal(&[
        "evaluate",
        "--model",
        s(&model),
        "--data",
        s(&bare_file),
        "--noise-mm",
        "-1",
    ]));
    assert!(e.contains("--noise-mm"), "{e}");
}

/// Every plot renders to a picture of its stated size with something drawn
/// on it, and `index.html` shows each of them with the results table (one
/// row per method, the saved one marked).
fn check_plots(dir: &std::path::Path, methods: &[serde_json::Value]) {
    let mut svgs: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .filter(|n| n.ends_with(".svg"))
        .collect();
    svgs.sort();
    let mut expected = vec![
        "cdf.svg".to_string(),
        "error_vs_joint.svg".into(),
        "parameters.svg".into(),
        "per_pose.svg".into(),
        "residuals.svg".into(),
    ];
    for m in methods.iter().skip(2) {
        expected.push(format!("convergence_{}.svg", m["method"].as_str().unwrap()));
    }
    expected.sort();
    assert_eq!(svgs, expected);
    for name in &svgs {
        let text = std::fs::read_to_string(dir.join(name)).unwrap();
        let tree = resvg::usvg::Tree::from_str(&text, &resvg::usvg::Options::default())
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        let size = tree.size().to_int_size();
        assert!(
            size.width() >= 800 && size.height() >= 500,
            "{name}: {size:?}"
        );
        let mut pixmap = resvg::tiny_skia::Pixmap::new(size.width(), size.height()).unwrap();
        resvg::render(
            &tree,
            resvg::tiny_skia::Transform::default(),
            &mut pixmap.as_mut(),
        );
        let pixels = pixmap.pixels();
        let white = pixels
            .iter()
            .filter(|p| p.red() > 250 && p.green() > 250 && p.blue() > 250)
            .count();
        let coloured = pixels
            .iter()
            .filter(|p| p.red().abs_diff(p.green()) > 60 || p.blue().abs_diff(p.green()) > 60)
            .count();
        assert!(
            white > pixels.len() / 2,
            "{name}: a white page with a plot on it"
        );
        assert!(
            coloured > 500,
            "{name}: data drawn in colour ({coloured} pixels)"
        );
    }
    let page = std::fs::read_to_string(dir.join("index.html")).unwrap();
    for name in &svgs {
        assert!(
            page.contains(&format!("<img src=\"{name}\"")),
            "index.html lacks {name}"
        );
    }
    let rows: Vec<&str> = page.lines().filter(|l| l.starts_with("<tr")).collect();
    assert_eq!(
        rows.len(),
        methods.len() + 1,
        "a header and a row per method"
    );
    for m in methods {
        let name = m["method"].as_str().unwrap();
        assert!(
            rows.iter().any(|r| r.contains(&format!("<td>{name}</td>"))),
            "no row for {name}"
        );
    }
    assert_eq!(
        rows.iter().filter(|r| r.contains("class=\"best\"")).count(),
        1
    );
}

/// Several markers, as a cell with a marker plate measures them: `simulate
/// --marker` names each pose's marker, `calibrate` places every one, the
/// model scores new data at each pose's own marker, and `apply --point marker
/// --marker B` aims at marker B (aiming at A with the same targets misses).
#[test]
fn several_markers_are_named_placed_and_aimed_at() {
    use gpcal_calibrate::simulate::{Simulator, sample_joints, stream};
    use gpcal_calibrate::truth::Truth;

    let d = scratch("markers");
    let (truth, fit, val, model) = (
        d.join("truth.toml"),
        d.join("fit.csv"),
        d.join("val.csv"),
        d.join("model.json"),
    );
    ok(&gpcal(&[
        "simulate",
        "--robot",
        "irb120",
        "--poses",
        "80",
        "--marker",
        "A=0,0,100",
        "--marker",
        "B=60,0,70",
        "--seed",
        "4",
        "--save-truth",
        s(&truth),
        "-o",
        s(&fit),
    ]));
    assert!(
        std::fs::read_to_string(&fit)
            .unwrap()
            .lines()
            .next()
            .unwrap()
            .ends_with(",marker")
    );
    ok(&gpcal(&[
        "simulate",
        "--truth",
        s(&truth),
        "--poses",
        "40",
        "--seed",
        "5",
        "-o",
        s(&val),
    ]));
    let table = ok(&gpcal(&[
        "calibrate",
        "--robot",
        "irb120",
        "--data",
        s(&fit),
        "--validate",
        s(&val),
        "--truth",
        s(&truth),
        "--method",
        "nominal,parametric",
        "-o",
        s(&model),
    ]));
    assert!(
        table.contains("marker `A` on the flange") && table.contains("marker `B` on the flange"),
        "{table}"
    );
    let scores = ok(&gpcal(&[
        "evaluate",
        "--model",
        s(&model),
        "--data",
        s(&val),
        "--truth",
        s(&truth),
    ]));
    let forward_rms: f64 = scores
        .lines()
        .find(|l| l.starts_with("forward"))
        .and_then(|l| l.split_whitespace().nth(4))
        .unwrap()
        .parse()
        .unwrap();
    assert!(forward_rms < 0.05, "{scores}");

    // Targets: where marker B truly is at known joints, in the device's frame.
    let text = std::fs::read_to_string(&truth).unwrap();
    let twin = Simulator::from_truth(Truth::from_toml(&text, "truth.toml").unwrap(), "truth.toml")
        .unwrap();
    let joints = sample_joints(twin.nominal(), 12, &mut stream(9, 1)).unwrap();
    let mut targets = String::from("x,y,z,roll,pitch,yaw\n");
    let mut wanted = Vec::new();
    for q in &joints {
        let pose = twin.reached_marker(q, 20.0, 1).unwrap();
        let rpy = gpcal_kinematics::rpy_from_rotation(&pose.matrix3);
        targets += &format!(
            "{},{},{},{},{},{}\n",
            pose.translation.x, pose.translation.y, pose.translation.z, rpy[0], rpy[1], rpy[2]
        );
        wanted.push(pose.translation);
    }
    let targets_file = d.join("targets.csv");
    std::fs::write(&targets_file, targets).unwrap();
    let miss = |marker: &str| -> f64 {
        let out = d.join(format!("joints-{marker}.csv"));
        ok(&gpcal(&[
            "apply",
            "--model",
            s(&model),
            "--targets",
            s(&targets_file),
            "--frame",
            "measurement",
            "--point",
            "marker",
            "--marker",
            marker,
            "--near",
            "0,0,0,0,0,0",
            "-o",
            s(&out),
        ]));
        let text = std::fs::read_to_string(&out).unwrap();
        let mut worst = 0.0f64;
        for (line, want) in text.lines().skip(1).zip(&wanted) {
            // A target the model finds no joints for has empty joint cells.
            let Ok(q) = line
                .split(',')
                .skip(7)
                .take(6)
                .map(|v| v.parse::<f64>())
                .collect::<Result<Vec<f64>, _>>()
            else {
                continue;
            };
            let got = twin.reached_marker(&q, 20.0, 1).unwrap().translation;
            worst = worst.max((got - *want).length());
        }
        worst
    };
    let aimed = miss("B");
    assert!(aimed < 1e-4, "marker B lands {aimed} m from its targets");
    assert!(miss("A") > 0.03, "aiming marker A at B's targets must miss");

    // Bad input, named: an unknown marker, a marker without --point marker,
    // one --marker alone, a marker the model does not know in the data.
    let bad = |args: &[&str], fragment: &str| {
        let e = fails(&gpcal(args));
        assert!(e.contains(fragment), "{args:?}: {e}");
    };
    let out = d.join("never.csv");
    bad(
        &[
            "apply",
            "--model",
            s(&model),
            "--targets",
            s(&targets_file),
            "--point",
            "marker",
            "--marker",
            "Q",
            "-o",
            s(&out),
        ],
        "--marker: marker `Q` is not one the model was calibrated with (A, B)",
    );
    bad(
        &[
            "apply",
            "--model",
            s(&model),
            "--targets",
            s(&targets_file),
            "--marker",
            "B",
            "-o",
            s(&out),
        ],
        "--marker B: targets of a marker need --point marker",
    );
    bad(
        &[
            "simulate",
            "--robot",
            "irb120",
            "--marker",
            "A=0,0,100",
            "-o",
            s(&out),
        ],
        "--marker: give two or more",
    );
    bad(
        &[
            "simulate",
            "--robot",
            "irb120",
            "--marker",
            "A",
            "--marker",
            "B=1,2,3",
            "-o",
            s(&out),
        ],
        "give NAME=x,y,z",
    );
    let renamed = d.join("renamed.csv");
    std::fs::write(
        &renamed,
        std::fs::read_to_string(&val)
            .unwrap()
            .replace(",B\n", ",Z\n"),
    )
    .unwrap();
    bad(
        &["evaluate", "--model", s(&model), "--data", s(&renamed)],
        "marker `Z` is not one the model was calibrated with (A, B)",
    );
    let blank = d.join("blank.csv");
    let text = std::fs::read_to_string(&val).unwrap();
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    lines[3] = lines[3].rsplit_once(',').unwrap().0.to_string() + ",";
    std::fs::write(&blank, lines.join("\n") + "\n").unwrap();
    bad(
        &["evaluate", "--model", s(&model), "--data", s(&blank)],
        "line 4, column `marker`: no marker name",
    );
    assert!(!out.exists());
}

/// `reregister` takes a model to a moved setup: fitted on poses of the
/// moved device, it scores the moved poses as the model scored them in
/// place; a failed run writes nothing.
#[test]
fn reregister_takes_a_model_to_a_moved_device() {
    let dir = scratch("reregister");
    let (fit, truth, val) = (
        dir.join("fit.csv"),
        dir.join("truth.toml"),
        dir.join("val.csv"),
    );
    ok(&gpcal(&[
        "simulate",
        "--robot",
        "puma560",
        "--errors",
        "geometric,gear",
        "--poses",
        "200",
        "--seed",
        "7",
        "--save-truth",
        s(&truth),
        "-o",
        s(&fit),
    ]));
    ok(&gpcal(&[
        "simulate",
        "--truth",
        s(&truth),
        "--poses",
        "200",
        "--seed",
        "8",
        "-o",
        s(&val),
    ]));
    let model = dir.join("model.json");
    ok(&gpcal(&[
        "calibrate",
        "--robot",
        "puma560",
        "--data",
        s(&fit),
        "--method",
        "hybrid",
        "--population",
        "100",
        "--generations",
        "5",
        "--quiet",
        "-o",
        s(&model),
    ]));
    // The validation poses seen from a device turned 90 degrees about z and
    // shifted: (x, y, z) -> (-y + 1, x - 2, z + 0.5).
    let text = std::fs::read_to_string(&val).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let column = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (x, y, z) = (column("x_m"), column("y_m"), column("z_m"));
    let moved_rows: Vec<String> = text
        .lines()
        .skip(1)
        .map(|l| {
            let mut cells: Vec<String> = l.split(',').map(str::to_string).collect();
            let v = |i: usize| cells[i].parse::<f64>().unwrap();
            let (px, py, pz) = (v(x), v(y), v(z));
            cells[x] = format!("{}", -py + 1.0);
            cells[y] = format!("{}", px - 2.0);
            cells[z] = format!("{}", pz + 0.5);
            cells.join(",")
        })
        .collect();
    let write = |name: &str, rows: &[String]| {
        let path = dir.join(name);
        std::fs::write(
            &path,
            format!("{}\n{}\n", header.join(","), rows.join("\n")),
        )
        .unwrap();
        path
    };
    let original: Vec<String> = text.lines().skip(1).map(str::to_string).collect();
    let (register_on, moved_check) = (
        write("moved-a.csv", &moved_rows[..80]),
        write("moved-b.csv", &moved_rows[80..]),
    );
    let in_place = write("in-place-b.csv", &original[80..]);
    let moved_model = dir.join("moved.json");
    let said = ok(&gpcal(&[
        "reregister",
        "--model",
        s(&model),
        "--data",
        s(&register_on),
        "-o",
        s(&moved_model),
    ]));
    assert!(
        said.contains("hybrid model registered on 80 poses"),
        "{said}"
    );
    let forward_rms = |model: &Path, data: &Path| -> f64 {
        let out = ok(&gpcal(&[
            "evaluate",
            "--model",
            s(model),
            "--data",
            s(data),
        ]));
        let line = out
            .lines()
            .find(|l| l.starts_with("forward"))
            .unwrap()
            .to_string();
        let words: Vec<&str> = line.split_whitespace().collect();
        words[words.iter().position(|w| *w == "rms").unwrap() + 1]
            .parse()
            .unwrap()
    };
    let (before, after) = (
        forward_rms(&model, &in_place),
        forward_rms(&moved_model, &moved_check),
    );
    assert!(
        after <= 1.2 * before + 0.002,
        "in place {before} mm, moved {after} mm"
    );
    // A bad file: one line naming it, nothing written.
    let missing = dir.join("missing.csv");
    let out = dir.join("never.json");
    let error = fails(&gpcal(&[
        "reregister",
        "--model",
        s(&model),
        "--data",
        s(&missing),
        "-o",
        s(&out),
    ]));
    assert!(
        error.contains("missing.csv") && error.lines().count() == 1,
        "{error}"
    );
    assert!(!out.exists());
}
