//! ROS bags and MCAP files written by independent writers (the `rosbags` Python package, and
//! Foxglove's `mcap` package for a plain MCAP of ROS 1 messages; fixtures/ros/generate.py): every kind returns exactly the samples written
//! (fixtures/ros/session.csv, bit for bit), lists its topics, and answers a wrong or
//! missing topic with the Imu topics it has; a damaged bag is an error, never a panic.

use super::*;

/// The rows of session.csv: t_ns, accelerometer, gyroscope.
fn written() -> Vec<(i64, Vector3<f64>, Vector3<f64>)> {
    let text = std::fs::read_to_string(fixture("ros/session.csv")).unwrap();
    text.lines()
        .skip(1)
        .map(|l| {
            let v: Vec<&str> = l.split(',').collect();
            let f = |i: usize| v[i].parse::<f64>().unwrap();
            (
                v[0].parse().unwrap(),
                Vector3::new(f(1), f(2), f(3)),
                Vector3::new(f(4), f(5), f(6)),
            )
        })
        .collect()
}

fn read(rel: &str, topics: RosTopics<'_>) -> Result<Log, IoError> {
    let opts = ReadOptions {
        ros_topics: topics,
        ..ReadOptions::default()
    };
    read_log(fixture(rel), Format::Auto, &opts)
}

#[test]
fn every_kind_of_bag_gives_the_samples_written() {
    let rows = written();
    for (rel, n, kind) in [
        ("ros/session.bag", rows.len(), "ROS 1 bag"),
        ("ros/short_bz2.bag", 200, "ROS 1 bag"),
        ("ros/short_lz4.bag", 200, "ROS 1 bag"),
        ("ros/chunked_bz2.bag", 200, "ROS 1 bag"),
        ("ros/short_db3", 200, "ROS 2 bag folder"),
        ("ros/short_db3/short_db3.db3", 200, "ROS 2 bag (SQLite)"),
        ("ros/short_mcap", 200, "ROS 2 bag folder"),
        ("ros/short_mcap/short_mcap.mcap", 200, "MCAP"),
        // Another producer's MCAP: ROS 1 messages in lz4 chunks (Foxglove's writer).
        ("ros/foxglove_ros1.mcap", 200, "MCAP"),
    ] {
        let log = read(rel, RosTopics::default()).unwrap_or_else(|e| panic!("{rel}: {e}"));
        assert!(log.format.starts_with(kind), "{rel}: {}", log.format);
        assert!(log.format.ends_with("topic /imu0"), "{rel}: {}", log.format);
        assert_eq!(log.meta.get("rostopic").map(String::as_str), Some("/imu0"));
        let a = &log.streams[&StreamKind::Accelerometer];
        let g = &log.streams[&StreamKind::Gyroscope];
        assert_eq!((a.len(), g.len()), (n, n), "{rel}");
        for (i, (t, av, gv)) in rows.iter().take(n).enumerate() {
            assert_eq!(a.timestamps_ns[i], *t, "{rel} row {i}");
            assert_eq!(g.timestamps_ns[i], *t, "{rel} row {i}");
            assert_eq!(a.samples[i], *av, "{rel} row {i}");
            assert_eq!(g.samples[i], *gv, "{rel} row {i}");
        }
        assert!(log.findings.is_empty(), "{rel}: {:?}", log.findings);
    }
}

#[test]
fn messages_recorded_out_of_stamp_order_are_put_in_stamp_order_and_said() {
    let log = read("ros/reordered.bag", RosTopics::default()).unwrap();
    let rows = written();
    let a = &log.streams[&StreamKind::Accelerometer];
    let g = &log.streams[&StreamKind::Gyroscope];
    assert_eq!(a.len(), 200);
    for (i, (t, av, gv)) in rows.iter().take(200).enumerate() {
        assert_eq!((a.timestamps_ns[i], a.samples[i]), (*t, *av), "row {i}");
        assert_eq!((g.timestamps_ns[i], g.samples[i]), (*t, *gv), "row {i}");
    }
    // The generator swaps every 17th message with the next, from the sixth: 12 late.
    assert_eq!(
        log.findings,
        [Finding::ReorderedByStamp {
            topic: "/imu0".into(),
            late: 12
        }]
    );
}

