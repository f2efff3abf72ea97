//! Writing the OARS SQLite layout: a new log in one transaction, a corrected copy, and
//! corrected values written over a copy's rows.

use std::path::Path;

use imu_model::nalgebra::Vector3;
use rusqlite::{Connection, OpenFlags};

use crate::log::{Log, StreamKind};
use crate::oars::{quote, read_snapshot};
use crate::{IoError, ReadOptions};

const SCHEMA: &str = "
CREATE TABLE meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE location (timestamp_ns INTEGER NOT NULL,
    latitude_deg REAL NOT NULL, longitude_deg REAL NOT NULL, altitude_m REAL,
    horizontal_accuracy_m REAL, vertical_accuracy_m REAL);
CREATE TABLE events (timestamp_ns INTEGER NOT NULL, kind TEXT NOT NULL);
";

/// Writes a log as a new OARS SQLite file, in one transaction. Refuses to overwrite.
///
/// Streams are written as they are; a non-finite value is stored as the text `NaN`/`inf`
/// (SQLite would turn a NaN REAL into NULL, which the schema's NOT NULL forbids), which the
/// reader parses and reports. On failure no partial file is left behind.
///
/// ```
/// use imu_io_oars::{read_log, write_oars, Format, Log, ReadOptions, Stream, StreamKind};
/// use imu_model::nalgebra::Vector3;
/// let dir = tempfile::tempdir().unwrap();
/// let path = dir.path().join("log.sqlite");
/// let mut log = Log::default();
/// log.streams.insert(StreamKind::Accelerometer, Stream::new(StreamKind::Accelerometer,
///     vec![0, 10_000_000], vec![Vector3::new(0.0, 0.0, 9.8), Vector3::new(0.0, 0.1, 9.8)]));
/// write_oars(&path, &log).unwrap();
/// let back = read_log(&path, Format::Oars, &ReadOptions::default()).unwrap();
/// assert_eq!(back.streams[&StreamKind::Accelerometer].samples, log.streams[&StreamKind::Accelerometer].samples);
/// ```
pub fn write_oars(path: impl AsRef<Path>, log: &Log) -> Result<(), IoError> {
    let path = path.as_ref();
    if path.exists() {
        return Err(IoError::OutputExists(path.to_path_buf()));
    }
    let r = write_new(path, log);
    if r.is_err() {
        let _ = std::fs::remove_file(path);
    }
    r
}

fn write_new(path: &Path, log: &Log) -> Result<(), IoError> {
    let mut conn = Connection::open(path).map_err(|e| IoError::sqlite(path, e))?;
    let tx = conn.transaction().map_err(|e| IoError::sqlite(path, e))?;
    tx.execute_batch(SCHEMA)
        .map_err(|e| IoError::sqlite(path, e))?;
    for kind in StreamKind::ALL {
        let extra = if kind.is_uncalibrated() {
            "bias_x REAL, bias_y REAL, bias_z REAL, "
        } else {
            ""
        };
        tx.execute_batch(&format!(
            "CREATE TABLE {} (timestamp_ns INTEGER NOT NULL, x REAL NOT NULL, y REAL NOT NULL, z REAL NOT NULL, {extra}accuracy INTEGER);",
            kind.table()
        ))
        .map_err(|e| IoError::sqlite(path, e))?;
    }
    {
        let mut meta = tx
            .prepare("INSERT INTO meta (key, value) VALUES (?1, ?2)")
            .map_err(|e| IoError::sqlite(path, e))?;
        for (k, v) in &log.meta {
            meta.execute((k, v)).map_err(|e| IoError::sqlite(path, e))?;
        }
        for (kind, s) in &log.streams {
            let mut ins = tx
                .prepare(&format!(
                    "INSERT INTO {} (timestamp_ns, x, y, z) VALUES (?1, ?2, ?3, ?4)",
                    kind.table()
                ))
                .map_err(|e| IoError::sqlite(path, e))?;
            for (t, v) in s.timestamps_ns.iter().zip(&s.samples) {
                if v.iter().all(|x| x.is_finite()) {
                    ins.execute((t, v.x, v.y, v.z))
                } else {
                    let f = |x: f64| x.to_string();
                    ins.execute((t, f(v.x), f(v.y), f(v.z)))
                }
                .map_err(|e| IoError::sqlite(path, e))?;
            }
        }
        let mut loc = tx
            .prepare("INSERT INTO location (timestamp_ns, latitude_deg, longitude_deg, altitude_m, horizontal_accuracy_m) VALUES (?1, ?2, ?3, ?4, ?5)")
            .map_err(|e| IoError::sqlite(path, e))?;
        for l in &log.location {
            loc.execute((
                l.timestamp_ns,
                l.latitude_deg,
                l.longitude_deg,
                l.altitude_m,
                l.horizontal_accuracy_m,
            ))
            .map_err(|e| IoError::sqlite(path, e))?;
        }
        let mut ev = tx
            .prepare("INSERT INTO events (timestamp_ns, kind) VALUES (?1, ?2)")
            .map_err(|e| IoError::sqlite(path, e))?;
        for e in &log.events {
            ev.execute((e.timestamp_ns, e.kind.as_str()))
                .map_err(|e| IoError::sqlite(path, e))?;
        }
    }
    tx.commit().map_err(|e| IoError::sqlite(path, e))
}

