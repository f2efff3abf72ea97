//! What a log holds once read: streams with their own clocks, location fixes, events, and
//! every finding about the data.

use std::collections::BTreeMap;
use std::fmt;

use imu_model::SensorKind;
use imu_model::nalgebra::Vector3;
use serde::Serialize;

/// The kinds of 3-axis stream a log can hold.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum StreamKind {
    /// Accelerometer, gravity included, m/s^2 (or counts).
    Accelerometer,
    /// Gyroscope, rad/s (or counts).
    Gyroscope,
    /// Magnetometer, microtesla.
    Magnetometer,
    /// Uncalibrated accelerometer.
    AccelerometerUncalibrated,
    /// Uncalibrated gyroscope.
    GyroscopeUncalibrated,
}

impl StreamKind {
    /// Every kind.
    pub const ALL: [StreamKind; 5] = [
        Self::Accelerometer,
        Self::Gyroscope,
        Self::Magnetometer,
        Self::AccelerometerUncalibrated,
        Self::GyroscopeUncalibrated,
    ];

    /// The OARS table name.
    pub const fn table(self) -> &'static str {
        match self {
            Self::Accelerometer => "accelerometer",
            Self::Gyroscope => "gyroscope",
            Self::Magnetometer => "magnetometer",
            Self::AccelerometerUncalibrated => "accelerometer_uncalibrated",
            Self::GyroscopeUncalibrated => "gyroscope_uncalibrated",
        }
    }

    /// The inertial sensor this stream measures, if any.
    pub const fn sensor(self) -> Option<SensorKind> {
        match self {
            Self::Accelerometer | Self::AccelerometerUncalibrated => {
                Some(SensorKind::Accelerometer)
            }
            Self::Gyroscope | Self::GyroscopeUncalibrated => Some(SensorKind::Gyroscope),
            Self::Magnetometer => None,
        }
    }

    /// Whether this is an `*_uncalibrated` stream.
    pub const fn is_uncalibrated(self) -> bool {
        matches!(
            self,
            Self::AccelerometerUncalibrated | Self::GyroscopeUncalibrated
        )
    }
}

impl fmt::Display for StreamKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.table())
    }
}

/// One sensor's samples with its own timestamps (integer nanoseconds, the log's clock).
///
/// Invariant after reading: timestamps strictly increase and every sample is finite (rows
/// that broke this were dropped and reported as [`Finding`]s).
#[derive(Clone, Debug, PartialEq)]
pub struct Stream {
    /// What the stream measures.
    pub kind: StreamKind,
    /// Timestamps, ns.
    pub timestamps_ns: Vec<i64>,
    /// Samples.
    pub samples: Vec<Vector3<f64>>,
    /// For SQLite logs, the rowid each sample came from (so a corrected log can be written
    /// back row by row); empty otherwise.
    pub row_ids: Vec<i64>,
}

impl Stream {
    /// A stream from timestamps and samples.
    pub fn new(kind: StreamKind, timestamps_ns: Vec<i64>, samples: Vec<Vector3<f64>>) -> Self {
        Self {
            kind,
            timestamps_ns,
            samples,
            row_ids: Vec::new(),
        }
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.samples.len()
    }

    /// True when there is no sample.
    pub fn is_empty(&self) -> bool {
        self.samples.is_empty()
    }

    /// First and last timestamp.
    pub fn span_ns(&self) -> Option<(i64, i64)> {
        Some((*self.timestamps_ns.first()?, *self.timestamps_ns.last()?))
    }

    /// Index range of the samples with `start_ns <= t <= end_ns`.
    pub fn range(&self, start_ns: i64, end_ns: i64) -> std::ops::Range<usize> {
        let a = self.timestamps_ns.partition_point(|&t| t < start_ns);
        let b = self.timestamps_ns.partition_point(|&t| t <= end_ns);
        a..b.max(a)
    }
}

