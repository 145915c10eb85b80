//! Bad and unusual input, class by class, for every command: each case must
//! end with exit status 1 and one `error:` line that names the problem, no
//! panic, and the case's folder exactly as it was (inputs unchanged, nothing
//! written).

use std::collections::BTreeMap;
use std::path::Path;
use std::sync::OnceLock;

use super::common::*;

/// One bad input: the files of its folder, the command, what the error says.
struct Case {
    name: &'static str,
    files: Vec<(String, Vec<u8>)>,
    args: Vec<String>,
    expect: &'static str,
}

fn case(name: &'static str, files: &[(&str, &[u8])], args: &str, expect: &'static str) -> Case {
    Case {
        name,
        files: files
            .iter()
            .map(|(n, b)| (n.to_string(), b.to_vec()))
            .collect(),
        args: args.split_whitespace().map(String::from).collect(),
        expect,
    }
}

/// Every file below `dir` with its bytes (symlinks as their target text).
fn snapshot(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    let mut files = BTreeMap::new();
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        let meta = std::fs::symlink_metadata(&path).unwrap();
        let bytes = if meta.file_type().is_symlink() {
            std::fs::read_link(&path)
                .unwrap()
                .to_string_lossy()
                .as_bytes()
                .to_vec()
        } else if meta.is_dir() {
            snapshot(&path)
                .into_keys()
                .collect::<Vec<_>>()
                .join("/")
                .into_bytes()
        } else {
            std::fs::read(&path).unwrap()
        };
        files.insert(name, bytes);
    }
    files
}

fn check(case: &Case) {
    let dir = scratch(&format!("bad-{}", case.name));
    for (name, bytes) in &case.files {
        if let Some(target) = name.strip_prefix("link:") {
            let (link, to) = target.split_once("->").unwrap();
            std::os::unix::fs::symlink(to, dir.join(link)).unwrap();
        } else {
            std::fs::write(dir.join(name), bytes).unwrap();
        }
    }
    let before = snapshot(&dir);
    let args: Vec<&str> = case.args.iter().map(String::as_str).collect();
    let run = gpcal_in(&dir, &args);
    let stderr = String::from_utf8_lossy(&run.stderr);
    let context = format!(
        "case `{}` (gpcal {}):\n{stderr}",
        case.name,
        case.args.join(" ")
    );
    assert_eq!(run.status.code(), Some(1), "{context}");
    assert!(!stderr.contains("panicked"), "{context}");
    let errors: Vec<&str> = stderr
        .lines()
        .filter(|l| l.starts_with("error: "))
        .collect();
    assert_eq!(errors.len(), 1, "one error line: {context}");
    assert!(
        errors[0].contains(case.expect),
        "expected `{}`: {context}",
        case.expect
    );
    assert!(errors[0].len() < 400, "a readable line: {context}");
    assert_eq!(snapshot(&dir), before, "the folder is unchanged: {context}");
    let _ = std::fs::remove_dir_all(&dir);
}

fn run_all(cases: &[Case]) {
    let mut names: Vec<&str> = cases.iter().map(|c| c.name).collect();
    names.sort_unstable();
    names.dedup();
    assert_eq!(names.len(), cases.len(), "case names are distinct");
    for c in cases {
        check(c);
    }
}

fn demo(name: &str) -> Vec<u8> {
    std::fs::read(workspace().join("data").join(name)).unwrap()
}

/// The demo measurements with their first data row's `column` set to `value`.
fn demo_with(column: &str, value: &str) -> Vec<u8> {
    let text = String::from_utf8(demo("puma560-measurements.csv")).unwrap();
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    let k = lines[0].split(',').position(|c| c == column).unwrap();
    let mut cells: Vec<String> = lines[1].split(',').map(String::from).collect();
    cells[k] = value.to_string();
    lines[1] = cells.join(",");
    (lines.join("\n") + "\n").into_bytes()
}

