//! Other loggers' files: Sensor Logger (folder and zip) and GnssLogger.

use imu_io_oars::*;
use imu_model::nalgebra::Vector3;

use crate::fixture;

#[test]
fn real_sensor_logger_folder() {
    let log = read_log(
        fixture("sensor_logger_android"),
        Format::Auto,
        &ReadOptions::default(),
    )
    .unwrap();
    // The reader the file selected names itself.
    assert_eq!(log.format, "Sensor Logger export folder");
    let a = &log.streams[&StreamKind::Accelerometer];
    assert_eq!(a.len(), 3000);
    // Header `time,seconds_elapsed,z,y,x`: columns mapped by name.
    assert_eq!(a.timestamps_ns[0], 1_707_663_721_345_109_200);
    assert_eq!(
        a.samples[0],
        Vector3::new(1.423729419708252, 6.9344000816345215, 7.511070251464844)
    );
    assert!(log.streams.contains_key(&StreamKind::Gyroscope));
    assert!(
        log.streams
            .contains_key(&StreamKind::AccelerometerUncalibrated)
    );
    assert_eq!(log.location.len(), 205);
    assert_eq!(log.location[0].latitude_deg, 35.1379197);
    assert_eq!(log.meta["device name"], "SM-S926U1");
    // About 16.85 ms between samples, not the 10 ms requested.
    let st = stream_stats(a).unwrap();
    assert!(
        (st.median_period_ns * 1e-6 - 16.85).abs() < 0.2,
        "{}",
        st.median_period_ns
    );
    let g = local_gravity(&log.location).unwrap().unwrap();
    assert!((g.value_mps2 - 9.797).abs() < 0.002, "{}", g.value_mps2);
}

#[test]
fn real_gnsslogger_files() {
    let log = read_log(
        fixture("gnsslogger/pixel6.txt"),
        Format::Auto,
        &ReadOptions::default(),
    )
    .unwrap();
    // Named as what it is, not as the default reader's (it said "OARS SQLite").
    assert_eq!(log.format, "GnssLogger text");
    let a = log
        .stream_for(imu_model::SensorKind::Accelerometer)
        .unwrap();
    assert_eq!(
        a.kind,
        StreamKind::AccelerometerUncalibrated,
        "UncalAccel preferred"
    );
    assert_eq!(a.len(), 10);
    assert!(log.location.len() > 200);
    assert_eq!(log.location[0].latitude_deg, 37.4265079783);
    let log = read_log(
        fixture("gnsslogger/all_sensors_pixel7.txt"),
        Format::GnssLogger,
        &ReadOptions::default(),
    )
    .unwrap();
    let a = log
        .stream_for(imu_model::SensorKind::Accelerometer)
        .unwrap();
    assert_eq!(a.timestamps_ns, vec![16_118_836_475_732]);
    assert_eq!(a.samples[0], Vector3::new(0.17288144, 0.44925246, 9.886545));
    assert_eq!(
        log.streams[&StreamKind::Gyroscope].samples[0].x,
        -0.06261369
    );
    // A corrupt field names its line and field.
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(fixture("gnsslogger/all_sensors_pixel7.txt")).unwrap();
    let bad = text.replace("0.44925246", "0.449x5246");
    let p = dir.path().join("bad.txt");
    std::fs::write(&p, bad).unwrap();
    // The file's one accelerometer record is corrupt: left out, and the error says why no
    // accelerometer is left.
    let e = read_log(&p, Format::GnssLogger, &ReadOptions::default()).unwrap_err();
    let msg = e.to_string();
    assert!(
        msg.contains("no readable UncalAccel or Accel records")
            && msg.contains("`0.449x5246` is not a number")
            && !msg.contains("Header Description"),
        "{msg}"
    );
}