/// A GNSS fix.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct LocationFix {
    /// Timestamp, ns (the sensors' clock).
    pub timestamp_ns: i64,
    /// Geodetic latitude, degrees.
    pub latitude_deg: f64,
    /// Longitude, degrees.
    pub longitude_deg: f64,
    /// Height above the WGS84 ellipsoid, m.
    pub altitude_m: Option<f64>,
    /// Horizontal accuracy, m.
    pub horizontal_accuracy_m: Option<f64>,
}

/// What happened to the recording.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum EventKind {
    /// Recording started.
    Start,
    /// Recording stopped.
    Stop,
    /// Paused.
    Pause,
    /// Resumed.
    Resume,
    /// Screen switched off: samples until `ScreenOn` are not trusted.
    ScreenOff,
    /// Screen switched on.
    ScreenOn,
    /// A discontinuity in the data.
    Discontinuity,
    /// Anything else (kept, not interpreted).
    Other(String),
}

impl EventKind {
    /// Parses the `kind` column.
    pub fn parse(s: &str) -> Self {
        match s.trim() {
            "start" => Self::Start,
            "stop" => Self::Stop,
            "pause" => Self::Pause,
            "resume" => Self::Resume,
            "screen_off" => Self::ScreenOff,
            "screen_on" => Self::ScreenOn,
            "discontinuity" => Self::Discontinuity,
            other => Self::Other(other.to_string()),
        }
    }

    /// The `kind` column's text.
    pub fn as_str(&self) -> &str {
        match self {
            Self::Start => "start",
            Self::Stop => "stop",
            Self::Pause => "pause",
            Self::Resume => "resume",
            Self::ScreenOff => "screen_off",
            Self::ScreenOn => "screen_on",
            Self::Discontinuity => "discontinuity",
            Self::Other(s) => s,
        }
    }
}

/// An event.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct Event {
    /// Timestamp, ns.
    pub timestamp_ns: i64,
    /// What happened.
    pub kind: EventKind,
}

/// Something found in the data and handled: reported, never silently averaged in.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
#[non_exhaustive]
pub enum Finding {
    /// Rows with NaN/inf/NULL values, dropped.
    NonFiniteRows {
        /// The stream.
        stream: StreamKind,
        /// How many.
        count: usize,
        /// Timestamp of the first.
        first_ns: i64,
    },
    /// Rows with a value beyond any sensor's range ([`imu_model::MAX_ABS_READING`]: a
    /// glitch such as 1e308), dropped.
    OutOfRangeRows {
        /// The stream.
        stream: StreamKind,
        /// How many.
        count: usize,
        /// Timestamp of the first.
        first_ns: i64,
        /// The largest magnitude found.
        largest: f64,
    },
    /// Rows repeating the previous timestamp, dropped.
    DuplicateTimestamps {
        /// The stream.
        stream: StreamKind,
        /// How many.
        count: usize,
        /// Timestamp of the first.
        first_ns: i64,
    },
    /// Rows whose timestamp steps backwards, dropped.
    BackwardTimestamps {
        /// The stream.
        stream: StreamKind,
        /// How many.
        count: usize,
        /// Timestamp of the first.
        first_ns: i64,
    },
    /// Records of a text log that could not be read (a corrupt field), left out.
    UnreadableRecords {
        /// The record type (e.g. `Fix`, `UncalAccel`).
        record: String,
        /// How many.
        count: usize,
        /// Line of the first.
        first_line: usize,
        /// What was wrong with the first.
        detail: String,
    },
    /// A ROS topic whose header stamps are zero: the bag's record times are used for it.
    RecordTimesUsed {
        /// The topic.
        topic: String,
        /// Messages with a zero stamp.
        zero_stamps: usize,
        /// Messages of the topic.
        messages: usize,
    },
    /// A ROS topic whose messages were recorded out of the order of their header stamps
    /// (transport's reordering, each less than a second late): put in stamp order.
    ReorderedByStamp {
        /// The topic.
        topic: String,
        /// Messages recorded after one with a later stamp.
        late: usize,
    },
    /// Messages of an Imu topic that do not decode as `sensor_msgs/Imu`, left out.
    UndecodableMessages {
        /// The topic.
        topic: String,
        /// How many.
        count: usize,
    },
    /// A ROS 1 bag its recorder did not close (no index): the messages up to where it
    /// stopped are read.
    UnclosedBag,
    /// An MCAP file that ends without its footer (its writer still writing, or stopped, or
    /// the file cut short): the messages of its complete records are read.
    McapWithoutFooter {
        /// The file's name.
        file: String,
        /// Its bytes read.
        bytes: u64,
    },
    /// Chunks of a ROS 1 bag or an MCAP file that do not decompress, parse or pass their
    /// CRC, left out: the messages of the other chunks are read.
    DamagedChunks {
        /// How many.
        count: usize,
        /// The first one's offset in the file, bytes.
        first_offset: u64,
        /// What was wrong with the first.
        detail: String,
    },
    /// A gap: no sample for more than a few median periods.
    Gap {
        /// The stream.
        stream: StreamKind,
        /// Last sample before.
        start_ns: i64,
        /// First sample after.
        end_ns: i64,
    },
}

