//! # imu-io-oars
//!
//! From a log file on disk to calibration-ready static poses (the log format is described in
//! the repository's `docs/log-format.md`):
//!
//! 1. [`read_log`]: an OARS SQLite log (read-only, columns found by name, unknown tables and
//!    columns ignored), an SQLite log of other names through a TOML [`Mapping`], a Sensor
//!    Logger CSV folder, a GnssLogger file, or plain text columns; each sensor a [`Stream`]
//!    with its own clock.
//!    Rows with NaN values, repeated or backward timestamps are dropped and reported as
//!    [`Finding`]s.
//! 2. [`analyse`]: actual rates, gaps, the stretches to keep out ([`Excluded`]: screen off
//!    and pauses from the events; gaps, noise bursts and rate drops from the data), and the
//!    still segments ([`find_static_segments`]); [`poses_for`] then gives the samples of a
//!    sensor inside each segment, matched by time.
//! 3. [`local_gravity`]: WGS84 normal gravity at the site of the location fixes.
//!
//! Writing: [`write_oars`] (synthetic logs) and [`write_corrected_copy`] (a calibrated copy
//! that leaves everything else as it was; [`read_snapshot`] with [`update_rows`] where a
//! logger may still be writing the log). Neither ever replaces an existing file.
//!
//! ```
//! use imu_io_oars::{analyse, read_log, write_oars, AnalysisOptions, Format, Log, ReadOptions, Stream, StreamKind};
//! use imu_model::nalgebra::Vector3;
//!
//! // A 100 Hz accelerometer: 5 s still, 2 s turning, 5 s still on another face.
//! let mut t = Vec::new();
//! let mut v = Vec::new();
//! for i in 0..1200i64 {
//!     let a = ((i - 500) as f64 / 200.0).clamp(0.0, 1.0) * std::f64::consts::FRAC_PI_2;
//!     let noise = if i % 2 == 0 { 0.01 } else { -0.01 };
//!     t.push(i * 10_000_000);
//!     v.push(Vector3::new(9.8 * a.sin() + noise, noise, 9.8 * a.cos()));
//! }
//! let mut log = Log::default();
//! log.streams.insert(StreamKind::Accelerometer, Stream::new(StreamKind::Accelerometer, t, v));
//! let dir = tempfile::tempdir().unwrap();
//! let path = dir.path().join("two-poses.sqlite");
//! write_oars(&path, &log)?;
//!
//! let log = read_log(&path, Format::Auto, &ReadOptions::default())?;
//! let a = analyse(&log, &AnalysisOptions::default());
//! assert_eq!(a.segmentation.segments.len(), 2);
//! # Ok::<(), imu_io_oars::IoError>(())
//! ```

mod clean;
mod csvlike;
mod error;
mod fields;
mod files;
mod gravity;
mod grow;
mod labels;
mod log;
#[cfg(feature = "sqlite")]
mod mapping;
#[cfg(feature = "sqlite")]
mod oars;
#[cfg(feature = "sqlite")]
mod oars_write;
mod order;
#[cfg(feature = "ros")]
pub mod ros;
mod segment;
mod table;
#[cfg(test)]
mod testing;
mod text;

use std::collections::BTreeMap;
use std::path::Path;

pub use clean::{
    CleanOptions, StreamStats, TroubleLevels, detect_trouble, event_exclusions, find_gaps,
    merged_spans, sanitize, stream_stats,
};
pub use csvlike::{CsvLines, MAX_ZIP_ENTRY_BYTES, MAX_ZIP_RATIO};
pub use error::IoError;
pub use files::MAX_TEXT_BYTES;
pub use gravity::{LocalGravity, local_gravity};
pub use grow::{GrowingKind, Growth, TextFollower, growing_kind};
pub use labels::{LabelColumn, LabelRun, label_column};
pub use log::{
    Event, EventKind, Excluded, ExclusionReason, Finding, LocationFix, Log, Stream, StreamKind,
    Topic,
};
#[cfg(feature = "sqlite")]
pub use mapping::{MappedLocation, MappedStream, Mapping};
#[cfg(feature = "sqlite")]
pub use oars::{read_oars_after, read_snapshot};
#[cfg(feature = "sqlite")]
pub use oars_write::{Correction, map_rows, update_rows, write_corrected_copy, write_oars};
pub use segment::{
    GivenPose, SegmentLevels, SegmentOptions, Segmentation, SegmentsRemoved, StaticSegment,
    StillLevels, distinct_attitudes, find_gyro_static_segments, find_static_segments,
    moving_variance_norm, pose_ranges, poses_for, segments_from_spans,
};
pub use text::{Column, ColumnSpec, MAX_RATE_HZ, MIN_RATE_HZ};

