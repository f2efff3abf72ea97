//! Crate-level behaviour: round trips, real files, segmentation against known poses, and
//! clear errors (never a panic) for bad input.

#![allow(
    clippy::float_cmp,
    reason = "a parsed decimal must be exactly the f64 of its literal"
)]

use std::path::{Path, PathBuf};

use imu_io_oars::*;
use imu_model::nalgebra::Vector3;
use rusqlite::Connection;

fn fixture(rel: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures")
        .join(rel)
}

/// A synthetic phone log: `poses` still attitudes of `still_s` seconds with 2 s smooth turns
/// between, 100 Hz accelerometer and 104 Hz gyroscope (own clocks, offset by 3 ms), white
/// noise, 1 Hz fixes.
fn synthetic(poses: &[Vector3<f64>], still_s: f64) -> (Log, Vec<(i64, i64)>) {
    let mut s = 99u64;
    let mut noise = move || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((s >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 0.035 // ~0.01 std
    };
    let turn_s = 2.0;
    let total = poses.len() as f64 * (still_s + turn_s);
    let dir_at = |t: f64| -> (Vector3<f64>, bool) {
        let k = (t / (still_s + turn_s)) as usize;
        let local = t - k as f64 * (still_s + turn_s);
        let a = poses[k.min(poses.len() - 1)].normalize();
        if local < still_s || k + 1 >= poses.len() {
            (a, true)
        } else {
            let b = poses[k + 1].normalize();
            let u = (local - still_s) / turn_s;
            let w = 0.5 - 0.5 * (std::f64::consts::PI * u).cos();
            // Rotate a onto b about their common normal (any normal for opposite faces).
            let mut axis = a.cross(&b);
            if axis.norm() < 1e-9 {
                axis = a.cross(&Vector3::new(a.z, a.x, a.y));
            }
            let angle = a.dot(&b).clamp(-1.0, 1.0).acos();
            let rot = imu_model::nalgebra::Rotation3::from_axis_angle(
                &imu_model::nalgebra::Unit::new_normalize(axis),
                w * angle,
            );
            (rot * a, false)
        }
    };
    let mut log = Log::default();
    let mut truth = Vec::new();
    for (kind, rate, offset) in [
        (StreamKind::Accelerometer, 100.0, 0i64),
        (StreamKind::Gyroscope, 104.0, 3_000_000),
    ] {
        let n = (total * rate) as i64;
        let mut ts = Vec::new();
        let mut v = Vec::new();
        for i in 0..n {
            let t = i as f64 / rate;
            ts.push(offset + (t * 1e9) as i64);
            let (d, _) = dir_at(t);
            let (d2, _) = dir_at(t + 0.01);
            let val = match kind {
                StreamKind::Accelerometer => d * 9.8,
                _ => d.cross(&d2) * 100.0, // turning rate while moving, 0 when still
            };
            v.push(
                val + Vector3::new(noise(), noise(), noise())
                    * if kind == StreamKind::Gyroscope {
                        0.1
                    } else {
                        1.0
                    },
            );
        }
        log.streams.insert(kind, Stream::new(kind, ts, v));
    }
    for k in 0..poses.len() {
        let a = k as f64 * (still_s + turn_s);
        let end = if k + 1 == poses.len() {
            total
        } else {
            a + still_s
        }; // the last stays still
        truth.push(((a * 1e9) as i64, (end * 1e9) as i64));
    }
    for i in 0..total as i64 {
        log.location.push(LocationFix {
            timestamp_ns: i * 1_000_000_000,
            latitude_deg: 35.7025 + 1e-5 * (i % 3) as f64,
            longitude_deg: 51.4,
            altitude_m: Some(1190.0 + (i % 5) as f64),
            horizontal_accuracy_m: Some(4.0),
        });
    }
    (log, truth)
}

fn faces() -> Vec<Vector3<f64>> {
    vec![
        Vector3::x(),
        -Vector3::x(),
        Vector3::y(),
        -Vector3::y(),
        Vector3::z(),
        -Vector3::z(),
        Vector3::new(1.0, 1.0, 1.0),
    ]
}

#[test]
fn round_trip_is_identical() {
    let (mut log, _) = synthetic(&faces()[..3], 3.0);
    log.events.push(Event {
        timestamp_ns: 5,
        kind: EventKind::ScreenOff,
    });
    log.events.push(Event {
        timestamp_ns: 7,
        kind: EventKind::Other("custom".into()),
    });
    log.meta.insert("device_model".into(), "synthetic".into());
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("rt.sqlite");
    write_oars(&p, &log).unwrap();
    let back = read_log(&p, Format::Oars, &ReadOptions::default()).unwrap();
    for (k, s) in &log.streams {
        let b = &back.streams[k];
        assert_eq!(b.timestamps_ns, s.timestamps_ns);
        assert_eq!(b.samples, s.samples, "{k}: bit-identical values");
        assert_eq!(b.row_ids.len(), s.len());
    }
    assert_eq!(back.location, log.location);
    assert_eq!(back.events, log.events);
    assert_eq!(back.meta, log.meta);
    assert!(back.findings.is_empty());
    // The schema, as other programs see it (plain SQL, not this crate's reader).
    let c = Connection::open(&p).unwrap();
    let cols = |t: &str| -> Vec<(String, String, bool)> {
        let mut st = c.prepare(&format!("PRAGMA table_info({t})")).unwrap();
        st.query_map([], |r| Ok((r.get(1)?, r.get(2)?, r.get::<_, i64>(3)? == 1)))
            .unwrap()
            .map(Result::unwrap)
            .collect()
    };
    let real = |n: &str| (n.to_string(), "REAL".to_string(), true);
    assert_eq!(
        cols("accelerometer"),
        vec![
            ("timestamp_ns".to_string(), "INTEGER".to_string(), true),
            real("x"),
            real("y"),
            real("z"),
            ("accuracy".to_string(), "INTEGER".to_string(), false),
        ]
    );
    assert_eq!(cols("gyroscope"), cols("accelerometer"));
    let names: Vec<String> = cols("location").into_iter().map(|c| c.0).collect();
    assert_eq!(
        names,
        [
            "timestamp_ns",
            "latitude_deg",
            "longitude_deg",
            "altitude_m",
            "horizontal_accuracy_m",
            "vertical_accuracy_m"
        ]
    );
    let (t, x): (i64, f64) = c
        .query_row(
            "SELECT timestamp_ns, x FROM accelerometer ORDER BY rowid LIMIT 1",
            [],
            |r| Ok((r.get(0)?, r.get(1)?)),
        )
        .unwrap();
    let a = &log.streams[&StreamKind::Accelerometer];
    assert_eq!((t, x), (a.timestamps_ns[0], a.samples[0].x));
    // Writing over an existing file is refused.
    assert!(matches!(
        write_oars(&p, &log),
        Err(IoError::OutputExists(_))
    ));
}

#[test]
fn segmentation_finds_known_poses_and_drops_screen_off() {
    let (mut log, truth) = synthetic(&faces(), 8.0);
    // Screen off during the fourth pose (marked by events), with garbage values.
    let (a4, b4) = truth[3];
    let (off, on) = (a4 + 2_000_000_000, a4 + 4_000_000_000);
    log.events.push(Event {
        timestamp_ns: off,
        kind: EventKind::ScreenOff,
    });
    log.events.push(Event {
        timestamp_ns: on,
        kind: EventKind::ScreenOn,
    });
    let acc = log.streams.get_mut(&StreamKind::Accelerometer).unwrap();
    for (t, v) in acc.timestamps_ns.iter().zip(acc.samples.iter_mut()) {
        if (off..on).contains(t) {
            *v += Vector3::new(((t / 10_000_000) % 7) as f64 - 3.0, 0.0, 0.0);
        }
    }
    // An unmarked noise burst in the sixth pose.
    let (a6, _) = truth[5];
    for (t, v) in acc.timestamps_ns.iter().zip(acc.samples.iter_mut()) {
        if (a6 + 3_000_000_000..a6 + 4_000_000_000).contains(t) {
            *v += Vector3::new(0.0, if (t / 10_000_000) % 2 == 0 { 0.8 } else { -0.8 }, 0.0);
        }
    }
    let a = analyse(&log, &AnalysisOptions::default());
    assert!(
        a.excluded
            .iter()
            .any(|e| e.reason == ExclusionReason::ScreenOff && e.start_ns == off)
    );
    // The screen-off garbage is found from the data too; the unmarked burst must be.
    let bursts: Vec<&Excluded> = a
        .excluded
        .iter()
        .filter(|e| e.reason == ExclusionReason::NoiseBurst && e.start_ns > b4)
        .collect();
    assert_eq!(bursts.len(), 1, "smooth turns are not bursts: {bursts:?}");
    let burst = bursts[0];
    assert!(
        burst.start_ns <= a6 + 3_000_000_000 && burst.end_ns >= a6 + 4_000_000_000 - 10_000_000
    );
    let segs = &a.segmentation.segments;
    // Seven poses; the fourth and sixth are cut in two by the exclusions (pieces >= 2 s).
    for (k, (ta, tb)) in truth.iter().enumerate() {
        let inside: Vec<&StaticSegment> = segs
            .iter()
            .filter(|s| s.start_ns >= *ta - 50_000_000 && s.end_ns <= *tb + 50_000_000)
            .collect();
        assert!(!inside.is_empty(), "pose {k} not found: {segs:?}");
        for s in &inside {
            assert!(
                !(s.start_ns < on && s.end_ns > off),
                "segment overlaps the screen-off stretch"
            );
        }
        if k == 3 || k == 5 {
            continue; // cut by the exclusions: pieces shorter than 2 s are dropped
        }
        // Boundaries within the window, the trim and a few samples of the true still span.
        let first = inside.first().unwrap();
        let last = inside.last().unwrap();
        assert!(
            (first.start_ns - ta).abs() < 1_000_000_000,
            "pose {k} start {} vs {ta}",
            first.start_ns
        );
        assert!(
            (last.end_ns - tb).abs() < 1_000_000_000,
            "pose {k} end {} vs {tb}",
            last.end_ns
        );
    }
    assert!(segs.len() <= truth.len() + 2, "{} segments", segs.len());
    let groups = distinct_attitudes(segs, 5.0);
    assert_eq!(groups.iter().max().unwrap() + 1, 7);
    // Samples of each sensor are matched by time.
    let poses = poses_for(&log, segs, imu_model::SensorKind::Gyroscope);
    assert_eq!(poses.len(), segs.len());
    let g = local_gravity(&log.location).unwrap().unwrap();
    assert!(
        (g.value_mps2 - imu_model::normal_gravity_mps2(35.70251, 1192.0).unwrap()).abs() < 1e-5
    );
}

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

fn expect_err(p: &Path, fmt: Format) -> IoError {
    read_log(p, fmt, &ReadOptions::default()).unwrap_err()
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

#[test]
fn nan_duplicate_and_backward_rows_are_reported() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("messy.sqlite");
    Connection::open(&p)
        .unwrap()
        .execute_batch(
            "CREATE TABLE accelerometer (timestamp_ns INTEGER, x REAL, y REAL, z REAL, extra TEXT);
             INSERT INTO accelerometer VALUES (10, 0, 0, 9.8, 'a'), (20, NULL, 0, 9.8, 'b'), (20, 0, 0, 9.8, 'c'),
               (30, 0, 0, 9.8, 'd'), (30, 1, 1, 1, 'dup'), (25, 0, 0, 9.8, 'back'), (40, 0, 0, 9.8, 'e');
             CREATE TABLE something_else (q INTEGER);",
        )
        .unwrap();
    let log = read_log(&p, Format::Auto, &ReadOptions::default()).unwrap();
    assert_eq!(
        log.streams[&StreamKind::Accelerometer].timestamps_ns,
        vec![10, 20, 30, 40]
    );
    // The first of a repeated timestamp survives (row 'd', not 'dup').
    let s = &log.streams[&StreamKind::Accelerometer];
    assert_eq!(s.samples[2], Vector3::new(0.0, 0.0, 9.8));
    assert_eq!(s.row_ids, vec![1, 3, 4, 7]);
    use imu_io_oars::Finding;
    let acc = StreamKind::Accelerometer;
    assert_eq!(
        log.findings,
        vec![
            Finding::NonFiniteRows {
                stream: acc,
                count: 1,
                first_ns: 20
            },
            // (20, NULL) was dropped as NaN, so (20, 'c') is no repeat; (30, 'dup') is.
            Finding::DuplicateTimestamps {
                stream: acc,
                count: 1,
                first_ns: 30
            },
            Finding::BackwardTimestamps {
                stream: acc,
                count: 1,
                first_ns: 25
            },
        ]
    );
}

/// Random bytes and mutated real files never panic any reader.
#[test]
fn fuzzed_inputs_never_panic() {
    let dir = tempfile::tempdir().unwrap();
    let (log, _) = synthetic(&faces()[..2], 2.0);
    let p = dir.path().join("base.sqlite");
    write_oars(&p, &log).unwrap();
    let base = std::fs::read(&p).unwrap();
    let text = std::fs::read(fixture("imu_tk_xsens/xsens_acc.txt")).unwrap();
    let text = &text[..20_000];
    let gnss = std::fs::read(fixture("gnsslogger/pixel6.txt")).unwrap();
    let mut s = 12345u64;
    let mut rnd = move || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        s >> 33
    };
    let spec: ColumnSpec = "t,ax,ay,az".parse().unwrap();
    for case in 0..80 {
        let f = dir.path().join(format!("fuzz{case}"));
        let bytes: Vec<u8> = match case % 4 {
            3 => {
                let mut b = gnss[..60_000].to_vec();
                for _ in 0..(1 + rnd() % 30) {
                    let i = (rnd() as usize) % b.len();
                    b[i] = b"0123456789.,e-#\nx"[(rnd() % 17) as usize];
                }
                b
            }
            0 => (0..(rnd() % 5000)).map(|_| rnd() as u8).collect(),
            1 => {
                let mut b = base.clone();
                for _ in 0..(1 + rnd() % 40) {
                    let i = (rnd() as usize) % b.len();
                    b[i] = rnd() as u8;
                }
                b
            }
            _ => {
                let mut b = text.to_vec();
                for _ in 0..(1 + rnd() % 20) {
                    let i = (rnd() as usize) % b.len();
                    b[i] = b"0123456789.,e- \nx"[(rnd() % 17) as usize];
                }
                b
            }
        };
        std::fs::write(&f, &bytes).unwrap();
        for fmt in [
            Format::Auto,
            Format::Oars,
            Format::GnssLogger,
            Format::Text {
                spec: spec.clone(),
                rate_hz: None,
            },
        ] {
            let r = std::panic::catch_unwind(|| {
                if let Ok(log) = read_log(&f, fmt.clone(), &ReadOptions::default()) {
                    let _ = analyse(&log, &AnalysisOptions::default());
                }
            });
            assert!(r.is_ok(), "case {case} panicked");
        }
    }
}