/// Why a stretch of time is excluded from calibration.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
#[non_exhaustive]
pub enum ExclusionReason {
    /// Between `screen_off` and `screen_on` events.
    ScreenOff,
    /// Between `pause` and `resume` events.
    Paused,
    /// A gap in a stream.
    Gap,
    /// Sample-to-sample noise far above the stream's typical level.
    NoiseBurst,
    /// The sample rate fell far below the stream's median.
    RateDrop,
}

impl ExclusionReason {
    /// The reason's one spelling (as serialised): `screen_off`, `paused`, `gap`,
    /// `noise_burst`, `rate_drop`.
    ///
    /// ```
    /// assert_eq!(imu_io_oars::ExclusionReason::ScreenOff.to_string(), "screen_off");
    /// ```
    pub fn name(&self) -> &'static str {
        match self {
            Self::ScreenOff => "screen_off",
            Self::Paused => "paused",
            Self::Gap => "gap",
            Self::NoiseBurst => "noise_burst",
            Self::RateDrop => "rate_drop",
        }
    }
}

impl std::fmt::Display for ExclusionReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// A stretch of time kept out of calibration.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct Excluded {
    /// Start, ns.
    pub start_ns: i64,
    /// End, ns.
    pub end_ns: i64,
    /// Why.
    pub reason: ExclusionReason,
    /// Which stream showed it (`None` for events).
    pub stream: Option<StreamKind>,
}

/// A log as read.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Log {
    /// The 3-axis streams, by kind.
    pub streams: BTreeMap<StreamKind, Stream>,
    /// Location fixes.
    pub location: Vec<LocationFix>,
    /// Events.
    pub events: Vec<Event>,
    /// `meta` key/value pairs.
    pub meta: BTreeMap<String, String>,
    /// Findings made while reading.
    pub findings: Vec<Finding>,
    /// Calibrate from the `*_uncalibrated` streams when both are present (GnssLogger logs,
    /// whose UncalAccel/UncalGyro are the raw outputs).
    pub prefer_uncalibrated: bool,
    /// How the file was read (the reader and, for text, the columns), for the user.
    pub format: String,
    /// A ROS bag's topics, each with its type, message count and rate (empty for other
    /// logs).
    pub topics: Vec<Topic>,
}

/// A topic of a ROS bag, as `inspect` lists it.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[non_exhaustive]
pub struct Topic {
    /// The topic's name (`/imu0`).
    pub name: String,
    /// The message type (`sensor_msgs/Imu`, `sensor_msgs/msg/Imu`).
    pub msgtype: String,
    /// Messages in the bag.
    pub messages: u64,
    /// Messages per second over the topic's span of record times (`None` for fewer than two
    /// messages).
    pub rate_hz: Option<f64>,
}