/// A calibration model of the demo data (parametric: quick) and a regression model.
fn models() -> &'static (Vec<u8>, Vec<u8>) {
    static MODELS: OnceLock<(Vec<u8>, Vec<u8>)> = OnceLock::new();
    MODELS.get_or_init(|| {
        let dir = scratch("bad-models");
        let data = workspace().join("data/puma560-measurements.csv");
        let koza = workspace().join("data/koza1.csv");
        let (calibration, regression) = (dir.join("cal.json"), dir.join("reg.json"));
        gpcal_ok(&[
            "calibrate",
            "--robot",
            "puma560",
            "--data",
            s(&data),
            "--method",
            "parametric",
            "-o",
            s(&calibration),
        ]);
        gpcal_ok(&[
            "regress",
            "--data",
            s(&koza),
            "--target",
            "y",
            "--population",
            "50",
            "--generations",
            "2",
            "--quiet",
            "-o",
            s(&regression),
        ]);
        (
            std::fs::read(calibration).unwrap(),
            std::fs::read(regression).unwrap(),
        )
    })
}

/// The calibration model with `from` replaced by `to` (once) in its text.
fn model_with(from: &str, to: &str) -> Vec<u8> {
    let text = String::from_utf8(models().0.clone()).unwrap();
    assert!(text.contains(from), "the model holds `{from}`");
    text.replacen(from, to, 1).into_bytes()
}

const KOZA_TEXT: &[u8] = b"x,y\n0.1,0.2\n0.3,0.4\n0.5,0.6\n0.7,0.9\n";

#[test]
fn sizes_and_counts_beyond_reason_are_refused_before_any_allocation() {
    let koza = demo("koza1.csv");
    run_all(&[
        case(
            "time-limit-regress",
            &[("k.csv", &koza)],
            "regress --data k.csv --target y --time-limit 1e300",
            "beyond what a clock can count",
        ),
        case(
            "time-limit-zero",
            &[("k.csv", &koza)],
            "regress --data k.csv --target y --time-limit 0",
            "--time-limit must be a number of seconds above 0",
        ),
        case(
            "time-limit-calibrate",
            &[],
            "calibrate --robot puma560 --data m.csv --time-limit 1e300",
            "beyond what a clock can count",
        ),
        case(
            "bench-rows-zero",
            &[],
            "bench vm --rows 0",
            "--rows must be at least 1",
        ),
        case(
            "bench-vars-zero",
            &[],
            "bench vm --vars 0",
            "--vars must be at least 1",
        ),
        case(
            "bench-count-zero",
            &[],
            "bench vm --count 0",
            "--count must be at least 1",
        ),
        case(
            "bench-rows-huge",
            &[],
            "bench vm --rows 100000000000",
            "needs",
        ),
        case(
            "bench-vars-huge",
            &[],
            "bench vm --vars 100000000",
            "GiB of memory",
        ),
        case(
            "simulate-poses-huge",
            &[],
            "simulate --robot puma560 --poses 100000000000 -o s.csv",
            "GiB of memory",
        ),
        case(
            "simulate-poses-zero",
            &[],
            "simulate --robot puma560 --poses 0 -o s.csv",
            "--poses must be at least 1",
        ),
        case(
            "threads-regress",
            &[("k.csv", &koza)],
            "regress --data k.csv --target y --threads 100000000",
            "far beyond this machine",
        ),
        case(
            "threads-bench",
            &[],
            "bench vm --threads 100000000",
            "far beyond this machine",
        ),
        case(
            "max-evaluations-zero",
            &[("k.csv", &koza)],
            "regress --data k.csv --target y --max-evaluations 0",
            "below the population size 1000",
        ),
        case(
            "nested-powers",
            &[
                ("x.csv", b"x\n1\n"),
                (
                    "p.txt",
                    b"((((((((((((((x)^15)^15)^15)^15)^15)^15)^15)^15)^15)^15)^15)^15)^15)^15\n",
                ),
            ],
            "eval --programs p.txt --data x.csv",
            "expands to more than 65535 instructions",
        ),
    ]);
}

