//! What is in a recording, what is wrong with it, and the poses found: the [`Inspection`]
//! (the CLI's `inspect --json`), and each reader's [`imu_io_oars::Finding`] as one record
//! shape ([`FindingRecord`]) wherever a finding is written.
//!
//! ```
//! use imu_calibrate::inspect::Inspection;
//! use imu_calibrate::{Recording, SensorKind};
//! # let (t, v) = imu_calibrate::doc_support::attitudes();
//! let rec = Recording::from_samples(SensorKind::Accelerometer, &t, &v, Default::default())?;
//! let i = Inspection::of(&rec)?;
//! assert_eq!(i.static_segments.len(), 14);
//! assert_eq!(i.distinct_attitudes, 14);
//! assert_eq!(i.gravity.value, None); // no location fixes
//! # Ok::<(), imu_calibrate::CalibrateError>(())
//! ```

use std::collections::BTreeMap;

use imu_io_oars::{Finding, SegmentsRemoved, StaticSegment, StreamStats};
use serde::{Deserialize, Serialize};

use crate::{CalibrateError, Recording, SensorKind, Warning};

/// A stream's statistics.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[non_exhaustive]
pub struct StreamRecord {
    /// The stream's table name (`accelerometer`, ...).
    pub name: String,
    /// Samples kept.
    pub samples: usize,
    /// Median rate, Hz (`None` for a stream of one sample: no period to take it from).
    pub rate_hz: Option<f64>,
    /// First timestamp, ns.
    pub start_ns: i64,
    /// Last timestamp, ns.
    pub end_ns: i64,
    /// Interquartile range of the sample periods, ns (`None` as for [`StreamRecord::rate_hz`]).
    pub period_iqr_ns: Option<f64>,
}

/// A still segment of the accelerometer.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[non_exhaustive]
pub struct SegmentRecord {
    /// Start, ns.
    pub start_ns: i64,
    /// End, ns.
    pub end_ns: i64,
    /// Accelerometer samples (0 in a log without an accelerometer).
    pub samples: usize,
    /// Gyroscope samples.
    pub gyro_samples: usize,
    /// Mean accelerometer reading (the gyroscope's mean rate in a log without an
    /// accelerometer).
    pub mean: [f64; 3],
    /// Which distinct attitude (0-based; segments within 5 deg share one); `None` in a log
    /// without an accelerometer, where nothing tells the attitudes apart.
    pub attitude: Option<usize>,
    /// Whether the gyroscope was still too (a gyroscope pose).
    pub gyro_still: bool,
}

/// A stretch kept out, on the recording's clock.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[non_exhaustive]
pub struct ExcludedRecord {
    /// Start, ns.
    pub start_ns: i64,
    /// End, ns.
    pub end_ns: i64,
    /// Why (`screen_off`, `paused`, `gap`, `noise_burst`, `rate_drop`).
    pub reason: String,
    /// The stream that showed it (`None` for events).
    pub stream: Option<String>,
}

/// Local gravity as the recording's location gives it.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[non_exhaustive]
pub struct GravityRecord {
    /// m/s^2, or `None` without location fixes.
    pub value: Option<f64>,
    /// Where it came from.
    pub source: String,
    /// Location fixes behind it.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub fixes: Option<usize>,
    /// Median absolute deviation of the fixes' latitude, m.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub horizontal_spread_m: Option<f64>,
    /// Median absolute deviation of their height, m.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub height_spread_m: Option<f64>,
}

/// How the still segments came about.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[non_exhaustive]
pub struct SegmentationSummary {
    /// The accelerometer's still-noise level.
    pub accel_level: f64,
    /// Its stillness threshold.
    pub accel_threshold: f64,
    /// What the tests removed.
    pub removed: SegmentsRemoved,
    /// Segments with both sensors still.
    pub gyro_static_segments: usize,
}