impl Log {
    /// Adds the streams, fixes, events, metadata and findings of another file of the same
    /// recording (on the same clock), e.g. a set that writes each sensor to its own file.
    /// A stream kind both hold is an error; metadata keys the log has already are kept.
    ///
    /// ```
    /// use imu_io_oars::{Log, Stream, StreamKind, IoError};
    /// let stream = |k| Stream::new(k, vec![0], vec![Default::default()]);
    /// let mut acc = Log::default();
    /// acc.streams.insert(StreamKind::Accelerometer, stream(StreamKind::Accelerometer));
    /// let mut gyro = Log::default();
    /// gyro.streams.insert(StreamKind::Gyroscope, stream(StreamKind::Gyroscope));
    /// acc.merge(gyro).unwrap();
    /// assert_eq!(acc.streams.len(), 2);
    /// let mut again = Log::default();
    /// again.streams.insert(StreamKind::Gyroscope, stream(StreamKind::Gyroscope));
    /// assert!(matches!(acc.merge(again), Err(IoError::DuplicateStream { .. })));
    /// ```
    pub fn merge(&mut self, other: Log) -> Result<(), crate::IoError> {
        if let Some(kind) = other.streams.keys().find(|k| self.streams.contains_key(k)) {
            return Err(crate::IoError::DuplicateStream { kind: *kind });
        }
        self.streams.extend(other.streams);
        self.location.extend(other.location);
        self.location.sort_by_key(|f| f.timestamp_ns);
        self.events.extend(other.events);
        self.events.sort_by_key(|e| e.timestamp_ns);
        for (k, v) in other.meta {
            self.meta.entry(k).or_insert(v);
        }
        self.findings.extend(other.findings);
        self.prefer_uncalibrated |= other.prefer_uncalibrated;
        Ok(())
    }

    /// Appends a later piece of the same log, read from where this one ended (the rows a
    /// logger wrote since): each stream's samples after its last time stamp (a row that
    /// repeats it or steps back is dropped and counted, as [`crate::sanitize`] drops it in a
    /// log read whole), the events, fixes and findings (a row finding of a kind the log has
    /// already adds to its count), metadata keys the log does not hold yet.
    ///
    /// ```
    /// use imu_io_oars::{Finding, Log, Stream, StreamKind};
    /// use imu_model::nalgebra::Vector3;
    /// let piece = |t: Vec<i64>| {
    ///     let mut log = Log::default();
    ///     let n = t.len();
    ///     log.streams.insert(StreamKind::Gyroscope,
    ///         Stream::new(StreamKind::Gyroscope, t, vec![Vector3::zeros(); n]));
    ///     log
    /// };
    /// let mut log = piece(vec![0, 10, 20]);
    /// log.append(piece(vec![20, 30, 40]));
    /// assert_eq!(log.streams[&StreamKind::Gyroscope].timestamps_ns, vec![0, 10, 20, 30, 40]);
    /// assert!(matches!(log.findings[..], [Finding::DuplicateTimestamps { count: 1, first_ns: 20, .. }]));
    /// ```
    pub fn append(&mut self, more: Log) {
        for (kind, s) in more.streams {
            let Some(have) = self.streams.get_mut(&kind) else {
                self.streams.insert(kind, s);
                continue;
            };
            let last = have.timestamps_ns.last().copied().unwrap_or(i64::MIN);
            // A piece is in time order already: what does not follow on is at its start.
            let skip = s.timestamps_ns.partition_point(|&t| t <= last);
            let dup = s.timestamps_ns[..skip]
                .iter()
                .filter(|&&t| t == last)
                .count();
            if dup > 0 {
                add_finding(
                    &mut self.findings,
                    Finding::DuplicateTimestamps {
                        stream: kind,
                        count: dup,
                        first_ns: last,
                    },
                );
            }
            if skip > dup {
                let first_ns = s.timestamps_ns[..skip]
                    .iter()
                    .copied()
                    .find(|&t| t < last)
                    .unwrap_or(last);
                add_finding(
                    &mut self.findings,
                    Finding::BackwardTimestamps {
                        stream: kind,
                        count: skip - dup,
                        first_ns,
                    },
                );
            }
            have.timestamps_ns
                .extend_from_slice(&s.timestamps_ns[skip..]);
            have.samples.extend_from_slice(&s.samples[skip..]);
            if !have.row_ids.is_empty() {
                have.row_ids
                    .extend_from_slice(s.row_ids.get(skip..).unwrap_or_default());
            }
        }
        self.location.extend(more.location);
        self.events.extend(more.events);
        for (k, v) in more.meta {
            self.meta.entry(k).or_insert(v);
        }
        for f in more.findings {
            add_finding(&mut self.findings, f);
        }
    }

