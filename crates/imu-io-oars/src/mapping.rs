//! Declarative mappings: read an SQLite log whose logger uses other table and column names,
//! described in a small TOML file, without code.
//!
//! ```toml
//! [[stream]]
//! kind = "accelerometer"      # or gyroscope, magnetometer, accelerometer_uncalibrated, ...
//! table = "acc_data"
//! time = "ts"                 # the time column
//! time_unit = "ms"            # s, ms, us or ns (default ns)
//! x = "ax"
//! y = "ay"
//! z = "az"
//! scale = 1.0                 # values are multiplied by this (e.g. 9.80665 for values in g)
//!
//! [location]                  # optional
//! table = "gps"
//! time = "t"
//! time_unit = "ms"
//! latitude = "lat"
//! longitude = "lon"
//! altitude = "alt"            # optional
//! ```

use std::path::Path;

use serde::Deserialize;

use crate::clean::sanitize;
use crate::log::{LocationFix, Log, StreamKind};
use crate::oars::{
    TableSpec, columns, integer, open_read_only, optional, quote, read_table, real, require,
};
use crate::{IoError, ReadOptions};

/// A mapping file.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Mapping {
    /// The 3-axis streams.
    pub stream: Vec<MappedStream>,
    /// Location fixes.
    pub location: Option<MappedLocation>,
}

/// One stream's table and columns.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct MappedStream {
    /// `accelerometer`, `gyroscope`, `magnetometer`, `accelerometer_uncalibrated`,
    /// `gyroscope_uncalibrated`.
    pub kind: String,
    /// Table.
    pub table: String,
    /// Time column.
    pub time: String,
    /// `s`, `ms`, `us` or `ns`.
    #[serde(default = "ns")]
    pub time_unit: String,
    /// X column.
    pub x: String,
    /// Y column.
    pub y: String,
    /// Z column.
    pub z: String,
    /// Factor applied to the values.
    #[serde(default = "one")]
    pub scale: f64,
}

/// The location table and columns.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct MappedLocation {
    /// Table.
    pub table: String,
    /// Time column.
    pub time: String,
    /// `s`, `ms`, `us` or `ns`.
    #[serde(default = "ns")]
    pub time_unit: String,
    /// Latitude column, degrees.
    pub latitude: String,
    /// Longitude column, degrees.
    pub longitude: String,
    /// Ellipsoidal height column, m.
    pub altitude: Option<String>,
}

fn ns() -> String {
    "ns".into()
}

fn one() -> f64 {
    1.0
}

fn unit_ns(u: &str) -> Result<f64, IoError> {
    match u {
        "s" => Ok(1e9),
        "ms" => Ok(1e6),
        "us" => Ok(1e3),
        "ns" => Ok(1.0),
        other => Err(IoError::Spec(format!(
            "time_unit `{other}`: use s, ms, us or ns"
        ))),
    }
}

fn kind(s: &str) -> Result<StreamKind, IoError> {
    StreamKind::ALL
        .into_iter()
        .find(|k| k.table() == s)
        .ok_or_else(|| IoError::Spec(format!("stream kind `{s}`: use accelerometer, gyroscope, magnetometer, accelerometer_uncalibrated or gyroscope_uncalibrated")))
}

impl Mapping {
    /// Parses a mapping's TOML text.
    ///
    /// ```
    /// use imu_io_oars::Mapping;
    /// let m = Mapping::parse("[[stream]]\nkind = 'accelerometer'\ntable = 'acc'\ntime = 'ts'\nx = 'ax'\ny = 'ay'\nz = 'az'\n").unwrap();
    /// assert_eq!(m.stream[0].time_unit, "ns");
    /// assert!(Mapping::parse("[[stream]]\nkind = 'accelerometer'\n").is_err());
    /// ```
    pub fn parse(text: &str) -> Result<Self, IoError> {
        let m: Mapping = toml::from_str(text).map_err(|e| IoError::Spec(e.to_string()))?;
        for s in &m.stream {
            kind(&s.kind)?;
            unit_ns(&s.time_unit)?;
            if !s.scale.is_finite() || s.scale == 0.0 {
                return Err(IoError::Spec(format!(
                    "stream `{}`: scale must be finite and non-zero",
                    s.kind
                )));
            }
        }
        if let Some(l) = &m.location {
            unit_ns(&l.time_unit)?;
        }
        Ok(m)
    }
}

/// Reads an SQLite log through a mapping file.
pub(crate) fn read_mapped(
    path: &Path,
    mapping: &Path,
    opts: &ReadOptions<'_>,
) -> Result<Log, IoError> {
    let text = std::fs::read_to_string(mapping).map_err(|e| IoError::Unreadable {
        path: mapping.to_path_buf(),
        source: e,
    })?;
    let m = Mapping::parse(&text)?;
    let conn = open_read_only(path)?;
    let mut log = Log::default();
    for s in &m.stream {
        let k = kind(&s.kind)?;
        let scale = unit_ns(&s.time_unit)?;
        let spec = TableSpec {
            table: &s.table,
            time: &s.time,
            xyz: [&s.x, &s.y, &s.z],
            time_scale_ns: Some(scale),
            value_scale: s.scale,
        };
        let raw = read_table(&conn, path, &spec, opts).map_err(|e| match e {
            IoError::Sqlite { .. } => IoError::MissingTable {
                path: path.to_path_buf(),
                table: s.table.clone(),
                found: "(see the mapping)".into(),
            },
            e => e,
        })?;
        let (st, f) = sanitize(k, raw.timestamps_ns, raw.samples, raw.row_ids);
        log.findings.extend(f);
        if !st.is_empty() {
            log.streams.insert(k, st);
        }
    }
    if opts.require_accelerometer
        && log
            .stream_for(imu_model::SensorKind::Accelerometer)
            .is_none()
    {
        return Err(IoError::Spec(
            "the mapping names no accelerometer stream with rows".into(),
        ));
    }
    if let Some(l) = &m.location {
        let cols = columns(&conn, path, &l.table)?;
        let mut need = vec![l.time.as_str(), l.latitude.as_str(), l.longitude.as_str()];
        if let Some(a) = &l.altitude {
            need.push(a);
        }
        require(path, &l.table, &cols, &need)?;
        let scale = unit_ns(&l.time_unit)?;
        let sql = format!(
            "SELECT {}, {}, {}, {} FROM {}",
            quote(&l.time),
            quote(&l.latitude),
            quote(&l.longitude),
            l.altitude
                .as_deref()
                .map(quote)
                .unwrap_or_else(|| "NULL".into()),
            quote(&l.table)
        );
        let mut st = conn.prepare(&sql).map_err(|e| IoError::sqlite(path, e))?;
        let mut rows = st.query([]).map_err(|e| IoError::sqlite(path, e))?;
        while let Some(r) = rows.next().map_err(|e| IoError::sqlite(path, e))? {
            let g = |i: usize| r.get_ref(i).map_err(|e| IoError::sqlite(path, e));
            let t = if l.time_unit == "ns" {
                integer(g(0)?).ok()
            } else {
                real(g(0)?).ok().map(|t| (t * scale).round() as i64)
            };
            let (Some(t), Some(lat), Some(lon)) = (t, optional(g(1)?), optional(g(2)?)) else {
                continue;
            };
            log.location.push(LocationFix {
                timestamp_ns: t,
                latitude_deg: lat,
                longitude_deg: lon,
                altitude_m: optional(g(3)?),
                horizontal_accuracy_m: None,
            });
        }
    }
    Ok(log)
}