/// GnssLogger files of every version: v1 fixes (`Latitude`, `(UTC)TimeInMs`), v2 fixes
/// (`UnixTimeMillis`, no `elapsedRealtimeNanos`) placed on the sensors' clock through the
/// sensor records' UTC times, and a corrupt field that leaves its record out as a finding
/// with its line, never the file.
#[test]
fn gnsslogger_versions_and_corrupt_fields() {
    let utc0: i64 = 1_600_000_000_000;
    let el0: i64 = 5_000_000_000;
    for (version, fix_header) in [
        (
            "v1.4.0.0",
            "# Fix,Provider,Latitude,Longitude,Altitude,Speed,Accuracy,(UTC)TimeInMs",
        ),
        (
            "v2.0.0.1",
            "# Fix,Provider,LatitudeDegrees,LongitudeDegrees,AltitudeMeters,SpeedMps,AccuracyMeters,BearingDegrees,UnixTimeMillis",
        ),
    ] {
        let mut t = format!("# Version: {version} Platform: 10\n{fix_header}\n");
        t += "# UncalAccel,utcTimeMillis,elapsedRealtimeNanos,UncalAccelXMps2,UncalAccelYMps2,UncalAccelZMps2,BiasXMps2,BiasYMps2,BiasZMps2\n";
        let mut corrupt_line = 0;
        let mut line = 3;
        for i in 0..2000i64 {
            let (u, e) = (utc0 + i * 10, el0 + i * 10_000_000);
            t += &format!("UncalAccel,{u},{e},0.01,0.02,9.8,0,0,0\n");
            line += 1;
            if i % 100 == 0 {
                let alt = if i == 500 { "-29co.199999" } else { "1190.5" };
                let extra = if version.starts_with("v2") {
                    ",0.0"
                } else {
                    ""
                };
                t += &format!("Fix,gps,35.70,51.40,{alt},0.0,3.0{extra},{u}\n");
                line += 1;
                if i == 500 {
                    corrupt_line = line;
                }
            }
        }
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("gnss.txt");
        std::fs::write(&p, t).unwrap();
        let log = read_log(&p, Format::Auto, &ReadOptions::default()).unwrap();
        assert_eq!(log.location.len(), 19, "{version}");
        // On the sensors' clock: the first fix is at the first sensor sample.
        assert_eq!(log.location[0].timestamp_ns, el0, "{version}");
        assert_eq!(
            log.location[1].timestamp_ns,
            el0 + 1_000_000_000,
            "{version}"
        );
        assert!(
            log.findings.iter().any(|f| matches!(
                f,
                imu_io_oars::Finding::UnreadableRecords { record, count: 1, first_line, detail }
                    if record == "Fix" && *first_line == corrupt_line && detail.contains("-29co.199999")
            )),
            "{version}: {:?}",
            log.findings
        );
    }
}

/// A Sensor Logger export's other files are listed, not silently ignored.
#[test]
fn sensor_logger_lists_unread_files() {
    let log = read_log(
        fixture("sensor_logger_android"),
        Format::Auto,
        &ReadOptions::default(),
    )
    .unwrap();
    assert!(!log.meta.contains_key("unread_files"));
    let dir = tempfile::tempdir().unwrap();
    for e in std::fs::read_dir(fixture("sensor_logger_android")).unwrap() {
        let e = e.unwrap();
        std::fs::copy(e.path(), dir.path().join(e.file_name())).unwrap();
    }
    std::fs::write(
        dir.path().join("Gravity.csv"),
        "time,seconds_elapsed,z,y,x\n",
    )
    .unwrap();
    std::fs::write(dir.path().join("Orientation.csv"), "time\n").unwrap();
    let log = read_log(dir.path(), Format::Auto, &ReadOptions::default()).unwrap();
    assert_eq!(log.meta["unread_files"], "Gravity.csv, Orientation.csv");
}

