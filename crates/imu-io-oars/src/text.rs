//! Plain text columns: whitespace- or comma-separated numbers, named by a column spec.

use std::path::Path;

use crate::IoError;
use crate::log::{Log, StreamKind};
use crate::table::TextTable;

/// What each column of a text file holds.
///
/// Names: `t` (seconds), `t_ms`, `t_ns` (a time column), `ax ay az` (accelerometer),
/// `gx gy gz` (gyroscope), `mx my mz` (magnetometer), `_` (ignored), `i` (a sample number:
/// with a sample rate, the time base). Without a time column a sample rate must be given.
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
    /// A sample number: with a sample rate, the time base (`t = index / rate`), so that
    /// dropped samples keep their place.
    Index,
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
                "i" | "idx" | "index" | "n" => Column::Index,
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
            .filter(|c| matches!(c, Column::Time(_) | Column::Index))
            .count()
            > 1
        {
            return Err(IoError::Spec(
                "more than one time or sample-index column".into(),
            ));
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
/// column. A first line with a word in it is taken as a header. Lines starting with `#`
/// are comments. Every line must hold exactly the fields the spec names (see
/// [`Separator`]: with commas or semicolons an empty field counts). The file is read line
/// by line: its text is never in memory whole.
pub(crate) fn read_text(
    path: &Path,
    spec: &ColumnSpec,
    rate_hz: Option<f64>,
    threads: Option<usize>,
) -> Result<Log, IoError> {
    read_text_lines(path, crate::files::open_text(path)?, spec, rate_hz, threads)
}

/// [`read_text`] on text already read from `path` (its lines as a file's are taken).
pub(crate) fn read_text_columns(
    path: &Path,
    text: &str,
    spec: &ColumnSpec,
    rate_hz: Option<f64>,
) -> Result<Log, IoError> {
    read_text_lines(path, text.as_bytes(), spec, rate_hz, None)
}

/// A number of threads: `None` or 0 is the machine's cores, as elsewhere in the project.
fn threads_or_cores(threads: Option<usize>) -> usize {
    match threads {
        Some(n) if n > 0 => n,
        _ => std::thread::available_parallelism().map_or(1, |n| n.get()),
    }
}

/// [`read_text`] on lines read from `input` (see [`crate::files::for_each_batch`]); the
/// separator is decided from the first lines, held until there are enough of them. A long
/// batch of lines is parsed on up to `threads` threads ([`TextTable::push_batch`]; `None` or
/// 0: the machine's cores).
pub(crate) fn read_text_lines(
    path: &Path,
    input: impl std::io::BufRead,
    spec: &ColumnSpec,
    rate_hz: Option<f64>,
    threads: Option<usize>,
) -> Result<Log, IoError> {
    let threads = threads_or_cores(threads);
    check_time_base(spec, rate_hz)?;
    let mut head: Vec<(usize, String)> = Vec::new();
    let mut content_lines = 0;
    let mut table: Option<TextTable> = None;
    let start = |head: &mut Vec<(usize, String)>| -> Result<TextTable, IoError> {
        let sep = Separator::of_lines(head.iter().map(|(_, l)| l.as_str()));
        let mut t = TextTable::new(path, spec, rate_hz, sep).with_threads(threads);
        for (no, line) in head.drain(..) {
            t.push(no, &line)?;
        }
        Ok(t)
    };
    crate::files::for_each_batch(path, input, |batch| {
        let mut taken = 0;
        for (no, line) in batch.lines() {
            if table.is_some() {
                break;
            }
            taken += 1;
            head.push((no, line.to_string()));
            content_lines += usize::from(is_content(line));
            if content_lines >= SEPARATOR_LINES {
                table = Some(start(&mut head)?);
            }
        }
        match &mut table {
            Some(t) => t.push_batch(&batch.skip(taken)),
            None => Ok(()),
        }
    })?;
    match table {
        Some(t) => t.finish(),
        None => start(&mut head)?.finish(),
    }
}

/// A time column, or a sample rate in range.
pub(crate) fn check_time_base(spec: &ColumnSpec, rate_hz: Option<f64>) -> Result<(), IoError> {
    let time_col = spec
        .columns
        .iter()
        .position(|c| matches!(c, Column::Time(_)));
    let index_col = spec.columns.iter().position(|c| *c == Column::Index);
    match (time_col, rate_hz) {
        (None, None) if index_col.is_some() => Err(IoError::NoTimeBase { index_column: true }),
        (None, None) => Err(IoError::NoTimeBase {
            index_column: false,
        }),
        (_, Some(r)) if !(MIN_RATE_HZ..=MAX_RATE_HZ).contains(&r) => Err(IoError::Spec(format!(
            "sample rate {r} Hz: give a rate from {MIN_RATE_HZ} to {MAX_RATE_HZ} Hz"
        ))),
        _ => Ok(()),
    }
}

/// A line that holds data or a header (not blank, not a comment).
pub(crate) fn is_content(line: &str) -> bool {
    let body = line.trim();
    !body.is_empty() && !body.starts_with('#')
}

/// How many of the first content lines decide the separator.
pub(crate) const SEPARATOR_LINES: usize = 5;

impl std::fmt::Display for Column {
    /// The column's name in a column spec (`t_ns`, `ax`, `_`).
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Column::Time(1) => f.write_str("t_ns"),
            Column::Time(1_000) => f.write_str("t_us"),
            Column::Time(1_000_000) => f.write_str("t_ms"),
            Column::Time(_) => f.write_str("t"),
            Column::Skip => f.write_str("_"),
            Column::Index => f.write_str("i"),
            Column::Axis(k, a) => {
                let sensor = match k {
                    StreamKind::Gyroscope => "g",
                    StreamKind::Magnetometer => "m",
                    _ => "a",
                };
                write!(f, "{sensor}{}", ["x", "y", "z"][*a])
            }
        }
    }
}

