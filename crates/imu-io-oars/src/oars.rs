//! Reading the OARS SQLite layout (`docs/log-format.md`): read-only, columns found by
//! name, unknown tables and columns ignored, from one snapshot (`oars_write.rs` writes it).

use std::collections::BTreeMap;
use std::path::Path;

use imu_model::nalgebra::Vector3;
use rusqlite::types::ValueRef;
use rusqlite::{Connection, OpenFlags};

use crate::clean::sanitize;
use crate::files::probe;
use crate::log::{Event, EventKind, LocationFix, Log, StreamKind};
use crate::{IoError, ReadOptions};

pub(crate) fn columns(conn: &Connection, path: &Path, table: &str) -> Result<Vec<String>, IoError> {
    let mut st = conn
        .prepare(&format!("PRAGMA table_info(\"{table}\")"))
        .map_err(|e| IoError::sqlite(path, e))?;
    let names = st
        .query_map([], |r| r.get::<_, String>(1))
        .map_err(|e| IoError::sqlite(path, e))?
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| IoError::sqlite(path, e))?;
    Ok(names)
}

pub(crate) fn require(
    path: &Path,
    table: &str,
    have: &[String],
    need: &[&str],
) -> Result<(), IoError> {
    let missing: Vec<&str> = need
        .iter()
        .copied()
        .filter(|n| !have.iter().any(|h| h == n))
        .collect();
    if missing.is_empty() {
        Ok(())
    } else {
        Err(IoError::MissingColumns {
            path: path.to_path_buf(),
            table: table.to_string(),
            missing: missing.join(", "),
            found: have.join(", "),
        })
    }
}

pub(crate) fn real(v: ValueRef<'_>) -> Result<f64, String> {
    match v {
        ValueRef::Real(x) => Ok(x),
        ValueRef::Integer(i) => Ok(i as f64),
        ValueRef::Null => Ok(f64::NAN),
        ValueRef::Text(t) => {
            let s = String::from_utf8_lossy(t);
            s.trim()
                .parse::<f64>()
                .map_err(|_| format!("text `{s}` where a number belongs"))
        }
        ValueRef::Blob(_) => Err("a blob where a number belongs".into()),
    }
}

pub(crate) fn integer(v: ValueRef<'_>) -> Result<i64, String> {
    match v {
        ValueRef::Integer(i) => Ok(i),
        ValueRef::Real(x) if x.is_finite() && x.fract() == 0.0 && x.abs() < 9.2e18 => Ok(x as i64),
        ValueRef::Null => Err("NULL timestamp".into()),
        other => Err(format!(
            "{:?} is not an integer nanosecond timestamp",
            other.data_type()
        )),
    }
}

pub(crate) fn optional(v: ValueRef<'_>) -> Option<f64> {
    real(v).ok().filter(|x| x.is_finite())
}

/// Which table and columns hold a 3-axis stream, and their units.
pub(crate) struct TableSpec<'a> {
    pub table: &'a str,
    pub time: &'a str,
    pub xyz: [&'a str; 3],
    /// `None`: integer nanoseconds; `Some(k)`: a number of units of `k` ns each.
    pub time_scale_ns: Option<f64>,
    pub value_scale: f64,
}

pub(crate) fn quote(name: &str) -> String {
    format!("\"{}\"", name.replace('"', "\"\""))
}

/// A table's rows as read, before cleaning.
pub(crate) struct RawTable {
    pub timestamps_ns: Vec<i64>,
    pub samples: Vec<Vector3<f64>>,
    pub row_ids: Vec<i64>,
}

/// Reads one table's rows in their stored order.
pub(crate) fn read_table(
    conn: &Connection,
    path: &Path,
    spec: &TableSpec<'_>,
    opts: &ReadOptions<'_>,
) -> Result<RawTable, IoError> {
    read_table_after(conn, path, spec, opts, None)
}