#[test]
fn real_sensor_logger_folder() {
    let log = read_log(
        fixture("sensor_logger_android"),
        Format::Auto,
        &ReadOptions::default(),
    )
    .unwrap();
    let a = &log.streams[&StreamKind::Accelerometer];
    assert_eq!(a.len(), 3000);
    // Header `time,seconds_elapsed,z,y,x`: columns mapped by name.
    assert_eq!(a.timestamps_ns[0], 1_707_663_721_345_109_200);
    assert_eq!(
        a.samples[0],
        Vector3::new(1.423729419708252, 6.9344000816345215, 7.511070251464844)
    );
    assert!(log.streams.contains_key(&StreamKind::Gyroscope));
    assert!(
        log.streams
            .contains_key(&StreamKind::AccelerometerUncalibrated)
    );
    assert_eq!(log.location.len(), 205);
    assert_eq!(log.location[0].latitude_deg, 35.1379197);
    assert_eq!(log.meta["device name"], "SM-S926U1");
    // About 16.85 ms between samples, not the 10 ms requested.
    let st = stream_stats(a).unwrap();
    assert!(
        (st.median_period_ns * 1e-6 - 16.85).abs() < 0.2,
        "{}",
        st.median_period_ns
    );
    let g = local_gravity(&log.location).unwrap().unwrap();
    assert!((g.value_mps2 - 9.797).abs() < 0.002, "{}", g.value_mps2);
}

