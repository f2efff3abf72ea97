//! `Inspection`: what a recording holds, as `inspect` shows it.

use imu_calibrate::inspect::Inspection;
#[cfg(feature = "sqlite")]
use imu_calibrate::units::DeclaredUnits;
use imu_calibrate::{Recording, SensorKind};

/// The example's gyroscope alone (fixtures/example.sqlite: 24 poses of 5 s with turns of
/// 1.5 s between them, from t = 0, per example.truth.json): its own stillness gives the
/// segments, one inside each pose, with no attitudes; the accelerometer's log keeps its
/// attitudes.
#[cfg(feature = "sqlite")]
#[test]
fn a_log_without_an_accelerometer_lists_the_gyroscopes_own_segments() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures");
    let truth: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("example.truth.json")).unwrap())
            .unwrap();
    let (poses, still_s, turn_s) = (
        truth["poses"].as_u64().unwrap() as usize,
        truth["still_s"].as_f64().unwrap(),
        truth["turn_s"].as_f64().unwrap(),
    );
    let log = imu_calibrate::io::read_log(
        dir.join("example.sqlite"),
        imu_calibrate::Format::Auto,
        &imu_calibrate::ReadOptions::default(),
    )
    .unwrap();
    let g = &log.streams[&imu_calibrate::io::StreamKind::Gyroscope];
    let xyz: Vec<[f64; 3]> = g.samples.iter().map(|v| [v.x, v.y, v.z]).collect();
    let rec = Recording::from_samples(
        SensorKind::Gyroscope,
        &g.timestamps_ns,
        &xyz,
        DeclaredUnits::default(),
    )
    .unwrap();
    let i = Inspection::of(&rec).unwrap();
    assert_eq!(i.segments_from, SensorKind::Gyroscope);
    assert_eq!(i.static_segments.len(), poses);
    assert_eq!(i.distinct_attitudes, 0);
    for (k, s) in i.static_segments.iter().enumerate() {
        let (a, b) = (
            k as f64 * (still_s + turn_s),
            k as f64 * (still_s + turn_s) + still_s,
        );
        let (start, end) = (s.start_ns as f64 * 1e-9, s.end_ns as f64 * 1e-9);
        assert!(
            a <= start && end <= b && end - start > 0.5 * still_s,
            "segment {k}: {start}-{end} s in pose {a}-{b} s"
        );
        assert_eq!(s.attitude, None);
        assert!(s.gyro_samples > 0 && s.samples == 0, "{s:?}");
    }
    // The whole log: the accelerometer's segments, with their attitudes.
    let whole = Recording::read(
        dir.join("example.sqlite"),
        &imu_calibrate::ReadSettings::with_format(imu_calibrate::Format::Auto),
    )
    .unwrap();
    let i = Inspection::of(&whole).unwrap();
    assert_eq!(i.segments_from, SensorKind::Accelerometer);
    assert!(i.static_segments.iter().all(|s| s.attitude.is_some()));
    assert!(i.distinct_attitudes > 20, "{}", i.distinct_attitudes);
}

/// A GnssLogger file of one record per sensor (the shape of the app's header-only export,
/// `../shared/data/gnsslogger/all_sensors_pixel7.txt`): `inspect` lists every stream with
/// its one sample and no rate (none can be taken from one sample), and a calibration says
/// how many samples the sensor has rather than only that no pose was found.
#[test]
fn streams_of_one_sample_are_listed_and_named_when_no_pose_is_found() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("gnss_log.txt");
    std::fs::write(
        &path,
        "# UncalAccel,utcTimeMillis,elapsedRealtimeNanos,UncalAccelXMps2,UncalAccelYMps2,UncalAccelZMps2,BiasXMps2,BiasYMps2,BiasZMps2\n\
         # Gyro,utcTimeMillis,elapsedRealtimeNanos,GyroXRadPerSec,GyroYRadPerSec,GyroZRadPerSec\n\
         UncalAccel,1699400576750,16118836475732,0.17,0.45,9.89,0.07,0.0,-0.03\n\
         Gyro,1699400576750,16118836475732,-0.06,-0.09,0.04\n",
    )
    .unwrap();
    let rec = Recording::read(
        &path,
        &imu_calibrate::ReadSettings::with_format(imu_calibrate::Format::Auto),
    )
    .unwrap();
    let i = Inspection::of(&rec).unwrap();
    let names: Vec<&str> = i.streams.iter().map(|s| s.name.as_str()).collect();
    assert_eq!(
        names,
        ["gyroscope", "accelerometer_uncalibrated"],
        "{:?}",
        i.streams
    );
    for s in &i.streams {
        assert_eq!(
            (s.samples, s.start_ns, s.end_ns),
            (1, 16118836475732, 16118836475732)
        );
        assert_eq!((s.rate_hz, s.period_iqr_ns), (None, None), "{s:?}");
    }
    let err =
        imu_calibrate::Calibrator::new(&imu_calibrate::Settings::new(SensorKind::Accelerometer))
            .run(&rec)
            .unwrap_err();
    match &err {
        imu_calibrate::CalibrateError::NoPoses {
            sensor, samples, ..
        } => assert_eq!((*sensor, *samples), (SensorKind::Accelerometer, 1)),
        e => panic!("{e:?}"),
    }
    assert!(
        err.to_string()
            .contains("in the accelerometer's 1 sample over 0.000 s"),
        "{err}"
    );
}
