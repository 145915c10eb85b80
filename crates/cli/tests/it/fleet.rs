//! `gpcal calibrate --fleet`: every cell calibrated as its own `calibrate`
//! would, and a bad cell stopping the whole fleet before anything is written.

use crate::common::*;

/// Two simulated cells (different robots and seeds) in `dir`.
fn two_cells(dir: &std::path::Path) {
    for (robot, seed, file) in [("puma560", "2", "a.csv"), ("irb140", "3", "b.csv")] {
        gpcal_ok(&[
            "simulate",
            "--robot",
            robot,
            "--errors",
            "geometric,compliance",
            "--poses",
            "60",
            "--seed",
            seed,
            "--output",
            s(&dir.join(file)),
            "--quiet",
        ]);
    }
}

/// The report without what the clock decides (fit times).
fn without_times(report: &str) -> serde_json::Value {
    fn strip(v: &mut serde_json::Value) {
        match v {
            serde_json::Value::Object(map) => {
                map.retain(|k, _| !k.ends_with("_s"));
                map.values_mut().for_each(strip);
            }
            serde_json::Value::Array(items) => items.iter_mut().for_each(strip),
            _ => {}
        }
    }
    let mut value: serde_json::Value = serde_json::from_str(report).unwrap();
    strip(&mut value);
    value
}

#[test]
fn every_cell_writes_what_its_own_calibrate_writes() {
    let dir = scratch("fleet-same-bytes");
    two_cells(&dir);
    let gp = "--population 40 --generations 3";
    std::fs::write(
        dir.join("fleet.toml"),
        r#"
        [defaults]
        method = "parametric,hybrid"
        population = 40
        generations = 3

        [[cell]]
        name = "line-1"
        robot = "puma560"
        data = "a.csv"
        output = "fleet-a.json"
        report = "fleet-a-report.json"

        [[cell]]
        robot = "irb140"
        data = "b.csv"
        output = "fleet-b.json"
        split_seed = 4
        seed = 9
        "#,
    )
    .unwrap();
    // Run from elsewhere: the cells' paths are the fleet file's folder's.
    let run = gpcal_in(
        &std::env::temp_dir(),
        &[
            "--threads",
            "2",
            "calibrate",
            "--fleet",
            s(&dir.join("fleet.toml")),
        ],
    );
    let text = ok(&run);
    assert!(text.contains("== 1 of 2: line-1"), "{text}");
    assert!(
        text.contains("Puma 560") && text.contains("ABB IRB 140"),
        "{text}"
    );

    // The same cells alone, on another thread count.
    for (robot, data, extra) in [
        ("puma560", "a.csv", vec!["--report", "solo-a-report.json"]),
        ("irb140", "b.csv", vec!["--split-seed", "4", "--seed", "9"]),
    ] {
        let output = format!("solo-{}", data.replace(".csv", ".json"));
        let mut args = vec![
            "--threads",
            "1",
            "calibrate",
            "--robot",
            robot,
            "--method",
            "parametric,hybrid",
            "-o",
            &output,
        ];
        let data_path = dir.join(data);
        args.extend(["--data", s(&data_path)]);
        args.extend(gp.split(' '));
        args.extend(extra);
        ok(&gpcal_in(&dir, &args));
    }
    for cell in ["a", "b"] {
        let fleet = std::fs::read(dir.join(format!("fleet-{cell}.json"))).unwrap();
        let solo = std::fs::read(dir.join(format!("solo-{cell}.json"))).unwrap();
        assert!(
            fleet == solo,
            "cell {cell}: the fleet's model differs from the solo run's"
        );
    }
    let fleet = std::fs::read_to_string(dir.join("fleet-a-report.json")).unwrap();
    let solo = std::fs::read_to_string(dir.join("solo-a-report.json")).unwrap();
    assert_eq!(without_times(&fleet), without_times(&solo));
}

