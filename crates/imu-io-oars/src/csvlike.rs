//! The two phone-app text formats: Sensor Logger's CSV folder and Google's GnssLogger file.
//! Columns and fields are found by their header names, never by position.

use std::collections::HashMap;
use std::path::Path;

use imu_model::nalgebra::Vector3;

use crate::IoError;
use crate::clean::sanitize;
use crate::log::{LocationFix, Log, StreamKind};

use crate::files::read_text_file;

fn parse_f64(path: &Path, line: usize, column: &str, text: &str) -> Result<f64, IoError> {
    text.trim().parse::<f64>().map_err(|_| IoError::Parse {
        path: path.to_path_buf(),
        line,
        column: column.to_string(),
        detail: format!("`{text}` is not a number"),
    })
}

fn parse_i64(path: &Path, line: usize, column: &str, text: &str) -> Result<i64, IoError> {
    text.trim().parse::<i64>().map_err(|_| IoError::Parse {
        path: path.to_path_buf(),
        line,
        column: column.to_string(),
        detail: format!("`{text}` is not an integer nanosecond time"),
    })
}

/// A Sensor Logger export: the folder, or the zip file the app shares (its entries read
/// only when used, each within [`MAX_ZIP_RATIO`] and [`MAX_ZIP_ENTRY_BYTES`]).
enum Export {
    Folder(std::path::PathBuf),
    Zip {
        path: std::path::PathBuf,
        /// Each file's name (without the folders inside the zip) and its entry's index.
        entries: HashMap<String, usize>,
    },
}

/// The largest ratio of an entry's size to its compressed size read from a zip: CSV
/// compresses some tenfold, a zip bomb a thousandfold.
pub const MAX_ZIP_RATIO: u64 = 200;

/// The largest entry read from a zip, bytes (the text of a day of 500 Hz samples).
pub const MAX_ZIP_ENTRY_BYTES: u64 = 4 << 30;