#[test]
fn real_gnsslogger_files() {
    let log = read_log(
        fixture("gnsslogger/pixel6.txt"),
        Format::Auto,
        &ReadOptions::default(),
    )
    .unwrap();
    let a = log
        .stream_for(imu_model::SensorKind::Accelerometer)
        .unwrap();
    assert_eq!(
        a.kind,
        StreamKind::AccelerometerUncalibrated,
        "UncalAccel preferred"
    );
    assert_eq!(a.len(), 10);
    assert!(log.location.len() > 200);
    assert_eq!(log.location[0].latitude_deg, 37.4265079783);
    let log = read_log(
        fixture("gnsslogger/all_sensors_pixel7.txt"),
        Format::GnssLogger,
        &ReadOptions::default(),
    )
    .unwrap();
    let a = log
        .stream_for(imu_model::SensorKind::Accelerometer)
        .unwrap();
    assert_eq!(a.timestamps_ns, vec![16_118_836_475_732]);
    assert_eq!(a.samples[0], Vector3::new(0.17288144, 0.44925246, 9.886545));
    assert_eq!(
        log.streams[&StreamKind::Gyroscope].samples[0].x,
        -0.06261369
    );
    // A corrupt field names its line and field.
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(fixture("gnsslogger/all_sensors_pixel7.txt")).unwrap();
    let bad = text.replace("0.44925246", "0.449x5246");
    let p = dir.path().join("bad.txt");
    std::fs::write(&p, bad).unwrap();
    // The file's one accelerometer record is corrupt: left out, and the error says why no
    // accelerometer is left.
    let e = read_log(&p, Format::GnssLogger, &ReadOptions::default()).unwrap_err();
    let msg = e.to_string();
    assert!(
        msg.contains("no readable UncalAccel or Accel records")
            && msg.contains("`0.449x5246` is not a number")
            && !msg.contains("Header Description"),
        "{msg}"
    );
}