/// Which reader to use.
#[derive(Clone, Debug, Default, PartialEq)]
pub enum Format {
    /// Decide from the file: SQLite files are read as OARS.
    #[default]
    Auto,
    /// The OARS SQLite layout.
    Oars,
    /// The Sensor Logger app's CSV export folder.
    SensorLogger,
    /// Google's GnssLogger text file.
    GnssLogger,
    /// An SQLite log with other table and column names, described by a TOML mapping.
    Mapping(std::path::PathBuf),
    /// Text columns.
    Text {
        /// What each column holds.
        spec: ColumnSpec,
        /// Sample rate, Hz, when there is no time column.
        rate_hz: Option<f64>,
    },
}

impl Format {
    /// The reader a name names, as the front ends take it: `auto`, `oars`, `sensor-logger`
    /// or `gnsslogger`; text needs its column layout and a mapping its file, so they have
    /// constructors of their own, not a name.
    ///
    /// ```
    /// use imu_io_oars::Format;
    /// assert_eq!(Format::named("sensor-logger").unwrap(), Format::SensorLogger);
    /// assert!(Format::named("text").is_err());
    /// ```
    pub fn named(name: &str) -> Result<Self, IoError> {
        match name.trim().to_ascii_lowercase().as_str() {
            "auto" => Ok(Self::Auto),
            "oars" => Ok(Self::Oars),
            "sensor-logger" | "sensor_logger" => Ok(Self::SensorLogger),
            "gnsslogger" => Ok(Self::GnssLogger),
            "text" => Err(IoError::UnknownFormat(
                "the text format needs its column layout (t,ax,ay,az, ...)".into(),
            )),
            "mapping" => Err(IoError::UnknownFormat(
                "the mapping format needs its mapping file (TOML)".into(),
            )),
            o => Err(IoError::UnknownFormat(format!(
                "format `{o}`: give auto, oars, sensor-logger or gnsslogger, or a text log's column layout"
            ))),
        }
    }
}

/// Called during long reads with `(table, rows read, rows in all)`.
pub type Progress<'a> = &'a dyn Fn(&str, u64, u64);

/// What to read.
#[derive(Clone, Copy)]
pub struct ReadOptions<'a> {
    /// The streams to load (tables not named are not read at all).
    pub streams: &'a [StreamKind],
    /// Fail when the log has no accelerometer stream.
    pub require_accelerometer: bool,
    /// Progress callback.
    pub progress: Option<Progress<'a>>,
    /// The sample rate of a text table without a time column whose layout its header
    /// names (read with [`Format::Auto`]), Hz; a [`Format::Text`] carries its own.
    pub text_rate_hz: Option<f64>,
    /// The topics of a ROS bag to read.
    pub ros_topics: RosTopics<'a>,
    /// Keep each SQLite row's rowid ([`Stream::row_ids`]), to write values back into the
    /// rows ([`update_rows`]); off by default, as the ids take a quarter more memory.
    /// [`read_snapshot`] always keeps them.
    pub row_ids: bool,
    /// Threads a long text log's lines are parsed on (`None` or 0: the machine's cores);
    /// the log read is the same whatever their number.
    pub threads: Option<usize>,
}

/// Which topics of a ROS bag to read (all `None`: the bag's one `sensor_msgs/Imu` topic).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RosTopics<'a> {
    /// The `sensor_msgs/Imu` topic whose messages give both sensors.
    pub imu: Option<&'a str>,
    /// A topic whose messages' `linear_acceleration` is the accelerometer.
    pub accel: Option<&'a str>,
    /// A topic whose messages' `angular_velocity` is the gyroscope.
    pub gyro: Option<&'a str>,
}

impl Default for ReadOptions<'_> {
    fn default() -> Self {
        Self {
            streams: &[
                StreamKind::Accelerometer,
                StreamKind::Gyroscope,
                StreamKind::AccelerometerUncalibrated,
                StreamKind::GyroscopeUncalibrated,
            ],
            require_accelerometer: true,
            progress: None,
            text_rate_hz: None,
            ros_topics: RosTopics::default(),
            row_ids: false,
            threads: None,
        }
    }
}

impl std::fmt::Debug for ReadOptions<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ReadOptions")
            .field("streams", &self.streams)
            .field("require_accelerometer", &self.require_accelerometer)
            .finish_non_exhaustive()
    }
}