#[test]
fn the_topics_are_listed_with_type_count_and_rate() {
    let log = read("ros/session.bag", RosTopics::default()).unwrap();
    let n = written().len() as u64;
    let imu = log.topics.iter().find(|t| t.name == "/imu0").unwrap();
    assert_eq!((imu.msgtype.as_str(), imu.messages), ("sensor_msgs/Imu", n));
    assert!(
        (imu.rate_hz.unwrap() - 25.0).abs() < 1e-9,
        "{:?}",
        imu.rate_hz
    );
    let rosout = log.topics.iter().find(|t| t.name == "/rosout").unwrap();
    assert_eq!(rosout.msgtype, "std_msgs/String");
    assert_eq!(rosout.messages, n.div_ceil(25));
}

#[test]
fn a_topic_is_asked_for_where_the_bag_has_several_and_a_wrong_one_is_answered() {
    let e = read("ros/two_imus.bag", RosTopics::default()).unwrap_err();
    match &e {
        IoError::RosTopic { imu_topics, .. } => assert_eq!(imu_topics, &["/imu0", "/imu1"]),
        e => panic!("{e}"),
    }
    assert!(e.to_string().contains("2 sensor_msgs/Imu topics"), "{e}");
    let e = read(
        "ros/two_imus.bag",
        RosTopics {
            imu: Some("/imu"),
            ..RosTopics::default()
        },
    )
    .unwrap_err();
    assert!(
        e.to_string()
            .contains("no topic /imu; its sensor_msgs/Imu topics: /imu0, /imu1"),
        "{e}"
    );
    // /imu1's stamps are all zero: its record times are used, and said once.
    let log = read(
        "ros/two_imus.bag",
        RosTopics {
            imu: Some("/imu1"),
            ..RosTopics::default()
        },
    )
    .unwrap();
    let rows = written();
    let a = &log.streams[&StreamKind::Accelerometer];
    assert_eq!(a.timestamps_ns[0], rows[0].0 + 3_000_000);
    assert_eq!(
        log.findings,
        [Finding::RecordTimesUsed {
            topic: "/imu1".into(),
            zero_stamps: 50,
            messages: 50
        }]
    );
    // Separate topics for the two sensors.
    let log = read(
        "ros/two_imus.bag",
        RosTopics {
            accel: Some("/imu0"),
            gyro: Some("/imu1"),
            ..RosTopics::default()
        },
    )
    .unwrap();
    assert_eq!(
        log.streams[&StreamKind::Gyroscope].timestamps_ns[0],
        rows[0].0 + 3_000_000
    );
    assert_eq!(
        log.streams[&StreamKind::Accelerometer].timestamps_ns[0],
        rows[0].0
    );
    // A topic that is not an Imu.
    let e = read(
        "ros/session.bag",
        RosTopics {
            imu: Some("/rosout"),
            ..RosTopics::default()
        },
    )
    .unwrap_err();
    assert!(e.to_string().contains("carries std_msgs/String"), "{e}");
}

/// The top-level records of a ROS 1 bag (its format: a length-prefixed header, whose
/// `op` field says the kind, then length-prefixed data): `(offset, op, data range)`.
fn ros1_records(b: &[u8]) -> Vec<(usize, u8, std::ops::Range<usize>)> {
    let u32_at = |i: usize| u32::from_le_bytes(b[i..i + 4].try_into().unwrap()) as usize;
    let mut out = Vec::new();
    let mut i = b"#ROSBAG V2.0\n".len();
    while i < b.len() {
        let hl = u32_at(i);
        let header = &b[i + 4..i + 4 + hl];
        let op = header[header.windows(3).position(|w| w == b"op=").unwrap() + 3];
        let dl = u32_at(i + 4 + hl);
        let data = i + 8 + hl..i + 8 + hl + dl;
        out.push((i, op, data.clone()));
        i = data.end;
    }
    out
}