#[test]
fn absurd_values_are_refused_where_they_are_read() {
    let big_link = String::from_utf8(ok(&gpcal(&["robot", "show", "puma560"])).into_bytes())
        .unwrap()
        .replacen("a = 0.4318", "a = 1e300", 1);
    run_all(&[
        case(
            "position-1e300",
            &[("m.csv", &demo_with("x_m", "1e300"))],
            "calibrate --robot puma560 --data m.csv",
            "line 2, column `x_m`: position 1e300 m is beyond 1000 m",
        ),
        case(
            "link-1e300",
            &[
                ("r.toml", big_link.as_bytes()),
                ("m.csv", &demo("puma560-measurements.csv")),
            ],
            "calibrate --robot r.toml --data m.csv",
            "`dh.a` is 1e300 m, beyond 1000 m",
        ),
        case(
            "noise-1e300",
            &[],
            "simulate --robot puma560 --noise-mm 1e300 -o s.csv",
            "--noise-mm: must be a number from 0 to 100",
        ),
        case(
            "backlash-negative",
            &[],
            "simulate --robot puma560 --errors backlash --backlash-deg=-0.1 -o s.csv",
            "--backlash-deg: must be a number from 0 to 5",
        ),
        case(
            "spread-below-one",
            &[],
            "simulate --robot puma560 --compliance-spread 0.5 -o s.csv",
            "--compliance-spread: is a factor of 1 or more, got 0.5",
        ),
        case(
            "gear-order-zero",
            &[],
            "simulate --robot puma560 --gear-max-order 0 -o s.csv",
            "--gear-max-order: must be 1 to 64, got 0",
        ),
        case(
            "std-zero",
            &[("m.csv", &demo_with("std_y_m", "0"))],
            "calibrate --robot puma560 --data m.csv",
            "line 2, column `std_y_m`: standard deviation 0 m must be positive",
        ),
        case(
            "std-negative",
            &[("m.csv", &demo_with("std_y_m", "-1e-5"))],
            "calibrate --robot puma560 --data m.csv",
            "must be positive",
        ),
        case(
            "marker-far",
            &[("m.csv", &demo("puma560-measurements.csv"))],
            "calibrate --robot puma560 --data m.csv --marker-mm 0,0,1e9",
            "beyond 10 m from the flange",
        ),
        case(
            "f32-out-of-range",
            &[("k.csv", b"x,y\n1,2\n2,1e39\n3,4\n")],
            "regress --data k.csv --target y --precision f32",
            "line 3, column `y`: `1e39` is beyond f32's range",
        ),
    ]);
}

#[test]
fn degenerate_data_is_refused_with_the_reason() {
    let demo_text = String::from_utf8(demo("puma560-measurements.csv")).unwrap();
    let row = demo_text.lines().nth(1).unwrap();
    let identical = format!(
        "{}\n{}",
        demo_text.lines().next().unwrap(),
        format!("{row}\n").repeat(60)
    );
    let koza = demo("koza1.csv");
    run_all(&[
        case(
            "identical-poses",
            &[("m.csv", identical.as_bytes())],
            "calibrate --robot puma560 --data m.csv",
            "1 distinct joint configuration(s) among",
        ),
        case(
            "holdout-too-small",
            &[("m.csv", &demo("puma560-measurements.csv"))],
            "calibrate --robot puma560 --data m.csv --holdout 0.001",
            "--holdout: 0.001 of 300 poses holds out none",
        ),
        case(
            "constant-target",
            &[("k.csv", b"x,y\n1,2\n2,2\n3,2\n")],
            "regress --data k.csv --target y",
            "is constant on the training rows",
        ),
        case(
            "train-test-overlap",
            &[("k.csv", &koza)],
            "regress --data k.csv --target y --train-rows 0:200 --test-rows 0:50",
            "overlap",
        ),
        case(
            "holdout-none",
            &[("k.csv", KOZA_TEXT)],
            "regress --data k.csv --target y --holdout 0.01",
            "holds out no row",
        ),
    ]);
}

