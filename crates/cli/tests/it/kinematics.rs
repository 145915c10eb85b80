//! `gpcal robot`, `gpcal fk` and `gpcal ik` as a user runs them.

use std::path::Path;

use super::common::*;

fn reference_row(stem: &str) -> Vec<f64> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../kinematics/tests/fixtures")
        .join(format!("{stem}_fk.csv"));
    let text = std::fs::read_to_string(path).unwrap();
    text.lines()
        .nth(1)
        .unwrap()
        .split(',')
        .map(|v| v.parse().unwrap())
        .collect()
}

#[test]
fn fk_reproduces_the_reference_toolbox() {
    for stem in ["puma560", "ur10", "kr5"] {
        let row = reference_row(stem);
        let joints: Vec<String> = row[..6].iter().map(|v| v.to_string()).collect();
        let out = ok(&gpcal(&[
            "fk",
            "--robot",
            stem,
            "--joints",
            &joints.join(","),
        ]));
        let mut lines = out.lines();
        assert_eq!(
            lines.next().unwrap(),
            "q1_rad,q2_rad,q3_rad,q4_rad,q5_rad,q6_rad,x_m,y_m,z_m,roll_rad,pitch_rad,yaw_rad"
        );
        let values: Vec<f64> = lines
            .next()
            .unwrap()
            .split(',')
            .map(|v| v.parse().unwrap())
            .collect();
        for k in 0..3 {
            assert!((values[6 + k] - row[6 + k]).abs() < 1e-9, "{stem} axis {k}");
        }
    }
}

#[test]
fn ik_all_returns_poses_that_fk_confirms() {
    let fk = ok(&gpcal(&[
        "fk",
        "--robot",
        "irb140",
        "--joints",
        "10,20,-30,40,50,60",
        "--degrees",
        "--mm",
    ]));
    let pose = fk
        .lines()
        .nth(1)
        .unwrap()
        .split(',')
        .skip(6)
        .collect::<Vec<_>>()
        .join(",");
    let ik = ok(&gpcal(&[
        "ik",
        "--robot",
        "irb140",
        "--pose",
        &pose,
        "--degrees",
        "--mm",
        "--all",
    ]));
    let rows: Vec<&str> = ik.lines().skip(1).collect();
    assert!(!rows.is_empty() && rows.len() <= 8);
    let mut found = false;
    for row in rows {
        let cells: Vec<&str> = row.split(',').collect();
        assert_eq!(cells.len(), 1 + 6 + 6 + 2, "{row}");
        let q: Vec<f64> = cells[7..13].iter().map(|v| v.parse().unwrap()).collect();
        found |= q
            .iter()
            .zip([10.0, 20.0, -30.0, 40.0, 50.0, 60.0])
            .all(|(a, b)| (a - b).abs() < 1e-6);
        let back = ok(&gpcal(&[
            "fk",
            "--robot",
            "irb140",
            "--joints",
            &cells[7..13].join(","),
            "--degrees",
            "--mm",
        ]));
        let p: Vec<f64> = back
            .lines()
            .nth(1)
            .unwrap()
            .split(',')
            .skip(6)
            .map(|v| v.parse().unwrap())
            .collect();
        let want: Vec<f64> = pose.split(',').map(|v| v.parse().unwrap()).collect();
        for k in 0..3 {
            assert!((p[k] - want[k]).abs() < 1e-6, "{row}");
        }
    }
    assert!(found, "the original joints are among the solutions");
}

