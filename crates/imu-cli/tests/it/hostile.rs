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

#[test]
fn damaged_sqlite_never_panics_and_never_leaves_output() {
    let s = Scratch::new();
    let good = std::fs::read(s.path("log.sqlite")).unwrap();
    let mut rng = Rng(0x5eed_1234_abcd_0001);
    let mut tried = 0;
    let mut variants: Vec<(String, Vec<u8>)> = vec![
        ("empty.sqlite".into(), Vec::new()),
        ("header-only.sqlite".into(), good[..100].to_vec()),
        ("one-page.sqlite".into(), good[..4096].to_vec()),
        ("half.sqlite".into(), good[..good.len() / 2].to_vec()),
        (
            "short-by-one.sqlite".into(),
            good[..good.len() - 1].to_vec(),
        ),
    ];
    let mut zeroed = good.clone();
    zeroed[16..100].fill(0);
    variants.push(("zeroed-header.sqlite".into(), zeroed));
    for k in 0..6 {
        let mut b = good.clone();
        for _ in 0..8 {
            let i = (rng.next() as usize) % b.len();
            b[i] ^= 1 << (rng.next() % 8);
        }
        variants.push((format!("flipped-{k}.sqlite"), b));
    }
    let mut pages = good.clone();
    for _ in 0..3 {
        let p = 1 + (rng.next() as usize) % (good.len() / 4096 - 1);
        for byte in &mut pages[p * 4096..(p + 1) * 4096] {
            *byte = rng.next() as u8;
        }
    }
    variants.push(("garbage-pages.sqlite".into(), pages));
    for (name, bytes) in &variants {
        std::fs::write(s.path(name), bytes).unwrap();
        run_every_command(&s, name, &mut tried);
    }
    assert!(tried >= 100, "{tried}");
}

#[test]
fn hostile_values_and_timestamps_are_findings_or_clear_errors() {
    let s = Scratch::new();
    let cases: &[(&str, &str)] = &[
        (
            "text-x.sqlite",
            "UPDATE accelerometer SET x = 'abc' WHERE rowid % 97 = 0;",
        ),
        (
            "null-y.sqlite",
            "CREATE TABLE a2 AS SELECT * FROM accelerometer; DROP TABLE accelerometer;
             ALTER TABLE a2 RENAME TO accelerometer;
             UPDATE accelerometer SET y = NULL WHERE rowid % 89 = 0;",
        ),
        (
            "blob-z.sqlite",
            "UPDATE accelerometer SET z = x'00ff' WHERE rowid % 83 = 0;",
        ),
        (
            "huge.sqlite",
            "UPDATE accelerometer SET x = 1e308 WHERE rowid % 50 = 0;",
        ),
        (
            "huge-gyro.sqlite",
            "UPDATE gyroscope SET z = -1e300 WHERE rowid % 7 = 0;",
        ),
        (
            "inf.sqlite",
            "UPDATE accelerometer SET x = 'inf' WHERE rowid % 61 = 0;",
        ),
        ("all-huge.sqlite", "UPDATE accelerometer SET x = 1e308;"),
        (
            "reversed.sqlite",
            "UPDATE accelerometer SET timestamp_ns = -timestamp_ns;",
        ),
        ("equal.sqlite", "UPDATE accelerometer SET timestamp_ns = 5;"),
        (
            "extreme.sqlite",
            "UPDATE accelerometer SET timestamp_ns = 9223372036854775807 - rowid;",
        ),
        (
            "text-time.sqlite",
            "UPDATE accelerometer SET timestamp_ns = 'soon' WHERE rowid = 10;",
        ),
        (
            "real-time.sqlite",
            "UPDATE gyroscope SET timestamp_ns = 1.5e300 WHERE rowid = 10;",
        ),
        ("zero-rows.sqlite", "DELETE FROM accelerometer;"),
        (
            "one-row.sqlite",
            "DELETE FROM accelerometer WHERE rowid > 1;",
        ),
        (
            "two-rows.sqlite",
            "DELETE FROM accelerometer WHERE rowid > 2;",
        ),
        ("no-gyro.sqlite", "DROP TABLE gyroscope;"),
        ("no-accel.sqlite", "DROP TABLE accelerometer;"),
        ("no-x.sqlite", "ALTER TABLE accelerometer DROP COLUMN x;"),
        (
            "constant.sqlite",
            "UPDATE accelerometer SET x = 0, y = 0, z = 9.8;",
        ),
        (
            "bad-location.sqlite",
            "UPDATE location SET latitude_deg = 400, altitude_m = 'high';",
        ),
        (
            "bad-events.sqlite",
            "INSERT INTO events VALUES (1, 'wobble'); INSERT INTO events VALUES ('x', 'screen_off'); INSERT INTO events VALUES (9223372036854775807, 'screen_off');",
        ),
    ];
    let mut tried = 0;
    for (name, sql) in cases {
        altered_log(&s, name, sql);
        run_every_command(&s, name, &mut tried);
    }
    // The glitch of the issue: MP and the rotations ended in a spin; now the rows are findings.
    let o = s.run(&["inspect", "huge.sqlite"]);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains("beyond any sensor's range")
            && text
                .lines()
                .filter(|l| l.contains("mean ("))
                .all(|l| !l.contains("inf") && !l.contains("NaN")),
        "{text}"
    );
    for input in ["rd", "md", "dd"] {
        let o = s.run(&[
            "calibrate",
            "huge.sqlite",
            "--sensor",
            "accel",
            "--input",
            input,
            "-q",
        ]);
        assert!(o.status.success(), "{input}: {}", stderr(&o));
    }
    assert!(tried > 150, "{tried}");
}

