//! Where output goes: a closed pipe ends quietly, a full disk is an error, a
//! device or a symlink is written through (never replaced), and a run that
//! fails leaves every file as it was.

use std::io::Read;
use std::process::{Command, Stdio};

use super::common::*;

fn command(args: &[&str]) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_gpcal"));
    c.args(args);
    c
}

/// Runs `command` with its standard output a pipe that `read` reads from and
/// then closes; the exit status and standard error.
fn with_reader(
    mut command: Command,
    read: impl FnOnce(&mut std::process::ChildStdout),
) -> (std::process::ExitStatus, String) {
    let mut child = command
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut out = child.stdout.take().unwrap();
    read(&mut out);
    drop(out);
    let mut stderr = String::new();
    let mut err = child.stderr.take().unwrap();
    err.read_to_string(&mut stderr).unwrap();
    (child.wait().unwrap(), stderr)
}

#[test]
fn a_closed_pipe_ends_quietly_and_a_full_disk_is_an_error() {
    for args in [
        vec!["robot", "list"],
        vec!["robot", "show", "puma560"],
        vec![
            "bench",
            "vm",
            "--rows",
            "64",
            "--count",
            "10",
            "--repeats",
            "1",
        ],
        vec!["fk", "--robot", "puma560", "--joints", "0,0,0,0,0,0"],
    ] {
        // Reader gone before gpcal writes: exit 0 (or SIGPIPE), nothing on stderr.
        let (status, stderr) = with_reader(command(&args), |_| {});
        assert!(
            status.success() || status.code().is_none(),
            "{args:?}: {status:?} {stderr}"
        );
        assert!(stderr.is_empty(), "{args:?}: {stderr}");

        let full = std::fs::OpenOptions::new()
            .write(true)
            .open("/dev/full")
            .unwrap();
        let run = command(&args).stdout(full).output().unwrap();
        let stderr = String::from_utf8_lossy(&run.stderr);
        assert_eq!(run.status.code(), Some(1), "{args:?}: {stderr}");
        assert!(
            stderr.contains("error: cannot write to standard output"),
            "{stderr}"
        );
        assert!(!stderr.contains("panicked"), "{stderr}");
    }
}

#[test]
fn large_output_into_a_short_reader_ends_quietly() {
    // `| head -1` of a long table: the reader leaves after one line.
    let dir = scratch("out-head");
    let mut rows = String::from("q1,q2,q3,q4,q5,q6\n");
    for i in 0..20_000 {
        rows.push_str(&format!("{},0,0,0,0,0\n", i as f64 * 1e-4));
    }
    std::fs::write(dir.join("q.csv"), rows).unwrap();
    let (status, stderr) = with_reader(
        command(&["fk", "--robot", "puma560", "--data", s(&dir.join("q.csv"))]),
        |out| {
            let mut first = [0u8; 16];
            out.read_exact(&mut first).unwrap();
        },
    );
    assert!(
        status.success() || status.code().is_none(),
        "{status:?} {stderr}"
    );
    assert!(stderr.is_empty(), "{stderr}");
}

/// `gpcal fk` of the Puma's zero pose, written to `out` (relative to `dir`).
fn fk_into(dir: &std::path::Path, out: &str) {
    let args = [
        "fk",
        "--robot",
        "puma560",
        "--joints",
        "0,0,0,0,0,0",
        "-o",
        out,
    ];
    ok(&gpcal_in(dir, &args));
}

#[test]
fn devices_and_symlinks_are_written_through_never_replaced() {
    use std::os::unix::fs::FileTypeExt;
    let dir = scratch("out-links");
    // A symlink to a file: the target gets the bytes, the link stays a link.
    std::fs::write(dir.join("target.csv"), "old").unwrap();
    std::os::unix::fs::symlink("target.csv", dir.join("link.csv")).unwrap();
    fk_into(&dir, "link.csv");
    assert!(
        std::fs::symlink_metadata(dir.join("link.csv"))
            .unwrap()
            .file_type()
            .is_symlink()
    );
    assert!(
        std::fs::read_to_string(dir.join("target.csv"))
            .unwrap()
            .starts_with("q1_rad,")
    );
    // A dangling symlink: the file is created where it points.
    std::os::unix::fs::symlink("new.csv", dir.join("dangling.csv")).unwrap();
    fk_into(&dir, "dangling.csv");
    assert!(
        std::fs::read_to_string(dir.join("new.csv"))
            .unwrap()
            .starts_with("q1_rad,")
    );
    // A device: written into, and still the device afterwards (tests may run as root).
    fk_into(&dir, "/dev/null");
    assert!(
        std::fs::metadata("/dev/null")
            .unwrap()
            .file_type()
            .is_char_device()
    );
    // No temporary file is left behind.
    let names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert!(names.iter().all(|n| !n.ends_with(".tmp")), "{names:?}");
}

#[test]
fn a_run_that_fails_late_changes_no_output() {
    let dir = scratch("out-late");
    let koza = workspace().join("data/koza1.csv");
    std::fs::write(dir.join("model.json"), "previous").unwrap();
    // The report's folder does not exist: the run fails when it writes, and
    // the model it would have written beside it stays as it was.
    let run = gpcal_in(
        &dir,
        &[
            "regress",
            "--data",
            s(&koza),
            "--target",
            "y",
            "--population",
            "20",
            "--generations",
            "1",
            "--quiet",
            "-o",
            "model.json",
            "--report",
            "missing/report.json",
        ],
    );
    let stderr = fails(&run);
    assert!(
        stderr.contains("cannot write missing/report.json"),
        "{stderr}"
    );
    assert_eq!(
        std::fs::read_to_string(dir.join("model.json")).unwrap(),
        "previous"
    );
    assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 1);
}

#[test]
fn outputs_keep_the_permissions_of_the_file_they_replace() {
    use std::os::unix::fs::PermissionsExt;
    let dir = scratch("out-mode");
    let out = dir.join("poses.csv");
    std::fs::write(&out, "old").unwrap();
    std::fs::set_permissions(&out, std::fs::Permissions::from_mode(0o640)).unwrap();
    ok(&gpcal(&[
        "fk",
        "--robot",
        "puma560",
        "--joints",
        "0,0,0,0,0,0",
        "-o",
        s(&out),
    ]));
    let mode = std::fs::metadata(&out).unwrap().permissions().mode() & 0o777;
    assert_eq!(mode, 0o640);
}