#[test]
fn unreachable_poses_get_an_error_row_and_others_still_solve() {
    let dir = std::env::temp_dir().join(format!("gpcal-ik-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let poses = dir.join("poses.csv");
    std::fs::write(
        &poses,
        "x,y,z,roll,pitch,yaw\n5,0,0,0,0,0\n0.4,0.1,0.5,3.1,0.2,0.1\n",
    )
    .unwrap();
    let out = ok(&gpcal(&[
        "ik",
        "--robot",
        "puma560",
        "--data",
        poses.to_str().unwrap(),
    ]));
    let lines: Vec<&str> = out.lines().collect();
    assert!(
        lines[1].starts_with("1,") && lines[1].contains("out of reach"),
        "{}",
        lines[1]
    );
    assert!(
        lines[2].starts_with("2,") && lines[2].ends_with(','),
        "{}",
        lines[2]
    );
}

#[test]
fn robot_files_round_trip_and_bad_ones_name_the_line() {
    let dir = std::env::temp_dir().join(format!("gpcal-robot-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("ur5.toml");
    let text = ok(&gpcal(&["robot", "show", "ur5"]));
    std::fs::write(&file, &text).unwrap();
    assert_eq!(ok(&gpcal(&["robot", "show", file.to_str().unwrap()])), text);
    let a = ok(&gpcal(&[
        "fk",
        "--robot",
        "ur5",
        "--joints",
        "0.1,0.2,0.3,0.4,0.5,0.6",
    ]));
    let b = ok(&gpcal(&[
        "fk",
        "--robot",
        file.to_str().unwrap(),
        "--joints",
        "0.1,0.2,0.3,0.4,0.5,0.6",
    ]));
    assert_eq!(a, b);

    std::fs::write(
        &file,
        text.replacen("direction = 1.0", "direction = 2.0", 1),
    )
    .unwrap();
    let run = gpcal(&["robot", "show", file.to_str().unwrap()]);
    assert!(!run.status.success());
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(
        stderr.contains("ur5.toml, line 4 (joint 1): `direction` must be 1 or -1"),
        "{stderr}"
    );

    let run = gpcal(&["fk", "--robot", "nosuchbot", "--joints", "0"]);
    assert!(String::from_utf8_lossy(&run.stderr).contains("neither a built-in robot"));
    let run = gpcal(&["fk", "--robot", "ur5", "--joints", "0,0,0"]);
    assert!(
        String::from_utf8_lossy(&run.stderr)
            .contains("--joints needs 6 comma-separated numbers, got 3")
    );
}

fn numbers(line: &str) -> Vec<f64> {
    line.split(',').filter_map(|c| c.parse().ok()).collect()
}

/// Units come from the header: a file in degrees and millimetres gives the
/// same poses as one in radians and metres, whatever the flags say, and each
/// command reads what the other wrote.
#[test]
fn files_are_read_in_the_units_their_headers_name() {
    let dir = scratch("units");
    let write = |name: &str, text: &str| std::fs::write(dir.join(name), text).unwrap();
    write(
        "rad.csv",
        "q1_rad,q2_rad,q3_rad,q4_rad,q5_rad,q6_rad\n0.5,0.3,-0.2,0.1,0.6,-0.4\n",
    );
    let d = |v: f64| v.to_degrees().to_string();
    write(
        "deg.csv",
        &format!(
            "q6_deg,q5_deg,q4_deg,q3_deg,q2_deg,q1_deg\n{},{},{},{},{},{}\n",
            d(-0.4),
            d(0.6),
            d(0.1),
            d(-0.2),
            d(0.3),
            d(0.5)
        ),
    );
    let fk = |file: &str, flags: &[&str]| {
        let path = dir.join(file);
        let mut args = vec!["fk", "--robot", "puma560", "--data", s(&path)];
        args.extend_from_slice(flags);
        ok(&gpcal(&args))
    };
    let rad = numbers(fk("rad.csv", &[]).lines().nth(1).unwrap());
    // The degrees file read without --degrees (its header says so) and with it.
    for flags in [&[][..], &["--degrees"][..]] {
        let out = fk("deg.csv", flags);
        let values = numbers(out.lines().nth(1).unwrap());
        let scale = if flags.is_empty() {
            1.0
        } else {
            180.0 / std::f64::consts::PI
        };
        for k in 0..6 {
            assert!((values[k] - rad[k] * scale).abs() < 1e-9, "{out}");
            assert!(
                (values[6 + k] - rad[6 + k] * if k < 3 { 1.0 } else { scale }).abs() < 1e-9,
                "{out}"
            );
        }
    }
    // fk's output (joints and pose, with units) is ik's input as it is.
    write("poses.csv", &fk("rad.csv", &["--mm", "--degrees"]));
    let ik = ok(&gpcal(&[
        "ik",
        "--robot",
        "puma560",
        "--data",
        s(&dir.join("poses.csv")),
        "--near",
        "0.5,0.3,-0.2,0.1,0.6,-0.4",
    ]));
    let solved = numbers(ik.lines().nth(1).unwrap());
    for k in 0..6 {
        assert!((solved[7 + k] - rad[k]).abs() < 1e-9, "{ik}");
    }
    // And ik's output (a text column included) is fk's input.
    write("solved.csv", &ik);
    let again = numbers(fk("solved.csv", &[]).lines().nth(1).unwrap());
    for k in 0..12 {
        assert!((again[k] - rad[k]).abs() < 1e-9);
    }
}

/// Prismatic joints are lengths: --mm scales them, --degrees does not.
#[test]
fn prismatic_joints_take_length_units() {
    let dir = scratch("prismatic");
    let robot = dir.join("slide.toml");
    std::fs::write(
        &robot,
        "name = \"slide\"\n[[joint]]\nname = \"z\"\ntype = \"prismatic\"\noffset = 0.0\nlimits = [0.0, 0.5]\n\
         origin = { xyz = [0.0, 0.0, 0.1], rpy = [0.0, 0.0, 0.0], axis = [0.0, 0.0, 1.0] }\n\
         [[joint]]\nname = \"r\"\ntype = \"revolute\"\noffset = 0.0\nlimits = [-3.0, 3.0]\n\
         dh = { d = 0.0, a = 0.3, alpha = 0.0 }\n",
    )
    .unwrap();
    let z = |flags: &[&str], joints: &str| {
        let mut args = vec!["fk", "--robot", s(&robot), "--joints", joints];
        args.extend_from_slice(flags);
        let out = ok(&gpcal(&args));
        (
            out.lines().next().unwrap().to_string(),
            numbers(out.lines().nth(1).unwrap()),
        )
    };
    let (header, v) = z(&["--mm", "--degrees"], "250,90");
    assert_eq!(
        header,
        "q1_mm,q2_deg,x_mm,y_mm,z_mm,roll_deg,pitch_deg,yaw_deg"
    );
    assert!(
        (v[4] - 350.0).abs() < 1e-9 && (v[3] - 300.0).abs() < 1e-9,
        "{v:?}"
    );
    let (header, v) = z(&["--degrees"], "0.25,90");
    assert!(header.starts_with("q1_m,q2_deg"), "{header}");
    assert!((v[4] - 0.35).abs() < 1e-12, "{v:?}");
}
