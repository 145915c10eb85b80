//! `gpcal regress --distributed islands`: one island per MPI rank, the same
//! model for the same rank count, checkpoints of every island; and what
//! every build refuses about running as several ranks.

use crate::common::*;

/// The demo's Koza-1 file, copied into `dir` as `koza1.csv`.
fn koza1_in(dir: &std::path::Path) {
    let demo = workspace().join("data/koza1.csv");
    std::fs::copy(demo, dir.join("koza1.csv")).unwrap();
}

/// `regress` on `koza1.csv` with small settings, the model to `model`.
#[cfg(feature = "mpi")]
fn small_run<'a>(model: &'a str, more: &[&'a str]) -> Vec<&'a str> {
    let mut args = vec![
        "--threads",
        "1",
        "regress",
        "--data",
        "koza1.csv",
        "--target",
        "y",
        "--population",
        "60",
        "--seed",
        "4",
        "--quiet",
        "-o",
        model,
    ];
    args.extend_from_slice(more);
    args
}

#[test]
fn running_as_ranks_needs_distributed_and_distributed_needs_mpi() {
    let dir = scratch("islands-refusals");
    koza1_in(&dir);
    let plain = std::process::Command::new(env!("CARGO_BIN_EXE_gpcal"))
        .current_dir(&dir)
        .env("OMPI_COMM_WORLD_SIZE", "3")
        .args([
            "regress",
            "--data",
            "koza1.csv",
            "--target",
            "y",
            "-o",
            "m.json",
        ])
        .output()
        .unwrap();
    let error = fails(&plain);
    assert!(
        error.contains("3 MPI ranks without --distributed"),
        "{error}"
    );
    assert!(!dir.join("m.json").exists());
    let error = fails(&gpcal_in(
        &dir,
        &[
            "regress",
            "--data",
            "koza1.csv",
            "--target",
            "y",
            "--migrants",
            "3",
        ],
    ));
    assert!(error.contains("--distributed"), "{error}");
    #[cfg(not(feature = "mpi"))]
    {
        let error = fails(&gpcal_in(
            &dir,
            &[
                "regress",
                "--data",
                "koza1.csv",
                "--target",
                "y",
                "--distributed",
                "islands",
            ],
        ));
        assert!(error.contains("built with the `mpi` feature"), "{error}");
    }
}

/// One rank is the plain run; two and three ranks give the same model run
/// after run, printed once.
#[cfg(feature = "mpi")]
#[test]
fn islands_reproduce_for_a_rank_count_and_one_island_is_the_plain_run() {
    let dir = scratch("islands-mpi");
    koza1_in(&dir);
    let gens = ["--generations", "8"];
    ok(&gpcal_in(&dir, &small_run("plain.json", &gens)));
    let islands = [
        "--generations",
        "8",
        "--distributed",
        "islands",
        "--migration-interval",
        "3",
    ];
    ok(&mpirun(&dir, "1", &small_run("one.json", &islands)));
    let read = |name: &str| std::fs::read(dir.join(name)).unwrap();
    assert!(
        read("plain.json") == read("one.json"),
        "one island is not the plain run"
    );
    for ranks in ["2", "3"] {
        let (a, b) = (format!("n{ranks}a.json"), format!("n{ranks}b.json"));
        let reported: Vec<&str> = islands
            .iter()
            .copied()
            .chain(["--report", "r.json"])
            .collect();
        let first = ok(&mpirun(&dir, ranks, &small_run(&a, &reported)));
        ok(&mpirun(&dir, ranks, &small_run(&b, &islands)));
        assert!(read(&a) == read(&b), "{ranks} ranks: two runs, two models");
        // Nor does the thread count per rank change the job.
        let c = format!("n{ranks}c.json");
        let mut threaded = small_run(&c, &islands);
        threaded[1] = "2";
        ok(&mpirun(&dir, ranks, &threaded));
        assert!(
            read(&a) == read(&c),
            "{ranks} ranks: another thread count, another model"
        );
        assert_eq!(first.matches("model:").count(), 1, "{first}");
        // Eight generations, trading at 3 and 6.
        let report: serde_json::Value = serde_json::from_slice(&read("r.json")).unwrap();
        let traded = &report["islands"];
        assert_eq!(traded["ranks"], ranks.parse::<u64>().unwrap(), "{report}");
        assert_eq!(traded["migrations"], 2, "{report}");
        assert!(
            traded["bytes_sent"].as_u64().unwrap() > 2 * 5 * 8,
            "{report}"
        );
    }
}

/// A checkpoint holds every island: resuming it with as many ranks ends
/// where the uninterrupted job ends; another rank count or a plain resume
/// is refused by name.
#[cfg(feature = "mpi")]
#[test]
fn island_checkpoints_resume_with_as_many_ranks() {
    let dir = scratch("islands-mpi-resume");
    koza1_in(&dir);
    let common = [
        "--distributed",
        "islands",
        "--migration-interval",
        "2",
        "--migrants",
        "3",
        "--checkpoint-every",
        "3",
    ];
    let with = |more: &[&'static str]| -> Vec<&'static str> {
        common.iter().chain(more).copied().collect()
    };
    ok(&mpirun(
        &dir,
        "2",
        &small_run("whole.json", &with(&["--generations", "12"])),
    ));
    ok(&mpirun(
        &dir,
        "2",
        &small_run(
            "first.json",
            &with(&["--generations", "6", "--checkpoint", "c.bin"]),
        ),
    ));
    assert!(
        std::fs::read(dir.join("c.bin"))
            .unwrap()
            .starts_with(b"GPIS")
    );
    ok(&mpirun(
        &dir,
        "2",
        &small_run(
            "resumed.json",
            &with(&["--generations", "12", "--resume", "c.bin"]),
        ),
    ));
    let read = |name: &str| std::fs::read(dir.join(name)).unwrap();
    assert!(
        read("whole.json") == read("resumed.json"),
        "the resumed job ends elsewhere"
    );
    let error = fails(&mpirun(
        &dir,
        "3",
        &small_run(
            "three.json",
            &with(&["--generations", "12", "--resume", "c.bin"]),
        ),
    ));
    assert!(
        error.contains("holds 2 islands but the job has 3 ranks"),
        "{error}"
    );
    assert_eq!(
        error.matches("holds 2 islands").count(),
        1,
        "said once: {error}"
    );
    let error = fails(&gpcal_in(
        &dir,
        &small_run("plain.json", &["--generations", "12", "--resume", "c.bin"]),
    ));
    assert!(
        error.contains("a checkpoint of 2 islands: resume it with mpirun -n 2"),
        "{error}"
    );
    // Other trading is another run.
    let other = [
        "--distributed",
        "islands",
        "--migration-interval",
        "4",
        "--migrants",
        "3",
        "--generations",
        "12",
        "--resume",
        "c.bin",
    ];
    let error = fails(&mpirun(&dir, "2", &small_run("other.json", &other)));
    assert!(error.contains("migration: every 2 generations"), "{error}");
    for name in ["three.json", "plain.json", "other.json"] {
        assert!(!dir.join(name).exists(), "{name} written by a refused run");
    }
}

/// Bad data is said once for the whole job, naming the ranks, and nothing is written.
#[cfg(feature = "mpi")]
#[test]
fn a_bad_file_fails_every_island_in_one_line() {
    let dir = scratch("islands-mpi-bad");
    std::fs::write(dir.join("koza1.csv"), "x,y\n1,2\n2,oops\n3,4\n").unwrap();
    let run = mpirun(
        &dir,
        "2",
        &small_run("m.json", &["--distributed", "islands"]),
    );
    let error = fails(&run);
    assert!(
        error.contains("every rank: ") && error.contains("koza1.csv"),
        "{error}"
    );
    assert_eq!(
        error.lines().filter(|l| l.starts_with("error:")).count(),
        1,
        "{error}"
    );
    assert!(!dir.join("m.json").exists());
}

/// A rank failing mid-run (rank 0 cannot write the checkpoint) ends the
/// whole job, naming the rank and the cause, instead of leaving the other
/// islands waiting for its migrants.
#[cfg(feature = "mpi")]
#[test]
fn a_rank_failing_mid_run_ends_the_job() {
    let dir = scratch("islands-mpi-abort");
    koza1_in(&dir);
    let args = [
        "--distributed",
        "islands",
        "--generations",
        "8",
        "--checkpoint",
        "missing/c.bin",
    ];
    let error = fails(&mpirun(&dir, "2", &small_run("m.json", &args)));
    assert!(
        error.contains("error: rank 0: cannot write missing/c.bin"),
        "{error}"
    );
    assert!(!dir.join("m.json").exists());
}

/// Migration settings no island can trade by are refused by their flag,
/// once for the job, before any island starts.
#[cfg(feature = "mpi")]
#[test]
fn bad_migration_settings_are_refused_by_flag() {
    let dir = scratch("islands-mpi-flags");
    koza1_in(&dir);
    for (more, said) in [
        (
            ["--migration-interval", "0"],
            "--migration-interval: the migration interval must be at least 1",
        ),
        (
            ["--migrants", "61"],
            "--migrants: 61 migrants from a population of 60",
        ),
    ] {
        let args: Vec<&str> = ["--distributed", "islands"]
            .into_iter()
            .chain(more)
            .collect();
        let error = fails(&mpirun(&dir, "2", &small_run("m.json", &args)));
        assert!(error.contains(&format!("every rank: {said}")), "{error}");
        assert_eq!(error.matches(said).count(), 1, "{error}");
        assert!(!dir.join("m.json").exists());
    }
}