/// [`read_table`]; with `after`, only the rows past that rowid, in rowid order (their
/// rowids kept).
pub(crate) fn read_table_after(
    conn: &Connection,
    path: &Path,
    spec: &TableSpec<'_>,
    opts: &ReadOptions<'_>,
    after: Option<i64>,
) -> Result<RawTable, IoError> {
    let table = spec.table;
    let cols = columns(conn, path, table)?;
    require(
        path,
        table,
        &cols,
        &[spec.time, spec.xyz[0], spec.xyz[1], spec.xyz[2]],
    )?;
    let has_rowid = conn
        .prepare(&format!("SELECT rowid FROM {} LIMIT 1", quote(table)))
        .is_ok();
    if after.is_some() && !has_rowid {
        return Err(IoError::Spec(format!(
            "{}: table `{table}` has no rowid, so its new rows cannot be told from those read: read it whole",
            path.display()
        )));
    }
    let filter = rows_past(after);
    let total: i64 = conn
        .query_row(
            &format!("SELECT count(*) FROM {}{filter}", quote(table)),
            [],
            |r| r.get(0),
        )
        .map_err(|e| IoError::sqlite(path, e))?;
    let with_rowid = (opts.row_ids || after.is_some()) && has_rowid;
    let names = format!(
        "{}, {}, {}, {}",
        quote(spec.time),
        quote(spec.xyz[0]),
        quote(spec.xyz[1]),
        quote(spec.xyz[2])
    );
    let sql = match (with_rowid, after) {
        (true, Some(_)) => format!("SELECT {names}, rowid FROM {}{filter}", quote(table)),
        (true, None) => format!("SELECT {names}, rowid FROM {}", quote(table)),
        _ => format!("SELECT {names} FROM {}", quote(table)),
    };
    let mut st = conn.prepare(&sql).map_err(|e| IoError::sqlite(path, e))?;
    let mut rows = st.query([]).map_err(|e| IoError::sqlite(path, e))?;
    let cap = usize::try_from(total).unwrap_or(0);
    let (mut ts, mut v, mut ids) = (Vec::with_capacity(cap), Vec::with_capacity(cap), Vec::new());
    if with_rowid {
        ids.reserve(cap);
    }
    let mut row_no = 0usize;
    while let Some(r) = rows.next().map_err(|e| IoError::sqlite(path, e))? {
        row_no += 1;
        let bad = |column: &str, detail: String| IoError::BadValue {
            path: path.to_path_buf(),
            table: table.to_string(),
            row: row_no,
            column: column.to_string(),
            detail,
        };
        let get = |i: usize| r.get_ref(i).map_err(|e| IoError::sqlite(path, e));
        let t = match spec.time_scale_ns {
            None => integer(get(0)?).map_err(|d| bad(spec.time, d))?,
            Some(k) => {
                let t = real(get(0)?).map_err(|d| bad(spec.time, d))? * k;
                if !(t.is_finite() && t.abs() < 9.2e18) {
                    return Err(bad(spec.time, "time is not finite".into()));
                }
                t.round() as i64
            }
        };
        let x = real(get(1)?).map_err(|d| bad(spec.xyz[0], d))?;
        let y = real(get(2)?).map_err(|d| bad(spec.xyz[1], d))?;
        let z = real(get(3)?).map_err(|d| bad(spec.xyz[2], d))?;
        ts.push(t);
        v.push(Vector3::new(x, y, z) * spec.value_scale);
        if with_rowid {
            ids.push(r.get::<_, i64>(4).map_err(|e| IoError::sqlite(path, e))?);
        }
        if let Some(p) = opts.progress.filter(|_| row_no.is_multiple_of(65_536)) {
            p(table, row_no as u64, total as u64);
        }
    }
    if let Some(p) = opts.progress {
        p(table, row_no as u64, total as u64);
    }
    Ok(RawTable {
        timestamps_ns: ts,
        samples: v,
        row_ids: ids,
    })
}

/// Opens an SQLite log read-only, after checking that it is one.
pub(crate) fn open_read_only(path: &Path) -> Result<Connection, IoError> {
    if !probe(path)? {
        return Err(IoError::NotSqlite(path.to_path_buf()));
    }
    let conn = Connection::open_with_flags(
        path,
        OpenFlags::SQLITE_OPEN_READ_ONLY | OpenFlags::SQLITE_OPEN_NO_MUTEX,
    )
    .map_err(|e| IoError::sqlite(path, e))?;
    // A logger committing meanwhile holds its lock for milliseconds: wait for it.
    conn.busy_timeout(std::time::Duration::from_secs(10))
        .map_err(|e| IoError::sqlite(path, e))?;
    Ok(conn)
}