#[test]
fn every_output_flag_pointed_at_every_input_is_refused() {
    let s = Scratch::new();
    std::os::unix::fs::symlink(s.path("log.sqlite"), s.path("link.sqlite")).unwrap();
    std::fs::copy(
        fixture("imu_tk_xsens/gyro_static_100.txt"),
        s.path("gyro.txt"),
    )
    .unwrap();
    let base = ["calibrate", "log.sqlite", "--sensor", "accel", "-q"];
    let with = |extra: &[&'static str]| {
        let mut v: Vec<&str> = base.to_vec();
        v.extend_from_slice(extra);
        v
    };
    let cases: Vec<Vec<&str>> = vec![
        with(&["--out", "log.sqlite"]),
        with(&["--out", "link.sqlite"]),
        with(&["--out", "./log.sqlite", "--force"]),
        with(&["--check", "check.sqlite", "--out", "check.sqlite"]),
        with(&[
            "--noise-from",
            "check.sqlite",
            "--input",
            "rd",
            "--out",
            "check.sqlite",
        ]),
        with(&["--plots", "log.sqlite"]),
        vec![
            "calibrate",
            "log.sqlite",
            "--sensor",
            "gyro",
            "--method",
            "rotations",
            "--accel-calib",
            "cal.json",
            "--out",
            "cal.json",
            "--force",
        ],
        vec![
            "calibrate",
            "log.sqlite",
            "--sensor",
            "accel",
            "--with",
            "gyro.txt",
            "--with-columns",
            "t,gx,gy,gz",
            "--out",
            "gyro.txt",
            "--force",
        ],
        vec![
            "allan",
            "log.sqlite",
            "--sensor",
            "accel",
            "--plot",
            "log.sqlite",
        ],
        vec![
            "allan",
            "log.sqlite",
            "--sensor",
            "accel",
            "--kalibr",
            "link.sqlite",
            "--force",
        ],
        vec![
            "apply",
            "cal.json",
            "log.sqlite",
            "--out",
            "log.sqlite",
            "--force",
        ],
        vec![
            "apply",
            "cal.json",
            "log.sqlite",
            "--out",
            "cal.json",
            "--force",
        ],
        vec!["denoise", "log.sqlite", "--out", "link.sqlite", "--force"],
        vec![
            "denoise", "--text", "gyro.txt", "--out", "gyro.txt", "--force",
        ],
    ];
    for args in &cases {
        check_fails(&s, args, "is the input");
    }
    // The WAL file of a log is the log too.
    let c = rusqlite::Connection::open(s.path("log.sqlite")).unwrap();
    c.pragma_update(None, "journal_mode", "WAL").unwrap();
    c.pragma_update(None, "wal_autocheckpoint", 0).unwrap();
    c.execute("INSERT INTO meta VALUES ('k', 'v')", []).unwrap();
    assert!(s.path("log.sqlite-wal").exists());
    check_fails(
        &s,
        &[
            "calibrate",
            "log.sqlite",
            "--sensor",
            "accel",
            "-q",
            "--out",
            "log.sqlite-wal",
            "--force",
        ],
        "is the input",
    );
    drop(c);
}