#[test]
fn mapping_reads_other_names() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("other.sqlite");
    Connection::open(&p)
        .unwrap()
        .execute_batch(
            "CREATE TABLE acc_data (ts REAL, ax REAL, ay REAL, az REAL);
             INSERT INTO acc_data VALUES (0.0, 0.0, 0.0, 1.0), (10.0, 0.0, 0.5, 1.0), (20.0, 0.0, 0.0, 1.0);
             CREATE TABLE gps (t INTEGER, lat REAL, lon REAL, alt REAL);
             INSERT INTO gps VALUES (0, 35.7, 51.4, 1190.0);",
        )
        .unwrap();
    let m = dir.path().join("map.toml");
    std::fs::write(
        &m,
        "[[stream]]\nkind = 'accelerometer'\ntable = 'acc_data'\ntime = 'ts'\ntime_unit = 'ms'\nx = 'ax'\ny = 'ay'\nz = 'az'\nscale = 9.80665\n\n[location]\ntable = 'gps'\ntime = 't'\ntime_unit = 'ms'\nlatitude = 'lat'\nlongitude = 'lon'\naltitude = 'alt'\n",
    )
    .unwrap();
    let log = read_log(&p, Format::Mapping(m.clone()), &ReadOptions::default()).unwrap();
    let a = &log.streams[&StreamKind::Accelerometer];
    assert_eq!(a.timestamps_ns, vec![0, 10_000_000, 20_000_000]);
    assert_eq!(a.samples[1], Vector3::new(0.0, 0.5 * 9.80665, 9.80665));
    assert_eq!(log.location.len(), 1);
    // A mapping naming a column that is not there says which.
    std::fs::write(&m, "[[stream]]\nkind = 'accelerometer'\ntable = 'acc_data'\ntime = 'ts'\nx = 'ax'\ny = 'ay'\nz = 'aw'\n").unwrap();
    let e = read_log(&p, Format::Mapping(m.clone()), &ReadOptions::default()).unwrap_err();
    assert!(e.to_string().contains("aw"), "{e}");
    std::fs::write(
        &m,
        "[[stream]]\nkind = 'barometer'\ntable = 'a'\ntime = 't'\nx = 'x'\ny = 'y'\nz = 'z'\n",
    )
    .unwrap();
    assert!(matches!(
        read_log(&p, Format::Mapping(m), &ReadOptions::default()),
        Err(IoError::Spec(_))
    ));
}