/// Whether `path` is an SQLite file (by its first 16 bytes; a folder or a pipe is not).
///
/// ```
/// let dir = tempfile::tempdir().unwrap();
/// let p = dir.path().join("a.txt");
/// std::fs::write(&p, "t,ax,ay,az\n").unwrap();
/// assert!(!imu_io_oars::is_sqlite(&p)?);
/// assert!(imu_io_oars::is_sqlite("/no/such/file").is_err());
/// # Ok::<(), imu_io_oars::IoError>(())
/// ```
pub fn is_sqlite(path: impl AsRef<Path>) -> Result<bool, IoError> {
    files::probe(path.as_ref())
}

/// Reads a log.
pub fn read_log(
    path: impl AsRef<Path>,
    format: Format,
    opts: &ReadOptions<'_>,
) -> Result<Log, IoError> {
    let path = path.as_ref();
    let described = format.clone();
    let mut log = read_log_as(path, format, opts)?;
    if log.format.is_empty() {
        log.format = match described {
            Format::Auto | Format::Oars => "OARS SQLite".to_string(),
            Format::SensorLogger => "Sensor Logger export folder".to_string(),
            Format::GnssLogger => "GnssLogger text".to_string(),
            Format::Mapping(m) => format!("SQLite through the mapping {}", m.display()),
            Format::Text { spec, .. } => format!("text, columns {spec}"),
        };
    }
    Ok(log)
}

fn read_log_as(path: &Path, format: Format, opts: &ReadOptions<'_>) -> Result<Log, IoError> {
    match format {
        Format::Oars => sqlite_reader(path, opts),
        Format::Text { spec, rate_hz } => text::read_text(path, &spec, rate_hz, opts.threads),
        Format::SensorLogger => {
            files::probe(path)?;
            csvlike::read_sensor_logger(path)
        }
        Format::GnssLogger => csvlike::read_gnsslogger(path),
        Format::Mapping(m) => mapped_reader(path, &m, opts),
        Format::Auto => {
            // Each reader the file selects names itself.
            let named = |log: Result<Log, IoError>, name: &str| {
                log.map(|mut l| {
                    if l.format.is_empty() {
                        l.format = name.to_string();
                    }
                    l
                })
            };
            if let Some(kind) = ros_kind(path) {
                ros_reader(path, kind, opts)
            } else if files::probe(path)? {
                named(sqlite_reader(path, opts), "OARS SQLite")
            } else if (path.is_dir()
                && [
                    "TotalAcceleration.csv",
                    "Gyroscope.csv",
                    "AccelerometerUncalibrated.csv",
                    "GyroscopeUncalibrated.csv",
                ]
                .iter()
                .any(|f| path.join(f).exists()))
                || path
                    .extension()
                    .is_some_and(|e| e.eq_ignore_ascii_case("zip"))
            {
                named(
                    csvlike::read_sensor_logger(path),
                    "Sensor Logger export folder",
                )
            } else if path.is_dir() {
                Err(IoError::FolderWithoutLog(path.to_path_buf()))
            } else {
                // Read once: the file may be a pipe.
                auto_text_lines(path, opts.text_rate_hz, opts.threads)
            }
        }
    }
}

/// How much of a text log is read before its reader is chosen (whole lines of it).
const TEXT_HEAD_BYTES: u64 = 256 << 10;

/// [`auto_text`] of a file or standard input, read line by line: the reader is chosen from
/// the text's first lines, and a table whose header names its columns is then read a line
/// at a time (its text never whole in memory). GnssLogger files are read whole.
fn auto_text_lines(
    path: &Path,
    rate_hz: Option<f64>,
    threads: Option<usize>,
) -> Result<Log, IoError> {
    use std::io::Read;
    let mut input = files::open_text(path)?;
    let mut head = Vec::new();
    (&mut input)
        .take(TEXT_HEAD_BYTES)
        .read_to_end(&mut head)
        .map_err(|e| error::unreadable(path, e))?;
    if (head.len() as u64) < TEXT_HEAD_BYTES {
        let text = files::text_of(path, head)?;
        return auto_text(path, &text, rate_hz);
    }
    // The head's whole lines, as text, tell the reader.
    let cut = head
        .iter()
        .rposition(|b| matches!(b, b'\n' | b'\r'))
        .map_or(0, |i| i + 1);
    let text = files::text_of(path, head[..cut].to_vec())?;
    if csvlike::looks_like_gnsslogger(&text) {
        input
            .read_to_end(&mut head)
            .map_err(|e| error::unreadable(path, e))?;
        let whole = files::text_of(path, head)?;
        return auto_text(path, &whole, rate_hz);
    }
    match header_spec(path, &text) {
        Some(spec) => text::read_header_table(
            path,
            &text,
            std::io::Cursor::new(head).chain(input),
            spec,
            rate_hz,
            threads,
        ),
        None => auto_text(path, &text, rate_hz),
    }
}