/// Opens an OARS log read-only and reads what `opts` asks for, every table from one
/// snapshot (one read transaction: a logger writing meanwhile changes nothing read).
pub(crate) fn read_oars(path: &Path, opts: &ReadOptions<'_>) -> Result<Log, IoError> {
    let conn = open_read_only(path)?;
    let tx = conn
        .unchecked_transaction()
        .map_err(|e| IoError::sqlite(path, e))?;
    let log = read_oars_in(&tx, path, opts)?;
    tx.finish().map_err(|e| IoError::sqlite(path, e))?;
    Ok(log)
}

/// Reads an OARS log from `src` and copies the very snapshot it read into the new file
/// `dst` (SQLite's backup API inside the same read transaction), so that the copy holds
/// exactly the rows read, with the same rowids, even while a logger is still writing to
/// `src` and with committed rows still in its `-wal` file. The copy is in rollback-journal
/// mode. Refuses an existing `dst`; on failure `dst` is removed.
///
/// With [`update_rows`](crate::update_rows) this is how a corrected copy of a log is made.
///
/// ```
/// use imu_io_oars::{read_snapshot, write_oars, Log, ReadOptions, Stream, StreamKind};
/// use imu_model::nalgebra::Vector3;
/// let dir = tempfile::tempdir().unwrap();
/// let (src, dst) = (dir.path().join("log.sqlite"), dir.path().join("copy.sqlite"));
/// let mut log = Log::default();
/// log.streams.insert(StreamKind::Accelerometer, Stream::new(StreamKind::Accelerometer,
///     vec![0, 10_000_000], vec![Vector3::new(0.0, 0.0, 9.8); 2]));
/// write_oars(&src, &log)?;
/// let read = read_snapshot(&src, &dst, &ReadOptions::default())?;
/// assert_eq!(read.streams[&StreamKind::Accelerometer].row_ids, vec![1, 2]);
/// assert!(dst.exists());
/// # Ok::<(), imu_io_oars::IoError>(())
/// ```
pub fn read_snapshot(
    src: impl AsRef<Path>,
    dst: impl AsRef<Path>,
    opts: &ReadOptions<'_>,
) -> Result<Log, IoError> {
    let (src, dst) = (src.as_ref(), dst.as_ref());
    if dst.symlink_metadata().is_ok() {
        return Err(IoError::OutputExists(dst.to_path_buf()));
    }
    let conn = open_read_only(src)?;
    let tx = conn
        .unchecked_transaction()
        .map_err(|e| IoError::sqlite(src, e))?;
    let opts = ReadOptions {
        row_ids: true,
        ..*opts
    };
    let log = read_oars_in(&tx, src, &opts)?;
    let copied = copy_snapshot(&tx, src, dst);
    if copied.is_err() {
        let _ = std::fs::remove_file(dst);
    }
    copied?;
    tx.finish().map_err(|e| IoError::sqlite(src, e))?;
    Ok(log)
}

/// Copies the open snapshot of `conn` into the new file `dst` in one backup step.
fn copy_snapshot(conn: &Connection, src: &Path, dst: &Path) -> Result<(), IoError> {
    let mut out = Connection::open(dst).map_err(|e| IoError::sqlite(dst, e))?;
    {
        let backup =
            rusqlite::backup::Backup::new(conn, &mut out).map_err(|e| IoError::sqlite(src, e))?;
        // One step of all pages: the whole copy is read under the open read transaction.
        match backup.step(-1).map_err(|e| IoError::sqlite(src, e))? {
            rusqlite::backup::StepResult::Done => {}
            other => {
                return Err(IoError::Unreadable {
                    path: src.to_path_buf(),
                    source: std::io::Error::other(format!(
                        "the copy did not complete ({other:?}); another program holds the log locked"
                    )),
                });
            }
        }
    }
    out.pragma_update(None, "journal_mode", "DELETE")
        .map_err(|e| IoError::sqlite(dst, e))?;
    out.close().map_err(|(_, e)| IoError::sqlite(dst, e))
}