    /// The log from `start_ns` on: each stream's samples at or after it (copied), the events
    /// and the metadata; no findings, fixes or topics. What [`crate::analyse_with_levels`]
    /// analyses of a recording being made.
    pub fn tail_from(&self, start_ns: i64) -> Log {
        let streams = self
            .streams
            .iter()
            .map(|(k, s)| {
                let from = s.timestamps_ns.partition_point(|&t| t < start_ns);
                let tail = Stream {
                    kind: s.kind,
                    timestamps_ns: s.timestamps_ns[from..].to_vec(),
                    samples: s.samples[from..].to_vec(),
                    row_ids: s.row_ids.get(from..).map_or_else(Vec::new, <[i64]>::to_vec),
                };
                (*k, tail)
            })
            .collect();
        Log {
            streams,
            events: self.events.clone(),
            meta: self.meta.clone(),
            prefer_uncalibrated: self.prefer_uncalibrated,
            format: self.format.clone(),
            ..Log::default()
        }
    }

    /// The stream to calibrate a sensor from: the calibrated stream if there is one, else
    /// the uncalibrated one (the other way round with `prefer_uncalibrated`).
    pub fn stream_for(&self, sensor: SensorKind) -> Option<&Stream> {
        self.stream_kind_for(sensor).map(|k| &self.streams[&k])
    }

    /// Which stream [`Log::stream_for`] takes for a sensor.
    pub fn stream_kind_for(&self, sensor: SensorKind) -> Option<StreamKind> {
        let (a, b) = match sensor {
            SensorKind::Accelerometer => (
                StreamKind::Accelerometer,
                StreamKind::AccelerometerUncalibrated,
            ),
            SensorKind::Gyroscope => (StreamKind::Gyroscope, StreamKind::GyroscopeUncalibrated),
        };
        let (a, b) = if self.prefer_uncalibrated {
            (b, a)
        } else {
            (a, b)
        };
        [a, b].into_iter().find(|k| self.streams.contains_key(k))
    }
}

/// Adds a finding to a log's: a row finding of a stream and kind already there adds its
/// count to that one's (the first row stays the earlier one's); any other is pushed.
fn add_finding(findings: &mut Vec<Finding>, f: Finding) {
    use Finding::{BackwardTimestamps, DuplicateTimestamps, NonFiniteRows, OutOfRangeRows};
    for have in findings.iter_mut() {
        match (have, &f) {
            (
                NonFiniteRows { stream, count, .. },
                NonFiniteRows {
                    stream: s,
                    count: c,
                    ..
                },
            )
            | (
                DuplicateTimestamps { stream, count, .. },
                DuplicateTimestamps {
                    stream: s,
                    count: c,
                    ..
                },
            )
            | (
                BackwardTimestamps { stream, count, .. },
                BackwardTimestamps {
                    stream: s,
                    count: c,
                    ..
                },
            ) if stream == s => {
                *count += c;
                return;
            }
            (
                OutOfRangeRows {
                    stream,
                    count,
                    largest,
                    ..
                },
                OutOfRangeRows {
                    stream: s,
                    count: c,
                    largest: l,
                    ..
                },
            ) if stream == s => {
                *count += c;
                *largest = largest.max(*l);
                return;
            }
            _ => {}
        }
    }
    findings.push(f);
}