/// New values for rows of one stream's table, by rowid.
#[derive(Clone, Copy, Debug)]
pub struct Correction<'a> {
    /// The stream (table).
    pub stream: StreamKind,
    /// The rowids ([`crate::Stream::row_ids`]).
    pub row_ids: &'a [i64],
    /// The new values, one per rowid.
    pub values: &'a [Vector3<f64>],
}

/// Copies an OARS log to `dst` (a consistent snapshot, through SQLite's backup API) and
/// replaces the values of the given rows (by rowid), in one transaction; every other table,
/// column and row stays as it was. Refuses an existing `dst`; on failure `dst` is removed.
///
/// The rowids must come from a read of the same snapshot: where another program may still
/// be writing the log, read it with [`read_snapshot`] and correct with [`update_rows`].
pub fn write_corrected_copy(
    src: impl AsRef<Path>,
    dst: impl AsRef<Path>,
    updates: &[Correction<'_>],
) -> Result<(), IoError> {
    let (src, dst) = (src.as_ref(), dst.as_ref());
    // The snapshot copy alone: no stream needs reading.
    let only_copy = ReadOptions {
        streams: &[],
        require_accelerometer: false,
        ..ReadOptions::default()
    };
    read_snapshot(src, dst, &only_copy)?;
    let r = update_rows(dst, updates);
    if r.is_err() {
        let _ = std::fs::remove_file(dst);
    }
    r
}

/// Replaces the values of rows (by rowid) of a log in one transaction: the second half of
/// a corrected copy made with [`read_snapshot`]. Only for a copy the caller owns.
pub fn update_rows(path: impl AsRef<Path>, updates: &[Correction<'_>]) -> Result<(), IoError> {
    let dst = path.as_ref();
    let mut conn = Connection::open_with_flags(dst, OpenFlags::SQLITE_OPEN_READ_WRITE)
        .map_err(|e| IoError::sqlite(dst, e))?;
    let tx = conn.transaction().map_err(|e| IoError::sqlite(dst, e))?;
    for c in updates {
        if c.row_ids.len() != c.values.len() {
            return Err(IoError::Unusable(format!(
                "{} corrected values for {} rows of `{}`",
                c.values.len(),
                c.row_ids.len(),
                c.stream.table()
            )));
        }
        let mut st = tx
            .prepare(&format!(
                "UPDATE {} SET x = ?1, y = ?2, z = ?3 WHERE rowid = ?4",
                c.stream.table()
            ))
            .map_err(|e| IoError::sqlite(dst, e))?;
        for (id, v) in c.row_ids.iter().zip(c.values.iter()) {
            if st
                .execute((v.x, v.y, v.z, id))
                .map_err(|e| IoError::sqlite(dst, e))?
                != 1
            {
                return Err(IoError::Unusable(format!(
                    "row {id} of `{}` is not in the copy",
                    c.stream.table()
                )));
            }
        }
    }
    tx.commit().map_err(|e| IoError::sqlite(dst, e))?;
    conn.close().map_err(|(_, e)| IoError::sqlite(dst, e))
}

/// Replaces every row of a stream's table whose three values are finite numbers by `f` of
/// its timestamp (`None` where it is not an integer) and them (`f` returning `None` leaves
/// the row as it was), in one transaction, and returns how many rows were replaced and how many were left
/// as they were. Rows the reader drops
/// as duplicates or out of order are readings too, and are corrected with the rest; rows
/// with a NaN, NULL or non-numeric value are left as they were. Only for a copy the caller
/// owns (made with [`read_snapshot`]).
///
/// ```
/// use imu_io_oars::{map_rows, write_oars, Log, Stream, StreamKind};
/// use imu_model::nalgebra::Vector3;
/// let dir = tempfile::tempdir().unwrap();
/// let p = dir.path().join("log.sqlite");
/// let mut log = Log::default();
/// log.streams.insert(StreamKind::Accelerometer, Stream::new(StreamKind::Accelerometer,
///     vec![0, 0, 10], vec![Vector3::new(1.0, 2.0, 3.0), Vector3::new(1.0, 2.0, 3.0),
///     Vector3::new(f64::NAN, 0.0, 0.0)]));
/// write_oars(&p, &log)?;
/// assert_eq!(map_rows(&p, StreamKind::Accelerometer, |_t, v| Some(v * 2.0))?, (2, 1));
/// # Ok::<(), imu_io_oars::IoError>(())
/// ```
pub fn map_rows(
    path: impl AsRef<Path>,
    stream: StreamKind,
    f: impl Fn(Option<i64>, Vector3<f64>) -> Option<Vector3<f64>>,
) -> Result<(usize, usize), IoError> {
    let dst = path.as_ref();
    let table = stream.table();
    let mut conn = Connection::open_with_flags(dst, OpenFlags::SQLITE_OPEN_READ_WRITE)
        .map_err(|e| IoError::sqlite(dst, e))?;
    let tx = conn.transaction().map_err(|e| IoError::sqlite(dst, e))?;
    let mut n = 0;
    let total: i64 = tx
        .query_row(&format!("SELECT count(*) FROM {}", quote(table)), [], |r| {
            r.get(0)
        })
        .map_err(|e| IoError::sqlite(dst, e))?;
    {
        let mut read = tx
            .prepare(&format!(
                "SELECT rowid, x, y, z, timestamp_ns FROM {} WHERE typeof(x) IN ('real', 'integer') AND typeof(y) IN ('real', 'integer') AND typeof(z) IN ('real', 'integer')",
                quote(table)
            ))
            .map_err(|e| IoError::sqlite(dst, e))?;
        let mut write = tx
            .prepare(&format!(
                "UPDATE {} SET x = ?1, y = ?2, z = ?3 WHERE rowid = ?4",
                quote(table)
            ))
            .map_err(|e| IoError::sqlite(dst, e))?;
        let mut rows = read.query([]).map_err(|e| IoError::sqlite(dst, e))?;
        while let Some(r) = rows.next().map_err(|e| IoError::sqlite(dst, e))? {
            let get = |i: usize| r.get::<_, f64>(i).map_err(|e| IoError::sqlite(dst, e));
            let id: i64 = r.get(0).map_err(|e| IoError::sqlite(dst, e))?;
            let v = Vector3::new(get(1)?, get(2)?, get(3)?);
            if !v.iter().all(|x| x.abs() <= imu_model::MAX_ABS_READING) {
                continue;
            }
            let t = match r.get_ref(4).map_err(|e| IoError::sqlite(dst, e))? {
                rusqlite::types::ValueRef::Integer(t) => Some(t),
                _ => None,
            };
            let Some(w) = f(t, v) else {
                continue;
            };
            write
                .execute((w.x, w.y, w.z, id))
                .map_err(|e| IoError::sqlite(dst, e))?;
            n += 1;
        }
    }
    tx.commit().map_err(|e| IoError::sqlite(dst, e))?;
    conn.close().map_err(|(_, e)| IoError::sqlite(dst, e))?;
    Ok((n, usize::try_from(total).unwrap_or(0).saturating_sub(n)))
}