#[test]
fn a_bad_cell_stops_the_fleet_before_anything_is_written() {
    let dir = scratch("fleet-bad");
    two_cells(&dir);
    let good = "[[cell]]\nname = \"good\"\nrobot = \"puma560\"\ndata = \"a.csv\"\nmethod = \"parametric\"\noutput = \"good.json\"\n";
    for (second, expected) in [
        (
            "[[cell]]\nname = \"typo\"\nrobot = \"irb140\"\ndata = \"b.csv\"\nmethods = \"all\"\n",
            "fleet.toml: cell 2 (`typo`): unexpected argument '--methods'",
        ),
        (
            "[[cell]]\nname = \"missing\"\nrobot = \"irb140\"\ndata = \"nothere.csv\"\nmethod = \"parametric\"\n",
            "cell 2 (`missing`)",
        ),
        (
            "[[cell]]\nname = \"clash\"\nrobot = \"irb140\"\ndata = \"b.csv\"\nmethod = \"parametric\"\noutput = \"good.json\"\n",
            "cell 2 (`clash`): --output",
        ),
        (
            "[[cell]]\nname = \"overwrites-input\"\nrobot = \"irb140\"\ndata = \"b.csv\"\nmethod = \"parametric\"\noutput = \"a.csv\"\n",
            "cell 2 (`overwrites-input`): --output",
        ),
        (
            "[[cell]]\nname = \"bad-method\"\nrobot = \"irb140\"\ndata = \"b.csv\"\nmethod = \"hybird\"\n",
            "cell 2 (`bad-method`)",
        ),
        (
            "[[cell]]\nname = \"bad-robot\"\nrobot = \"nosuch\"\ndata = \"b.csv\"\nmethod = \"parametric\"\n",
            "cell 2 (`bad-robot`)",
        ),
        (
            "[[cell]]\nrobot = \"irb140\"\n",
            "cell 2 (`cell 2`): no `data`",
        ),
    ] {
        let fleet = dir.join("fleet.toml");
        std::fs::write(&fleet, format!("{good}\n{second}")).unwrap();
        let a_before = std::fs::read(dir.join("a.csv")).unwrap();
        let error = fails(&gpcal(&["calibrate", "--fleet", s(&fleet), "--quiet"]));
        // One error line, naming the file and the cell (warnings of a cell
        // already fitted may precede it).
        let errors: Vec<&str> = error.lines().filter(|l| l.starts_with("error:")).collect();
        assert_eq!(errors.len(), 1, "{error}");
        assert!(errors[0].contains(expected), "{second}: {error}");
        assert!(
            !dir.join("good.json").exists(),
            "{second}: the good cell's model was written"
        );
        assert_eq!(std::fs::read(dir.join("a.csv")).unwrap(), a_before);
    }
    // --fleet takes no other calibrate option beside it.
    let error = fails(&gpcal(&[
        "calibrate",
        "--fleet",
        s(&dir.join("fleet.toml")),
        "--method",
        "all",
    ]));
    assert!(error.contains("--fleet"), "{error}");
}

/// Every option `calibrate --help` lists, beside --fleet, is refused (the
/// fleet file holds each cell's options); the global ones are not.
#[test]
fn fleet_takes_no_calibrate_option_beside_it() {
    let help = ok(&gpcal(&["calibrate", "--help"]));
    // (option, whether it takes a value) from lines like `  -o, --output <OUTPUT>`.
    let options: Vec<(&str, bool)> = help
        .lines()
        .filter_map(|l| {
            let words: Vec<&str> = l.trim_start().split([' ', ',']).collect();
            let at = words.iter().position(|w| w.starts_with("--"))?;
            words[0].starts_with('-').then(|| {
                (
                    words[at],
                    words.get(at + 1).is_some_and(|w| w.starts_with('<')),
                )
            })
        })
        .filter(|(o, _)| !["--fleet", "--help", "--threads", "--quiet"].contains(o))
        .collect();
    assert!(options.len() > 25, "{options:?}");
    for (option, takes_value) in options {
        let mut args = vec!["calibrate", "--fleet", "none.toml", option];
        if takes_value {
            args.push("1");
        }
        let mut error = fails(&gpcal(&args));
        // An option of named values checks its value first: give it one.
        if let Some(rest) = error.split("[possible values: ").nth(1) {
            let first = rest.split([',', ']']).next().unwrap().trim().to_string();
            *args.last_mut().unwrap() = &first;
            error = fails(&gpcal(&args));
        }
        assert!(
            error.contains("cannot be used with"),
            "{option} beside --fleet: {error}"
        );
    }
    // Global flags on either side of the command are fine (the missing file is the error).
    for args in [
        &["--threads", "1", "calibrate", "--fleet", "none.toml"][..],
        &[
            "calibrate",
            "--fleet",
            "none.toml",
            "--quiet",
            "--threads",
            "2",
        ],
    ] {
        let error = fails(&gpcal(args));
        assert!(error.contains("none.toml"), "{args:?}: {error}");
        assert!(!error.contains("cannot be used with"), "{args:?}: {error}");
    }
}