#[test]
fn columns_are_read_by_name_and_unit_never_silently_by_position() {
    let poses = b"x_m,y_m,z_m,roll_rad,pitch_rad,yaw_rad\n0.4,0.1,0.8,0,0,0\n";
    let joints = b"q1_rad,q2_rad,q3_rad,q4_rad,q5_rad,q6_rad\n0,0,0,0,0,0\n";
    run_all(&[
        case("fk-of-poses", &[("p.csv", poses)], "fk --robot puma560 --data p.csv", "no joint columns by name"),
        case("ik-of-joints", &[("q.csv", joints)], "ik --robot puma560 --data q.csv", "no pose columns by name"),
        case("simulate-targets-of-joints", &[("q.csv", joints)], "simulate --robot puma560 --targets q.csv -o s.csv", "no pose columns by name"),
        case("fk-missing-q3", &[("q.csv", b"q1,q2,q4,q5,q6\n0,0,0,0,0\n")], "fk --robot puma560 --data q.csv", "no column for joint 3 (`q3_rad`)"),
        case("fk-length-unit-on-revolute", &[("q.csv", b"q1_mm,q2,q3,q4,q5,q6\n0,0,0,0,0,0\n")], "fk --robot puma560 --data q.csv", "`q1_mm` is in a length unit, but joint 1 (revolute) is an angle"),
        case("ik-missing-yaw", &[("p.csv", b"x,y,z,roll,pitch\n1,2,3,4,5\n")], "ik --robot puma560 --data p.csv", "no column `yaw_rad`"),
        case("positional-x1-with-header", &[("d.csv", b"x,y\n1,2\n"), ("p.txt", b"x1 + 1\n")], "eval --programs p.txt --data d.csv", "unknown variable `x1` (known: x, y)"),
        case("positional-x0-with-header", &[("d.csv", b"x1,x2,y\n1,2,3\n"), ("p.txt", b"x0\n")], "eval --programs p.txt --data d.csv", "unknown variable `x0`"),
        case("text-column-read", &[("d.csv", b"id,x\nA,1\nB,2\n"), ("p.txt", b"id + x\n")], "eval --programs p.txt --data d.csv", "line 2, column `id`: `A` is not a number"),
        case("measurement-bare-unit", &[("m.csv", b"q1,q2_rad,q3_rad,q4_rad,q5_rad,q6_rad,x_m,y_m,z_m\n0,0,0,0,0,0,2,3,4\n")], "calibrate --robot puma560 --data m.csv", "column `q1` has no unit"),
        case("measurement-missing-joint", &[("m.csv", b"q1_rad,x_m,y_m,z_m\n1,2,3,4\n")], "calibrate --robot puma560 --data m.csv", "no column for joint 2 of 6 (`q2_rad` or `q2_deg`)"),
        case("measurement-q7", &[("m.csv", b"q1_rad,q2_rad,q3_rad,q4_rad,q5_rad,q6_rad,q7_rad,x_m,y_m,z_m\n0,0,0,0,0,0,0,1,2,3\n")], "calibrate --robot puma560 --data m.csv", "7 joint columns but robot `Puma 560` has 6"),
    ]);
}

