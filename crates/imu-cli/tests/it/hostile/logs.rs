//! Hostile logs: damaged SQLite and ROS bags (ROS 1, MCAP, ROS 2 SQLite), hostile values and timestamps, WAL rows and a concurrent
//! writer, text encodings, line ends, separators, pipes and links.

use super::*;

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
fn damaged_bags_never_panic_and_never_leave_output() {
    let s = Scratch::new();
    let mut rng = Rng(0x5eed_1234_abcd_0002);
    let mut tried = 0;
    for (rel, ext) in [
        ("ros/session.bag", "bag"),
        ("ros/chunked_bz2.bag", "bag"),
        ("ros/short_lz4.bag", "bag"),
        ("ros/short_mcap/short_mcap.mcap", "mcap"),
        ("ros/foxglove_ros1.mcap", "mcap"),
        ("ros/short_db3/short_db3.db3", "db3"),
    ] {
        let good = std::fs::read(fixture(rel)).unwrap();
        let mut variants = vec![
            ("half", good[..good.len() / 2].to_vec()),
            ("short-by-one", good[..good.len() - 1].to_vec()),
            ("magic-only", good[..16.min(good.len())].to_vec()),
        ];
        for k in 0..2 {
            let mut b = good.clone();
            for _ in 0..6 {
                let i = (rng.next() as usize) % b.len();
                b[i] ^= 1 << (rng.next() % 8);
            }
            variants.push((if k == 0 { "flipped-0" } else { "flipped-1" }, b));
        }
        for (what, bytes) in variants {
            let name = format!("{}-{what}.{ext}", rel.replace('/', "_"));
            std::fs::write(s.path(&name), bytes).unwrap();
            run_every_command(&s, &name, &mut tried);
        }
    }
    assert!(tried >= 250, "{tried}");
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