/// A zipped Sensor Logger export (as the app shares it, its files in a folder inside the
/// zip, deflated) reads like the folder.
#[test]
fn sensor_logger_zip_reads_like_the_folder() {
    use std::io::Write;
    let folder = fixture("sensor_logger_android");
    let dir = tempfile::tempdir().unwrap();
    let zpath = dir.path().join("export.zip");
    let mut z = zip::ZipWriter::new(std::fs::File::create(&zpath).unwrap());
    let opts = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated);
    for e in std::fs::read_dir(&folder).unwrap() {
        let e = e.unwrap();
        z.start_file(
            format!("2024-02-11_15-02-01/{}", e.file_name().to_string_lossy()),
            opts,
        )
        .unwrap();
        z.write_all(&std::fs::read(e.path()).unwrap()).unwrap();
    }
    z.finish().unwrap();
    let a = read_log(&folder, Format::Auto, &ReadOptions::default()).unwrap();
    let b = read_log(&zpath, Format::Auto, &ReadOptions::default()).unwrap();
    assert_eq!(b.format, "Sensor Logger export (zip)");
    assert_eq!(a.streams, b.streams);
    assert_eq!(a.location, b.location);
    assert_eq!(a.meta, b.meta);
    // A file that is not a zip says so.
    let bad = dir.path().join("bad.zip");
    std::fs::write(&bad, b"not a zip").unwrap();
    let e = read_log(&bad, Format::Auto, &ReadOptions::default()).unwrap_err();
    assert!(e.to_string().contains("not a readable zip file"), "{e}");
}

/// The fixture's Sensor Logger export zipped into `dir/name` (in a folder inside the zip),
/// without its file `skip`, with the entries `extra` (name, bytes) added.
fn zipped(
    dir: &std::path::Path,
    name: &str,
    skip: Option<&str>,
    extra: &[(&str, &[u8])],
) -> std::path::PathBuf {
    use std::io::Write;
    let zpath = dir.join(name);
    let mut z = zip::ZipWriter::new(std::fs::File::create(&zpath).unwrap());
    let opts = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated)
        .large_file(true);
    for e in std::fs::read_dir(fixture("sensor_logger_android")).unwrap() {
        let e = e.unwrap();
        let file = e.file_name().to_string_lossy().into_owned();
        if skip == Some(file.as_str()) {
            continue;
        }
        z.start_file(format!("x/{file}"), opts).unwrap();
        z.write_all(&std::fs::read(e.path()).unwrap()).unwrap();
    }
    for (entry, bytes) in extra {
        z.start_file(*entry, opts).unwrap();
        z.write_all(bytes).unwrap();
    }
    z.finish().unwrap();
    zpath
}

/// Zip bombs and doubtful zips: an entry the reader does not use is listed, not read; a
/// used entry that expands a thousandfold is refused; two entries of one name, or a used one that is not
/// text, are named rather than one picked or "no rows" said.
#[test]
fn zipped_exports_are_read_only_as_far_as_needed() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let zeros = vec![0u8; 1 << 20];
    let z = zipped(d, "video.zip", None, &[("x/Video.bin", &zeros)]);
    let log = read_log(&z, Format::Auto, &ReadOptions::default()).unwrap();
    assert!(
        log.meta["unread_files"].contains("Video.bin"),
        "{:?}",
        log.meta
    );
    let newlines = vec![b'\n'; 64 << 20];
    let latin1 = b"time,seconds_elapsed,z,y,x\n1,0,0,0,\xe9\n".to_vec();
    let g = Some("Gyroscope.csv");
    for (z, needle) in [
        (
            zipped(d, "bomb.zip", g, &[("x/Gyroscope.csv", &newlines)]),
            "zip bomb",
        ),
        (
            zipped(
                d,
                "twice.zip",
                None,
                &[("y/Gyroscope.csv", b"time,x\n1,2\n")],
            ),
            "two entries are named Gyroscope.csv",
        ),
        (
            zipped(d, "latin1.zip", g, &[("x/Gyroscope.csv", &latin1)]),
            "not UTF-8",
        ),
    ] {
        let e = read_log(&z, Format::Auto, &ReadOptions::default()).unwrap_err();
        assert!(e.to_string().contains(needle), "{needle}: {e}");
    }
}
