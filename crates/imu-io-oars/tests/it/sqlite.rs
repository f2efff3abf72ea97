//! OARS SQLite logs: round trips and mapped layouts.

use imu_io_oars::*;
use imu_model::nalgebra::Vector3;
use rusqlite::Connection;

use crate::{faces, synthetic};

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
    let with_ids = ReadOptions {
        row_ids: true,
        ..ReadOptions::default()
    };
    let ids = read_log(&p, Format::Oars, &with_ids).unwrap();
    for (k, s) in &log.streams {
        let b = &back.streams[k];
        assert_eq!(b.timestamps_ns, s.timestamps_ns);
        assert_eq!(b.samples, s.samples, "{k}: bit-identical values");
        // Row ids only when asked for (they are for writing values back).
        assert!(b.row_ids.is_empty());
        assert_eq!(
            ids.streams[k].row_ids,
            (1..=s.len() as i64).collect::<Vec<_>>()
        );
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