impl std::fmt::Display for ColumnSpec {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let names: Vec<String> = self.columns.iter().map(Column::to_string).collect();
        f.write_str(&names.join(","))
    }
}

impl ColumnSpec {
    /// The columns named by a CSV header, for `--format auto` without `--columns`: common
    /// names of other loggers and packages (`time`, `timestamp`, `t_ns`; `acc_x`, `accX`,
    /// `ax`, `AccelXMps2`, `accelerometer_x`; `gyr_x`, `gyro_x`, `gx`, `wx`,
    /// `GyroXRadPerSec`; `mag_x`, `mx`), case-insensitive, units in brackets or after an
    /// underscore ignored; bare `x,y,z` columns take their sensor from the file name
    /// (`acc...`, `gyr...`). Columns it does not know are skipped; `None` when the header
    /// names no full sensor.
    ///
    /// ```
    /// use imu_io_oars::{Column, ColumnSpec, StreamKind};
    /// let s = ColumnSpec::from_header("timestamp_ns,acc_x,acc_y,acc_z,temp", "imu.csv").unwrap();
    /// assert_eq!(s.columns[0], Column::Time(1));
    /// assert_eq!(s.columns[1], Column::Axis(StreamKind::Accelerometer, 0));
    /// assert_eq!(s.columns[4], Column::Skip);
    /// let g = ColumnSpec::from_header("time [s];x;y;z", "Gyroscope.csv").unwrap();
    /// assert_eq!(g.columns[3], Column::Axis(StreamKind::Gyroscope, 2));
    /// assert!(ColumnSpec::from_header("a,b,c", "x.csv").is_none());
    /// ```
    pub fn from_header(header: &str, file_name: &str) -> Option<Self> {
        let sep = if header.contains(';') {
            ';'
        } else if header.contains(',') {
            ','
        } else {
            '\t'
        };
        let names: Vec<String> = if sep == '\t' && !header.contains('\t') {
            header.split_whitespace().map(str::to_string).collect()
        } else {
            header.split(sep).map(|n| n.trim().to_string()).collect()
        };
        let file = file_name.to_ascii_lowercase();
        let file_kind = if file.contains("acc") {
            Some(StreamKind::Accelerometer)
        } else if file.contains("gyr") {
            Some(StreamKind::Gyroscope)
        } else if file.contains("mag") {
            Some(StreamKind::Magnetometer)
        } else {
            None
        };
        let mut columns = Vec::with_capacity(names.len());
        let mut time_seen = false;
        for raw in &names {
            let lower = raw.to_ascii_lowercase();
            // Units in brackets: `time [s]`, `acc_x (m/s^2)`.
            let base = lower
                .split(['[', '('])
                .next()
                .unwrap_or("")
                .trim()
                .replace([' ', '-', '.'], "_");
            let col = Self::time_column(&base)
                .filter(|_| !time_seen)
                .or_else(|| Self::axis_column(&base, file_kind))
                .unwrap_or(Column::Skip);
            if matches!(col, Column::Time(_)) {
                time_seen = true;
            }
            if col != Column::Skip && columns.contains(&col) {
                columns.push(Column::Skip);
            } else {
                columns.push(col);
            }
        }
        let spec = Self { columns };
        let full = [
            StreamKind::Accelerometer,
            StreamKind::Gyroscope,
            StreamKind::Magnetometer,
        ]
        .iter()
        .any(|k| {
            spec.columns
                .iter()
                .filter(|c| matches!(c, Column::Axis(kk, _) if kk == k))
                .count()
                == 3
        });
        // A sensor with only some of its axes named is not used.
        let columns = spec
            .columns
            .iter()
            .map(|c| match c {
                Column::Axis(k, _)
                    if spec
                        .columns
                        .iter()
                        .filter(|x| matches!(x, Column::Axis(kk, _) if kk == k))
                        .count()
                        != 3 =>
                {
                    Column::Skip
                }
                other => *other,
            })
            .collect();
        full.then_some(Self { columns })
    }