/// GnssLogger files of every version: v1 fixes (`Latitude`, `(UTC)TimeInMs`), v2 fixes
/// (`UnixTimeMillis`, no `elapsedRealtimeNanos`) placed on the sensors' clock through the
/// sensor records' UTC times, and a corrupt field that leaves its record out as a finding
/// with its line, never the file.
#[test]
fn gnsslogger_versions_and_corrupt_fields() {
    let utc0: i64 = 1_600_000_000_000;
    let el0: i64 = 5_000_000_000;
    for (version, fix_header) in [
        (
            "v1.4.0.0",
            "# Fix,Provider,Latitude,Longitude,Altitude,Speed,Accuracy,(UTC)TimeInMs",
        ),
        (
            "v2.0.0.1",
            "# Fix,Provider,LatitudeDegrees,LongitudeDegrees,AltitudeMeters,SpeedMps,AccuracyMeters,BearingDegrees,UnixTimeMillis",
        ),
    ] {
        let mut t = format!("# Version: {version} Platform: 10\n{fix_header}\n");
        t += "# UncalAccel,utcTimeMillis,elapsedRealtimeNanos,UncalAccelXMps2,UncalAccelYMps2,UncalAccelZMps2,BiasXMps2,BiasYMps2,BiasZMps2\n";
        let mut corrupt_line = 0;
        let mut line = 3;
        for i in 0..2000i64 {
            let (u, e) = (utc0 + i * 10, el0 + i * 10_000_000);
            t += &format!("UncalAccel,{u},{e},0.01,0.02,9.8,0,0,0\n");
            line += 1;
            if i % 100 == 0 {
                let alt = if i == 500 { "-29co.199999" } else { "1190.5" };
                let extra = if version.starts_with("v2") {
                    ",0.0"
                } else {
                    ""
                };
                t += &format!("Fix,gps,35.70,51.40,{alt},0.0,3.0{extra},{u}\n");
                line += 1;
                if i == 500 {
                    corrupt_line = line;
                }
            }
        }
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("gnss.txt");
        std::fs::write(&p, t).unwrap();
        let log = read_log(&p, Format::Auto, &ReadOptions::default()).unwrap();
        assert_eq!(log.location.len(), 19, "{version}");
        // On the sensors' clock: the first fix is at the first sensor sample.
        assert_eq!(log.location[0].timestamp_ns, el0, "{version}");
        assert_eq!(
            log.location[1].timestamp_ns,
            el0 + 1_000_000_000,
            "{version}"
        );
        assert!(
            log.findings.iter().any(|f| matches!(
                f,
                imu_io_oars::Finding::UnreadableRecords { record, count: 1, first_line, detail }
                    if record == "Fix" && *first_line == corrupt_line && detail.contains("-29co.199999")
            )),
            "{version}: {:?}",
            log.findings
        );
    }
}