/// The columns a text's header names, if its first content line is one.
fn header_spec(path: &Path, text: &str) -> Option<ColumnSpec> {
    text.lines()
        .map(str::trim)
        .find(|l| !l.is_empty() && !l.starts_with('#'))
        .and_then(|h| {
            let name = path.file_name().map(|n| n.to_string_lossy().into_owned());
            ColumnSpec::from_header(h, &name.unwrap_or_default())
        })
}

/// A text log whose reader the text tells: GnssLogger's, or a table whose header names its
/// columns.
fn auto_text(path: &Path, text: &str, rate_hz: Option<f64>) -> Result<Log, IoError> {
    if csvlike::looks_like_gnsslogger(text) {
        let mut log = csvlike::read_gnsslogger_text(path, text)?;
        if log.format.is_empty() {
            log.format = "GnssLogger text".into();
        }
        Ok(log)
    } else if let Some(spec) = header_spec(path, text) {
        text::read_header_table(path, text, text.as_bytes(), spec, rate_hz, None)
    } else if path.extension().is_some_and(|e| {
        ["sqlite", "sqlite3", "db"]
            .iter()
            .any(|x| e.eq_ignore_ascii_case(x))
    }) {
        // Named as a database, and not one: say that, not how to read text.
        Err(IoError::NotSqlite(path.to_path_buf()))
    } else {
        Err(text::no_column_names(path, text, rate_hz))
    }
}

/// Reads a log from text already in memory (a stream on standard input, say): columns by
/// [`Format::Text`], or with [`Format::Auto`] a GnssLogger file or a table whose header
/// names its columns. `name` names the text in messages. Other formats are files, not text.
///
/// ```
/// use imu_io_oars::{read_log_text, Format, StreamKind};
/// let text = "t,ax,ay,az\n0.00,0,0,9.8\n0.01,0,0,9.8\n0.02,0,0,9.8\n";
/// let log = read_log_text("-", text, Format::Auto)?;
/// assert_eq!(log.streams[&StreamKind::Accelerometer].len(), 3);
/// let spec = "t ax ay az".parse()?;
/// let log = read_log_text("-", "0 0 0 9.8\n1 0 0 9.8\n", Format::Text { spec, rate_hz: None })?;
/// assert_eq!(log.streams[&StreamKind::Accelerometer].timestamps_ns[1], 1_000_000_000);
/// assert!(read_log_text("-", "", Format::Oars).is_err());
/// let e = read_log_text("-", "0 0 0 9.8\n", Format::Auto).unwrap_err();
/// assert!(matches!(e, imu_io_oars::IoError::NoColumnNames { .. }), "{e}");
/// # Ok::<(), imu_io_oars::IoError>(())
/// ```
pub fn read_log_text(name: impl AsRef<Path>, text: &str, format: Format) -> Result<Log, IoError> {
    let path = name.as_ref();
    let mut log = match &format {
        Format::Text { spec, rate_hz } => text::read_text_columns(path, text, spec, *rate_hz)?,
        Format::Auto => auto_text(path, text, None).map_err(|e| match e {
            IoError::NotSqlite(_) => text::no_column_names(path, text, None),
            e => e,
        })?,
        Format::GnssLogger => csvlike::read_gnsslogger_text(path, text)?,
        _ => {
            return Err(IoError::NotFromText(path.to_path_buf()));
        }
    };
    if log.format.is_empty() {
        log.format = match format {
            Format::Text { spec, .. } => format!("text, columns {spec}"),
            Format::GnssLogger => "GnssLogger text".into(),
            _ => "text".into(),
        };
    }
    Ok(log)
}

/// The kind of ROS recording `path` is, if it is one (without the `ros` feature, whether it
/// is one at all).
#[cfg(feature = "ros")]
fn ros_kind(path: &Path) -> Option<ros::RosKind> {
    ros::kind_of(path)
}

