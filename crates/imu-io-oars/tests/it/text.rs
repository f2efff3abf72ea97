//! Text tables: columns, headers, time bases, and clear errors for bad input.

use imu_io_oars::*;
use imu_model::nalgebra::Vector3;
use rusqlite::Connection;

use crate::{expect_err, faces, fixture, synthetic};

#[test]
fn real_xsens_text_file() {
    let spec: ColumnSpec = "t,ax,ay,az".parse().unwrap();
    let log = read_log(
        fixture("imu_tk_xsens/xsens_acc.txt"),
        Format::Text {
            spec,
            rate_hz: None,
        },
        &ReadOptions::default(),
    )
    .unwrap();
    let s = &log.streams[&StreamKind::Accelerometer];
    assert_eq!(s.len(), 51_175);
    assert_eq!(s.samples[0], Vector3::new(33108.0, 33329.0, 36429.0));
    assert_eq!(s.timestamps_ns[0], 29_840_000);
    let st = stream_stats(s).unwrap();
    assert!((st.rate_hz - 100.0).abs() < 1.0, "{}", st.rate_hz);
    // imu_tk's detector finds 38 intervals with a 101-sample window and k = 6 times the
    // variance of the first 50 s; this segmenter, with its trims and 2 s minimum, about the same.
    let opts = AnalysisOptions {
        segment: SegmentOptions {
            window_s: 1.01,
            initial_still_s: Some(50.0),
            trim_s: 0.0,
            ..Default::default()
        },
        ..Default::default()
    };
    let a = analyse(&log, &opts);
    let n = a.segmentation.segments.len();
    assert!((36..=40).contains(&n), "{n} segments");
    // A clean session moved by hand: the moves between poses are not noise bursts (once
    // 26 of them were reported as such).
    assert!(
        !a.excluded
            .iter()
            .any(|e| e.reason == imu_io_oars::ExclusionReason::NoiseBurst),
        "{:?}",
        a.excluded
    );
}

#[test]
fn bad_input_gives_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // Not an SQLite file.
    let p = d.join("text.sqlite");
    std::fs::write(&p, "hello, I am text\n").unwrap();
    let e = expect_err(&p, Format::Auto);
    assert!(matches!(e, IoError::NotSqlite(_)), "{e}");
    // SQLite without an accelerometer table.
    let p = d.join("noacc.sqlite");
    Connection::open(&p)
        .unwrap()
        .execute_batch("CREATE TABLE gyroscope (timestamp_ns INTEGER, x REAL, y REAL, z REAL);")
        .unwrap();
    let e = expect_err(&p, Format::Oars);
    assert!(
        matches!(e, IoError::MissingTable { .. }) && e.to_string().contains("gyroscope"),
        "{e}"
    );
    // Wrong columns.
    let p = d.join("cols.sqlite");
    Connection::open(&p)
        .unwrap()
        .execute_batch("CREATE TABLE accelerometer (t INTEGER, x REAL, y REAL, zz REAL);")
        .unwrap();
    let e = expect_err(&p, Format::Oars);
    assert!(e.to_string().contains("timestamp_ns, z"), "{e}");
    // Empty table.
    let p = d.join("empty.sqlite");
    Connection::open(&p)
        .unwrap()
        .execute_batch("CREATE TABLE accelerometer (timestamp_ns INTEGER, x REAL, y REAL, z REAL);")
        .unwrap();
    assert!(matches!(
        expect_err(&p, Format::Oars),
        IoError::EmptyTable { .. }
    ));
    // A text value in a number column names the row.
    let p = d.join("textvalue.sqlite");
    Connection::open(&p)
        .unwrap()
        .execute_batch("CREATE TABLE accelerometer (timestamp_ns INTEGER, x REAL, y REAL, z REAL); INSERT INTO accelerometer VALUES (1, 0, 0, 9.8), (2, 'oops', 0, 9.8);")
        .unwrap();
    let e = expect_err(&p, Format::Oars);
    assert!(
        matches!(&e, IoError::BadValue { row: 2, column, .. } if column == "x"),
        "{e}"
    );
    // Truncated database.
    let (log, _) = synthetic(&faces()[..2], 3.0);
    let p = d.join("full.sqlite");
    write_oars(&p, &log).unwrap();
    let bytes = std::fs::read(&p).unwrap();
    let t = d.join("truncated.sqlite");
    std::fs::write(&t, &bytes[..bytes.len() / 3]).unwrap();
    let e = expect_err(&t, Format::Oars);
    assert!(
        matches!(e, IoError::Corrupt { .. } | IoError::Sqlite { .. }),
        "{e}"
    );
    // Malformed number in a text file: line and column.
    let p = d.join("bad.csv");
    std::fs::write(&p, "t,ax,ay,az\n0.00,1,2,3\n0.01,1,2x,3\n").unwrap();
    let spec: ColumnSpec = "t,ax,ay,az".parse().unwrap();
    let e = expect_err(
        &p,
        Format::Text {
            spec: spec.clone(),
            rate_hz: None,
        },
    );
    assert!(
        matches!(&e, IoError::Parse { line: 3, column, .. } if column == "3"),
        "{e}"
    );
    assert!(e.to_string().contains("bad.csv:3"), "{e}");
    // A path that does not exist.
    assert!(matches!(
        expect_err(&d.join("nope.sqlite"), Format::Auto),
        IoError::NotFound(_)
    ));
    // A folder is not a log.
    assert!(matches!(expect_err(d, Format::Oars), IoError::NotSqlite(_)));
    // A database locked by another writer.
    let conn = Connection::open(d.join("full.sqlite")).unwrap();
    conn.execute_batch(
        "PRAGMA locking_mode = EXCLUSIVE; BEGIN EXCLUSIVE; UPDATE accelerometer SET x = x;",
    )
    .unwrap();
    let e = expect_err(&d.join("full.sqlite"), Format::Oars);
    assert!(matches!(e, IoError::Unreadable { .. }), "{e}");
    drop(conn);
}