    fn time_column(base: &str) -> Option<Column> {
        let ns = [
            "t_ns",
            "time_ns",
            "timestamp_ns",
            "timestamp",
            "ts_ns",
            "elapsedrealtimenanos",
            "nanos",
        ];
        let ms = [
            "t_ms",
            "time_ms",
            "timestamp_ms",
            "ms",
            "millis",
            "utctimemillis",
        ];
        let us = ["t_us", "time_us", "timestamp_us"];
        let s = [
            "t",
            "t_s",
            "time",
            "time_s",
            "seconds",
            "seconds_elapsed",
            "sec",
            "secs",
        ];
        if ns.contains(&base) {
            Some(Column::Time(1))
        } else if ms.contains(&base) {
            Some(Column::Time(1_000_000))
        } else if us.contains(&base) {
            Some(Column::Time(1_000))
        } else if s.contains(&base) {
            Some(Column::Time(1_000_000_000))
        } else {
            None
        }
    }

    fn axis_column(base: &str, file_kind: Option<StreamKind>) -> Option<Column> {
        let compact = base.replace('_', "");
        // `x`, `y`, `z` alone take the sensor from the file name.
        if let (Some(k), Some(a)) = (
            file_kind,
            ["x", "y", "z"].iter().position(|n| *n == compact),
        ) {
            return Some(Column::Axis(k, a));
        }
        let kinds: [(StreamKind, &[&str]); 3] = [
            (
                StreamKind::Accelerometer,
                &["accelerometer", "accel", "acc", "a", "uncalaccel"],
            ),
            (
                StreamKind::Gyroscope,
                &["gyroscope", "gyro", "gyr", "g", "w", "omega", "uncalgyro"],
            ),
            (StreamKind::Magnetometer, &["magnetometer", "mag", "m"]),
        ];
        for (kind, prefixes) in kinds {
            for p in prefixes {
                let Some(rest) = compact.strip_prefix(p) else {
                    continue;
                };
                // The axis letter, then nothing or a unit (`XMps2`, `x_mps2`).
                let mut chars = rest.chars();
                let axis = match chars.next() {
                    Some('x') => 0,
                    Some('y') => 1,
                    Some('z') => 2,
                    _ => continue,
                };
                let unit = chars.as_str();
                let units_ok = unit.is_empty()
                    || [
                        "mps2",
                        "ms2",
                        "g",
                        "radpersec",
                        "rads",
                        "radps",
                        "dps",
                        "degs",
                        "ut",
                        "microt",
                    ]
                    .contains(&unit);
                if units_ok {
                    return Some(Column::Axis(kind, axis));
                }
            }
        }
        None
    }
}