#[cfg(feature = "ros")]
fn ros_reader(path: &Path, kind: ros::RosKind, opts: &ReadOptions<'_>) -> Result<Log, IoError> {
    let log = ros::read(path, kind, &opts.ros_topics)?;
    if opts.require_accelerometer && !log.streams.contains_key(&StreamKind::Accelerometer) {
        return Err(IoError::RosTopic {
            path: path.to_path_buf(),
            detail: "no accelerometer topic is read: name the Imu topic, or the accelerometer's topic too".into(),
            imu_topics: Vec::new(),
        });
    }
    Ok(log)
}

#[cfg(not(feature = "ros"))]
fn ros_kind(path: &Path) -> Option<()> {
    let mut head = [0u8; 13];
    let n = std::fs::File::open(path)
        .and_then(|mut f| std::io::Read::read(&mut f, &mut head))
        .ok()?;
    (head[..n].starts_with(b"#ROSBAG V2.0\n")
        || head[..n].starts_with(b"\x89MCAP0\r\n")
        || (path.is_dir() && path.join("metadata.yaml").is_file()))
    .then_some(())
}

#[cfg(not(feature = "ros"))]
fn ros_reader(path: &Path, _: (), _: &ReadOptions<'_>) -> Result<Log, IoError> {
    Err(IoError::RosDisabled(path.to_path_buf()))
}

#[cfg(feature = "sqlite")]
fn sqlite_reader(path: &Path, opts: &ReadOptions<'_>) -> Result<Log, IoError> {
    if files::is_stdin(path) {
        return Err(IoError::SqliteOnPipe(path.to_path_buf()));
    }
    oars::read_oars(path, opts)
}

#[cfg(feature = "sqlite")]
fn mapped_reader(path: &Path, m: &Path, opts: &ReadOptions<'_>) -> Result<Log, IoError> {
    mapping::read_mapped(path, m, opts)
}

#[cfg(not(feature = "sqlite"))]
fn sqlite_reader(path: &Path, _: &ReadOptions<'_>) -> Result<Log, IoError> {
    Err(IoError::SqliteDisabled(path.to_path_buf()))
}

#[cfg(not(feature = "sqlite"))]
fn mapped_reader(path: &Path, _: &Path, _: &ReadOptions<'_>) -> Result<Log, IoError> {
    Err(IoError::SqliteDisabled(path.to_path_buf()))
}

/// Options of [`analyse`].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct AnalysisOptions {
    /// Data-driven checks.
    pub clean: CleanOptions,
    /// Segmentation.
    pub segment: SegmentOptions,
}

impl AnalysisOptions {
    /// How far past a part's first sample its analysis with a whole recording's levels
    /// ([`analyse_with_levels`]) may differ from the whole's, s: the moving-variance window
    /// (its windows are cut short at the part's start), and the burst check's windows with
    /// the longest motion run (a run at the part's start has no window before it to tell a
    /// motion from a burst).
    pub fn part_margin_s(&self) -> f64 {
        self.segment.window_s + 3.0 * self.clean.window_s + clean::MOTION_BUMP_NS as f64 * 1e-9
    }
}

/// Everything `inspect` shows and `calibrate` needs.
#[derive(Clone, Debug, PartialEq)]
pub struct Analysis {
    /// Timing of every stream.
    pub stats: BTreeMap<StreamKind, StreamStats>,
    /// Findings: those made while reading, and the gaps.
    pub findings: Vec<Finding>,
    /// Stretches kept out of calibration.
    pub excluded: Vec<Excluded>,
    /// The still segments.
    pub segmentation: Segmentation,
    /// The levels the checks compared the data with (see [`analyse_with_levels`]).
    pub levels: DetectorLevels,
}

/// What the checks of [`analyse`] take from a whole recording: each stream's median sample
/// period and burst level, and the still levels. A part of the recording analysed with
/// them ([`analyse_with_levels`]) is judged as the whole is.
#[derive(Clone, Debug, Default, PartialEq)]
#[non_exhaustive]
pub struct DetectorLevels {
    /// Each sensor stream's median sample period, ns (gaps are against it).
    pub median_period_ns: BTreeMap<StreamKind, f64>,
    /// Each sensor stream's burst and rate-drop levels.
    pub trouble: BTreeMap<StreamKind, TroubleLevels>,
    /// The still levels.
    pub still: SegmentLevels,
}

/// Times, gaps, exclusions and static segments of a log.
pub fn analyse(log: &Log, opts: &AnalysisOptions) -> Analysis {
    analysis(log, opts, None)
}

