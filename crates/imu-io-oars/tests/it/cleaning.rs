//! Bad rows reported, never averaged in; fuzzed input never panics.

use imu_io_oars::*;
use imu_model::nalgebra::Vector3;
use rusqlite::Connection;

use crate::{faces, fixture, synthetic};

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
    let with_ids = ReadOptions {
        row_ids: true,
        ..ReadOptions::default()
    };
    let log = read_log(&p, Format::Auto, &with_ids).unwrap();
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