/// Reads a table whose columns came from its header ([`ColumnSpec::from_header`]). The
/// header says seconds, milli- or nanoseconds only sometimes (`time` is seconds in one
/// logger and Unix nanoseconds in another), so the time unit is the one that gives a rate
/// of 1 Hz to 100 kHz.
///
/// `head` is the text's beginning (its first lines, for the time unit); `input` all of it.
pub(crate) fn read_header_table(
    path: &Path,
    head: &str,
    input: impl std::io::BufRead,
    spec: ColumnSpec,
    rate_hz: Option<f64>,
    threads: Option<usize>,
) -> Result<Log, IoError> {
    let (spec, note) = header_time_unit(head, spec);
    let mut log = read_text_lines(path, input, &spec, rate_hz, threads)?;
    log.format = format!("text, columns {spec} from its header{note}");
    Ok(log)
}

/// The spec with the time unit its first rows' rate suggests, and a note saying so.
pub(crate) fn header_time_unit(text: &str, spec: ColumnSpec) -> (ColumnSpec, &'static str) {
    let mut spec = spec;
    let mut note = "";
    if let Some(tc) = spec
        .columns
        .iter()
        .position(|c| matches!(c, Column::Time(_)))
    {
        // The median step of the time column over its first rows, in the column's unit.
        let sep = Separator::of(text);
        let times: Vec<f64> = text
            .lines()
            .skip(1)
            .filter(|l| !l.trim().is_empty() && !l.starts_with('#'))
            .take(64)
            .filter_map(|l| {
                sep.fields(l.trim())
                    .get(tc)
                    .and_then(|f| f.parse::<f64>().ok())
            })
            .collect();
        let mut steps: Vec<f64> = times
            .windows(2)
            .map(|w| w[1] - w[0])
            .filter(|d| *d > 0.0)
            .collect();
        steps.sort_by(f64::total_cmp);
        if let (Some(step), Column::Time(scale)) = (steps.get(steps.len() / 2), spec.columns[tc])
            && !(1e4..=1e9).contains(&(step * scale as f64))
            && let Some(better) = [1i64, 1_000, 1_000_000, 1_000_000_000]
                .into_iter()
                .find(|k| (1e4..=1e9).contains(&(step * *k as f64)))
        {
            spec.columns[tc] = Column::Time(better);
            note = " (time unit from the sample rate)";
        }
    }
    (spec, note)
}

/// How a text table separates its fields, decided from its first lines: semicolons (a
/// decimal comma is then a decimal point), else commas, else runs of whitespace. With
/// semicolons or commas every field counts, an empty one too.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Separator {
    Semicolon,
    Comma,
    Whitespace,
}

impl Separator {
    pub(crate) fn of(text: &str) -> Self {
        Self::of_lines(text.lines())
    }

    /// The separator of the first [`SEPARATOR_LINES`] content lines of `lines`.
    pub(crate) fn of_lines<'l>(lines: impl Iterator<Item = &'l str>) -> Self {
        let first: Vec<&str> = lines
            .map(str::trim)
            .filter(|l| !l.is_empty() && !l.starts_with('#'))
            .take(SEPARATOR_LINES)
            .collect();
        if first.iter().any(|l| l.contains(';')) {
            Self::Semicolon
        } else if first.iter().any(|l| l.contains(',')) {
            Self::Comma
        } else {
            Self::Whitespace
        }
    }

    /// The fields of a trimmed line, each trimmed, as written (see [`parse_field`] for a
    /// decimal comma).
    pub(crate) fn split(self, line: &str) -> impl Iterator<Item = &str> {
        let (by, white) = match self {
            Self::Semicolon => (';', false),
            Self::Comma => (',', false),
            Self::Whitespace => (' ', true),
        };
        let separated = (!white).then(|| line.split(by).map(str::trim));
        let spaced = white.then(|| line.split_whitespace());
        separated
            .into_iter()
            .flatten()
            .chain(spaced.into_iter().flatten())
    }

    /// A field as the reader saw it (a decimal comma as a point with semicolons).
    pub(crate) fn as_read(self, field: &str) -> std::borrow::Cow<'_, str> {
        if self == Self::Semicolon && field.contains(',') {
            std::borrow::Cow::Owned(field.replace(',', "."))
        } else {
            std::borrow::Cow::Borrowed(field)
        }
    }

    /// The fields of a trimmed line, each trimmed.
    pub(crate) fn fields(self, line: &str) -> Vec<std::borrow::Cow<'_, str>> {
        self.split(line).map(|f| self.as_read(f)).collect()
    }

    pub(crate) fn describe(self) -> &'static str {
        match self {
            Self::Semicolon => "separated by `;`",
            Self::Comma => "separated by `,`",
            Self::Whitespace => "separated by spaces",
        }
    }
}