/// `--format auto` reads a CSV with a header as other loggers and packages write it: the
/// columns by their names, the time unit from the sample rate where the name does not say,
/// semicolons with decimal commas, and bare `x,y,z` columns by the file's name.
#[test]
fn csv_with_a_header_is_read_by_its_names() {
    let rows: Vec<[f64; 4]> = (0..400)
        .map(|i| {
            let t = i as f64 * 0.01;
            [
                t,
                0.01 * (i % 7) as f64,
                -0.02,
                9.8 + 0.001 * (i % 3) as f64,
            ]
        })
        .collect();
    let dir = tempfile::tempdir().unwrap();
    let write = |name: &str, header: &str, sep: &str, time: &dyn Fn(f64) -> String, comma: bool| {
        let mut s = format!("{header}\n");
        for r in &rows {
            let v: Vec<String> = [r[1], r[2], r[3]]
                .iter()
                .map(|x| {
                    let t = format!("{x}");
                    if comma { t.replace('.', ",") } else { t }
                })
                .collect();
            s += &format!("{}{sep}{}\n", time(r[0]), v.join(sep));
        }
        let p = dir.path().join(name);
        std::fs::write(&p, s).unwrap();
        p
    };
    let secs = |t: f64| format!("{t}");
    let nanos = |t: f64| {
        format!(
            "{}",
            1_700_000_000_000_000_000i64 + (t * 1e9).round() as i64
        )
    };
    let files = [
        write("a.csv", "time,acc_x,acc_y,acc_z", ",", &secs, false),
        write(
            "b.csv",
            "timestamp,AccelXMps2,AccelYMps2,AccelZMps2",
            ",",
            &nanos,
            false,
        ),
        write(
            "c.csv",
            "Time [s];ax;ay;az",
            ";",
            &|t| format!("{t}").replace('.', ","),
            true,
        ),
        write("Accelerometer.csv", "time\tx\ty\tz", "\t", &nanos, false),
    ];
    let mut first: Option<Vec<Vector3<f64>>> = None;
    for p in &files {
        let log = read_log(p, Format::Auto, &ReadOptions::default())
            .unwrap_or_else(|e| panic!("{}: {e}", p.display()));
        assert!(log.format.contains("from its header"), "{}", log.format);
        let s = &log.streams[&StreamKind::Accelerometer];
        let st = stream_stats(s).unwrap();
        assert!(
            (st.rate_hz - 100.0).abs() < 0.01,
            "{}: {}",
            p.display(),
            st.rate_hz
        );
        match &first {
            None => first = Some(s.samples.clone()),
            Some(f) => assert_eq!(&s.samples, f, "{}", p.display()),
        }
    }
    // A header that names no sensor is not guessed at.
    let p = write("d.csv", "time,a,b,c", ",", &secs, false);
    assert!(matches!(
        read_log(&p, Format::Auto, &ReadOptions::default()),
        Err(IoError::NoColumnNames { .. })
    ));
}

