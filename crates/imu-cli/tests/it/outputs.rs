//! Files end to end: a special file is never replaced (not even with --force), an input's
//! SQLite side-file name is never an output, a command's outputs appear together with no
//! staging folder left; a calibration no sensor could have is never read, applied or
//! written; calibration files as other tools save them are read; a log a writer left
//! mid-transaction is named as such.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn run(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_imu-calib"))
        .args(args)
        .arg("-q")
        .current_dir(dir)
        .output()
        .unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn example_copy(dir: &Path) -> PathBuf {
    let log = dir.join("log.sqlite");
    std::fs::copy(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/example.sqlite"),
        &log,
    )
    .unwrap();
    log
}

fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

/// The example's copy and its accelerometer's device file `a.json` in `dir`, as JSON.
fn accel_device_file(dir: &Path) -> serde_json::Value {
    example_copy(dir);
    let o = run(
        dir,
        &[
            "calibrate",
            "log.sqlite",
            "--sensor",
            "accel",
            "--out",
            "a.json",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    serde_json::from_str(&std::fs::read_to_string(dir.join("a.json")).unwrap()).unwrap()
}

#[test]
fn special_files_and_side_file_names_are_refused() {
    let d = tempfile::tempdir().unwrap();
    let dir = d.path();
    accel_device_file(dir);
    std::os::unix::fs::symlink("/dev/null", dir.join("null")).unwrap();
    let o = run(
        dir,
        &["apply", "a.json", "log.sqlite", "--out", "null", "--force"],
    );
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("character device"), "{}", stderr(&o));
    assert!(
        std::fs::symlink_metadata(dir.join("null"))
            .unwrap()
            .file_type()
            .is_symlink()
    );
    // The journal's name of the log, which does not exist: SQLite would take it for the
    // log's own journal.
    for side in ["log.sqlite-journal", "log.sqlite-wal"] {
        let o = run(
            dir,
            &["allan", "log.sqlite", "--sensor", "gyro", "--kalibr", side],
        );
        assert_eq!(o.status.code(), Some(1), "{side}: {}", stderr(&o));
        assert!(stderr(&o).contains("SQLite"), "{side}: {}", stderr(&o));
        assert!(!dir.join(side).exists());
    }
    let o = run(dir, &["inspect", "log.sqlite"]);
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn a_commands_outputs_appear_together_and_no_staging_is_left() {
    let d = tempfile::tempdir().unwrap();
    let dir = d.path();
    example_copy(dir);
    let args = [
        "calibrate",
        "log.sqlite",
        "--sensor",
        "accel",
        "--method",
        "all",
        "--input",
        "md",
        "--plots",
        "figs",
        "--out",
        "dev.json",
    ];
    let o = run(dir, &args);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(names(dir), ["dev.json", "figs", "log.sqlite"]);
    let figs = names(&dir.join("figs"));
    assert!(figs.iter().all(|f| f.ends_with(".svg")), "{figs:?}");
    assert!(figs.len() >= 3, "{figs:?}");
    // Again without --force: refused before any work, nothing replaced or added.
    let before = std::fs::read(dir.join("dev.json")).unwrap();
    let o = run(dir, &args);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("--force"), "{}", stderr(&o));
    assert_eq!(std::fs::read(dir.join("dev.json")).unwrap(), before);
    assert_eq!(names(&dir.join("figs")), figs);
    assert_eq!(names(dir), ["dev.json", "figs", "log.sqlite"]);
}

/// A device file no sensor could have (the issue's `bx = 1.7e308, sx = 0.5`, which put
/// -inf into every row, and `bx = 1e300`) is refused by `apply`, and nothing is written.
#[test]
fn apply_refuses_a_calibration_outside_physical_bounds() {
    let d = tempfile::tempdir().unwrap();
    let dir = d.path();
    let good = accel_device_file(dir);
    for (i, (bx, sx)) in [(1.7e308, 0.5), (1e300, 0.98), (5e2, 0.98), (0.07, 1e-9)]
        .into_iter()
        .enumerate()
    {
        let mut bad = good.clone();
        bad["accelerometer"]["parameters"]["bx"] = bx.into();
        bad["accelerometer"]["parameters"]["sx"] = sx.into();
        let file = format!("bad{i}.json");
        std::fs::write(dir.join(&file), bad.to_string()).unwrap();
        for out in ["o.csv", "o.sqlite"] {
            let o = run(dir, &["apply", &file, "log.sqlite", "--out", out]);
            assert_eq!(o.status.code(), Some(1), "{bx} {sx} {out}: {}", stderr(&o));
            assert!(
                stderr(&o).contains("no sensor has such a calibration"),
                "{bx} {sx}: {}",
                stderr(&o)
            );
            assert!(!dir.join(out).exists());
        }
    }
    // The calibration as it was still applies.
    let o = run(dir, &["apply", "a.json", "log.sqlite", "--out", "o.csv"]);
    assert!(o.status.success(), "{}", stderr(&o));
}

/// A device file is checked on every read, with `apply`'s rules: `export` and `--add-to`
/// refuse a singular or absurd calibration, and an accelerometer whose readings were in
/// deg/s, rather than write a file another tool takes for a calibration.
#[test]
fn every_read_of_a_device_file_checks_it() {
    let d = tempfile::tempdir().unwrap();
    let dir = d.path();
    let good = accel_device_file(dir);
    let mut cases = Vec::new();
    for sx in [0.0, 1e-300, 1e300] {
        let mut bad = good.clone();
        bad["accelerometer"]["parameters"]["sx"] = sx.into();
        cases.push((
            format!("sx = {sx}"),
            bad,
            "no sensor has such a calibration",
        ));
    }
    let mut deg = good.clone();
    deg["accelerometer"]["units_in"] = "deg/s".into();
    cases.push(("units_in deg/s".into(), deg, "deg/s"));
    for (i, (what, bad, needle)) in cases.into_iter().enumerate() {
        let file = format!("bad{i}.json");
        std::fs::write(dir.join(&file), bad.to_string()).unwrap();
        for args in [
            vec!["export", &file, "--to", "imucal", "--out", "x.json"],
            vec!["export", &file, "--to", "openvins", "--out", "x.yaml"],
            vec![
                "calibrate",
                "log.sqlite",
                "--sensor",
                "gyro",
                "--add-to",
                &file,
                "--out",
                "x.json",
            ],
        ] {
            let o = run(dir, &args);
            assert_eq!(o.status.code(), Some(1), "{what} {args:?}: {}", stderr(&o));
            assert!(
                stderr(&o).contains(needle),
                "{what} {args:?}: {}",
                stderr(&o)
            );
            assert!(!dir.join("x.json").exists() && !dir.join("x.yaml").exists());
        }
    }
}

/// `-` where it cannot serve, and calibration files as other tools save them: `--plots -`
/// and `--out - --json` are refused (the JSON report was dropped without a word); a device
/// file with a byte-order mark is read; a version that is not a whole number is named; an
/// imucal file is taken by `--add-to` as by `apply`.
#[test]
fn standard_output_and_calibration_files_as_other_tools_save_them() {
    let d = tempfile::tempdir().unwrap();
    let dir = d.path();
    let good = accel_device_file(dir);
    let cal = ["calibrate", "log.sqlite", "--sensor", "accel"];
    for (extra, needle) in [
        (&["--plots", "-"][..], "cannot take a folder"),
        (
            &["--out", "-", "--json"][..],
            "both print to standard output",
        ),
    ] {
        let o = run(dir, &[&cal[..], extra].concat());
        assert_eq!(o.status.code(), Some(1), "{extra:?}: {}", stderr(&o));
        assert!(stderr(&o).contains(needle), "{extra:?}: {}", stderr(&o));
    }
    assert!(!dir.join("-").exists());
    std::fs::write(dir.join("bom.json"), format!("\u{feff}{good}")).unwrap();
    let o = run(
        dir,
        &["export", "bom.json", "--to", "imucal", "--out", "i.json"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let mut v2 = good.clone();
    v2["format_version"] = "2".into();
    std::fs::write(dir.join("v2.json"), v2.to_string()).unwrap();
    let o = run(
        dir,
        &["export", "v2.json", "--to", "imucal", "--out", "j.json"],
    );
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("`format_version` is \"2\""),
        "{}",
        stderr(&o)
    );
    // imucal's file of the accelerometer (written just now), as --add-to.
    let o = run(
        dir,
        &[
            "calibrate",
            "log.sqlite",
            "--sensor",
            "gyro",
            "--add-to",
            "i.json",
            "--out",
            "both.json",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let both: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("both.json")).unwrap()).unwrap();
    let (a, b) = (
        &good["accelerometer"]["parameters"]["sx"],
        &both["accelerometer"]["parameters"]["sx"],
    );
    assert!(
        (a.as_f64().unwrap() - b.as_f64().unwrap()).abs() < 1e-9,
        "{a} vs {b}"
    );
}

/// A key given twice in a calibration file or a pose list (a hand edit that left the old
/// value in) is refused by every command that reads the file, naming the key; before, the
/// last value was used without a word.
#[test]
fn a_key_given_twice_in_a_calibration_or_pose_file_is_refused() {
    let d = tempfile::tempdir().unwrap();
    let dir = d.path();
    accel_device_file(dir);
    let text = std::fs::read_to_string(dir.join("a.json")).unwrap();
    let twice = text.replacen(
        "\"parameters\": {",
        "\"parameters\": {\n      \"sx\": 0.5,",
        1,
    );
    assert_ne!(twice, text);
    std::fs::write(dir.join("twice.json"), twice).unwrap();
    std::fs::write(
        dir.join("poses.json"),
        r#"[{"label": "up", "start_s": 1, "end_s": 5, "start_s": 2}]"#,
    )
    .unwrap();
    for args in [
        &["apply", "twice.json", "log.sqlite", "--out", "c.sqlite"][..],
        &["export", "twice.json", "--to", "imucal", "--out", "i.json"],
        &[
            "calibrate",
            "log.sqlite",
            "--sensor",
            "gyro",
            "--add-to",
            "twice.json",
            "--out",
            "both.json",
        ],
        &[
            "calibrate",
            "log.sqlite",
            "--sensor",
            "accel",
            "--poses",
            "poses.json",
        ],
    ] {
        let o = run(dir, args);
        assert_eq!(o.status.code(), Some(1), "{args:?}: {}", stderr(&o));
        let e = stderr(&o);
        assert!(
            e.contains("the key `sx` is given twice")
                || e.contains("the key `start_s` is given twice"),
            "{args:?}: {e}"
        );
        for out in ["c.sqlite", "i.json", "both.json"] {
            assert!(!dir.join(out).exists(), "{args:?} wrote {out}");
        }
    }
}

/// A log whose writer stopped mid-transaction (a hot journal beside it, made here by
/// Python's sqlite3 exiting inside a transaction) is named as such with what to do, not
/// "attempt to write a readonly database: Error code 776"; the log and its journal stay.
#[test]
fn a_hot_journal_is_named_with_what_to_do() {
    let d = tempfile::tempdir().unwrap();
    let dir = d.path();
    example_copy(dir);
    let script = "import sqlite3, os\n\
        c = sqlite3.connect('log.sqlite', isolation_level=None)\n\
        c.execute('pragma journal_mode=delete'); c.execute('create table junk(a)')\n\
        c.execute('pragma cache_size=1'); c.execute('begin')\n\
        for _ in range(3000): c.execute('insert into junk values (randomblob(1000))')\n\
        os._exit(0)\n";
    let st = Command::new("python3")
        .args(["-c", script])
        .current_dir(dir)
        .status()
        .unwrap();
    assert!(st.success());
    let journal = std::fs::read(dir.join("log.sqlite-journal")).unwrap();
    let log = std::fs::read(dir.join("log.sqlite")).unwrap();
    let o = run(dir, &["inspect", "log.sqlite"]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("left its journal") && stderr(&o).contains("PRAGMA quick_check"),
        "{}",
        stderr(&o)
    );
    assert_eq!(
        std::fs::read(dir.join("log.sqlite-journal")).unwrap(),
        journal
    );
    assert_eq!(std::fs::read(dir.join("log.sqlite")).unwrap(), log);
}

/// Kalibr noise figures no sensor has (1e300, 1e-300) are refused as such when read, not
/// blamed on "NaN/inf samples" or "constant samples (a stuck sensor)" by the fit.
#[test]
fn kalibr_figures_beyond_any_sensor_are_refused_when_read() {
    let d = tempfile::tempdir().unwrap();
    let dir = d.path();
    example_copy(dir);
    for density in ["1e300", "1e-300"] {
        std::fs::write(
            dir.join("imu.yaml"),
            format!(
                "accelerometer_noise_density: {density}\naccelerometer_random_walk: 3.0e-4\ngyroscope_noise_density: 1.7e-4\ngyroscope_random_walk: 2.0e-5\nrostopic: /imu0\nupdate_rate: 100.0\n"
            ),
        )
        .unwrap();
        let o = run(
            dir,
            &[
                "calibrate",
                "log.sqlite",
                "--sensor",
                "accel",
                "--noise-from",
                "imu.yaml",
            ],
        );
        assert_eq!(o.status.code(), Some(1), "{density}: {}", stderr(&o));
        assert!(
            stderr(&o).contains("no sensor has such a figure"),
            "{density}: {}",
            stderr(&o)
        );
    }
}

/// `-` as an input is standard input for every file flag (a pose file here), and naming
/// it for two inputs of one command is refused, since it can be read once; an SQLite log
/// piped in is told to be saved as a file.
#[test]
fn standard_input_serves_one_input() {
    let d = tempfile::tempdir().unwrap();
    let dir = d.path();
    example_copy(dir);
    let poses = "label,start_s,end_s\nz_a,33.5,36.5\nx_p,0.5,4.0\ny_a,20.5,23.5\nx_a,7.5,10.5\nz_p,27.0,30.0\ny_p,14.0,17.0\n";
    let piped_bytes = |args: &[&str], input: &[u8]| {
        let mut child = Command::new(env!("CARGO_BIN_EXE_imu-calib"))
            .args(args)
            .arg("-q")
            .current_dir(dir)
            .stdin(std::process::Stdio::piped())
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        use std::io::Write;
        let _ = child.stdin.take().unwrap().write_all(input);
        child.wait_with_output().unwrap()
    };
    let piped = |args: &[&str]| piped_bytes(args, poses.as_bytes());
    let cal = [
        "calibrate",
        "log.sqlite",
        "--sensor",
        "accel",
        "--method",
        "sps",
    ];
    let o = piped(&[&cal[..], &["--poses", "-", "--json"]].concat());
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["poses"].as_array().unwrap().len(), 6);
    let o = piped(&["calibrate", "-", "--sensor", "accel", "--poses", "-"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("can be read once"), "{}", stderr(&o));
    // An SQLite log on standard input: one answer, whatever the format named (it was "read
    // it as an OARS log", then with --format oars "not an SQLite database").
    let sqlite = std::fs::read(dir.join("log.sqlite")).unwrap();
    for format in ["auto", "oars"] {
        let o = piped_bytes(&["inspect", "-", "--format", format], &sqlite);
        assert_eq!(o.status.code(), Some(1));
        assert!(
            stderr(&o).contains("an SQLite database on a pipe"),
            "{format}: {}",
            stderr(&o)
        );
    }
}