/// The top-level records of an MCAP file (its format: 8 bytes of magic, then records of an
/// opcode byte, a u64 length and the body): `(offset, opcode, body range)`.
fn mcap_records(b: &[u8]) -> Vec<(usize, u8, std::ops::Range<usize>)> {
    let mut out = Vec::new();
    let mut i = 8;
    while i + 9 <= b.len() - 8 {
        let len = u64::from_le_bytes(b[i + 1..i + 9].try_into().unwrap()) as usize;
        out.push((i, b[i], i + 9..i + 9 + len));
        i += 9 + len;
    }
    out
}

#[test]
fn a_damaged_chunk_is_left_out_and_the_other_chunks_are_read() {
    // ROS 1 bz2 chunks (op 5) and an MCAP file's lz4 chunks (opcode 6).
    for (rel, chunks, detail) in [
        (
            "ros/chunked_bz2.bag",
            ros1_records as fn(&[u8]) -> Vec<(usize, u8, std::ops::Range<usize>)>,
            "bz2",
        ),
        ("ros/foxglove_ros1.mcap", mcap_records, "MCAP chunk"),
    ] {
        let bytes = std::fs::read(fixture(rel)).unwrap();
        let chunk_op = if rel.ends_with(".bag") { 5 } else { 6 };
        let chunks: Vec<_> = chunks(&bytes)
            .into_iter()
            .filter(|r| r.1 == chunk_op)
            .collect();
        assert!(chunks.len() > 10, "{rel}: {} chunks", chunks.len());
        let (offset, _, data) = chunks[chunks.len() / 2].clone();
        let mut b = bytes.clone();
        for byte in &mut b[data.start + data.len() / 3..data.start + data.len() / 2] {
            *byte ^= 0x5a;
        }
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join(rel.rsplit('/').next().unwrap());
        std::fs::write(&p, &b).unwrap();
        let log = read_log(&p, Format::Auto, &ReadOptions::default()).unwrap();
        let rows = written();
        let a = &log.streams[&StreamKind::Accelerometer];
        // The samples read are the written ones, in order, with one run missing.
        let lost = 200 - a.len();
        assert!((1..40).contains(&lost), "{rel}: {lost} lost");
        let first_lost = (0..a.len())
            .find(|&i| a.timestamps_ns[i] != rows[i].0)
            .unwrap();
        for i in 0..a.len() {
            let j = if i < first_lost { i } else { i + lost };
            assert_eq!(
                (a.timestamps_ns[i], a.samples[i]),
                (rows[j].0, rows[j].1),
                "{rel} sample {i}"
            );
        }
        match &log.findings[..] {
            [
                Finding::DamagedChunks {
                    count: 1,
                    first_offset,
                    detail: d,
                },
            ] => {
                assert_eq!(*first_offset, offset as u64, "{rel}");
                assert!(d.contains(detail), "{rel}: {d}");
            }
            f => panic!("{rel}: {f:?}"),
        }
    }
}

#[test]
fn damaged_bags_are_errors_never_panics() {
    let dir = tempfile::tempdir().unwrap();
    for rel in [
        "ros/short_bz2.bag",
        "ros/short_lz4.bag",
        "ros/session.bag",
        "ros/short_mcap/short_mcap.mcap",
        "ros/foxglove_ros1.mcap",
    ] {
        let bytes = std::fs::read(fixture(rel)).unwrap();
        let p = dir.path().join(rel.replace('/', "_"));
        // Cut short at many points, and single bytes changed at many points.
        let mut seed = 0x9e3779b97f4a7c15u64;
        for k in 0..60 {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            let at = (seed as usize) % bytes.len();
            let mut b = bytes.clone();
            if k % 2 == 0 {
                b.truncate(at.max(13));
            } else {
                b[at] ^= 0xff;
            }
            std::fs::write(&p, &b).unwrap();
            // Any outcome but a panic: an error, or the messages that survived.
            let _ = read_log(&p, Format::Auto, &ReadOptions::default());
        }
    }
}