/// A sample-index column with a rate is the time base: a dropped sample leaves its gap.
#[test]
fn a_sample_index_column_is_a_time_base() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("idx.txt");
    let mut t = String::new();
    for i in (0..100).filter(|i| *i != 50) {
        t += &format!("{i} 0.1 0.2 9.8\n");
    }
    std::fs::write(&p, t).unwrap();
    let spec: ColumnSpec = "i,ax,ay,az".parse().unwrap();
    let log = read_log(
        &p,
        Format::Text {
            spec: spec.clone(),
            rate_hz: Some(50.0),
        },
        &ReadOptions::default(),
    )
    .unwrap();
    let ts = &log.streams[&StreamKind::Accelerometer].timestamps_ns;
    assert_eq!(ts[49], 49 * 20_000_000);
    assert_eq!(ts[50], 51 * 20_000_000);
    let e = read_log(
        &p,
        Format::Text {
            spec,
            rate_hz: None,
        },
        &ReadOptions::default(),
    )
    .unwrap_err();
    assert!(e.to_string().contains("needs the sample rate"), "{e}");
}

/// Every field of a delimited line counts: an empty field or one more than the columns name
/// is an error at its line and column, never a shift of the next fields into its place; a
/// `_` column takes whatever it holds, an empty field too.
#[test]
fn empty_and_extra_fields_are_errors_at_their_place() {
    let dir = tempfile::tempdir().unwrap();
    let read = |name: &str, text: &str, cols: &str| {
        let p = dir.path().join(name);
        std::fs::write(&p, text).unwrap();
        read_log(
            &p,
            Format::Text {
                spec: cols.parse().unwrap(),
                rate_hz: None,
            },
            &ReadOptions::default(),
        )
    };
    let place = |r: Result<Log, IoError>| match r {
        Err(IoError::Parse { line, column, .. }) => (line, column),
        Err(e) => panic!("not a parse error: {e}"),
        Ok(l) => panic!("read: {:?}", l.streams),
    };
    // The issue's line: `0,1,,3,4` with t,ax,ay,az read ay = 3, az = 4 before.
    let body = "0,1,2,3\n0.01,1,,3\n0.02,1,2,3\n";
    assert_eq!(
        place(read("empty.csv", body, "t,ax,ay,az")),
        (2, "3".into())
    );
    // An empty field on the first line makes no header of it.
    assert_eq!(
        place(read("first.csv", "0,1,,3\n0.01,1,2,3\n", "t,ax,ay,az")),
        (1, "3".into())
    );
    // One field more than the columns name: an error at the extra column.
    assert_eq!(
        place(read("extra.csv", "0,1,2,3,4\n0.01,1,2,3,4\n", "t,ax,ay,az")),
        (1, "5".into())
    );
    // Spaces: runs of them separate, so no field is empty, but an extra one still counts.
    assert_eq!(
        place(read("extra.txt", "0 1 2 3 4\n", "t,ax,ay,az")),
        (1, "5".into())
    );
    // Semicolons with decimal commas.
    assert_eq!(
        place(read("semi.csv", "0;1,5;;3\n", "t,ax,ay,az")),
        (1, "3".into())
    );
    // `_` takes an empty field; the readings are where the columns say.
    let log = read(
        "skip.csv",
        "t,ax,note,ay,az\n0,1,,2,3\n0.01,4,x,5,6\n",
        "t,ax,_,ay,az",
    )
    .unwrap();
    let a = &log.streams[&StreamKind::Accelerometer];
    assert_eq!(a.samples[0], Vector3::new(1.0, 2.0, 3.0));
    assert_eq!(a.samples[1], Vector3::new(4.0, 5.0, 6.0));
    assert_eq!(a.timestamps_ns, vec![0, 10_000_000]);
}