#[test]
fn files_of_other_robots_or_missing_columns_are_refused() {
    let m = demo("puma560-measurements.csv");
    let no_temperature: Vec<u8> = String::from_utf8(m.clone())
        .unwrap()
        .lines()
        .map(|l| l.rsplit_once(',').unwrap().0.to_string() + "\n")
        .collect::<String>()
        .into_bytes();
    let irb_truth = {
        let dir = scratch("bad-irb-truth");
        let truth = dir.join("t.toml");
        gpcal_ok(&[
            "simulate",
            "--robot",
            "irb120",
            "--poses",
            "20",
            "--save-truth",
            s(&truth),
            "-o",
            s(&dir.join("x.csv")),
        ]);
        std::fs::read(truth).unwrap()
    };
    run_all(&[
        case(
            "validate-lacks-extra",
            &[("m.csv", &m), ("v.csv", &no_temperature)],
            "calibrate --robot puma560 --data m.csv --validate v.csv",
            "the model reads column `temperature_c`, which the measurements lack",
        ),
        case(
            "truth-of-another-robot",
            &[("m.csv", &m), ("t.toml", &irb_truth)],
            "calibrate --robot puma560 --data m.csv --truth t.toml --method nominal",
            "is a twin of `ABB IRB 120`, not of the robot given",
        ),
        case(
            "evaluate-truth-of-another-robot",
            &[
                ("cal.json", &models().0),
                ("m.csv", &m),
                ("t.toml", &irb_truth),
            ],
            "evaluate --model cal.json --data m.csv --truth t.toml",
            "t.toml is a twin of `ABB IRB 120`, not of the robot given",
        ),
        case(
            "evaluate-missing-truth",
            &[("cal.json", &models().0), ("v.csv", &no_temperature)],
            "evaluate --model cal.json --data v.csv --truth nothing.toml",
            "cannot read nothing.toml",
        ),
    ]);
}

#[test]
fn robot_descriptions_follow_one_set_of_rules_in_toml_and_urdf() {
    let toml = String::from_utf8(ok(&gpcal(&["robot", "show", "puma560"])).into_bytes()).unwrap();
    let urdf = String::from_utf8(ok(&gpcal(&["robot", "show", "puma560", "--urdf"])).into_bytes())
        .unwrap();
    let first_joint = urdf.find("<joint ").unwrap();
    let origin =
        first_joint + urdf[first_joint..].find("<origin xyz=\"").unwrap() + "<origin xyz=\"".len();
    let mut nan_urdf = urdf.clone();
    let end = origin + nan_urdf[origin..].find(' ').unwrap();
    nan_urdf.replace_range(origin..end, "nan");
    // A NaN in a link's inertial, on a link no joint moves: still a bad file.
    let mut nan_inertial = urdf.clone();
    let at = nan_inertial.find("<origin xyz=\"").unwrap() + "<origin xyz=\"".len();
    let to = at + nan_inertial[at..].find(' ').unwrap();
    nan_inertial.replace_range(at..to, "nan");
    let cycle = b"<robot name=\"c\"><link name=\"base\"/><link name=\"a\"/><link name=\"b\"/>\
        <joint name=\"j1\" type=\"revolute\"><parent link=\"base\"/><child link=\"a\"/><axis xyz=\"0 0 1\"/><limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/></joint>\
        <joint name=\"j2\" type=\"revolute\"><parent link=\"a\"/><child link=\"b\"/><axis xyz=\"0 0 1\"/><limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/></joint>\
        <joint name=\"j3\" type=\"revolute\"><parent link=\"b\"/><child link=\"a\"/><axis xyz=\"0 0 1\"/><limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/></joint></robot>";
    let three_limits = toml.replacen("limits = [", "limits = [1.0, ", 1);
    let nan_toml = toml.replacen("d = 0.67183", "d = nan", 1);
    run_all(&[
        case(
            "urdf-cycle",
            &[("c.urdf", cycle)],
            "robot show c.urdf",
            "not a tree",
        ),
        case(
            "urdf-nan",
            &[("r.urdf", nan_urdf.as_bytes())],
            "fk --robot r.urdf --joints 0,0,0,0,0,0",
            "has NaN, not a finite number",
        ),
        case(
            "urdf-inertial-nan",
            &[("r.urdf", nan_inertial.as_bytes())],
            "fk --robot r.urdf --joints 0,0,0,0,0,0",
            "link `base_link`: inertial: ",
        ),
        case(
            "toml-nan",
            &[("r.toml", nan_toml.as_bytes())],
            "fk --robot r.toml --joints 0,0,0,0,0,0",
            "`dh.d` is NaN, not a finite number",
        ),
        case(
            "toml-three-limits",
            &[("r.toml", three_limits.as_bytes())],
            "robot show r.toml",
            "`limits` needs 2 numbers, found 3",
        ),
        case(
            "toml-syntax-one-line",
            &[("r.toml", b"name = [\n")],
            "robot show r.toml",
            "r.toml: line 1",
        ),
    ]);
}

