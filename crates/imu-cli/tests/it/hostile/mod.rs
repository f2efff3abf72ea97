//! The binary against hostile inputs and conditions it makes itself (fixed seeds): damaged,
//! truncated and bit-flipped SQLite; wrong column types, NULL, blobs, huge and non-finite
//! values; reversed, equal and extreme timestamps; 0, 1 and 2 rows; WAL files with
//! uncheckpointed rows and a concurrent writer; text encodings, line ends and separators;
//! links, FIFOs and folders; every output flag pointed at every input; kills during
//! `apply`; out-of-range flags; closed and full standard output.
//!
//! Every run is checked for what a user relies on: an exit code of 0, 1 or 2; no panic;
//! on failure one `error:` line on stderr; inputs byte-identical afterwards; after a
//! failure nothing under the output's name and no staging folder left behind.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

const BIN: &str = env!("CARGO_BIN_EXE_imu-calib");

fn fixture(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures")
        .join(name)
}

/// A scratch folder with a copy of the example log and a calibration made from it.
struct Scratch {
    dir: tempfile::TempDir,
}

impl Scratch {
    fn new() -> Self {
        let dir = tempfile::tempdir().unwrap();
        std::fs::copy(fixture("example.sqlite"), dir.path().join("log.sqlite")).unwrap();
        std::fs::copy(
            fixture("example-check.sqlite"),
            dir.path().join("check.sqlite"),
        )
        .unwrap();
        crate::common::write_still_log(&dir.path().join("still.csv"));
        let s = Self { dir };
        let o = s.run(&[
            "calibrate",
            "log.sqlite",
            "--sensor",
            "accel",
            "--out",
            "cal.json",
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        s
    }
    fn path(&self, name: &str) -> PathBuf {
        self.dir.path().join(name)
    }
    fn run(&self, args: &[&str]) -> Output {
        Command::new(BIN)
            .args(args)
            .current_dir(self.dir.path())
            .stdin(Stdio::null())
            .output()
            .unwrap()
    }
    /// A digest of every file's bytes, by name (staging folders show up as names too). An
    /// SQLite `-shm` file is SQLite's shared index, which every reader updates: its bytes are
    /// not the user's data and are not compared.
    fn snapshot(&self) -> BTreeMap<String, u64> {
        use std::hash::{Hash, Hasher};
        let mut m = BTreeMap::new();
        for e in std::fs::read_dir(self.dir.path()).unwrap().flatten() {
            let name = e.file_name().to_string_lossy().into_owned();
            let meta = std::fs::symlink_metadata(e.path()).unwrap();
            let mut h = std::collections::hash_map::DefaultHasher::new();
            if meta.is_file() && !name.ends_with("-shm") {
                std::fs::read(e.path()).unwrap().hash(&mut h);
            }
            m.insert(name, h.finish());
        }
        m
    }
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Runs a command that may succeed or fail, and checks the promises either way; `outputs`
/// are the files it may create. Returns the exit code.
fn check_run(s: &Scratch, args: &[&str], outputs: &[&str]) -> i32 {
    check_run_output(s, args, outputs).0
}

/// [`check_run`], also returning the command's standard error.
fn check_run_output(s: &Scratch, args: &[&str], outputs: &[&str]) -> (i32, String) {
    let before = s.snapshot();
    let o = s.run(args);
    let code = o.status.code().unwrap_or(-1);
    let err = stderr(&o);
    assert!(
        matches!(code, 0..=2),
        "{args:?}: exit {code} (a signal or a panic)\n{err}"
    );
    assert!(!err.contains("panicked"), "{args:?}: panic\n{err}");
    let after = s.snapshot();
    for (name, bytes) in &before {
        assert_eq!(
            after.get(name),
            Some(bytes),
            "{args:?}: input {name} changed"
        );
    }
    for name in after.keys() {
        if before.contains_key(name) {
            continue;
        }
        assert!(
            !name.starts_with(".imu-calib-"),
            "{args:?}: staging folder {name} left behind"
        );
        assert!(
            code == 0 && outputs.contains(&name.as_str()),
            "{args:?}: exit {code} left {name} behind\n{err}"
        );
    }
    if code == 1 {
        let errors = err.lines().filter(|l| l.starts_with("error")).count();
        assert_eq!(errors, 1, "{args:?}: one error line expected\n{err}");
        // The error ends the output, or its hint line after it.
        let mut last = err.lines().rev();
        let end = match last.next().unwrap_or("") {
            h if h.starts_with("hint: ") => last.next().unwrap_or(""),
            l => l,
        };
        assert!(end.starts_with("error: "), "{err}");
    }
    (code, err)
}

/// A failure with one clear line that contains `needle`.
fn check_fails(s: &Scratch, args: &[&str], needle: &str) {
    let (code, err) = check_run_output(s, args, &[]);
    assert!(
        code == 1 || code == 2,
        "{args:?}: exit {code}, expected a failure"
    );
    assert!(
        err.contains(needle),
        "{args:?}: the message should say `{needle}`:\n{err}"
    );
}

/// Runs SQL on a copy of the example log, named `name`.
fn altered_log(s: &Scratch, name: &str, sql: &str) {
    std::fs::copy(s.path("log.sqlite"), s.path(name)).unwrap();
    let c = rusqlite::Connection::open(s.path(name)).unwrap();
    c.execute_batch(sql).unwrap();
}

/// The commands a user runs on a log, with the outputs they may write.
fn every_command(log: &str) -> Vec<(Vec<String>, Vec<&'static str>)> {
    let v = |a: &[&str]| a.iter().map(|x| x.to_string()).collect::<Vec<_>>();
    vec![
        (v(&["inspect", log]), vec![]),
        (v(&["inspect", log, "--json"]), vec![]),
        (v(&["calibrate", log, "--sensor", "accel", "-q"]), vec![]),
        (
            v(&[
                "calibrate",
                log,
                "--sensor",
                "accel",
                "--method",
                "all",
                "--input",
                "all",
                "-q",
                "--out",
                "o.json",
            ]),
            vec!["o.json"],
        ),
        (v(&["calibrate", log, "--sensor", "gyro", "-q"]), vec![]),
        (
            v(&[
                "calibrate",
                log,
                "--sensor",
                "gyro",
                "--method",
                "rotations",
                "-q",
            ]),
            vec![],
        ),
        (
            v(&["apply", "cal.json", log, "--out", "o.sqlite"]),
            vec!["o.sqlite"],
        ),
        (
            v(&["apply", "cal.json", log, "--out", "o.csv"]),
            vec!["o.csv"],
        ),
        (v(&["denoise", log, "--out", "d.sqlite"]), vec!["d.sqlite"]),
        (
            v(&["allan", log, "--sensor", "gyro", "--kalibr", "k.yaml"]),
            vec!["k.yaml"],
        ),
    ]
}

fn run_every_command(s: &Scratch, log: &str, tried: &mut usize) {
    for (args, outs) in every_command(log) {
        let a: Vec<&str> = args.iter().map(String::as_str).collect();
        check_run(s, &a, &outs);
        *tried += 1;
        for o in outs {
            let _ = std::fs::remove_file(s.path(o));
        }
    }
}

/// A small deterministic generator (xorshift), so that CI runs the same damage every time.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }
}

/// Rows in a log's accelerometer table.
fn accel_rows(path: &Path) -> i64 {
    let c = rusqlite::Connection::open(path).unwrap();
    c.query_row("SELECT count(*) FROM accelerometer", [], |r| r.get(0))
        .unwrap()
}

mod flags;
mod logs;
mod outputs;