/// Text with no header and no column layout: the error says what its lines hold and the
/// likely layout, and whether a sample rate is needed too (one message, not one retry per
/// missing setting).
#[test]
fn headerless_text_is_told_its_likely_columns() {
    let dir = tempfile::tempdir().unwrap();
    let lines = |first: &dyn Fn(usize) -> Option<String>, rest: usize| -> String {
        (0..40)
            .map(|i| {
                let mut f: Vec<String> = first(i).into_iter().collect();
                f.extend(
                    (0..rest).map(|k| format!("{}", 0.01 * (k as f64) + 1e-3 * (i % 3) as f64)),
                );
                f.join(" ") + "\n"
            })
            .collect()
    };
    let cases: [(&str, String, &str, bool); 5] = [
        ("six.txt", lines(&|_| None, 6), "ax,ay,az,gx,gy,gz", true),
        (
            "t_s.txt",
            lines(&|i| Some(format!("{}", i as f64 * 0.01)), 6),
            "t,ax,ay,az,gx,gy,gz",
            false,
        ),
        (
            "t_ms.txt",
            lines(&|i| Some(format!("{}", 1000 + i * 10)), 3),
            "t_ms,ax,ay,az",
            false,
        ),
        (
            "index.txt",
            lines(&|i| Some(i.to_string()), 6),
            "i,ax,ay,az,gx,gy,gz",
            true,
        ),
        (
            "five.txt",
            lines(&|i| Some(format!("{}", i as f64 * 0.01)), 4),
            "t,ax,ay,az,_",
            false,
        ),
    ];
    for (name, text, want, rate) in cases {
        let p = dir.path().join(name);
        std::fs::write(&p, &text).unwrap();
        match read_log(&p, Format::Auto, &ReadOptions::default()) {
            Err(IoError::NoColumnNames {
                proposal,
                needs_rate,
                ..
            }) => {
                assert_eq!(proposal.as_deref(), Some(want), "{name}");
                assert_eq!(needs_rate, rate, "{name}");
            }
            other => panic!("{name}: {other:?}"),
        }
        // The layout proposed reads the file.
        let spec: ColumnSpec = want.parse().unwrap();
        let log = read_log(
            &p,
            Format::Text {
                spec,
                rate_hz: rate.then_some(100.0),
            },
            &ReadOptions::default(),
        )
        .unwrap();
        assert_eq!(log.streams[&StreamKind::Accelerometer].len(), 40, "{name}");
    }
    // A rate already given is not asked for again.
    let p = dir.path().join("six.txt");
    let with_rate = ReadOptions {
        text_rate_hz: Some(100.0),
        ..Default::default()
    };
    assert!(matches!(
        read_log(&p, Format::Auto, &with_rate),
        Err(IoError::NoColumnNames {
            needs_rate: false,
            ..
        })
    ));
}

/// A header that names the columns but no time: the sample rate given is the time base
/// (it was ignored, and the rate asked for again).
#[test]
fn a_header_without_time_takes_the_rate_given() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("acc.csv");
    let mut text = String::from("acc_x,acc_y,acc_z\n");
    for i in 0..50 {
        text += &format!("0.0,{},9.8\n", 1e-3 * (i % 2) as f64);
    }
    std::fs::write(&p, text).unwrap();
    assert!(matches!(
        read_log(&p, Format::Auto, &ReadOptions::default()),
        Err(IoError::NoTimeBase { .. })
    ));
    let opts = ReadOptions {
        text_rate_hz: Some(102.4),
        ..Default::default()
    };
    let log = read_log(&p, Format::Auto, &opts).unwrap();
    let a = &log.streams[&StreamKind::Accelerometer];
    assert_eq!(a.len(), 50);
    assert_eq!(a.timestamps_ns[1], (1e9 / 102.4_f64).round() as i64);
}

