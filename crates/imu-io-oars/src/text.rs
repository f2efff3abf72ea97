//! Plain text columns: whitespace- or comma-separated numbers, named by a column spec.

use std::path::Path;

use imu_model::nalgebra::Vector3;

use crate::IoError;
use crate::clean::sanitize;
use crate::log::{Log, StreamKind};

/// What each column of a text file holds.
///
/// Names: `t` (seconds), `t_ms`, `t_ns` (a time column), `ax ay az` (accelerometer),
/// `gx gy gz` (gyroscope), `mx my mz` (magnetometer), `_` (ignored). Without a time column
/// a sample rate must be given.
///
/// ```
/// use imu_io_oars::ColumnSpec;
/// let s: ColumnSpec = "t,ax,ay,az".parse().unwrap();
/// assert_eq!(s.columns.len(), 4);
/// assert!("t,ax,ay".parse::<ColumnSpec>().is_err()); // az missing
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct ColumnSpec {
    /// The role of each column in order.
    pub columns: Vec<Column>,
}

/// The role of one text column.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Column {
    /// Time, with this many nanoseconds per unit.
    Time(i64),
    /// Axis `axis` (0..3) of a stream.
    Axis(StreamKind, usize),
    /// Ignored.
    Skip,
}

impl std::str::FromStr for ColumnSpec {
    type Err = IoError;
    fn from_str(s: &str) -> Result<Self, IoError> {
        let mut columns = Vec::new();
        for name in s.split([',', ' ']).map(str::trim).filter(|n| !n.is_empty()) {
            let c = match name {
                "t" | "t_s" => Column::Time(1_000_000_000),
                "t_ms" => Column::Time(1_000_000),
                "t_ns" => Column::Time(1),
                "_" | "skip" => Column::Skip,
                _ => {
                    let (k, axis) = name.split_at(name.len().saturating_sub(1));
                    let kind = match k {
                        "a" => StreamKind::Accelerometer,
                        "g" => StreamKind::Gyroscope,
                        "m" => StreamKind::Magnetometer,
                        _ => {
                            return Err(IoError::Spec(format!(
                                "unknown column `{name}`; use t, t_ms, t_ns, ax..az, gx..gz, mx..mz or _"
                            )));
                        }
                    };
                    let axis = match axis {
                        "x" => 0,
                        "y" => 1,
                        "z" => 2,
                        _ => return Err(IoError::Spec(format!("unknown column `{name}`"))),
                    };
                    Column::Axis(kind, axis)
                }
            };
            if c != Column::Skip && columns.contains(&c) {
                return Err(IoError::Spec(format!("column `{name}` given twice")));
            }
            columns.push(c);
        }
        if columns
            .iter()
            .filter(|c| matches!(c, Column::Time(_)))
            .count()
            > 1
        {
            return Err(IoError::Spec("more than one time column".into()));
        }
        for kind in [
            StreamKind::Accelerometer,
            StreamKind::Gyroscope,
            StreamKind::Magnetometer,
        ] {
            let n = columns
                .iter()
                .filter(|c| matches!(c, Column::Axis(k, _) if *k == kind))
                .count();
            if n != 0 && n != 3 {
                return Err(IoError::Spec(format!(
                    "{kind} needs all three axes, {n} given"
                )));
            }
        }
        if !columns.iter().any(|c| matches!(c, Column::Axis(..))) {
            return Err(IoError::Spec(
                "no sensor columns (ax,ay,az / gx,gy,gz / mx,my,mz)".into(),
            ));
        }
        Ok(Self { columns })
    }
}

/// The slowest sample rate a text log may declare, Hz.
pub const MIN_RATE_HZ: f64 = 1e-3;
/// The fastest sample rate a text log may declare, Hz.
pub const MAX_RATE_HZ: f64 = 1e6;

/// Reads a text file by a column spec; `rate_hz` gives the time base when there is no time
/// column. A first line that is not numeric is taken as a header. Lines starting with `#`
/// are comments.
pub(crate) fn read_text(
    path: &Path,
    spec: &ColumnSpec,
    rate_hz: Option<f64>,
) -> Result<Log, IoError> {
    read_text_columns(path, &crate::oars::read_text_file(path)?, spec, rate_hz)
}