/// Everything `inspect` shows of a recording.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[non_exhaustive]
pub struct Inspection {
    /// The streams.
    pub streams: Vec<StreamRecord>,
    /// The still segments: the accelerometer's, or in a log without an accelerometer the
    /// gyroscope's own ([`Inspection::segments_from`]).
    pub static_segments: Vec<SegmentRecord>,
    /// Whose stillness found [`Inspection::static_segments`].
    pub segments_from: SensorKind,
    /// How many distinct attitudes they hold.
    pub distinct_attitudes: usize,
    /// Stretches kept out.
    pub excluded: Vec<ExcludedRecord>,
    /// What reading found.
    pub findings: Vec<FindingRecord>,
    /// Local gravity from the location fixes.
    pub gravity: GravityRecord,
    /// How the segments came about.
    pub segmentation: SegmentationSummary,
    /// What the user should know (given poses the detector did not find still).
    pub warnings: Vec<Warning>,
    /// The logger's metadata.
    pub meta: BTreeMap<String, String>,
    /// The log's format.
    pub format: String,
    /// A ROS bag's topics (absent for other logs).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub topics: Vec<imu_io_oars::Topic>,
}

impl Inspection {
    /// A segment's samples: the accelerometer's, or the gyroscope's where the segments are
    /// the gyroscope's own.
    pub fn samples_of(&self, s: &SegmentRecord) -> usize {
        match self.segments_from {
            SensorKind::Gyroscope => s.gyro_samples,
            SensorKind::Accelerometer => s.samples,
        }
    }

    /// The inspection of a recording.
    pub fn of(rec: &Recording) -> Result<Self, CalibrateError> {
        let a = &rec.analysis;
        // Without an accelerometer the gyroscope's own still segments are the poses.
        let gyro_only = rec.log.stream_for(SensorKind::Accelerometer).is_none();
        let segs = if gyro_only {
            &a.segmentation.segments
        } else {
            &a.segmentation.accel_segments
        };
        let both_still = |s: &StaticSegment| {
            a.segmentation
                .segments
                .iter()
                .any(|b| b.start_ns <= s.end_ns && b.end_ns >= s.start_ns)
        };
        let groups: Vec<Option<usize>> = if gyro_only {
            vec![None; segs.len()]
        } else {
            imu_io_oars::distinct_attitudes(segs, 5.0)
                .into_iter()
                .map(Some)
                .collect()
        };
        let gravity = match imu_io_oars::local_gravity(&rec.log.location)? {
            Some(g) => GravityRecord {
                value: Some(g.value_mps2),
                source: g.source.to_string(),
                fixes: Some(rec.log.location.len()),
                horizontal_spread_m: Some(g.horizontal_spread_m),
                height_spread_m: Some(g.height_spread_m),
            },
            None => GravityRecord {
                value: None,
                source: "no location fixes".into(),
                fixes: None,
                horizontal_spread_m: None,
                height_spread_m: None,
            },
        };
        Ok(Self {
            // Every stream read, those too short for timing statistics too.
            streams: rec
                .log
                .streams
                .iter()
                .filter_map(|(k, s)| {
                    let (start_ns, end_ns) = s.span_ns()?;
                    let st: Option<&StreamStats> = a.stats.get(k);
                    Some(StreamRecord {
                        name: k.table().to_string(),
                        samples: s.len(),
                        rate_hz: st.map(|st| st.rate_hz).filter(|r| r.is_finite()),
                        start_ns,
                        end_ns,
                        period_iqr_ns: st.map(|st| st.period_iqr_ns),
                    })
                })
                .collect(),
            static_segments: segs
                .iter()
                .zip(&groups)
                .map(|(s, g)| SegmentRecord {
                    start_ns: s.start_ns,
                    end_ns: s.end_ns,
                    samples: s.samples,
                    gyro_samples: s.gyro_samples,
                    mean: s.mean,
                    attitude: *g,
                    gyro_still: both_still(s),
                })
                .collect(),
            distinct_attitudes: groups.iter().flatten().max().map_or(0, |m| m + 1),
            segments_from: if gyro_only {
                SensorKind::Gyroscope
            } else {
                SensorKind::Accelerometer
            },
            excluded: a
                .excluded
                .iter()
                .map(|e| ExcludedRecord {
                    start_ns: e.start_ns,
                    end_ns: e.end_ns,
                    reason: e.reason.to_string(),
                    stream: e.stream.map(|s| s.table().to_string()),
                })
                .collect(),
            findings: a.findings.iter().map(FindingRecord::from).collect(),
            topics: rec.log.topics.clone(),
            gravity,
            segmentation: SegmentationSummary {
                accel_level: a.segmentation.accel_level,
                accel_threshold: a.segmentation.accel_threshold,
                removed: a.segmentation.removed,
                gyro_static_segments: a.segmentation.segments.len(),
            },
            warnings: rec.warnings.clone(),
            meta: rec.log.meta.clone(),
            format: rec.log.format.clone(),
        })
    }
}