impl Export {
    fn open(path: &Path) -> Result<Self, IoError> {
        if path.is_dir() {
            return Ok(Self::Folder(path.to_path_buf()));
        }
        let is_zip = path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("zip"));
        if !is_zip {
            return Err(IoError::Unusable(format!(
                "{} is a file: a Sensor Logger export is a folder of CSV files (TotalAcceleration.csv, Gyroscope.csv, ...) or the zip file the app shares",
                path.display()
            )));
        }
        let mut z = Self::archive(path)?;
        let mut entries: HashMap<String, usize> = HashMap::new();
        let mut full_names: HashMap<String, String> = HashMap::new();
        for i in 0..z.len() {
            let entry = z.by_index_raw(i).map_err(|e| {
                IoError::Unusable(format!("{}: entry {i} unreadable ({e})", path.display()))
            })?;
            if entry.is_dir() {
                continue;
            }
            // The export's files may sit in a folder inside the zip.
            let full = entry
                .name()
                .map_err(|e| {
                    IoError::Unusable(format!("{}: entry {i} unreadable ({e})", path.display()))
                })?
                .to_string();
            let name = full.rsplit('/').next().unwrap_or_default().to_string();
            if let Some(other) = full_names.insert(name.clone(), full.clone()) {
                return Err(IoError::Unusable(format!(
                    "{}: two entries are named {name} ({other} and {full}), and only one can be read: unzip it and keep the one you mean",
                    path.display()
                )));
            }
            entries.insert(name, i);
        }
        Ok(Self::Zip {
            path: path.to_path_buf(),
            entries,
        })
    }

    fn archive(path: &Path) -> Result<zip::ZipArchive<std::fs::File>, IoError> {
        let f = std::fs::File::open(path).map_err(|e| crate::error::unreadable(path, e))?;
        zip::ZipArchive::new(f).map_err(|e| {
            IoError::Unusable(format!("{}: not a readable zip file ({e})", path.display()))
        })
    }

    /// One entry's text, read within the limits: UTF-8, at most [`MAX_ZIP_ENTRY_BYTES`],
    /// and at most [`MAX_ZIP_RATIO`] times its compressed size.
    fn read_entry(path: &Path, name: &str, index: usize) -> Result<String, IoError> {
        use std::io::Read;
        let mut z = Self::archive(path)?;
        let entry = z.by_index(index).map_err(|e| {
            IoError::Unusable(format!("{}: {name}: unreadable ({e})", path.display()))
        })?;
        let limit = MAX_ZIP_ENTRY_BYTES.min(entry.compressed_size().max(1) * MAX_ZIP_RATIO);
        let declared = entry.size();
        let too_big = |size: String| {
            IoError::Unusable(format!(
                "{}: {name} expands to {size} from {} bytes (a ratio beyond {MAX_ZIP_RATIO}, or beyond {} GiB): not read, as a zip bomb would be; unzip it and read the folder if it is really so large",
                path.display(),
                entry.compressed_size(),
                MAX_ZIP_ENTRY_BYTES >> 30
            ))
        };
        if declared > limit {
            return Err(too_big(format!("{declared} bytes")));
        }
        let mut bytes = Vec::with_capacity(declared as usize);
        let mut bounded = entry.take(limit + 1);
        bounded.read_to_end(&mut bytes).map_err(|e| {
            IoError::Unusable(format!("{}: {name}: unreadable ({e})", path.display()))
        })?;
        if bytes.len() as u64 > limit {
            return Err(IoError::Unusable(format!(
                "{}: {name} expands beyond {limit} bytes (more than its header says): not read, as a zip bomb would be",
                path.display()
            )));
        }
        crate::files::text_of(&path.join(name), bytes)
    }

    /// The path of one of the export's files, for messages.
    fn path_of(&self, name: &str) -> std::path::PathBuf {
        match self {
            Self::Folder(d) => d.join(name),
            Self::Zip { path, .. } => path.join(name),
        }
    }

    /// A file's text, `None` when the export lacks it.
    fn read(&self, name: &str) -> Result<Option<String>, IoError> {
        match self {
            Self::Folder(d) => {
                let p = d.join(name);
                if p.exists() {
                    read_text_file(&p).map(Some)
                } else {
                    Ok(None)
                }
            }
            Self::Zip { path, entries } => match entries.get(name) {
                Some(i) => Self::read_entry(path, name, *i).map(Some),
                None => Ok(None),
            },
        }
    }

    fn names(&self) -> Vec<String> {
        let mut v: Vec<String> = match self {
            Self::Folder(d) => std::fs::read_dir(d)
                .map(|d| {
                    d.flatten()
                        .map(|e| e.file_name().to_string_lossy().into_owned())
                        .collect()
                })
                .unwrap_or_default(),
            Self::Zip { entries, .. } => entries.keys().cloned().collect(),
        };
        v.sort();
        v
    }
}

/// The line number of each CSV record from its byte offset, counted incrementally (one
/// pass over the text for records in order). The `csv` crate does not count blank lines,
/// and its offset is where the blank lines before a record begin: they are skipped.
///
/// ```
/// use imu_io_oars::CsvLines;
/// let text = "a,b\n\n1,2\n3,4\n";
/// let mut lines = CsvLines::default();
/// assert_eq!(lines.line(text, 4), 3); // the blank line 2 skipped
/// assert_eq!(lines.line(text, 9), 4);
/// assert_eq!(lines.line(text, 0), 1); // backwards: counted again from the start
/// ```
#[derive(Clone, Debug, Default)]
pub struct CsvLines {
    counted_to: usize,
    newlines: usize,
}

impl CsvLines {
    /// The 1-based line of the record at byte `offset` of `text`.
    pub fn line(&mut self, text: &str, offset: usize) -> usize {
        let bytes = text.as_bytes();
        let mut at = offset.min(bytes.len());
        while matches!(bytes.get(at), Some(b'\n' | b'\r')) {
            at += 1;
        }
        if at < self.counted_to {
            *self = Self::default();
        }
        self.newlines += bytes[self.counted_to..at]
            .iter()
            .filter(|b| **b == b'\n')
            .count();
        self.counted_to = at;
        1 + self.newlines
    }
}

/// A CSV file read by the `csv` crate (quoted fields, a byte-order mark, spaces around
/// fields): its header and its records with their line numbers.
struct CsvTable {
    header: Vec<String>,
    rows: Vec<(usize, csv::StringRecord)>,
}