#[test]
fn damaged_model_files_are_refused_by_every_command_that_reads_them() {
    let targets = b"x_m,y_m,z_m,roll_rad,pitch_rad,yaw_rad\n0.4,0.1,0.8,0,0,0\n";
    let m = demo("puma560-measurements.csv");
    let absurd = model_with("a = 0.4318", "a = 1e300");
    let string_version = model_with("\"version\": 4", "\"version\": \"4\"");
    let five_joints = {
        let text = String::from_utf8(models().0.clone()).unwrap();
        let value: serde_json::Value = serde_json::from_str(&text).unwrap();
        let robot = value["robot"].as_str().unwrap();
        let last = robot.rfind("[[joint]]").unwrap();
        let mut v = value.clone();
        v["robot"] = serde_json::Value::String(robot[..last].to_string());
        serde_json::to_vec_pretty(&v).unwrap()
    };
    // A marker 50 m from the flange: no registration a measurement gives.
    let far_marker = {
        let text = String::from_utf8(models().0.clone()).unwrap();
        let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
        v["registration"]["marker"]["xyz"][0] = serde_json::json!(50.0);
        serde_json::to_vec_pretty(&v).unwrap()
    };
    let regression = String::from_utf8(models().1.clone()).unwrap();
    let bad_slope = regression.replacen("\"slope\": ", "\"slope\": 1e999, \"x\": ", 1);
    run_all(&[
        case(
            "evaluate-absurd-model",
            &[("cal.json", &absurd), ("m.csv", &m)],
            "evaluate --model cal.json --data m.csv",
            "beyond 1000 m",
        ),
        case(
            "apply-absurd-model",
            &[("cal.json", &absurd), ("t.csv", targets)],
            "apply --model cal.json --targets t.csv -o q.csv",
            "beyond 1000 m",
        ),
        case(
            "export-absurd-model",
            &[("cal.json", &absurd)],
            "export --model cal.json --lang c",
            "beyond 1000 m",
        ),
        case(
            "model-version-string",
            &[("cal.json", &string_version), ("m.csv", &m)],
            "evaluate --model cal.json --data m.csv",
            "`version` is \"4\"",
        ),
        case(
            "model-marker-out-of-reach",
            &[("cal.json", &far_marker), ("t.csv", targets)],
            "apply --model cal.json --targets t.csv -o q.csv",
            "beyond any measurement's reach",
        ),
        case(
            "model-five-and-six-joints",
            &[("cal.json", &five_joints), ("m.csv", &m)],
            "evaluate --model cal.json --data m.csv",
            "the parts of the file disagree",
        ),
        case(
            "predict-bad-slope",
            &[("r.json", bad_slope.as_bytes()), ("k.csv", KOZA_TEXT)],
            "predict --model r.json --data k.csv",
            "r.json",
        ),
        case(
            "predict-missing-input",
            &[("r.json", regression.as_bytes()), ("k.csv", b"z,y\n1,2\n")],
            "predict --model r.json --data k.csv",
            "r.json reads column `x`",
        ),
        case(
            "predict-version",
            &[
                (
                    "r.json",
                    regression
                        .replacen("\"version\": 1", "\"version\": 9", 1)
                        .as_bytes(),
                ),
                ("k.csv", KOZA_TEXT),
            ],
            "predict --model r.json --data k.csv",
            "`version` is 9",
        ),
    ]);
}