/// A text log of `rows` lines, `t,ax,ay,az` with a header, a comment and blank lines, with
/// the line ends `eol` (after a byte-order mark when `bom`).
fn long_table(rows: usize, eol: &str, bom: bool) -> String {
    let mut t = String::new();
    if bom {
        t.push('\u{feff}');
    }
    t.push_str(&format!(
        "# made by a test{eol}time,accX,accY,accZ{eol}{eol}"
    ));
    for i in 0..rows {
        let n = ((i * 7919) % 23) as f64 / 1000.0;
        t.push_str(&format!("{:.3},{n},{},9.81{eol}", i as f64 * 0.01, -n));
        if i % 5000 == 4999 {
            t.push_str(&format!("# {i}{eol}"));
        }
    }
    t
}

/// A file read line by line (a header table past the first 256 kB, a column spec) gives
/// every row as written, and what the same text in memory (line ends made `\n`) gives, for
/// `\n`, `\r\n` and lone `\r` line ends and a byte-order mark; and an error in a line far
/// into the file names its line and offset.
#[test]
fn text_read_line_by_line_equals_text_read_whole() {
    let dir = tempfile::tempdir().unwrap();
    for (eol, bom) in [("\n", false), ("\r\n", true), ("\r", false)] {
        let text = long_table(30_000, eol, bom);
        assert!(text.len() > 600_000);
        let path = dir.path().join("long.csv");
        std::fs::write(&path, &text).unwrap();
        // The whole text as a file's is read: line ends made `\n`, the mark dropped.
        let plain = text
            .trim_start_matches('\u{feff}')
            .replace("\r\n", "\n")
            .replace('\r', "\n");
        let whole = read_log_text("long.csv", &plain, Format::Auto).unwrap();
        let lines = read_log(&path, Format::Auto, &ReadOptions::default()).unwrap();
        assert_eq!(lines.streams, whole.streams, "{eol:?}");
        assert_eq!(lines.findings, whole.findings, "{eol:?}");
        assert_eq!(lines.format, whole.format, "{eol:?}");
        // Every row as written: the time and the three values of the generator.
        let s = &lines.streams[&StreamKind::Accelerometer];
        assert_eq!(s.len(), 30_000);
        for (i, (t, v)) in s.timestamps_ns.iter().zip(&s.samples).enumerate() {
            let n = ((i * 7919) % 23) as f64 / 1000.0;
            let t_written: f64 = format!("{:.3}", i as f64 * 0.01).parse().unwrap();
            assert_eq!(*t, (t_written * 1e9).round() as i64, "{eol:?} row {i}");
            assert_eq!(*v, Vector3::new(n, -n, 9.81), "{eol:?} row {i}");
        }
        let spec: ColumnSpec = "t,ax,ay,az".parse().unwrap();
        let format = Format::Text {
            spec,
            rate_hz: None,
        };
        let by_spec = read_log(&path, format.clone(), &ReadOptions::default()).unwrap();
        let whole_by_spec = read_log_text("long.csv", &plain, format).unwrap();
        assert_eq!(by_spec.streams, whole_by_spec.streams, "{eol:?}");
    }
    // A bad field and a byte that is not UTF-8, both on line 20,004 (of 20,000 rows after
    // the comment, header and blank line, and the comment every 5,000 rows).
    let text = long_table(30_000, "\n", false);
    let line_start =
        |no: usize| -> usize { text.split_inclusive('\n').take(no - 1).map(str::len).sum() };
    let at = line_start(20_004);
    let mut bad = text.clone();
    bad.replace_range(at..at + 1, "x");
    let path = dir.path().join("bad.csv");
    std::fs::write(&path, &bad).unwrap();
    let e = read_log(&path, Format::Auto, &ReadOptions::default()).unwrap_err();
    assert!(
        matches!(&e, IoError::Parse { line: 20_004, column, .. } if column == "1"),
        "{e}"
    );
    let mut bytes = text.into_bytes();
    bytes[at + 2] = 0xff;
    std::fs::write(&path, &bytes).unwrap();
    let e = read_log(&path, Format::Auto, &ReadOptions::default()).unwrap_err();
    assert!(
        matches!(&e, IoError::NotText { offset, value: 0xff, .. } if *offset == at + 2),
        "{e}"
    );
}
