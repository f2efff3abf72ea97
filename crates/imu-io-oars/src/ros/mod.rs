//! ROS recordings without ROS: ROS 1 bags (`.bag`; uncompressed, bz2 and lz4 chunks),
//! ROS 2 bags (the SQLite storage, a `.db3` or the folder `ros2 bag record` makes; the
//! MCAP storage) and plain MCAP files (ROS 2 CDR or ROS 1 messages), read for their
//! `sensor_msgs/Imu` topics (feature `ros`).
//!
//! An Imu message's `linear_acceleration` and `angular_velocity` become one accelerometer
//! and one gyroscope sample at its `header.stamp` (m/s^2 and rad/s, as the message
//! defines them); orientation and the covariances are ignored (`orientation_covariance[0]
//! = -1`, "no orientation", is normal). A topic whose stamps are zero is placed at the
//! bag's record times, and said so; messages transport recorded a little late (less than
//! a second behind) are put in the order of their stamps, and said so. Every topic of the
//! bag is listed with its type, message count and rate ([`crate::Log::topics`]).
//!
//! Which Imu topic: the one the bag has, else the one named ([`RosTopics::imu`]); a bag
//! with several and none named is refused with their names, and a name the bag lacks is
//! answered with the Imu topics it has. A device that publishes its accelerometer and
//! gyroscope on separate topics (RealSense: `/camera/accel/sample`, `/camera/gyro/sample`)
//! is read with [`RosTopics::accel`] and [`RosTopics::gyro`].
//!
//! The messages are decoded as they are read (the ROS 1 reader maps the file; the MCAP and
//! SQLite readers stream it): memory holds the samples, not the file.

mod imu;
mod mcap_file;
mod ros1;
#[cfg(feature = "sqlite")]
mod ros2_sqlite;

pub use crate::RosTopics;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use crate::{Finding, IoError, Log, Stream, StreamKind, Topic};
use imu_model::nalgebra::Vector3;

pub(crate) use imu::Encoding;

/// The first bytes of a ROS 1 bag.
const ROS1_MAGIC: &[u8] = b"#ROSBAG V2.0\n";
/// The first bytes of an MCAP file.
const MCAP_MAGIC: &[u8] = b"\x89MCAP0\r\n";

/// What kind of ROS recording a path is, by its first bytes (or, for a folder, by its
/// `metadata.yaml`); `None` for anything else.
pub(crate) fn kind_of(path: &Path) -> Option<RosKind> {
    if path.is_dir() {
        return path
            .join("metadata.yaml")
            .is_file()
            .then_some(RosKind::Ros2Folder);
    }
    let mut head = [0u8; 16];
    let n = std::fs::File::open(path)
        .and_then(|mut f| std::io::Read::read(&mut f, &mut head))
        .ok()?;
    let head = &head[..n];
    if head.starts_with(ROS1_MAGIC) {
        Some(RosKind::Ros1)
    } else if head.starts_with(MCAP_MAGIC) {
        Some(RosKind::Mcap)
    } else if head.starts_with(b"SQLite format 3\0") && is_ros2_sqlite(path) {
        Some(RosKind::Ros2Sqlite)
    } else {
        None
    }
}

/// Whether an SQLite file is a ROS 2 bag (tables `topics` and `messages`).
fn is_ros2_sqlite(path: &Path) -> bool {
    #[cfg(feature = "sqlite")]
    {
        ros2_sqlite::is_ros2(path)
    }
    #[cfg(not(feature = "sqlite"))]
    {
        let _ = path;
        false
    }
}

/// The kinds of ROS recording.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum RosKind {
    Ros1,
    Mcap,
    Ros2Sqlite,
    Ros2Folder,
}

impl RosKind {
    fn name(self) -> &'static str {
        match self {
            Self::Ros1 => "ROS 1 bag",
            Self::Mcap => "MCAP",
            Self::Ros2Sqlite => "ROS 2 bag (SQLite)",
            Self::Ros2Folder => "ROS 2 bag folder",
        }
    }
}

/// Reads a ROS recording of the given kind.
pub(crate) fn read(path: &Path, kind: RosKind, topics: &RosTopics<'_>) -> Result<Log, IoError> {
    let mut c = Collector::default();
    match kind {
        RosKind::Ros1 => ros1::read(path, &mut c)?,
        RosKind::Mcap => mcap_file::read(path, &mut c)?,
        RosKind::Ros2Sqlite => read_sqlite(path, &mut c)?,
        RosKind::Ros2Folder => {
            let files = folder_files(path)?;
            for f in &files {
                if f.extension().is_some_and(|e| e == "mcap") {
                    mcap_file::read(f, &mut c)?;
                } else {
                    read_sqlite(f, &mut c)?;
                }
            }
        }
    }
    c.into_log(path, kind, topics)
}