#[test]
fn no_solution_is_an_error_not_a_success() {
    run_all(&[
        case(
            "ik-pose-unreachable",
            &[],
            "ik --robot puma560 --pose 10,0,0,0,0,0",
            "--pose: no solution: target is out of reach",
        ),
        case(
            "ik-data-none-solved",
            &[(
                "p.csv",
                b"x_m,y_m,z_m,roll_rad,pitch_rad,yaw_rad\n10,0,0,0,0,0\n20,0,0,0,0,0\n",
            )],
            "ik --robot puma560 --data p.csv -o q.csv",
            "no pose of p.csv has a solution",
        ),
    ]);
}

#[test]
fn outputs_that_are_inputs_or_each_other_are_refused_before_any_work() {
    let koza = demo("koza1.csv");
    let m = demo("puma560-measurements.csv");
    let toml = ok(&gpcal(&["robot", "show", "puma560"])).into_bytes();
    let ipa = b"shoulder_pan_joint;shoulder_lift_joint;elbow_joint;wrist_1_joint;wrist_2_joint;wrist_3_joint;measurement_temperature;measurement_x;measurement_y;measurement_z\n0;0;0;0;0;0;20;1;2;3\n";
    let (calibration, _) = models();
    run_all(&[
        case(
            "regress-over-data",
            &[("k.csv", &koza)],
            "regress --data k.csv --target y -o k.csv",
            "--output k.csv is the same file as --data k.csv",
        ),
        case(
            "regress-over-data-dot",
            &[("k.csv", &koza)],
            "regress --data k.csv --target y -o ./k.csv",
            "refusing to overwrite an input",
        ),
        case(
            "regress-checkpoint-over-data",
            &[("k.csv", &koza)],
            "regress --data k.csv --target y --checkpoint k.csv",
            "--checkpoint k.csv is the same file as --data",
        ),
        case(
            "regress-report-is-output",
            &[("k.csv", &koza)],
            "regress --data k.csv --target y -o x.json --report x.json",
            "are the same file",
        ),
        case(
            "regress-over-symlinked-data",
            &[("k.csv", &koza), ("link:l.csv->k.csv", b"")],
            "regress --data k.csv --target y -o l.csv",
            "refusing to overwrite an input",
        ),
        case(
            "import-over-source",
            &[("f.csv", ipa)],
            "import ipa f.csv -o f.csv",
            "refusing to overwrite an input",
        ),
        case(
            "apply-over-model",
            &[("m.json", calibration)],
            "apply --model m.json --targets t.csv -o m.json",
            "refusing to overwrite an input",
        ),
        case(
            "calibrate-robot-out-over-robot",
            &[("r.toml", &toml), ("m.csv", &m)],
            "calibrate --robot r.toml --data m.csv --robot-out r.toml",
            "refusing to overwrite an input",
        ),
        case(
            "calibrate-report-is-output",
            &[("m.csv", &m)],
            "calibrate --robot puma560 --data m.csv --report x.json -o x.json",
            "are the same file",
        ),
        case(
            "simulate-truth-is-output",
            &[],
            "simulate --robot puma560 --save-truth s.csv -o s.csv",
            "are the same file",
        ),
        case(
            "eval-over-programs",
            &[("k.csv", &koza), ("p.txt", b"x\n")],
            "eval --programs p.txt --data k.csv -o p.txt",
            "refusing to overwrite an input",
        ),
        case(
            "fk-over-data",
            &[("q.csv", b"q1,q2,q3,q4,q5,q6\n0,0,0,0,0,0\n")],
            "fk --robot puma560 --data q.csv -o q.csv",
            "refusing to overwrite an input",
        ),
        case(
            "output-is-a-directory",
            &[("k.csv", &koza)],
            "regress --data k.csv --target y -o .",
            "is a directory",
        ),
    ]);
}

