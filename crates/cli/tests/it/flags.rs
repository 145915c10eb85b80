//! Flags every command shares: `--threads` bounds all of a command's
//! parallel work and never changes its result; `--quiet` silences progress
//! and notes but never a warning or an error.

use super::common::*;

const COMMANDS: [&[&str]; 15] = [
    &["eval"],
    &["regress"],
    &["predict"],
    &["bench", "vm"],
    &["bench", "run"],
    &["robot", "list"],
    &["fk"],
    &["ik"],
    &["simulate"],
    &["plan"],
    &["import", "ipa"],
    &["calibrate"],
    &["evaluate"],
    &["apply"],
    &["export"],
];

#[test]
fn every_command_takes_threads_and_quiet() {
    for command in COMMANDS {
        let mut args = command.to_vec();
        args.push("--help");
        let run = gpcal(&args);
        let help = String::from_utf8_lossy(&run.stdout);
        if !run.status.success() {
            // A subcommand name this build does not have is a test to fix.
            panic!("{args:?}: {}", String::from_utf8_lossy(&run.stderr));
        }
        assert!(
            help.contains("--threads <THREADS>") && help.contains("--quiet"),
            "{args:?}:\n{help}"
        );
    }
}

#[test]
fn threads_change_nothing_in_fk_and_ik_over_files() {
    let d = scratch("flags-threads");
    let (joints, poses) = (d.join("q.csv"), d.join("poses.csv"));
    let mut csv = String::from("q1,q2,q3,q4,q5,q6\n");
    for i in 0..400 {
        let t = i as f64 * 0.01;
        csv += &format!(
            "{},{},{},{},{},{}\n",
            t.sin(),
            0.3 + 0.2 * t.cos(),
            -0.5 + 0.1 * t,
            0.2,
            0.4 - 0.05 * t,
            t
        );
    }
    std::fs::write(&joints, csv).unwrap();
    let fk = |threads: &str| {
        ok(&gpcal(&[
            "fk",
            "--robot",
            "puma560",
            "--data",
            s(&joints),
            "--threads",
            threads,
        ]))
    };
    let one = fk("1");
    assert_eq!(one, fk("2"));
    assert_eq!(one.lines().count(), 401);
    // The poses fk wrote, back through ik on one and two threads.
    let pose_csv: String = one
        .lines()
        .map(|l| l.split(',').skip(6).collect::<Vec<_>>().join(",") + "\n")
        .collect();
    std::fs::write(&poses, pose_csv).unwrap();
    let ik = |threads: &str| {
        ok(&gpcal(&[
            "--threads",
            threads,
            "ik",
            "--robot",
            "puma560",
            "--data",
            s(&poses),
            "--all",
        ]))
    };
    assert_eq!(ik("1"), ik("2"));
}

#[test]
fn quiet_silences_notes_but_not_warnings_or_errors() {
    let d = scratch("flags-quiet");
    let out = d.join("m.csv");
    let simulate = |quiet: bool| {
        let mut args = vec![
            "simulate",
            "--robot",
            "puma560",
            "--poses",
            "20",
            "-o",
            s(&out),
        ];
        if quiet {
            args.push("--quiet");
        }
        let run = gpcal(&args);
        assert!(run.status.success());
        String::from_utf8_lossy(&run.stderr).to_string()
    };
    assert!(simulate(false).contains("simulated 20 poses"));
    assert_eq!(simulate(true), "");
    // A pose out of reach: the warning that the answer is partial stays.
    let poses = d.join("far.csv");
    std::fs::write(
        &poses,
        "x,y,z,roll,pitch,yaw\n0.53059,-0.09757,1.21860,0.04031,-0.20372,0.28796\n9,9,9,0,0,0\n",
    )
    .unwrap();
    let run = gpcal(&["ik", "--robot", "puma560", "--data", s(&poses), "--quiet"]);
    assert!(run.status.success());
    assert!(
        String::from_utf8_lossy(&run.stderr).contains("warning: 1 of 2 pose(s) had no solution")
    );
    let failed = fails(&gpcal(&[
        "fk",
        "--robot",
        "nosuchrobot",
        "--joints",
        "0",
        "--quiet",
    ]));
    assert!(failed.starts_with("error:"), "{failed}");
}