#[cfg(feature = "sqlite")]
fn read_sqlite(path: &Path, c: &mut Collector) -> Result<(), IoError> {
    ros2_sqlite::read(path, c)
}

#[cfg(not(feature = "sqlite"))]
fn read_sqlite(path: &Path, _: &mut Collector) -> Result<(), IoError> {
    Err(IoError::SqliteDisabled(path.to_path_buf()))
}

/// The storage files of a ROS 2 bag folder, in name order (a split bag's parts).
fn folder_files(dir: &Path) -> Result<Vec<PathBuf>, IoError> {
    let entries = std::fs::read_dir(dir).map_err(|e| IoError::Unreadable {
        path: dir.to_path_buf(),
        source: e,
    })?;
    let mut files: Vec<PathBuf> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "db3" || e == "mcap"))
        .collect();
    files.sort();
    if files.is_empty() {
        let compressed = std::fs::read_dir(dir)
            .into_iter()
            .flatten()
            .filter_map(|e| e.ok())
            .any(|e| e.file_name().to_string_lossy().ends_with(".zstd"));
        return Err(IoError::Ros {
            path: dir.to_path_buf(),
            detail: if compressed {
                "a ROS 2 bag compressed file by file (.zstd): decompress it first (`ros2 bag decompress`, or `zstd -d` on each file)".into()
            } else {
                "a folder with metadata.yaml but no .db3 or .mcap file".into()
            },
        });
    }
    Ok(files)
}

/// One topic's messages as read.
#[derive(Default)]
struct TopicData {
    msgtype: String,
    messages: u64,
    first_record_ns: Option<i64>,
    last_record_ns: Option<i64>,
    /// Decoded Imu messages: header stamp (ns), record time (ns), acceleration, rate.
    stamps_ns: Vec<i64>,
    record_ns: Vec<i64>,
    accel: Vec<Vector3<f64>>,
    gyro: Vec<Vector3<f64>>,
    /// Imu messages that did not decode.
    undecodable: u64,
}

/// Gathers the messages of every topic as the readers hand them over.
#[derive(Default)]
pub(crate) struct Collector {
    topics: BTreeMap<String, TopicData>,
    /// A ROS 1 bag whose recorder did not close it (no index).
    pub(crate) unclosed: bool,
    /// An MCAP file without its footer: its name and the bytes read.
    pub(crate) without_footer: Option<(String, u64)>,
    /// Chunks left out as damaged: how many, the first one's offset and what was wrong.
    damaged: Option<(usize, u64, String)>,
}

/// Whether a message type is `sensor_msgs/Imu` (ROS 1) or `sensor_msgs/msg/Imu` (ROS 2).
fn is_imu(msgtype: &str) -> bool {
    matches!(msgtype, "sensor_msgs/Imu" | "sensor_msgs/msg/Imu")
}

impl Collector {
    /// Takes one message of `topic` (of type `msgtype`), recorded at `record_ns`.
    pub(crate) fn message(
        &mut self,
        topic: &str,
        msgtype: &str,
        encoding: Encoding,
        record_ns: i64,
        data: &[u8],
    ) {
        let t = match self.topics.get_mut(topic) {
            Some(t) => t,
            None => self
                .topics
                .entry(topic.to_string())
                .or_insert_with(|| TopicData {
                    msgtype: msgtype.to_string(),
                    ..TopicData::default()
                }),
        };
        t.messages += 1;
        t.first_record_ns = Some(t.first_record_ns.map_or(record_ns, |f| f.min(record_ns)));
        t.last_record_ns = Some(t.last_record_ns.map_or(record_ns, |l| l.max(record_ns)));
        if !is_imu(msgtype) {
            return;
        }
        match imu::decode(encoding, data) {
            Some(m) => {
                t.stamps_ns.push(m.stamp_ns);
                t.record_ns.push(record_ns);
                t.accel.push(m.linear_acceleration);
                t.gyro.push(m.angular_velocity);
            }
            None => t.undecodable += 1,
        }
    }

    /// Leaves out a chunk that does not decompress or parse, at byte `offset`.
    pub(crate) fn damaged_chunk(&mut self, offset: u64, detail: String) {
        match &mut self.damaged {
            Some((n, ..)) => *n += 1,
            None => self.damaged = Some((1, offset, detail)),
        }
    }

    /// Counts a topic that has no messages yet (a ROS 2 bag lists its topics first).
    pub(crate) fn topic(&mut self, topic: &str, msgtype: &str) {
        self.topics
            .entry(topic.to_string())
            .or_insert_with(|| TopicData {
                msgtype: msgtype.to_string(),
                ..TopicData::default()
            });
    }