#[test]
fn one_overwrite_rule_for_every_output() {
    let s = Scratch::new();
    let outputs: Vec<(Vec<&str>, &str)> = vec![
        (
            vec![
                "calibrate",
                "log.sqlite",
                "--sensor",
                "accel",
                "-q",
                "--out",
            ],
            "x.json",
        ),
        (
            vec!["allan", "log.sqlite", "--sensor", "accel", "--plot"],
            "x.svg",
        ),
        (
            vec!["allan", "log.sqlite", "--sensor", "accel", "--kalibr"],
            "x.yaml",
        ),
        (vec!["apply", "cal.json", "log.sqlite", "--out"], "x.sqlite"),
        (vec!["apply", "cal.json", "log.sqlite", "--out"], "x.csv"),
        (vec!["denoise", "log.sqlite", "--out"], "y.sqlite"),
    ];
    for (args, out) in outputs {
        std::fs::write(s.path(out), b"keep me").unwrap();
        let mut a = args.clone();
        a.push(out);
        check_fails(&s, &a, "--force");
        assert_eq!(std::fs::read(s.path(out)).unwrap(), b"keep me");
        a.push("--force");
        let o = s.run(&a);
        assert!(o.status.success(), "{a:?}: {}", stderr(&o));
        assert_ne!(std::fs::read(s.path(out)).unwrap(), b"keep me", "{a:?}");
    }
    // --plots: every figure is checked before the first is written.
    std::fs::create_dir(s.path("figs")).unwrap();
    std::fs::write(s.path("figs/parameters.svg"), b"keep me").unwrap();
    check_fails(
        &s,
        &[
            "calibrate",
            "log.sqlite",
            "--sensor",
            "accel",
            "-q",
            "--plots",
            "figs",
        ],
        "--force",
    );
    assert_eq!(std::fs::read_dir(s.path("figs")).unwrap().count(), 1);
    assert_eq!(
        std::fs::read(s.path("figs/parameters.svg")).unwrap(),
        b"keep me"
    );
}

/// Rows in a log's accelerometer table.
fn accel_rows(path: &Path) -> i64 {
    let c = rusqlite::Connection::open(path).unwrap();
    c.query_row("SELECT count(*) FROM accelerometer", [], |r| r.get(0))
        .unwrap()
}

#[test]
fn wal_rows_and_a_concurrent_writer_reach_the_output_whole() {
    let s = Scratch::new();
    let log = s.path("log.sqlite");
    let c = rusqlite::Connection::open(&log).unwrap();
    c.pragma_update(None, "journal_mode", "WAL").unwrap();
    c.pragma_update(None, "wal_autocheckpoint", 0).unwrap();
    let n0 = accel_rows(&log);
    let last: i64 = c
        .query_row("SELECT max(timestamp_ns) FROM accelerometer", [], |r| {
            r.get(0)
        })
        .unwrap();
    c.execute_batch("BEGIN").unwrap();
    for i in 1..=1000 {
        c.execute(
            "INSERT INTO accelerometer (timestamp_ns, x, y, z) VALUES (?1, 0.1, 0.2, 9.8)",
            [last + i * 10_000_000],
        )
        .unwrap();
    }
    c.execute("INSERT OR REPLACE INTO meta VALUES ('edited', 'yes')", [])
        .unwrap();
    c.execute_batch("COMMIT").unwrap();
    assert!(std::fs::metadata(s.path("log.sqlite-wal")).unwrap().len() > 0);
    for cmd in [
        vec!["apply", "cal.json", "log.sqlite", "--out", "o.sqlite"],
        vec!["denoise", "log.sqlite", "--out", "d.sqlite"],
    ] {
        assert_eq!(check_run(&s, &cmd, &[cmd[cmd.len() - 1]]), 0);
        let out = s.path(cmd[cmd.len() - 1]);
        assert_eq!(accel_rows(&out), n0 + 1000, "{cmd:?}");
        let o = rusqlite::Connection::open(&out).unwrap();
        let edited: String = o
            .query_row("SELECT value FROM meta WHERE key = 'edited'", [], |r| {
                r.get(0)
            })
            .unwrap();
        assert_eq!(edited, "yes");
        if cmd[0] != "apply" {
            continue;
        }
        // The appended rows are corrected too: (0.1, 0.2, 9.8) is not a corrected value.
        let raw: i64 = o
            .query_row(
                "SELECT count(*) FROM accelerometer WHERE x = 0.1 AND y = 0.2 AND z = 9.8",
                [],
                |r| r.get(0),
            )
            .unwrap();
        assert_eq!(raw, 0, "{cmd:?}: rows left uncorrected");
    }
    // A writer appending throughout: every output is a consistent snapshot, and every row in
    // it was corrected (none keeps the writer's raw value).
    let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let writer = {
        let stop = stop.clone();
        let log = log.clone();
        std::thread::spawn(move || {
            let w = rusqlite::Connection::open(&log).unwrap();
            w.busy_timeout(std::time::Duration::from_secs(5)).unwrap();
            let mut t = last + 2_000_000_000_000;
            while !stop.load(std::sync::atomic::Ordering::Relaxed) {
                w.execute_batch("BEGIN").unwrap();
                for _ in 0..50 {
                    t += 10_000_000;
                    w.execute(
                        "INSERT INTO accelerometer (timestamp_ns, x, y, z) VALUES (?1, 0.1, 0.2, 9.8)",
                        [t],
                    )
                    .unwrap();
                }
                w.execute_batch("COMMIT").unwrap();
            }
        })
    };
    for k in 0..8 {
        let out = format!("c{k}.sqlite");
        let o = s.run(&["apply", "cal.json", "log.sqlite", "--out", &out]);
        assert!(o.status.success(), "{}", stderr(&o));
        let c = rusqlite::Connection::open(s.path(&out)).unwrap();
        let ok: String = c
            .query_row("PRAGMA integrity_check", [], |r| r.get(0))
            .unwrap();
        assert_eq!(ok, "ok");
        let raw: i64 = c
            .query_row(
                "SELECT count(*) FROM accelerometer WHERE x = 0.1 AND y = 0.2 AND z = 9.8",
                [],
                |r| r.get(0),
            )
            .unwrap();
        assert_eq!(
            raw, 0,
            "{out}: rows the writer added after the read were not corrected"
        );
    }
    stop.store(true, std::sync::atomic::Ordering::Relaxed);
    writer.join().unwrap();
}