/// A Sensor Logger export's other files are listed, not silently ignored.
#[test]
fn sensor_logger_lists_unread_files() {
    let log = read_log(
        fixture("sensor_logger_android"),
        Format::Auto,
        &ReadOptions::default(),
    )
    .unwrap();
    assert!(!log.meta.contains_key("unread_files"));
    let dir = tempfile::tempdir().unwrap();
    for e in std::fs::read_dir(fixture("sensor_logger_android")).unwrap() {
        let e = e.unwrap();
        std::fs::copy(e.path(), dir.path().join(e.file_name())).unwrap();
    }
    std::fs::write(
        dir.path().join("Gravity.csv"),
        "time,seconds_elapsed,z,y,x\n",
    )
    .unwrap();
    std::fs::write(dir.path().join("Orientation.csv"), "time\n").unwrap();
    let log = read_log(dir.path(), Format::Auto, &ReadOptions::default()).unwrap();
    assert_eq!(log.meta["unread_files"], "Gravity.csv, Orientation.csv");
}

/// A slow turn about the vertical during a pose moves the gyroscope but neither |a| nor
/// gravity's direction: the pose is the accelerometer's, not the gyroscope's (once the
/// accelerometer lost such poses to the gyroscope's still spans, and nothing said why).
#[test]
fn accelerometer_poses_need_only_the_accelerometer_still() {
    let (mut log, truth) = synthetic(&faces(), 6.0);
    let g = log.streams.get_mut(&StreamKind::Gyroscope).unwrap();
    // A turn about the vertical in the middle of pose 3: 0.3 rad/s, rising and falling.
    let (a, b) = truth[2];
    for (t, v) in g.timestamps_ns.iter().zip(g.samples.iter_mut()) {
        if *t > a + 1_000_000_000 && *t < b - 1_000_000_000 {
            let u = (*t - a - 1_000_000_000) as f64 / (b - a - 2_000_000_000) as f64;
            v.z += 0.3 * (std::f64::consts::PI * u).sin();
        }
    }
    let an = analyse(&log, &AnalysisOptions::default());
    let seg = &an.segmentation;
    assert_eq!(seg.accel_segments.len(), truth.len(), "{seg:?}");
    assert!(seg.segments.len() < truth.len());
    assert!(seg.removed.gyroscope_moving >= 1, "{:?}", seg.removed);
    // The accelerometer's poses come from its own segments, the gyroscope's from both.
    let acc = poses_for(
        &log,
        seg.for_sensor(imu_model::SensorKind::Accelerometer),
        imu_model::SensorKind::Accelerometer,
    );
    let gyr = poses_for(
        &log,
        seg.for_sensor(imu_model::SensorKind::Gyroscope),
        imu_model::SensorKind::Gyroscope,
    );
    assert_eq!(acc.len(), truth.len());
    assert_eq!(gyr.len(), seg.segments.len());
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
        Err(IoError::NoColumnNames(_))
    ));
}