/// A finding of the reader, as every output writes it.
///
/// ```
/// use imu_calibrate::inspect::FindingRecord;
/// use imu_io_oars::{Finding, StreamKind};
/// let f = Finding::Gap { stream: StreamKind::Gyroscope, start_ns: 1_000_000_000, end_ns: 1_500_000_000 };
/// let r = FindingRecord::from(&f);
/// assert_eq!((r.kind.as_str(), r.count, r.end_ns), ("gap", 1, Some(1_500_000_000)));
/// assert_eq!(r.message, "gyroscope: gap of 0.500 s at 1.000 s");
/// ```
#[derive(Clone, Debug, PartialEq, Serialize)]
#[non_exhaustive]
pub struct FindingRecord {
    /// What kind (`non_finite_rows`, `out_of_range_rows`, `duplicate_timestamps`,
    /// `backward_timestamps`, `unreadable_records`, `gap`, and the ROS readers' kinds of
    /// docs/json.md; `other` in a report of the layout before records).
    pub kind: String,
    /// The stream.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub stream: Option<String>,
    /// When the first occurred (a gap: its start), ns.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub time_ns: Option<i64>,
    /// How many rows or records (a gap: 1).
    pub count: usize,
    /// A gap's end, ns.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub end_ns: Option<i64>,
    /// In words.
    pub message: String,
}

impl std::fmt::Display for FindingRecord {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.message)
    }
}

impl From<&Finding> for FindingRecord {
    fn from(f: &Finding) -> Self {
        let kind = serde_json::to_value(f)
            .ok()
            .and_then(|v| v["kind"].as_str().map(str::to_string))
            .unwrap_or_else(|| "other".into());
        let (stream, time_ns, count, end_ns) = match f {
            Finding::NonFiniteRows {
                stream,
                count,
                first_ns,
            }
            | Finding::OutOfRangeRows {
                stream,
                count,
                first_ns,
                ..
            }
            | Finding::DuplicateTimestamps {
                stream,
                count,
                first_ns,
            }
            | Finding::BackwardTimestamps {
                stream,
                count,
                first_ns,
            } => (Some(*stream), Some(*first_ns), *count, None),
            Finding::Gap {
                stream,
                start_ns,
                end_ns,
            } => (Some(*stream), Some(*start_ns), 1, Some(*end_ns)),
            Finding::UnreadableRecords { count, .. }
            | Finding::UndecodableMessages { count, .. }
            | Finding::DamagedChunks { count, .. }
            | Finding::ReorderedByStamp { late: count, .. } => (None, None, *count, None),
            Finding::RecordTimesUsed { zero_stamps, .. } => (None, None, *zero_stamps, None),
            _ => (None, None, 0, None),
        };
        Self {
            kind,
            stream: stream.map(|s| s.table().to_string()),
            time_ns,
            count,
            end_ns,
            message: crate::finding_text(f),
        }
    }
}

/// A report of the layout before records held each finding as its message.
impl<'de> Deserialize<'de> for FindingRecord {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        #[derive(Deserialize)]
        #[serde(deny_unknown_fields)]
        struct Record {
            kind: String,
            #[serde(default)]
            stream: Option<String>,
            #[serde(default)]
            time_ns: Option<i64>,
            count: usize,
            #[serde(default)]
            end_ns: Option<i64>,
            message: String,
        }
        #[derive(Deserialize)]
        #[serde(untagged)]
        enum Either {
            Record(Record),
            Text(String),
        }
        Ok(match Either::deserialize(d)? {
            Either::Record(r) => Self {
                kind: r.kind,
                stream: r.stream,
                time_ns: r.time_ns,
                count: r.count,
                end_ns: r.end_ns,
                message: r.message,
            },
            Either::Text(message) => Self {
                kind: "other".into(),
                stream: None,
                time_ns: None,
                count: 0,
                end_ns: None,
                message,
            },
        })
    }
}