/// The error for text that no header describes, with what its lines show: how many numbers
/// each holds, whether the first increases as a time does, and the likely column layout
/// (a time first where one increases; then an accelerometer, a gyroscope and a
/// magnetometer by threes; `_` for the rest). `rate_hz`: a sample rate already given.
pub(crate) fn no_column_names(path: &Path, text: &str, rate_hz: Option<f64>) -> IoError {
    let sep = Separator::of(text);
    let rows: Vec<Vec<f64>> = text
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty() && !l.starts_with('#'))
        .take(50)
        .map(|l| {
            sep.fields(l)
                .iter()
                .map(|f| f.parse::<f64>().unwrap_or(f64::NAN))
                .collect()
        })
        .collect();
    let n = rows.first().map(Vec::len).filter(|n| {
        *n > 0
            && rows
                .iter()
                .all(|r| r.len() == *n && r.iter().all(|v| v.is_finite()))
    });
    let Some(n) = n else {
        return IoError::NoColumnNames {
            path: path.to_path_buf(),
            fields: None,
            time_column: false,
            index_column: false,
            proposal: None,
            needs_rate: false,
        };
    };
    let time_column = rows.len() >= 3 && rows.windows(2).all(|w| w[1][0] > w[0][0]);
    let mut cols: Vec<&str> = Vec::new();
    let mut index = false;
    if time_column {
        let mut steps: Vec<f64> = rows.windows(2).map(|w| w[1][0] - w[0][0]).collect();
        steps.sort_by(f64::total_cmp);
        let step = steps[steps.len() / 2];
        // A count 0, 1, 2, ... is a sample index; else the unit that gives 1 Hz to 100 kHz.
        index = rows.iter().all(|r| r[0].fract() == 0.0)
            && steps.iter().all(|d| (*d - 1.0).abs() < 1e-9);
        cols.push(if index {
            "i"
        } else if step <= 1.0 {
            "t"
        } else if step <= 1e3 {
            "t_ms"
        } else if step <= 1e6 {
            "t_us"
        } else {
            "t_ns"
        });
    }
    let names = ["ax", "ay", "az", "gx", "gy", "gz", "mx", "my", "mz"];
    let data = n - cols.len();
    let sensors = (data / 3).min(3);
    cols.extend(&names[..sensors * 3]);
    cols.extend(std::iter::repeat_n("_", data - sensors * 3));
    let proposal = (sensors > 0).then(|| cols.join(","));
    IoError::NoColumnNames {
        path: path.to_path_buf(),
        fields: Some(n),
        time_column,
        index_column: index,
        needs_rate: proposal.is_some() && (!time_column || index) && rate_hz.is_none(),
        proposal,
    }
}

#[cfg(test)]
mod tests {
    /// `None` and 0 are the machine's cores, as `threads: 0` is for the fits and the
    /// wavelets; any other number is itself.
    #[test]
    fn no_threads_named_is_the_cores() {
        let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
        assert_eq!(super::threads_or_cores(None), cores);
        assert_eq!(super::threads_or_cores(Some(0)), cores);
        assert_eq!(super::threads_or_cores(Some(1)), 1);
        assert_eq!(super::threads_or_cores(Some(3)), 3);
    }
}
