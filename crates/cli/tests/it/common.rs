//! What every CLI test needs: running the binary, reading what it said, a
//! scratch folder of its own, and the workspace's demo files.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// `gpcal` with `args`, in the test's working directory.
pub fn gpcal(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_gpcal"))
        .args(args)
        .output()
        .expect("gpcal runs")
}

/// `gpcal` with `args`, run inside `dir` (so files may be named relative to it).
pub fn gpcal_in(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_gpcal"))
        .current_dir(dir)
        .args(args)
        .output()
        .expect("gpcal runs")
}

/// `gpcal`, asserting it succeeded (its standard error is the message otherwise).
pub fn gpcal_ok(args: &[&str]) -> Output {
    let run = gpcal(args);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    run
}

/// Standard output of a run that must have succeeded.
pub fn ok(o: &Output) -> String {
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    String::from_utf8(o.stdout.clone()).unwrap()
}

/// Standard error of a run that must have failed.
pub fn fails(o: &Output) -> String {
    assert!(!o.status.success(), "expected failure");
    String::from_utf8(o.stderr.clone()).unwrap()
}

/// A fresh, empty folder for one test. Tests of every module share one
/// process, so `name` must be unique across the binary (it is checked).
pub fn scratch(name: &str) -> PathBuf {
    use std::sync::Mutex;
    static TAKEN: Mutex<Vec<String>> = Mutex::new(Vec::new());
    let mut taken = TAKEN.lock().unwrap_or_else(|e| e.into_inner());
    assert!(
        !taken.iter().any(|t| t == name),
        "scratch folder `{name}` taken twice"
    );
    taken.push(name.to_string());
    drop(taken);
    let dir = std::env::temp_dir().join(format!("gpcal-it-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The workspace root (for `data/` and the fixtures).
pub fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

pub fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// `gpcal` under `mpirun -n ranks` (Open MPI, oversubscribed: more ranks than cores).
#[cfg(feature = "mpi")]
pub fn mpirun(dir: &std::path::Path, ranks: &str, args: &[&str]) -> std::process::Output {
    std::process::Command::new("mpirun")
        .current_dir(dir)
        // CI runs as root; Open MPI refuses that unless told.
        .env("OMPI_ALLOW_RUN_AS_ROOT", "1")
        .env("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1")
        .args(["--oversubscribe", "-n", ranks, env!("CARGO_BIN_EXE_gpcal")])
        .args(args)
        .output()
        .expect("mpirun runs (Open MPI's openmpi-bin)")
}