#[test]
fn a_killed_apply_leaves_nothing_under_the_final_name() {
    let s = Scratch::new();
    // A larger log: the example's accelerometer rows repeated, so that apply runs a while.
    altered_log(
        &s,
        "big.sqlite",
        "WITH RECURSIVE k(i) AS (SELECT 1 UNION ALL SELECT i + 1 FROM k WHERE i < 15)
         INSERT INTO accelerometer (timestamp_ns, x, y, z)
         SELECT a.timestamp_ns + k.i * 200000000000, a.x, a.y, a.z FROM accelerometer a, k;",
    );
    let complete = |p: &Path| {
        let c = rusqlite::Connection::open(p).unwrap();
        let ok: String = c
            .query_row("PRAGMA integrity_check", [], |r| r.get(0))
            .unwrap();
        ok == "ok" && accel_rows(p) == accel_rows(&s.path("big.sqlite"))
    };
    let staging = || {
        std::fs::read_dir(s.path(""))
            .unwrap()
            .flatten()
            .filter(|e| e.file_name().to_string_lossy().starts_with(".imu-calib-"))
            .count()
    };
    let mut outcomes = [0usize; 3];
    for (k, (signal, delay_ms)) in [
        ("KILL", 5),
        ("KILL", 40),
        ("KILL", 120),
        ("INT", 5),
        ("INT", 40),
        ("INT", 120),
        ("TERM", 60),
    ]
    .into_iter()
    .enumerate()
    {
        let out = s.path(&format!("k{k}.sqlite"));
        let staged_before = staging();
        let mut child = Command::new(BIN)
            .args(["apply", "cal.json", "big.sqlite", "--out"])
            .arg(&out)
            .current_dir(s.path(""))
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        std::thread::sleep(std::time::Duration::from_millis(delay_ms));
        let _ = Command::new("kill")
            .args([format!("-{signal}"), child.id().to_string()])
            .status();
        let status = child.wait().unwrap();
        if out.exists() {
            assert!(
                complete(&out),
                "{signal} after {delay_ms} ms: an incomplete output"
            );
            outcomes[0] += 1;
        } else {
            outcomes[1] += 1;
        }
        if signal != "KILL" && !status.success() {
            // A handled signal also removes the staging folder.
            assert_eq!(staging(), staged_before, "{signal}: staging folder left");
            // The handler's exit, or the signal itself when it came before the handler was
            // installed (a slow start): either way nothing was written.
            use std::os::unix::process::ExitStatusExt;
            assert!(
                status.code() == Some(130) || status.signal().is_some(),
                "{signal}: {status:?}"
            );
            outcomes[2] += 1;
        }
    }
    assert!(
        outcomes[1] > 0,
        "no run was interrupted in time: {outcomes:?}"
    );
}