    /// Whether nothing was read.
    pub(crate) fn is_empty(&self) -> bool {
        self.topics.is_empty()
    }

    fn listing(&self) -> Vec<Topic> {
        self.topics
            .iter()
            .map(|(name, t)| Topic {
                name: name.clone(),
                msgtype: t.msgtype.clone(),
                messages: t.messages,
                rate_hz: match (t.first_record_ns, t.last_record_ns) {
                    (Some(a), Some(b)) if b > a && t.messages > 1 => {
                        Some((t.messages - 1) as f64 / ((b - a) as f64 * 1e-9))
                    }
                    _ => None,
                },
            })
            .collect()
    }

    fn imu_topics(&self) -> Vec<String> {
        self.topics
            .iter()
            .filter(|(_, t)| is_imu(&t.msgtype))
            .map(|(n, _)| n.clone())
            .collect()
    }

    fn into_log(
        mut self,
        path: &Path,
        kind: RosKind,
        want: &RosTopics<'_>,
    ) -> Result<Log, IoError> {
        let imu_topics = self.imu_topics();
        let listing = self.listing();
        let unclosed = self.unclosed;
        let without_footer = self.without_footer.take();
        let damaged = self.damaged.take();
        let mut take = |name: &str| -> Result<TopicData, IoError> {
            match self.topics.remove(name) {
                Some(t) if is_imu(&t.msgtype) => Ok(t),
                Some(t) => Err(IoError::RosTopic {
                    path: path.to_path_buf(),
                    detail: format!(
                        "the topic {name} carries {}, not sensor_msgs/Imu",
                        t.msgtype
                    ),
                    imu_topics: imu_topics.clone(),
                }),
                None => Err(IoError::RosTopic {
                    path: path.to_path_buf(),
                    detail: format!("the bag has no topic {name}"),
                    imu_topics: imu_topics.clone(),
                }),
            }
        };
        let mut log = Log {
            topics: listing,
            ..Log::default()
        };
        // The topic's vectors move into the streams (no second copy of the samples).
        let add = |log: &mut Log, name: &str, mut t: TopicData, kinds: &[StreamKind]| {
            if let Some(late) = in_stamp_order(&mut t) {
                log.findings.push(Finding::ReorderedByStamp {
                    topic: name.to_string(),
                    late,
                });
            }
            let zero_stamps = t.stamps_ns.iter().filter(|s| **s == 0).count();
            let times = if zero_stamps > 0 {
                log.findings.push(Finding::RecordTimesUsed {
                    topic: name.to_string(),
                    zero_stamps,
                    messages: t.stamps_ns.len(),
                });
                t.record_ns
            } else {
                t.stamps_ns
            };
            if t.undecodable > 0 {
                log.findings.push(Finding::UndecodableMessages {
                    topic: name.to_string(),
                    count: t.undecodable as usize,
                });
            }
            let (mut accel, mut gyro, mut times) = (Some(t.accel), Some(t.gyro), Some(times));
            for (k, kind) in kinds.iter().enumerate() {
                let values = match kind {
                    StreamKind::Accelerometer => accel.take(),
                    _ => gyro.take(),
                }
                .unwrap_or_default();
                // The last stream takes the times, the others a copy.
                let t = if k + 1 == kinds.len() {
                    times.take()
                } else {
                    times.clone()
                }
                .unwrap_or_default();
                log.streams.insert(*kind, Stream::new(*kind, t, values));
            }
        };
        const BOTH: &[StreamKind] = &[StreamKind::Accelerometer, StreamKind::Gyroscope];
        let described = match (want.imu, want.accel, want.gyro) {
            (Some(imu), None, None) => {
                let t = take(imu)?;
                add(&mut log, imu, t, BOTH);
                log.meta.insert("rostopic".into(), imu.to_string());
                format!("topic {imu}")
            }
            (None, a, g) if a.is_some() || g.is_some() => {
                let mut words = Vec::new();
                if let Some(a) = a {
                    let t = take(a)?;
                    add(&mut log, a, t, &[StreamKind::Accelerometer]);
                    words.push(format!("accelerometer {a}"));
                }
                if let Some(g) = g {
                    let t = take(g)?;
                    add(&mut log, g, t, &[StreamKind::Gyroscope]);
                    words.push(format!("gyroscope {g}"));
                }
                words.join(", ")
            }
            (None, None, None) => match &imu_topics[..] {
                [only] => {
                    let only = only.clone();
                    let t = take(&only)?;
                    add(&mut log, &only, t, BOTH);
                    log.meta.insert("rostopic".into(), only.clone());
                    format!("topic {only}")
                }
                [] => {
                    return Err(IoError::RosTopic {
                        path: path.to_path_buf(),
                        detail: format!(
                            "the bag has no sensor_msgs/Imu topic; its topics: {}",
                            describe_topics(&log.topics)
                        ),
                        imu_topics,
                    });
                }
                several => {
                    return Err(IoError::RosTopic {
                        path: path.to_path_buf(),
                        detail: format!(
                            "the bag has {} sensor_msgs/Imu topics: name the one to read",
                            several.len()
                        ),
                        imu_topics: several.to_vec(),
                    });
                }
            },
            _ => {
                return Err(IoError::RosTopic {
                    path: path.to_path_buf(),
                    detail: "an Imu topic and separate accelerometer or gyroscope topics are named together: name the one Imu topic, or the two separate ones".into(),
                    imu_topics,
                });
            }
        };
        if unclosed {
            log.findings.push(Finding::UnclosedBag);
        }
        if let Some((file, bytes)) = without_footer {
            log.findings
                .push(Finding::McapWithoutFooter { file, bytes });
        }
        if let Some((count, first_offset, detail)) = damaged {
            log.findings.push(Finding::DamagedChunks {
                count,
                first_offset,
                detail,
            });
        }
        log.format = format!("{}, {described}", kind.name());
        Ok(log)
    }
}