/// Over 2 and 3 ranks the cells' models are the bytes of the process that ran
/// them alone; every table is printed once, in the fleet's order.
#[cfg(feature = "mpi")]
#[test]
fn ranks_share_the_cells_and_write_what_one_process_writes() {
    let dir = scratch("fleet-mpi");
    two_cells(&dir);
    let mut fleet = String::from(
        "[defaults]\nmethod = \"parametric,gp-inverse\"\npopulation = 30\ngenerations = 2\n",
    );
    for (i, (robot, data)) in [
        ("puma560", "a.csv"),
        ("irb140", "b.csv"),
        ("irb140", "b.csv"),
    ]
    .iter()
    .enumerate()
    {
        fleet.push_str(&format!(
            "[[cell]]\nname = \"c{i}\"\nrobot = \"{robot}\"\ndata = \"{data}\"\nseed = {}\noutput = \"OUT-{i}.json\"\n",
            i + 1
        ));
    }
    std::fs::write(dir.join("solo.toml"), fleet.replace("OUT", "solo")).unwrap();
    ok(&gpcal_in(
        &dir,
        &["calibrate", "--fleet", "solo.toml", "--quiet"],
    ));
    for ranks in ["2", "3"] {
        let name = format!("ranks{ranks}.toml");
        std::fs::write(dir.join(&name), fleet.replace("OUT", &format!("n{ranks}"))).unwrap();
        let run = mpirun(
            &dir,
            ranks,
            &["--threads", "1", "calibrate", "--fleet", &name, "--quiet"],
        );
        let text = ok(&run);
        let headers: Vec<&str> = text.lines().filter(|l| l.starts_with("== ")).collect();
        assert_eq!(
            headers,
            ["== 1 of 3: c0", "== 2 of 3: c1", "== 3 of 3: c2"],
            "{text}"
        );
        for i in 0..3 {
            let solo = std::fs::read(dir.join(format!("solo-{i}.json"))).unwrap();
            let ranked = std::fs::read(dir.join(format!("n{ranks}-{i}.json"))).unwrap();
            assert!(
                solo == ranked,
                "{ranks} ranks, cell {i}: not the solo run's model"
            );
        }
    }
}

/// A cell that fails on one rank makes the job fail with the rank and the
/// cause, and no rank writes anything.
#[cfg(feature = "mpi")]
#[test]
fn a_failing_rank_fails_the_job_and_nothing_is_written() {
    let dir = scratch("fleet-mpi-bad");
    two_cells(&dir);
    std::fs::write(
        dir.join("bad.csv"),
        "q1_rad,q2_rad,q3_rad,q4_rad,q5_rad,q6_rad,x_m,y_m,z_m\n0,0,0,0,0,0,1,NaN,3\n",
    )
    .unwrap();
    let fleet = "[defaults]\nmethod = \"parametric\"\n\
        [[cell]]\nname = \"good\"\nrobot = \"puma560\"\ndata = \"a.csv\"\noutput = \"good.json\"\n\
        [[cell]]\nname = \"broken\"\nrobot = \"puma560\"\ndata = \"bad.csv\"\noutput = \"broken.json\"\n\
        [[cell]]\nname = \"late\"\nrobot = \"irb140\"\ndata = \"b.csv\"\noutput = \"late.json\"\n";
    std::fs::write(dir.join("fleet.toml"), fleet).unwrap();
    let run = mpirun(
        &dir,
        "2",
        &["calibrate", "--fleet", "fleet.toml", "--quiet"],
    );
    let error = fails(&run);
    assert!(
        error.contains("rank ")
            && error.contains("cell 2 (`broken`)")
            && error.contains("line 2, column `y_m`"),
        "{error}"
    );
    for file in ["good.json", "broken.json", "late.json"] {
        assert!(!dir.join(file).exists(), "{file} was written");
    }
}

/// The default build under an MPI launcher refuses a fleet rather than
/// calibrate every cell on every rank.
#[cfg(not(feature = "mpi"))]
#[test]
fn a_build_without_mpi_refuses_to_run_as_ranks() {
    let dir = scratch("fleet-not-mpi");
    std::fs::write(
        dir.join("fleet.toml"),
        "[[cell]]\nrobot = \"puma560\"\ndata = \"a.csv\"\n",
    )
    .unwrap();
    let run = std::process::Command::new(env!("CARGO_BIN_EXE_gpcal"))
        .current_dir(&dir)
        .env("OMPI_COMM_WORLD_SIZE", "2")
        .args(["calibrate", "--fleet", "fleet.toml"])
        .output()
        .unwrap();
    let error = fails(&run);
    assert!(error.contains("built without the `mpi` feature"), "{error}");
}