/// [`analyse`] against given levels, in one pass over the log's samples: for a part of a
/// recording (its last minute, say: [`Log::tail_from`]) judged by the levels of the whole
/// recording, so that away from the part's start (a few of the checks' windows) it finds
/// what [`analyse`] finds there in the whole. A recording being made is followed so in time
/// that grows with the part, not with the recording.
///
/// ```
/// use imu_io_oars::{analyse, analyse_with_levels, AnalysisOptions, Log, Stream, StreamKind};
/// use imu_model::nalgebra::Vector3;
/// // 100 Hz: still 10 s, turning 3 s, still 10 s at another attitude.
/// let (mut t, mut v) = (Vec::new(), Vec::new());
/// for i in 0..2300i64 {
///     let s = i as f64 / 100.0;
///     let angle = if s < 10.0 { 0.0 } else if s < 13.0 { (s - 10.0) / 3.0 * 1.5 } else { 1.5 };
///     let noise = 1e-3 * ((i * 7919 % 13) as f64 - 6.0);
///     t.push(i * 10_000_000);
///     v.push(Vector3::new(noise, 9.81 * angle.sin(), 9.81 * angle.cos() - noise));
/// }
/// let mut log = Log::default();
/// log.streams.insert(StreamKind::Accelerometer, Stream::new(StreamKind::Accelerometer, t, v));
/// let opts = AnalysisOptions::default();
/// let whole = analyse(&log, &opts);
/// // The last 12 s, judged by the whole recording's levels: the same second pose.
/// let part = analyse_with_levels(&log.tail_from(11_000_000_000), &opts, &whole.levels);
/// let last = |a: &imu_io_oars::Analysis| a.segmentation.accel_segments.last().cloned();
/// assert_eq!(last(&part), last(&whole));
/// ```
pub fn analyse_with_levels(log: &Log, opts: &AnalysisOptions, levels: &DetectorLevels) -> Analysis {
    analysis(log, opts, Some(levels))
}

fn analysis(log: &Log, opts: &AnalysisOptions, given: Option<&DetectorLevels>) -> Analysis {
    let mut stats = BTreeMap::new();
    let mut levels = DetectorLevels::default();
    let mut findings = log.findings.clone();
    let end = log
        .streams
        .values()
        .filter_map(|s| s.span_ns())
        .map(|s| s.1)
        .max()
        .unwrap_or(0);
    let mut excluded = event_exclusions(&log.events, end);
    for (k, s) in &log.streams {
        let st = stream_stats(s);
        if let Some(st) = st {
            stats.insert(*k, st);
        }
        if k.sensor().is_some() {
            let period = match given {
                Some(g) => g.median_period_ns.get(k).copied(),
                None => st.map(|st| st.median_period_ns),
            };
            if let Some(p) = period {
                levels.median_period_ns.insert(*k, p);
                let (f, e) = clean::gaps_with(s, &opts.clean, p);
                findings.extend(f);
                excluded.extend(e);
            }
            let trouble = match given {
                Some(g) => g
                    .trouble
                    .get(k)
                    .map(|l| clean::trouble(s, &opts.clean, Some(l))),
                None => Some(clean::trouble(s, &opts.clean, None)),
            };
            if let Some((e, l)) = trouble {
                excluded.extend(e);
                if let Some(l) = l {
                    levels.trouble.insert(*k, l);
                }
            }
        }
    }
    excluded.sort_by_key(|e| (e.start_ns, e.end_ns));
    let spans = merged_spans(&excluded);
    let still = given.map(|g| &g.still);
    let (segmentation, still) = match log.stream_for(imu_model::SensorKind::Accelerometer) {
        Some(a) => segment::static_segments(
            a,
            log.stream_for(imu_model::SensorKind::Gyroscope),
            &spans,
            &opts.segment,
            still,
        ),
        // Without an accelerometer the gyroscope judges stillness alone.
        None => match log.stream_for(imu_model::SensorKind::Gyroscope) {
            Some(g) if g.len() > 3 => segment::gyro_segments(g, &spans, &opts.segment, still),
            _ => (
                Segmentation {
                    accel_level: f64::NAN,
                    accel_threshold: f64::NAN,
                    ..Segmentation::default()
                },
                SegmentLevels::default(),
            ),
        },
    };
    levels.still = still;
    Analysis {
        stats,
        findings,
        excluded,
        segmentation,
        levels: given.cloned().unwrap_or(levels),
    }
}

/// The README's example, compiled and run as a doctest.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;