/// A zipped Sensor Logger export (as the app shares it, its files in a folder inside the
/// zip, deflated) reads like the folder.
#[test]
fn sensor_logger_zip_reads_like_the_folder() {
    use std::io::Write;
    let folder = fixture("sensor_logger_android");
    let dir = tempfile::tempdir().unwrap();
    let zpath = dir.path().join("export.zip");
    let mut z = zip::ZipWriter::new(std::fs::File::create(&zpath).unwrap());
    let opts = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated);
    for e in std::fs::read_dir(&folder).unwrap() {
        let e = e.unwrap();
        z.start_file(
            format!("2024-02-11_15-02-01/{}", e.file_name().to_string_lossy()),
            opts,
        )
        .unwrap();
        z.write_all(&std::fs::read(e.path()).unwrap()).unwrap();
    }
    z.finish().unwrap();
    let a = read_log(&folder, Format::Auto, &ReadOptions::default()).unwrap();
    let b = read_log(&zpath, Format::Auto, &ReadOptions::default()).unwrap();
    assert_eq!(a.streams, b.streams);
    assert_eq!(a.location, b.location);
    assert_eq!(a.meta, b.meta);
    // A file that is not a zip says so.
    let bad = dir.path().join("bad.zip");
    std::fs::write(&bad, b"not a zip").unwrap();
    let e = read_log(&bad, Format::Auto, &ReadOptions::default()).unwrap_err();
    assert!(e.to_string().contains("not a readable zip file"), "{e}");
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
