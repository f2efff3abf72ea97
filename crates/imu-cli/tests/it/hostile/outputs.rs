//! Hostile conditions for outputs: every output flag pointed at every input, one overwrite
//! rule, kills during `apply`, closed and full standard output.

use super::*;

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
            vec!["allan", "still.csv", "--sensor", "accel", "--plot"],
            "x.svg",
        ),
        (
            vec!["allan", "still.csv", "--sensor", "accel", "--kalibr"],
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
        vec!["allan", "still.csv", "--sensor", "gyro"],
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
