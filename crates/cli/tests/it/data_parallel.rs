//! `gpcal regress --distributed data`: the rows shared among MPI ranks, the
//! model file the single process writes, to the byte, for any rank count;
//! a bad cell in a later rank's part said once, with its file line; what
//! the rows cannot be shared for, refused by its flag before any work.

use crate::common::*;

/// Rows enough that two and three ranks each hold whole chunks of them.
const ROWS: usize = 40_000;

/// A CSV of `ROWS` rows of `z = x^2 + 0.5 y` plus a little deterministic
/// wobble, written to `dir/name`, its line `bad_line` (if any) holding a
/// cell that is not a number.
fn rows_file(dir: &std::path::Path, name: &str, bad_line: Option<usize>) {
    let mut text = String::from("x,y,z\n");
    for i in 0..ROWS {
        let line = i + 2;
        let x = (i as f64 * 0.618_034).fract() * 4.0 - 2.0;
        let y = (i as f64 * 0.414_214).fract() * 2.0 - 1.0;
        let z = x * x + 0.5 * y + 0.01 * (i as f64).sin();
        if bad_line == Some(line) {
            text.push_str(&format!("{x},oops,{z}\n"));
        } else {
            text.push_str(&format!("{x},{y},{z}\n"));
        }
    }
    std::fs::write(dir.join(name), text).unwrap();
}

fn small_run<'a>(data: &'a str, model: &'a str, more: &[&'a str]) -> Vec<&'a str> {
    let mut args = vec![
        "--threads",
        "1",
        "regress",
        "--data",
        data,
        "--target",
        "z",
        "--inputs",
        "x,y",
        "--population",
        "40",
        "--generations",
        "4",
        "--seed",
        "9",
        "--quiet",
        "-o",
        model,
    ];
    args.extend_from_slice(more);
    args
}

/// Two and three ranks write the single process's model file, to the
/// byte; with test rows and a checkpoint too, and the checkpoint resumes
/// in a single process to the same model.
#[test]
fn every_rank_count_writes_the_single_process_model() {
    let dir = scratch("data-parallel-models");
    rows_file(&dir, "rows.csv", None);
    let read = |name: &str| std::fs::read(dir.join(name)).unwrap();
    for extra in [
        &[][..],
        &[
            "--test-rows",
            "33000:40000",
            "--local-search-iterations",
            "2",
        ][..],
    ] {
        ok(&gpcal_in(&dir, &small_run("rows.csv", "plain.json", extra)));
        for ranks in ["2", "3"] {
            let model = format!("n{ranks}.json");
            let mut args: Vec<&str> = extra.to_vec();
            args.extend(["--distributed", "data", "--report", "r.json"]);
            ok(&mpirun(&dir, ranks, &small_run("rows.csv", &model, &args)));
            assert!(
                read("plain.json") == read(&model),
                "{ranks} ranks ({extra:?}) differ from the single process"
            );
            let report: serde_json::Value = serde_json::from_slice(&read("r.json")).unwrap();
            let shared = &report["data_parallel"];
            assert_eq!(shared["ranks"], ranks.parse::<u64>().unwrap());
            let rows: u64 = shared["train_rows"]
                .as_array()
                .unwrap()
                .iter()
                .map(|r| r.as_u64().unwrap())
                .sum();
            let test = if extra.is_empty() { 0 } else { 7000 };
            assert_eq!(rows, (ROWS - test) as u64, "{shared}");
        }
    }
    let checkpointed = ["--distributed", "data", "--checkpoint", "c.bin"];
    let mut two_gens = small_run("rows.csv", "half.json", &checkpointed);
    let at = two_gens.iter().position(|a| *a == "4").unwrap();
    two_gens[at] = "2";
    ok(&mpirun(&dir, "2", &two_gens));
    ok(&gpcal_in(
        &dir,
        &small_run("rows.csv", "resumed.json", &["--resume", "c.bin"]),
    ));
    ok(&gpcal_in(&dir, &small_run("rows.csv", "plain.json", &[])));
    assert!(
        read("plain.json") == read("resumed.json"),
        "a data-parallel checkpoint resumed alone differs from the plain run"
    );
}

/// A bad cell in the last rank's part of the file is said once, naming the
/// file's own line, and nothing is written.
#[test]
fn a_bad_cell_in_a_later_part_is_said_once_with_its_line() {
    let dir = scratch("data-parallel-bad-cell");
    rows_file(&dir, "bad.csv", Some(ROWS - 5));
    let alone = fails(&gpcal_in(&dir, &small_run("bad.csv", "m.json", &[])));
    let alone = alone.trim().trim_start_matches("error: ");
    let shared = mpirun(
        &dir,
        "3",
        &small_run("bad.csv", "m.json", &["--distributed", "data"]),
    );
    assert!(!shared.status.success());
    let stderr = String::from_utf8_lossy(&shared.stderr);
    let errors: Vec<&str> = stderr.lines().filter(|l| l.starts_with("error:")).collect();
    assert_eq!(errors.len(), 1, "{stderr}");
    assert!(
        errors[0].contains(&format!("line {}", ROWS - 5)),
        "{stderr}"
    );
    assert!(errors[0].ends_with(alone), "{stderr}\n{alone}");
    assert!(!dir.join("m.json").exists());
}

/// Settings the shared rows cannot honour are refused by their flag, once.
#[test]
fn what_shared_rows_cannot_do_is_refused_by_its_flag() {
    let dir = scratch("data-parallel-refusals");
    rows_file(&dir, "rows.csv", None);
    for (more, flag) in [
        (&["--holdout", "0.2"][..], "--holdout"),
        (&["--migrants", "3"][..], "--migrants"),
        (&["--migration-interval", "2"][..], "--migration-interval"),
    ] {
        let mut args = vec!["--distributed", "data"];
        args.extend_from_slice(more);
        let run = mpirun(&dir, "2", &small_run("rows.csv", "m.json", &args));
        assert!(!run.status.success());
        let stderr = String::from_utf8_lossy(&run.stderr);
        let errors: Vec<&str> = stderr.lines().filter(|l| l.starts_with("error:")).collect();
        assert_eq!(errors.len(), 1, "{stderr}");
        assert!(errors[0].contains(flag), "{stderr}");
        assert!(!dir.join("m.json").exists());
    }
}

/// A file smaller than one chunk: the first rank holds every row, the
/// others none (their messages empty), and the model is still the plain run's.
#[test]
fn ranks_left_without_rows_still_give_the_plain_model() {
    let dir = scratch("data-parallel-small");
    std::fs::copy(workspace().join("data/koza1.csv"), dir.join("koza1.csv")).unwrap();
    let run = |model: &'static str, more: &[&'static str]| {
        let mut args = vec![
            "--threads",
            "1",
            "regress",
            "--data",
            "koza1.csv",
            "--target",
            "y",
            "--population",
            "40",
            "--generations",
            "3",
            "--quiet",
            "-o",
            model,
        ];
        args.extend_from_slice(more);
        args
    };
    ok(&gpcal_in(&dir, &run("plain.json", &[])));
    ok(&mpirun(
        &dir,
        "3",
        &run("n3.json", &["--distributed", "data"]),
    ));
    let read = |name: &str| std::fs::read(dir.join(name)).unwrap();
    assert!(
        read("plain.json") == read("n3.json"),
        "3 ranks on 200 rows differ"
    );
}
