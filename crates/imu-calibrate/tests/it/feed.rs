//! A recording followed while it is made (`imu_calibrate::feed`): what goes wrong is said
//! as a typed warning and the feed goes on, or ends with what was read.

use std::time::Duration;

use imu_calibrate::feed::{FileFollow, RecordingFeed};
use imu_calibrate::{CalibrateError, Format, ReadSettings, SensorKind, WarningCode};

/// `seconds` of a still accelerometer at 100 Hz as CSV lines (with the header).
fn csv(seconds: usize) -> Vec<String> {
    let mut lines = vec!["t,ax,ay,az".to_string()];
    for i in 0..seconds * 100 {
        let noise = 1e-3 * ((i * 7919 % 13) as f64 - 6.0);
        lines.push(format!("{},0,{noise},9.81", i as f64 / 100.0));
    }
    lines
}

fn accel_rows(log: &imu_calibrate::Log) -> usize {
    log.stream_for(SensorKind::Accelerometer).unwrap().len()
}

#[test]
fn a_malformed_line_of_a_stream_is_left_out_and_said_once() {
    let mut lines = csv(5);
    lines[200] = "1.99,0,zero,9.81".into();
    let mut feed = RecordingFeed::lines(
        "stream",
        std::io::Cursor::new(lines.join("\n") + "\n"),
        ReadSettings::with_format(Format::Auto),
    )
    .unwrap();
    let live = feed.grown().unwrap().expect("the rows so far");
    assert_eq!(accel_rows(live.log()), 499);
    let w = feed.take_warnings();
    assert_eq!(w.len(), 1, "{w:?}");
    assert_eq!(w[0].code, WarningCode::LineLeftOut);
    assert!(w[0].message.contains("line 201"), "{}", w[0].message);
    assert!(feed.grown().unwrap().is_none());
}

#[test]
fn a_file_replaced_while_followed_ends_the_feed_with_a_warning() {
    let d = tempfile::tempdir().unwrap();
    let log = d.path().join("log.csv");
    std::fs::write(&log, csv(8).join("\n") + "\n").unwrap();
    let follow = FileFollow::new(Duration::from_millis(10), Duration::from_secs(5));
    let mut feed =
        RecordingFeed::file(&log, ReadSettings::with_format(Format::Auto), follow).unwrap();
    assert_eq!(accel_rows(feed.grown().unwrap().unwrap().log()), 800);
    let fresh = d.path().join("log.csv.new");
    std::fs::write(&fresh, csv(4).join("\n") + "\n").unwrap();
    std::fs::rename(&fresh, &log).unwrap();
    assert!(feed.grown().unwrap().is_none());
    let w = feed.take_warnings();
    assert!(
        w.iter().any(|w| w.code == WarningCode::LogReplaced),
        "{w:?}"
    );
}

#[test]
fn a_file_that_never_becomes_readable_is_an_error_with_its_cause() {
    let d = tempfile::tempdir().unwrap();
    let log = d.path().join("log.csv");
    std::fs::write(&log, "t,ax,ay,az\n0,a,b,c\n").unwrap();
    let follow = FileFollow::new(Duration::from_millis(10), Duration::from_millis(300));
    let mut feed =
        RecordingFeed::file(&log, ReadSettings::with_format(Format::Auto), follow).unwrap();
    match feed.grown() {
        Err(CalibrateError::NeverReadable { source, idle_s, .. }) => {
            assert!((idle_s - 0.3).abs() < 1e-9);
            assert!(matches!(*source, CalibrateError::Io(_)), "{source}");
        }
        other => panic!("{other:?}"),
    }
    assert!(matches!(
        RecordingFeed::file(d.path().join("none.csv"), ReadSettings::default(), follow),
        Err(CalibrateError::File { .. })
    ));
}

/// An MCAP file as its writer makes it (Foxglove's, ROS 1 messages in lz4 chunks of 4 kB,
/// fixtures/ros/generate.py): no footer until it is finished. Each time it grows the feed
/// gives the messages of its complete records, said to be an unfinished file, and once it
/// is finished all of them, with nothing to say.
#[cfg(feature = "ros")]
#[test]
fn an_mcap_file_being_written_is_followed() {
    let fixture = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures/ros/foxglove_ros1.mcap");
    let whole = std::fs::read(fixture).unwrap();
    let d = tempfile::tempdir().unwrap();
    let file = d.path().join("imu.mcap");
    let follow = FileFollow::new(Duration::from_millis(5), Duration::from_secs(5));
    std::fs::write(&file, &whole[..10_000]).unwrap();
    let mut feed =
        RecordingFeed::file(&file, ReadSettings::with_format(Format::Auto), follow).unwrap();
    let mut last = 0;
    let mut times = Vec::new();
    for cut in [10_000, 14_000, 19_500, whole.len()] {
        std::fs::write(&file, &whole[..cut]).unwrap();
        let rec = feed.grown().unwrap().expect("the messages so far").log();
        let n = accel_rows(rec);
        let t = &rec
            .stream_for(SensorKind::Accelerometer)
            .unwrap()
            .timestamps_ns;
        // What was read before is read again unchanged, and more behind it.
        assert!(n > last, "{cut} bytes: {n} messages after {last}");
        assert_eq!(t[..last], times[..], "{cut} bytes");
        (last, times) = (n, t.clone());
        let unfinished = rec
            .findings
            .iter()
            .any(|f| matches!(f, imu_calibrate::io::Finding::McapWithoutFooter { bytes, .. } if *bytes == cut as u64));
        assert_eq!(
            unfinished,
            cut < whole.len(),
            "{cut} bytes: {:?}",
            rec.findings
        );
    }
    assert_eq!(last, 200);
    assert!(feed.take_warnings().is_empty());
}