#[test]
fn out_of_range_flags_are_refused_at_parse_time() {
    let s = Scratch::new();
    let cal = |flag: &str, v: &str| -> Vec<String> {
        vec![
            "calibrate".into(),
            "log.sqlite".into(),
            "--sensor".into(),
            "accel".into(),
            "-q".into(),
            format!("{flag}={v}"),
        ]
    };
    let mut cases: Vec<Vec<String>> = Vec::new();
    for v in ["nan", "inf", "-inf", "0", "-1", "1e300", "x"] {
        for flag in [
            "--window",
            "--threshold-factor",
            "--min-duration",
            "--init-still",
            "--gravity",
            "--gyro-scale-guess",
            "--sample-noise",
            "--level",
            "--jobs",
        ] {
            if flag == "--gyro-scale-guess" && v == "-1" {
                continue; // a negative scale is a valid start
            }
            cases.push(cal(flag, v));
        }
        cases.push(
            [
                "inspect",
                "x.txt",
                "--format",
                "text",
                "--columns",
                "ax,ay,az",
            ]
            .map(String::from)
            .into_iter()
            .chain([format!("--rate={v}")])
            .collect(),
        );
        cases.push(
            ["allan", "log.sqlite", "--sensor", "accel"]
                .map(String::from)
                .into_iter()
                .chain([format!("--per-octave={v}")])
                .collect(),
        );
        for flag in ["--count", "--samples", "--sample-std", "--gravity"] {
            cases.push(vec!["plan".into(), format!("{flag}={v}")]);
        }
    }
    // Targets: not numbers, not positive, unknown or repeated groups.
    for t in [
        "bias=nan",
        "bias=0",
        "bias=-1",
        "tilt=0.1",
        "bias=0.1,bias=0.2",
        "bias",
    ] {
        cases.push(vec!["plan".into(), format!("--target-std={t}")]);
    }
    // Counts beyond what a plan can use (they grew without bound before).
    for c in ["--count=1001", "--count=1000000000", "--samples=1000000000"] {
        cases.push(vec!["plan".into(), c.into()]);
        cases.push(vec!["plan".into(), "--sensor=gyro".into(), c.into()]);
    }
    for c in &cases {
        let a: Vec<&str> = c.iter().map(String::as_str).collect();
        let o = s.run(&a);
        assert_eq!(o.status.code(), Some(2), "{a:?}: {}", stderr(&o));
        let err = stderr(&o);
        assert!(
            err.contains("out of range")
                || err.contains("not a")
                || err.contains("finite")
                || err.contains("group"),
            "{a:?}: {err}"
        );
    }
    // In range, but longer than the recording.
    check_fails(
        &s,
        &[
            "calibrate",
            "log.sqlite",
            "--sensor",
            "accel",
            "--init-still",
            "1e5",
        ],
        "longer than the accelerometer's recording",
    );
    // The range is in the message.
    let o = s.run(&["denoise", "log.sqlite", "--out", "d.sqlite", "--level", "0"]);
    assert!(stderr(&o).contains("from 1 to 32"), "{}", stderr(&o));
    // A gravity outside Earth's is accepted with a warning.
    let o = s.run(&[
        "calibrate",
        "log.sqlite",
        "--sensor",
        "accel",
        "--gravity",
        "98.0665",
    ]);
    assert!(o.status.success());
    assert!(stderr(&o).contains("outside what Earth's surface allows"));
    // The sample noise in the documented SX,SY,SZ form.
    let o = s.run(&[
        "calibrate",
        "log.sqlite",
        "--sensor",
        "accel",
        "--input",
        "rd",
        "-q",
        "--sample-noise",
        "0.01,0.01,0.012",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn closed_and_full_standard_output() {
    let s = Scratch::new();
    for args in [
        vec!["inspect", "log.sqlite"],
        vec!["inspect", "log.sqlite", "--json"],
        vec![
            "calibrate",
            "log.sqlite",
            "--sensor",
            "accel",
            "--method",
            "all",
            "-q",
        ],
        vec![
            "calibrate",
            "log.sqlite",
            "--sensor",
            "accel",
            "--json",
            "-q",
        ],
        vec!["allan", "log.sqlite", "--sensor", "gyro"],
    ] {
        // A reader that closes the pipe at once: quiet, exit 0, no panic.
        let mut child = Command::new(BIN)
            .args(&args)
            .current_dir(s.path(""))
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        drop(child.stdout.take());
        let o = child.wait_with_output().unwrap();
        assert_eq!(o.status.code(), Some(0), "{args:?}: {}", stderr(&o));
        assert!(!stderr(&o).contains("panicked"), "{}", stderr(&o));
        // A full disk: one line, exit 1.
        let full = std::fs::OpenOptions::new()
            .write(true)
            .open("/dev/full")
            .unwrap();
        let o = Command::new(BIN)
            .args(&args)
            .current_dir(s.path(""))
            .stdout(full)
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(1), "{args:?}");
        let err = stderr(&o);
        assert!(
            err.lines().last().unwrap().contains("No space left"),
            "{err}"
        );
        assert!(!err.contains("panicked"));
    }
}

#[test]
fn text_logs_encodings_line_ends_pipes_and_links() {
    let s = Scratch::new();
    let xsens = std::fs::read_to_string(fixture("imu_tk_xsens/acc_static_100.txt")).unwrap();
    // `interval t x y z`: the interval number is skipped.
    let cols = [
        "--format",
        "text",
        "--columns",
        "_,t,ax,ay,az",
        "--units",
        "counts",
    ];
    fn inspect<'a>(name: &'a str, cols: &[&'a str]) -> Vec<&'a str> {
        let mut a = vec!["inspect", name];
        a.extend_from_slice(cols);
        a
    }
    // The same rows with other line ends, a byte-order mark, commas, tabs: all read the same.
    let segments = |name: &str| -> String {
        let o = s.run(&inspect(name, &cols));
        assert!(o.status.success(), "{name}: {}", stderr(&o));
        let t = String::from_utf8_lossy(&o.stdout).into_owned();
        t.lines()
            .filter(|l| l.contains("static segments") || l.contains("samples "))
            .collect::<Vec<_>>()
            .join("\n")
    };
    std::fs::write(s.path("lf.txt"), &xsens).unwrap();
    let want = segments("lf.txt");
    assert!(want.contains("static segments"), "{want}");
    let variants: Vec<(&str, String)> = vec![
        ("crlf.txt", xsens.replace('\n', "\r\n")),
        ("cr.txt", xsens.replace('\n', "\r")),
        ("bom.txt", format!("\u{feff}{xsens}")),
        ("comma.txt", xsens.replace(' ', ",")),
        ("tab.txt", xsens.replace(' ', "\t")),
        ("header.txt", format!("time acc_x acc_y acc_z\n{xsens}")),
    ];
    for (name, text) in &variants {
        std::fs::write(s.path(name), text).unwrap();
        assert_eq!(segments(name), want, "{name}");
    }
    // Not UTF-8: said so, with the byte.
    let mut latin = b"t ax ay az \xb5\n".to_vec();
    latin.extend_from_slice(xsens.as_bytes());
    std::fs::write(s.path("latin1.txt"), latin).unwrap();
    check_fails(&s, &inspect("latin1.txt", &cols), "not UTF-8 text");
    let utf16: Vec<u8> = "i,t,ax,ay,az\n0,0,1,2,3\n"
        .encode_utf16()
        .flat_map(|u| u.to_le_bytes())
        .collect();
    std::fs::write(s.path("utf16.txt"), [&[0xff, 0xfe][..], &utf16].concat()).unwrap();
    check_fails(&s, &inspect("utf16.txt", &cols), "not UTF-8 text");
    // A FIFO is read once.
    let fifo = s.path("pipe.txt");
    assert!(
        Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .unwrap()
            .success()
    );
    let feeder = {
        let fifo = fifo.clone();
        let text = xsens.clone();
        std::thread::spawn(move || std::fs::write(fifo, text).unwrap())
    };
    assert_eq!(segments("pipe.txt"), want.replace("pipe.txt", "lf.txt"));
    feeder.join().unwrap();
    std::fs::remove_file(&fifo).unwrap();
    // Links and folders.
    std::os::unix::fs::symlink("loop-b", s.path("loop-a")).unwrap();
    std::os::unix::fs::symlink("loop-a", s.path("loop-b")).unwrap();
    check_fails(
        &s,
        &["inspect", "loop-a"],
        "points (through others) to itself",
    );
    check_fails(&s, &["inspect", "no-such.sqlite"], "no such file");
    std::fs::create_dir(s.path("folder")).unwrap();
    check_fails(&s, &["inspect", "folder"], "is a folder");
    check_fails(
        &s,
        &["inspect", "lf.txt", "--format", "sensor-logger"],
        "is a file",
    );
    check_fails(
        &s,
        &[
            "inspect",
            "log.sqlite",
            "--format",
            "text",
            "--columns",
            "t,ax,ay,az",
        ],
        "SQLite database, not text",
    );
    // `_` skips a column whatever it holds.
    std::fs::write(
        s.path("labels.txt"),
        xsens
            .lines()
            .map(|l| format!("{l} x_a\n"))
            .collect::<String>(),
    )
    .unwrap();
    let o = s.run(&[
        "inspect",
        "labels.txt",
        "--format",
        "text",
        "--columns",
        "_,t,ax,ay,az,_",
        "--units",
        "counts",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    // Messages that were wrong.
    check_fails(
        &s,
        &[
            "inspect",
            "lf.txt",
            "--format",
            "text",
            "--columns",
            "ax,ay,az",
        ],
        "no time column",
    );
    let o = s.run(&[
        "calibrate",
        "log.sqlite",
        "--sensor",
        "accel",
        "--method",
        "all",
        "--json",
        "-q",
    ]);
    std::fs::write(s.path("report.json"), &o.stdout).unwrap();
    check_fails(
        &s,
        &["apply", "report.json", "log.sqlite", "--out", "o.sqlite"],
        "hint: write the calibration file with `imu-calib calibrate LOG --out FILE`",
    );
    check_fails(
        &s,
        &["apply", "lf.txt", "log.sqlite", "--out", "o.sqlite"],
        "not JSON",
    );
}

#[test]
fn denoise_text_reads_every_separator() {
    let s = Scratch::new();
    let rows: Vec<String> = (0..256)
        .map(|i| {
            let x = (i as f64 * 0.1).sin();
            format!("{x} {}", x * 2.0)
        })
        .collect();
    let mut outputs = Vec::new();
    for (name, sep) in [
        ("sp.txt", " "),
        ("comma.csv", ","),
        ("semi.csv", ";"),
        ("tab.tsv", "\t"),
    ] {
        let text = format!(
            "a{sep}b\n{}\n",
            rows.iter()
                .map(|r| r.replace(' ', sep))
                .collect::<Vec<_>>()
                .join("\n")
        );
        std::fs::write(s.path(name), text).unwrap();
        let out = format!("out-{name}");
        let o = s.run(&["denoise", "--text", name, "--out", &out]);
        assert!(o.status.success(), "{name}: {}", stderr(&o));
        let back = std::fs::read_to_string(s.path(&out)).unwrap();
        assert_eq!(back.lines().count(), 257, "{name}");
        assert_eq!(back.lines().next(), Some(format!("a{sep}b").as_str()));
        outputs.push(back.replace(sep, ","));
    }
    assert!(outputs.windows(2).all(|w| w[0] == w[1]));
    // A `#` comment line first (as imu_tk's interval files, fixtures/imu_tk_xsens, carry one)
    // is kept and neither the header nor the separator: the same numbers as without it.
    let text = format!("# two columns, made up\n{}\n", rows.join("\n"));
    std::fs::write(s.path("commented.txt"), text).unwrap();
    std::fs::write(s.path("plain.txt"), format!("{}\n", rows.join("\n"))).unwrap();
    for name in ["commented.txt", "plain.txt"] {
        let o = s.run(&["denoise", "--text", name, "--out", &format!("out-{name}")]);
        assert!(o.status.success(), "{name}: {}", stderr(&o));
    }
    let commented = std::fs::read_to_string(s.path("out-commented.txt")).unwrap();
    let plain = std::fs::read_to_string(s.path("out-plain.txt")).unwrap();
    assert_eq!(commented, format!("# two columns, made up\n{plain}"));
    std::fs::write(s.path("decimal-comma.csv"), "a;b\n0,5;1,5\n0,6;1,6\n").unwrap();
    check_fails(
        &s,
        &["denoise", "--text", "decimal-comma.csv", "--out", "o.csv"],
        "decimal commas",
    );
}