/// How far back a message's stamp may lie behind the one recorded before it and still be
/// transport's reordering (two publishers, a queue): beyond it, a clock that jumped, left to
/// the log's cleaning (the samples behind are dropped and said).
const MAX_REORDER_NS: i64 = 1_000_000_000;

/// Puts a topic's messages in the order of their header stamps where transport recorded
/// some late (each less than [`MAX_REORDER_NS`] behind the latest stamp before it); returns
/// how many were late. Stable: messages with equal stamps keep their recorded order.
fn in_stamp_order(t: &mut TopicData) -> Option<usize> {
    let (mut late, mut latest) = (0usize, i64::MIN);
    for &s in &t.stamps_ns {
        if s < latest {
            if latest - s >= MAX_REORDER_NS || s == 0 {
                return None;
            }
            late += 1;
        }
        latest = latest.max(s);
    }
    if late == 0 {
        return None;
    }
    let mut order: Vec<usize> = (0..t.stamps_ns.len()).collect();
    order.sort_by_key(|&i| t.stamps_ns[i]);
    t.stamps_ns = order.iter().map(|&i| t.stamps_ns[i]).collect();
    t.record_ns = order.iter().map(|&i| t.record_ns[i]).collect();
    t.accel = order.iter().map(|&i| t.accel[i]).collect();
    t.gyro = order.iter().map(|&i| t.gyro[i]).collect();
    Some(late)
}

/// `name (type, count)` for each topic.
fn describe_topics(topics: &[Topic]) -> String {
    if topics.is_empty() {
        return "none".into();
    }
    topics
        .iter()
        .map(|t| format!("{} ({}, {} messages)", t.name, t.msgtype, t.messages))
        .collect::<Vec<_>>()
        .join(", ")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn topic(stamps_s: &[f64]) -> TopicData {
        let stamps_ns: Vec<i64> = stamps_s.iter().map(|s| (s * 1e9) as i64).collect();
        TopicData {
            record_ns: (0..stamps_ns.len() as i64).collect(),
            accel: stamps_s
                .iter()
                .map(|s| Vector3::new(*s, 0.0, 0.0))
                .collect(),
            gyro: stamps_s
                .iter()
                .map(|s| Vector3::new(0.0, *s, 0.0))
                .collect(),
            stamps_ns,
            ..TopicData::default()
        }
    }

    #[test]
    fn late_messages_are_put_in_stamp_order_with_their_samples() {
        let mut t = topic(&[1.0, 1.02, 1.01, 1.03, 1.05, 1.04]);
        assert_eq!(in_stamp_order(&mut t), Some(2));
        let want = [1.0, 1.01, 1.02, 1.03, 1.04, 1.05];
        for (i, w) in want.iter().enumerate() {
            assert_eq!(t.stamps_ns[i], (w * 1e9) as i64);
            assert_eq!((t.accel[i].x, t.gyro[i].y), (*w, *w));
        }
        assert_eq!(t.record_ns, [0, 2, 1, 3, 5, 4]);
    }

    #[test]
    fn a_clock_that_jumps_back_is_left_as_recorded() {
        for stamps in [&[10.0, 10.5, 3.0, 3.5][..], &[1.0, 2.0, 3.0]] {
            let mut t = topic(stamps);
            assert_eq!(in_stamp_order(&mut t), None);
            assert_eq!(t.accel.iter().map(|v| v.x).collect::<Vec<_>>(), stamps);
        }
    }
}