/// Reads the rows of an OARS log past those read before: for each table, the rows past the
/// rowid `after` holds for it (all rows of a table it does not name), and `after` then holds
/// the last rowid read of each table. All tables are read from one snapshot; the metadata is
/// read whole. Appended ([`Log::append`]) to the log read before, the pieces make the log a
/// read of the whole gives (with [`ReadOptions::row_ids`], its rowids too). The way to
/// follow a log a logger is writing in time that grows with the rows written, not with the
/// log. A table without rowids cannot be read so.
///
/// ```
/// use std::collections::BTreeMap;
/// use imu_io_oars::{read_oars_after, write_oars, Log, ReadOptions, Stream, StreamKind};
/// use imu_model::nalgebra::Vector3;
/// let dir = tempfile::tempdir().unwrap();
/// let path = dir.path().join("log.sqlite");
/// let mut log = Log::default();
/// log.streams.insert(StreamKind::Accelerometer, Stream::new(StreamKind::Accelerometer,
///     vec![0, 10_000_000], vec![Vector3::new(0.0, 0.0, 9.8); 2]));
/// write_oars(&path, &log)?;
/// let mut after = BTreeMap::new();
/// let first = read_oars_after(&path, &ReadOptions::default(), &mut after)?;
/// assert_eq!(first.streams[&StreamKind::Accelerometer].len(), 2);
/// let again = read_oars_after(&path, &ReadOptions::default(), &mut after)?;
/// assert!(again.streams.is_empty()); // nothing new
/// # Ok::<(), imu_io_oars::IoError>(())
/// ```
pub fn read_oars_after(
    path: impl AsRef<Path>,
    opts: &ReadOptions<'_>,
    after: &mut BTreeMap<String, i64>,
) -> Result<Log, IoError> {
    let path = path.as_ref();
    let conn = open_read_only(path)?;
    let tx = conn
        .unchecked_transaction()
        .map_err(|e| IoError::sqlite(path, e))?;
    // The rowids move on only with a piece read whole.
    let mut next = after.clone();
    let log = read_oars_from(&tx, path, opts, Some(&mut next))?;
    tx.finish().map_err(|e| IoError::sqlite(path, e))?;
    *after = next;
    Ok(log)
}

fn read_oars_in(conn: &Connection, path: &Path, opts: &ReadOptions<'_>) -> Result<Log, IoError> {
    read_oars_from(conn, path, opts, None)
}

/// The rowid filter of a table's query past `after`'s rowid for it (none without `after`).
fn past(after: &Option<&mut BTreeMap<String, i64>>, table: &str) -> String {
    rows_past(
        after
            .as_ref()
            .map(|a| a.get(table).copied().unwrap_or(i64::MIN)),
    )
}

/// The end of a query taking the rows past rowid `after`, in rowid order (nothing without).
fn rows_past(after: Option<i64>) -> String {
    after.map_or(String::new(), |r| {
        format!(" WHERE rowid > {r} ORDER BY rowid")
    })
}

/// The largest rowid of a table, for `after` (none without it).
fn note_last(
    conn: &Connection,
    path: &Path,
    after: &mut Option<&mut BTreeMap<String, i64>>,
    table: &str,
) -> Result<(), IoError> {
    if let Some(a) = after {
        let last: Option<i64> = conn
            .query_row(
                &format!("SELECT max(rowid) FROM {}", quote(table)),
                [],
                |r| r.get(0),
            )
            .map_err(|e| IoError::sqlite(path, e))?;
        if let Some(last) = last {
            a.insert(table.to_string(), last);
        }
    }
    Ok(())
}