impl CsvTable {
    fn read(path: &Path, text: &str) -> Result<Self, IoError> {
        let mut r = csv::ReaderBuilder::new()
            .trim(csv::Trim::All)
            .flexible(true)
            .from_reader(text.as_bytes());
        let bad = |e: csv::Error| IoError::Parse {
            path: path.to_path_buf(),
            line: e.position().map_or(0, |p| p.line() as usize),
            column: "(csv)".into(),
            detail: e.to_string(),
        };
        let header: Vec<String> = r
            .headers()
            .map_err(bad)?
            .iter()
            .map(str::to_string)
            .collect();
        if header.iter().all(String::is_empty) {
            return Err(IoError::EmptyTable {
                path: path.to_path_buf(),
                table: "(csv)".into(),
            });
        }
        let mut rows = Vec::new();
        let mut lines = CsvLines::default();
        for rec in r.records() {
            let rec = rec.map_err(bad)?;
            if rec.iter().all(str::is_empty) {
                continue;
            }
            let line = lines.line(text, rec.position().map_or(0, |p| p.byte() as usize));
            rows.push((line, rec));
        }
        Ok(Self { header, rows })
    }

    fn column(&self, name: &str) -> Option<usize> {
        self.header.iter().position(|c| c == name)
    }
}

/// Reads one Sensor Logger CSV (`time,seconds_elapsed,z,y,x`, in any column order).
fn sensor_logger_csv(path: &Path, text: &str) -> Result<(Vec<i64>, Vec<Vector3<f64>>), IoError> {
    let table = CsvTable::read(path, text)?;
    let find = |n: &str| table.column(n);
    let (Some(t), Some(x), Some(y), Some(z)) = (find("time"), find("x"), find("y"), find("z"))
    else {
        return Err(IoError::MissingColumns {
            path: path.to_path_buf(),
            table: "(csv)".into(),
            missing: ["time", "x", "y", "z"]
                .iter()
                .filter(|n| find(n).is_none())
                .copied()
                .collect::<Vec<_>>()
                .join(", "),
            found: table.header.join(", "),
        });
    };
    let (mut ts, mut v) = (Vec::new(), Vec::new());
    for (line, f) in &table.rows {
        let get = |k: usize, name: &str| -> Result<&str, IoError> {
            f.get(k).ok_or_else(|| IoError::Parse {
                path: path.to_path_buf(),
                line: *line,
                column: name.to_string(),
                detail: format!("{} fields, the header has {}", f.len(), table.header.len()),
            })
        };
        ts.push(parse_i64(path, *line, "time", get(t, "time")?)?);
        v.push(Vector3::new(
            parse_f64(path, *line, "x", get(x, "x")?)?,
            parse_f64(path, *line, "y", get(y, "y")?)?,
            parse_f64(path, *line, "z", get(z, "z")?)?,
        ));
    }
    Ok((ts, v))
}