/// [`read_text`] on text already read from `path`.
pub(crate) fn read_text_columns(
    path: &Path,
    text: &str,
    spec: &ColumnSpec,
    rate_hz: Option<f64>,
) -> Result<Log, IoError> {
    let time_col = spec
        .columns
        .iter()
        .position(|c| matches!(c, Column::Time(_)));
    match (time_col, rate_hz) {
        (None, None) => {
            return Err(IoError::Spec(
                "no time column: give the sample rate (--rate HZ) or a time column (t, t_ms, t_ns)"
                    .into(),
            ));
        }
        (_, Some(r)) if !(MIN_RATE_HZ..=MAX_RATE_HZ).contains(&r) => {
            return Err(IoError::Spec(format!(
                "sample rate {r} Hz: give a rate from {MIN_RATE_HZ} to {MAX_RATE_HZ} Hz"
            )));
        }
        _ => {}
    }
    let kinds: Vec<StreamKind> = [
        StreamKind::Accelerometer,
        StreamKind::Gyroscope,
        StreamKind::Magnetometer,
    ]
    .into_iter()
    .filter(|k| {
        spec.columns
            .iter()
            .any(|c| matches!(c, Column::Axis(kk, _) if kk == k))
    })
    .collect();
    let mut ts: Vec<i64> = Vec::new();
    let mut data: Vec<Vec<Vector3<f64>>> = vec![Vec::new(); kinds.len()];
    let mut seen_data = false;
    let mut values: Vec<f64> = Vec::with_capacity(spec.columns.len());
    for (i, line) in text.lines().enumerate() {
        let line_no = i + 1;
        let body = line.trim();
        if body.is_empty() || body.starts_with('#') {
            continue;
        }
        let fields: Vec<&str> = body
            .split(|c: char| c == ',' || c.is_whitespace())
            .filter(|s| !s.is_empty())
            .collect();
        values.clear();
        let mut bad: Option<(usize, &str)> = None;
        for (k, f) in fields.iter().enumerate().take(spec.columns.len()) {
            if spec.columns[k] == Column::Skip {
                values.push(0.0); // never parsed: `_` skips whatever the column holds
                continue;
            }
            match f.parse::<f64>() {
                Ok(v) => values.push(v),
                Err(_) => {
                    bad = Some((k + 1, f));
                    break;
                }
            }
        }
        if let Some((col, text)) = bad {
            if !seen_data {
                seen_data = true; // a header line
                continue;
            }
            return Err(IoError::Parse {
                path: path.to_path_buf(),
                line: line_no,
                column: col.to_string(),
                detail: format!("`{text}` is not a number"),
            });
        }
        seen_data = true;
        if values.len() < spec.columns.len() {
            return Err(IoError::Parse {
                path: path.to_path_buf(),
                line: line_no,
                column: (values.len() + 1).to_string(),
                detail: format!(
                    "{} fields, the column spec names {}",
                    values.len(),
                    spec.columns.len()
                ),
            });
        }
        let t = match time_col {
            Some(c) => {
                let Column::Time(scale) = spec.columns[c] else {
                    unreachable!()
                };
                let v = values[c] * scale as f64;
                if !(v.is_finite() && v.abs() < 9.2e18) {
                    return Err(IoError::Parse {
                        path: path.to_path_buf(),
                        line: line_no,
                        column: (c + 1).to_string(),
                        detail: "time is not finite or beyond 292 years in ns".into(),
                    });
                }
                v.round() as i64
            }
            None => (ts.len() as f64 * 1e9 / rate_hz.unwrap_or(1.0)).round() as i64,
        };
        ts.push(t);
        for (slot, kind) in kinds.iter().enumerate() {
            let mut v = Vector3::zeros();
            for (c, col) in spec.columns.iter().enumerate() {
                if let Column::Axis(k, axis) = col
                    && k == kind
                {
                    v[*axis] = values[c];
                }
            }
            data[slot].push(v);
        }
    }
    let mut log = Log::default();
    for (kind, samples) in kinds.into_iter().zip(data) {
        let (s, f) = sanitize(kind, ts.clone(), samples, Vec::new());
        log.findings.extend(f);
        if !s.is_empty() {
            log.streams.insert(kind, s);
        }
    }
    if log.streams.is_empty() {
        return Err(IoError::EmptyTable {
            path: path.to_path_buf(),
            table: "(text)".into(),
        });
    }
    Ok(log)
}