fn read_oars_from(
    conn: &Connection,
    path: &Path,
    opts: &ReadOptions<'_>,
    mut after: Option<&mut BTreeMap<String, i64>>,
) -> Result<Log, IoError> {
    let tables: Vec<String> = {
        let mut st = conn
            .prepare("SELECT name FROM sqlite_master WHERE type = 'table'")
            .map_err(|e| IoError::sqlite(path, e))?;
        st.query_map([], |r| r.get::<_, String>(0))
            .map_err(|e| IoError::sqlite(path, e))?
            .collect::<Result<Vec<_>, _>>()
            .map_err(|e| IoError::sqlite(path, e))?
    };
    let has = |t: &str| tables.iter().any(|x| x == t);
    // Rows past an accelerometer read before: none new is no missing table.
    let continuing = after.as_ref().is_some_and(|a| {
        [
            StreamKind::Accelerometer,
            StreamKind::AccelerometerUncalibrated,
        ]
        .iter()
        .any(|k| a.contains_key(k.table()))
    });
    let mut log = Log::default();
    for kind in opts.streams.iter().copied() {
        let table = kind.table();
        if !has(table) {
            continue;
        }
        let spec = TableSpec {
            table,
            time: "timestamp_ns",
            xyz: ["x", "y", "z"],
            time_scale_ns: None,
            value_scale: 1.0,
        };
        let from = after
            .as_ref()
            .map(|a| a.get(table).copied().unwrap_or(i64::MIN));
        let mut raw = read_table_after(conn, path, &spec, opts, from)?;
        if let (Some(a), Some(&last)) = (&mut after, raw.row_ids.last()) {
            a.insert(table.to_string(), last);
        }
        if !opts.row_ids {
            raw.row_ids = Vec::new();
        }
        let (stream, findings) = sanitize(kind, raw.timestamps_ns, raw.samples, raw.row_ids);
        log.findings.extend(findings);
        if !stream.is_empty() {
            log.streams.insert(kind, stream);
        } else if kind == StreamKind::Accelerometer && !continuing {
            return Err(IoError::EmptyTable {
                path: path.to_path_buf(),
                table: table.to_string(),
            });
        }
    }
    if opts.require_accelerometer
        && !continuing
        && !log.streams.contains_key(&StreamKind::Accelerometer)
        && !log
            .streams
            .contains_key(&StreamKind::AccelerometerUncalibrated)
    {
        return Err(IoError::MissingTable {
            path: path.to_path_buf(),
            table: "accelerometer".into(),
            found: if tables.is_empty() {
                "(none)".into()
            } else {
                tables.join(", ")
            },
        });
    }
    if has("location") {
        let cols = columns(conn, path, "location")?;
        require(
            path,
            "location",
            &cols,
            &["timestamp_ns", "latitude_deg", "longitude_deg"],
        )?;
        let opt = |c: &str| {
            if cols.iter().any(|h| h == c) {
                c.to_string()
            } else {
                "NULL".to_string()
            }
        };
        let sql = format!(
            "SELECT timestamp_ns, latitude_deg, longitude_deg, {}, {} FROM location{}",
            opt("altitude_m"),
            opt("horizontal_accuracy_m"),
            past(&after, "location")
        );
        let mut st = conn.prepare(&sql).map_err(|e| IoError::sqlite(path, e))?;
        let mut rows = st.query([]).map_err(|e| IoError::sqlite(path, e))?;
        while let Some(r) = rows.next().map_err(|e| IoError::sqlite(path, e))? {
            let g = |i: usize| r.get_ref(i).map_err(|e| IoError::sqlite(path, e));
            let (Ok(t), Some(lat), Some(lon)) = (integer(g(0)?), optional(g(1)?), optional(g(2)?))
            else {
                continue;
            };
            log.location.push(LocationFix {
                timestamp_ns: t,
                latitude_deg: lat,
                longitude_deg: lon,
                altitude_m: optional(g(3)?),
                horizontal_accuracy_m: optional(g(4)?),
            });
        }
    }
    if has("location") {
        note_last(conn, path, &mut after, "location")?;
    }
    if has("events") {
        let cols = columns(conn, path, "events")?;
        require(path, "events", &cols, &["timestamp_ns", "kind"])?;
        let sql = format!(
            "SELECT timestamp_ns, kind FROM events{}",
            past(&after, "events")
        );
        let mut st = conn.prepare(&sql).map_err(|e| IoError::sqlite(path, e))?;
        let mut rows = st.query([]).map_err(|e| IoError::sqlite(path, e))?;
        while let Some(r) = rows.next().map_err(|e| IoError::sqlite(path, e))? {
            let t = integer(r.get_ref(0).map_err(|e| IoError::sqlite(path, e))?);
            let k: Option<String> = r.get(1).ok();
            if let (Ok(t), Some(k)) = (t, k) {
                log.events.push(Event {
                    timestamp_ns: t,
                    kind: EventKind::parse(&k),
                });
            }
        }
    }
    if has("events") {
        note_last(conn, path, &mut after, "events")?;
    }
    if has("meta") {
        let cols = columns(conn, path, "meta")?;
        if cols.iter().any(|c| c == "key") && cols.iter().any(|c| c == "value") {
            let mut st = conn
                .prepare("SELECT key, value FROM meta")
                .map_err(|e| IoError::sqlite(path, e))?;
            let pairs = st
                .query_map([], |r| Ok((r.get::<_, String>(0)?, r.get::<_, String>(1)?)))
                .map_err(|e| IoError::sqlite(path, e))?;
            for (k, v) in pairs.flatten() {
                log.meta.insert(k, v);
            }
        }
    }
    Ok(log)
}