/// Reads a Sensor Logger export: its folder, or the zip file the app shares.
pub(crate) fn read_sensor_logger(dir: &Path) -> Result<Log, IoError> {
    let export = Export::open(dir)?;
    let mut log = Log {
        format: match export {
            Export::Folder(_) => "Sensor Logger export folder",
            Export::Zip { .. } => "Sensor Logger export (zip)",
        }
        .to_string(),
        ..Log::default()
    };
    for (file, kind) in [
        ("TotalAcceleration.csv", StreamKind::Accelerometer),
        ("Gyroscope.csv", StreamKind::Gyroscope),
        (
            "AccelerometerUncalibrated.csv",
            StreamKind::AccelerometerUncalibrated,
        ),
        (
            "GyroscopeUncalibrated.csv",
            StreamKind::GyroscopeUncalibrated,
        ),
        ("Magnetometer.csv", StreamKind::Magnetometer),
    ] {
        let Some(text) = export.read(file)? else {
            continue;
        };
        let (ts, v) = sensor_logger_csv(&export.path_of(file), &text)?;
        let (s, f) = sanitize(kind, ts, v, Vec::new());
        log.findings.extend(f);
        if !s.is_empty() {
            log.streams.insert(kind, s);
        }
    }
    if log
        .stream_for(imu_model::SensorKind::Accelerometer)
        .is_none()
    {
        return Err(IoError::MissingTable {
            path: dir.to_path_buf(),
            table: "TotalAcceleration.csv".into(),
            found: export.names().join(", "),
        });
    }
    let loc = export.path_of("Location.csv");
    if let Some(text) = export.read("Location.csv")? {
        let table = CsvTable::read(&loc, &text)?;
        let find = |n: &str| table.column(n);
        if let (Some(t), Some(la), Some(lo)) = (find("time"), find("latitude"), find("longitude")) {
            let alt = find("altitude");
            let acc = find("horizontalAccuracy");
            for (line, f) in &table.rows {
                let (Some(tt), Some(lat), Some(lon)) = (f.get(t), f.get(la), f.get(lo)) else {
                    continue;
                };
                let opt =
                    |k: Option<usize>| k.and_then(|k| f.get(k)).and_then(|s| s.parse::<f64>().ok());
                log.location.push(LocationFix {
                    timestamp_ns: parse_i64(&loc, *line, "time", tt)?,
                    latitude_deg: parse_f64(&loc, *line, "latitude", lat)?,
                    longitude_deg: parse_f64(&loc, *line, "longitude", lon)?,
                    altitude_m: opt(alt),
                    horizontal_accuracy_m: opt(acc),
                });
            }
        }
    }
    // Files of the export that are not read are listed, never silently ignored.
    let known = [
        "TotalAcceleration.csv",
        "Gyroscope.csv",
        "AccelerometerUncalibrated.csv",
        "GyroscopeUncalibrated.csv",
        "Magnetometer.csv",
        "Location.csv",
        "Metadata.csv",
    ];
    let unread: Vec<String> = export
        .names()
        .into_iter()
        .filter(|n| !known.contains(&n.as_str()))
        .collect();
    if !unread.is_empty() {
        log.meta.insert("unread_files".into(), unread.join(", "));
    }
    if let Some(text) = export.read("Metadata.csv")? {
        // Quoted values (a device name with a comma) stay one value.
        let table = CsvTable::read(&export.path_of("Metadata.csv"), &text)?;
        if let Some((_, v)) = table.rows.first() {
            for (k, v) in table.header.iter().zip(v.iter()) {
                log.meta.insert(k.clone(), v.to_string());
            }
        }
    }
    // Sensor Logger's `time` is Unix time in ns on every platform.
    log.meta.insert("time_base".into(), "unix_epoch_ns".into());
    if !log.meta.contains_key("platform")
        && let Some(platform) = platform_from_magnitude(&log)
    {
        // No Metadata.csv: iOS writes the accelerometer in g, Android in m/s^2.
        log.meta.insert("platform".into(), platform.into());
        log.meta.insert(
            "platform_source".into(),
            "the accelerometer's magnitude (no Metadata.csv)".into(),
        );
    }
    Ok(log)
}

/// The platform a Sensor Logger export without its metadata came from, by the
/// accelerometer's median magnitude: about 1 (g) on iOS, about 9.8 (m/s^2) on Android.
fn platform_from_magnitude(log: &Log) -> Option<&'static str> {
    let a = log.stream_for(imu_model::SensorKind::Accelerometer)?;
    let step = (a.len() / 1000).max(1);
    let mut m: Vec<f64> = a.samples.iter().step_by(step).map(|v| v.norm()).collect();
    if m.is_empty() {
        return None;
    }
    m.sort_by(f64::total_cmp);
    let median = m[m.len() / 2];
    if (0.5..1.5).contains(&median) {
        Some("iOS")
    } else if (5.0..15.0).contains(&median) {
        Some("Android")
    } else {
        None
    }
}

/// Reads a GnssLogger text file: `# Type,field,...` header lines name each record's fields.
pub(crate) fn read_gnsslogger(path: &Path) -> Result<Log, IoError> {
    read_gnsslogger_text(path, &read_text_file(path)?)
}