#[test]
fn messages_say_the_cause_once_and_briefly() {
    let long_cell = format!(
        "x,y\n1,2\n{},3\n",
        "9".repeat(20 << 20).replacen('9', "a", 1)
    );
    run_all(&[
        case(
            "duplicate-header",
            &[("d.csv", b"x,x\n1,2\n"), ("p.txt", b"x\n")],
            "eval --programs p.txt --data d.csv",
            "column name `x` appears twice (positions 1 and 2)",
        ),
        case(
            "long-cell",
            &[("d.csv", long_cell.as_bytes()), ("p.txt", b"x\n")],
            "eval --programs p.txt --data d.csv",
            "(20971520 bytes)",
        ),
        case(
            "blank-lines-keep-line-numbers",
            &[("d.csv", b"x,y\n1,2\n\n\n3,oops\n"), ("p.txt", b"y\n")],
            "eval --programs p.txt --data d.csv",
            "d.csv, line 5, column `y`: `oops` is not a number",
        ),
        case(
            "cr-only-bad-cell",
            &[("d.csv", b"x,y\r1,2\r3,oops\r"), ("p.txt", b"y\n")],
            "eval --programs p.txt --data d.csv",
            "line 3, column `y`",
        ),
        case(
            "empty-cell",
            &[("d.csv", b"x,y\n1,\n"), ("p.txt", b"y\n")],
            "eval --programs p.txt --data d.csv",
            "line 2, column `y`: the cell is empty",
        ),
    ]);
    // The duplicate's cause is said once, not once per layer of the error.
    let dir = scratch("bad-duplicate-once");
    std::fs::write(dir.join("d.csv"), "x,x\n1,2\n").unwrap();
    std::fs::write(dir.join("p.txt"), "x\n").unwrap();
    let stderr = fails(&gpcal_in(
        &dir,
        &["eval", "--programs", "p.txt", "--data", "d.csv"],
    ));
    assert_eq!(stderr.matches("appears twice").count(), 1, "{stderr}");
}

/// Files that are unusual but valid read as they should.
#[test]
fn spreadsheet_exports_and_own_outputs_read_back() {
    let dir = scratch("bad-valid-unusual");
    let write = |name: &str, bytes: &[u8]| std::fs::write(dir.join(name), bytes).unwrap();
    // A byte-order mark, CRLF, an unused text column, quoted names.
    write("bom.csv", b"\xEF\xBB\xBFid,\"x\",y\r\nA,1,2\r\nB,3,4\r\n");
    write("p.txt", b"x * 2\naq(x, 1)\n");
    let out = ok(&gpcal_in(
        &dir,
        &[
            "eval",
            "--programs",
            "p.txt",
            "--data",
            "bom.csv",
            "-o",
            "e.csv",
        ],
    ));
    assert!(out.is_empty());
    let e = std::fs::read_to_string(dir.join("e.csv")).unwrap();
    assert!(e.starts_with("x * 2,\"aq(x, 1)\"\n2,"), "{e}");
    // gpcal reads its own output: the quoted header names programs, which
    // print in backquotes where they are not plain names.
    write("q.txt", b"`aq(x, 1)` + `x * 2`\n");
    let back = ok(&gpcal_in(
        &dir,
        &["eval", "--programs", "q.txt", "--data", "e.csv"],
    ));
    let values: Vec<f64> = back.lines().skip(1).map(|l| l.parse().unwrap()).collect();
    assert!(
        (values[0] - (2.0 + 1.0 / 2f64.sqrt())).abs() < 1e-12,
        "{back}"
    );
    // Lines ending in a lone carriage return.
    write("cr.csv", b"x,y\r1,2\r3,4\r");
    let cr = ok(&gpcal_in(
        &dir,
        &["eval", "--programs", "p.txt", "--data", "cr.csv"],
    ));
    assert_eq!(cr.lines().count(), 3, "{cr}");
}