/// Reads GnssLogger records from text already read from `path`.
pub(crate) fn read_gnsslogger_text(path: &Path, text: &str) -> Result<Log, IoError> {
    let mut fields: HashMap<String, Vec<String>> = HashMap::new();
    for line in text.lines().filter(|l| l.starts_with('#')) {
        let body = line.trim_start_matches('#').trim();
        let mut parts = body.split(',').map(str::trim);
        if let Some(kind) = parts.next().filter(|k| !k.is_empty()) {
            let names: Vec<String> = parts.map(str::to_string).collect();
            // `# Version: ...` and `# Header Description:` are prose, not record headers.
            if !names.is_empty() {
                fields.insert(kind.to_string(), names);
            }
        }
    }
    let streams = [
        (
            "UncalAccel",
            StreamKind::AccelerometerUncalibrated,
            "UncalAccel",
            "Mps2",
        ),
        ("Accel", StreamKind::Accelerometer, "Accel", "Mps2"),
        (
            "UncalGyro",
            StreamKind::GyroscopeUncalibrated,
            "UncalGyro",
            "RadPerSec",
        ),
        ("Gyro", StreamKind::Gyroscope, "Gyro", "RadPerSec"),
    ];
    let mut data: HashMap<&str, (Vec<i64>, Vec<Vector3<f64>>)> = HashMap::new();
    let mut log = Log::default();
    // Fixes of versions that time them by UTC only (v2: `UnixTimeMillis`), placed on the
    // sensors' clock afterwards through the sensor records' own UTC times.
    let mut utc_fixes: Vec<(i64, LocationFix)> = Vec::new();
    let mut clock_offsets: Vec<i64> = Vec::new();
    // Records that cannot be read: left out and reported per record type, never the end of
    // the file.
    let mut bad: std::collections::BTreeMap<String, (usize, usize, String)> = Default::default();
    for (i, line) in text.lines().enumerate() {
        if line.starts_with('#') || line.trim().is_empty() {
            continue;
        }
        let rec: Vec<&str> = line.split(',').collect();
        let kind = rec[0];
        let Some(names) = fields.get(kind) else {
            continue;
        };
        let has = |name: &str| names.iter().any(|n| n == name);
        let get = |name: &str| -> Result<&str, IoError> {
            let k = names
                .iter()
                .position(|n| n == name)
                .ok_or_else(|| IoError::Parse {
                    path: path.to_path_buf(),
                    line: i + 1,
                    column: name.to_string(),
                    detail: format!("the `# {kind}` header has no field `{name}`"),
                })?;
            rec.get(k + 1).copied().ok_or_else(|| IoError::Parse {
                path: path.to_path_buf(),
                line: i + 1,
                column: name.to_string(),
                detail: format!(
                    "record has {} fields, its header {}",
                    rec.len() - 1,
                    names.len()
                ),
            })
        };
        // The first of several names a field has had across the app's versions.
        let first = |alts: &[&'static str]| alts.iter().copied().find(|n| has(n));
        let parsed: Result<(), IoError> = (|| {
            if let Some((_, _, prefix, unit)) = streams.iter().find(|s| s.0 == kind) {
                let t = if has("elapsedRealtimeNanos") {
                    parse_i64(
                        path,
                        i + 1,
                        "elapsedRealtimeNanos",
                        get("elapsedRealtimeNanos")?,
                    )?
                } else {
                    parse_i64(path, i + 1, "utcTimeMillis", get("utcTimeMillis")?)?
                        .saturating_mul(1_000_000)
                };
                if has("elapsedRealtimeNanos")
                    && has("utcTimeMillis")
                    && let Ok(u) = get("utcTimeMillis")?.trim().parse::<i64>()
                {
                    clock_offsets.push(t - u.saturating_mul(1_000_000));
                }
                let mut v = Vector3::zeros();
                for (a, axis) in ["X", "Y", "Z"].iter().enumerate() {
                    let name = format!("{prefix}{axis}{unit}");
                    v[a] = parse_f64(path, i + 1, &name, get(&name)?)?;
                }
                let e = data.entry(kind).or_default();
                e.0.push(t);
                e.1.push(v);
            } else if kind == "Fix" {
                let lat = first(&["LatitudeDegrees", "Latitude"]).unwrap_or("LatitudeDegrees");
                let lon = first(&["LongitudeDegrees", "Longitude"]).unwrap_or("LongitudeDegrees");
                // An optional field: empty is absent, anything else must be a number.
                let opt = |alts: &[&'static str]| -> Result<Option<f64>, IoError> {
                    match first(alts).map(|n| (n, get(n))) {
                        Some((n, Ok(v))) if !v.trim().is_empty() => {
                            parse_f64(path, i + 1, n, v).map(Some)
                        }
                        _ => Ok(None),
                    }
                };
                let mut fix = LocationFix {
                    timestamp_ns: 0,
                    latitude_deg: parse_f64(path, i + 1, lat, get(lat)?)?,
                    longitude_deg: parse_f64(path, i + 1, lon, get(lon)?)?,
                    altitude_m: opt(&["AltitudeMeters", "Altitude"])?,
                    horizontal_accuracy_m: opt(&["AccuracyMeters", "Accuracy"])?,
                };
                match (
                    has("elapsedRealtimeNanos")
                        .then(|| get("elapsedRealtimeNanos"))
                        .transpose()?
                        .filter(|t| !t.trim().is_empty()),
                    first(&[
                        "UnixTimeMillis",
                        "utcTimeMillis",
                        "(UTC)TimeInMs",
                        "TimeInMs",
                    ]),
                ) {
                    (Some(t), _) => {
                        fix.timestamp_ns = parse_i64(path, i + 1, "elapsedRealtimeNanos", t)?;
                        log.location.push(fix);
                    }
                    (None, Some(name)) => {
                        let ms = parse_i64(path, i + 1, name, get(name)?)?;
                        utc_fixes.push((ms.saturating_mul(1_000_000), fix));
                    }
                    (None, None) => {}
                }
            }
            Ok(())
        })();
        if let Err(e) = parsed {
            let entry = bad
                .entry(kind.to_string())
                .or_insert((0, i + 1, e.to_string()));
            entry.0 += 1;
        }
    }
    if !utc_fixes.is_empty() {
        // Sensor records carry both clocks; without them, the sensors run on UTC too.
        clock_offsets.sort_unstable();
        let offset = clock_offsets
            .get(clock_offsets.len() / 2)
            .copied()
            .unwrap_or(0);
        for (utc_ns, mut fix) in utc_fixes {
            fix.timestamp_ns = utc_ns.saturating_add(offset);
            log.location.push(fix);
        }
        log.location.sort_by_key(|f| f.timestamp_ns);
    }
    for (record, (count, first_line, detail)) in bad {
        log.findings.push(crate::log::Finding::UnreadableRecords {
            record,
            count,
            first_line,
            detail,
        });
    }
    for (kind, sk, _, _) in streams {
        if let Some((ts, v)) = data.remove(kind) {
            let (s, f) = sanitize(sk, ts, v, Vec::new());
            log.findings.extend(f);
            if !s.is_empty() {
                log.streams.insert(sk, s);
            }
        }
    }
    log.prefer_uncalibrated = true;
    if log
        .stream_for(imu_model::SensorKind::Accelerometer)
        .is_none()
    {
        let mut k: Vec<&String> = fields.keys().collect();
        k.sort();
        let unreadable: Vec<String> = log
            .findings
            .iter()
            .filter_map(|f| match f {
                crate::log::Finding::UnreadableRecords { record, detail, .. }
                    if record.contains("Accel") =>
                {
                    Some(detail.clone())
                }
                _ => None,
            })
            .collect();
        return Err(IoError::Unusable(format!(
            "{}: no readable UncalAccel or Accel records (record types: {}){}",
            path.display(),
            k.into_iter().cloned().collect::<Vec<_>>().join(", "),
            if unreadable.is_empty() {
                String::new()
            } else {
                format!("; unreadable: {}", unreadable.join("; "))
            }
        )));
    }
    log.meta
        .insert("time_base".into(), "elapsed_realtime_ns".into());
    Ok(log)
}

/// True when the text looks like a GnssLogger log (a `# UncalAccel,` / `# Fix,` header in
/// its first 200 lines).
pub(crate) fn looks_like_gnsslogger(text: &str) -> bool {
    text.lines().take(200).any(|l| {
        l.starts_with("# UncalAccel,") || l.starts_with("# Accel,") || l.starts_with("# Fix,")
    })
}

#[cfg(test)]
mod csv_tests {
    use super::*;

    #[test]
    fn csv_tables_take_quotes_a_bom_and_spaces() {
        let text = "\u{feff}time, x ,y,z,name\n1,0.5, 1 ,2,\"a, b\"\n\n2,1,2,3,c\n";
        let t = CsvTable::read(Path::new("t.csv"), text).unwrap();
        assert_eq!(t.header, ["time", "x", "y", "z", "name"]);
        assert_eq!(t.rows.len(), 2);
        assert_eq!(t.rows[0].1.get(4), Some("a, b"));
        assert_eq!(t.rows[0].1.get(2), Some("1"));
        assert_eq!(t.rows[1].0, 4, "line numbers count the blank line");
        let (ts, v) = sensor_logger_csv(Path::new("t.csv"), text).unwrap();
        assert_eq!(ts, [1, 2]);
        assert_eq!(v[1], Vector3::new(1.0, 2.0, 3.0));
    }
}
