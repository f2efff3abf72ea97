//! `allan` on readings in raw counts: figures in counts, labelled so; Kalibr's file (SI)
//! refused without a calibration and written, in SI, with one. And a still log with a gap,
//! said.

use std::path::Path;
use std::process::{Command, Output};

use imu_calibrate::device::{DeviceCalibration, SensorEntry};
use imu_calibrate::{Calibration, ErrorModel, InputUnit, SensorCalibration, SensorKind, Units};

const BIN: &str = env!("CARGO_BIN_EXE_imu-calib");

/// Accelerometer: 400 counts per m/s^2 and white noise of 8 counts per sample (0.02 m/s^2,
/// N = 2e-3 m/s^2/sqrt(Hz) at 100 Hz); gyroscope: 4000 counts per rad/s and 4 counts
/// (1e-3 rad/s, N = 1e-4 rad/s/sqrt(Hz)).
const ACCEL_SCALE: f64 = 400.0;
const GYRO_SCALE: f64 = 4000.0;

fn write_counts_log(path: &Path) {
    let mut normal = crate::common::normal_source(11);
    let mut text = String::from("t,ax,ay,az,gx,gy,gz\n");
    for i in 0..60_000 {
        text += &format!(
            "{:.2},{:.3},{:.3},{:.3},{:.3},{:.3},{:.3}\n",
            i as f64 * 0.01,
            33000.0 + 8.0 * normal(),
            33000.0 + 8.0 * normal(),
            33000.0 + ACCEL_SCALE * 9.8 + 8.0 * normal(),
            32768.0 + 4.0 * normal(),
            32768.0 + 4.0 * normal(),
            32768.0 + 4.0 * normal(),
        );
    }
    std::fs::write(path, text).unwrap();
}

/// A device file of the two sensors' counts: M = scale I, B = the offsets.
fn write_device_file(path: &Path) {
    let mut dev = DeviceCalibration::new();
    for (sensor, scale, b) in [
        (SensorKind::Accelerometer, ACCEL_SCALE, 33000.0),
        (SensorKind::Gyroscope, GYRO_SCALE, 32768.0),
    ] {
        let mut c = Calibration::identity();
        c.m *= scale;
        c.b = [b; 3].into();
        let c = SensorCalibration::new(sensor, ErrorModel::NineParam, Units::Counts, c).unwrap();
        dev.set(sensor, SensorEntry::from_calibration(&c, InputUnit::Counts));
    }
    std::fs::write(path, dev.to_json()).unwrap();
}

fn allan(dir: &Path, extra: &[&str]) -> Output {
    Command::new(BIN)
        .args(["allan", "still.csv", "--units", "counts", "-q"])
        .args(extra)
        .current_dir(dir)
        .output()
        .unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn allan_of_counts_is_in_counts_and_in_si_with_a_calibration() {
    let d = tempfile::tempdir().unwrap();
    let dir = d.path();
    write_counts_log(&dir.join("still.csv"));
    write_device_file(&dir.join("device.json"));
    // Counts: the figures in counts (N = 8 / sqrt(100) = 0.8 counts/sqrt(Hz)), said so.
    let o = allan(dir, &["--sensor", "accel", "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["units"]["adev"], "counts");
    assert_eq!(v["units"]["white_noise_density"], "counts/sqrt(Hz)");
    let n = v["x"]["white_noise_density"].as_f64().unwrap();
    assert!((n / 0.8 - 1.0).abs() < 0.05, "{n}");
    assert!(v["kalibr"].is_null(), "{}", v["kalibr"]);
    let text = allan(dir, &["--sensor", "gyro"]);
    let text = String::from_utf8_lossy(&text.stdout);
    assert!(
        text.contains("counts/sqrt(Hz)") && !text.contains("rad/s"),
        "{text}"
    );
    // Kalibr's file of counts is refused before any output, naming the calibration.
    let o = allan(
        dir,
        &[
            "--sensor", "accel", "--kalibr", "imu.yaml", "--plot", "a.svg",
        ],
    );
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("raw counts") && stderr(&o).contains("--calibration FILE"),
        "{}",
        stderr(&o)
    );
    assert!(!dir.join("imu.yaml").exists() && !dir.join("a.svg").exists());
    // With the calibration: SI figures, the truth within 5 %, in Kalibr's file too.
    let o = allan(
        dir,
        &[
            "--sensor",
            "accel",
            "--json",
            "--calibration",
            "device.json",
            "--kalibr",
            "imu.yaml",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["units"]["adev"], "m/s^2");
    for axis in ["x", "y", "z"] {
        let n = v[axis]["white_noise_density"].as_f64().unwrap();
        assert!((n / 2e-3 - 1.0).abs() < 0.05, "{axis}: {n}");
    }
    let yaml: serde_norway::Value =
        serde_norway::from_str(&std::fs::read_to_string(dir.join("imu.yaml")).unwrap()).unwrap();
    let a = yaml["accelerometer_noise_density"].as_f64().unwrap();
    let g = yaml["gyroscope_noise_density"].as_f64().unwrap();
    assert!((a / 2e-3 - 1.0).abs() < 0.05, "{a}");
    assert!((g / 1e-4 - 1.0).abs() < 0.05, "{g}");
}

/// A still log with a gap (here 1e6 s between two halves): `allan` says so, since the Allan
/// deviation takes the samples as evenly spaced; the same log without it says nothing.
#[test]
fn allan_across_a_gap_says_so() {
    let d = tempfile::tempdir().unwrap();
    let mut noise = crate::common::normal_source(7);
    for (name, jump) in [("gap.csv", 1e6), ("even.csv", 0.0)] {
        let mut text = String::from("t,ax,ay,az,gx,gy,gz\n");
        for i in 0..20_000 {
            let t = i as f64 * 0.01 + if i >= 10_000 { jump } else { 0.0 };
            text += &format!(
                "{t:.2},{},{},{},{},{},{}\n",
                0.01 * noise(),
                0.01 * noise(),
                9.8 + 0.01 * noise(),
                1e-3 * noise(),
                1e-3 * noise(),
                1e-3 * noise()
            );
        }
        std::fs::write(d.path().join(name), text).unwrap();
        let o = std::process::Command::new(env!("CARGO_BIN_EXE_imu-calib"))
            .args(["allan", name, "--sensor", "gyro"])
            .current_dir(d.path())
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(o.status.success(), "{name}: {err}");
        assert_eq!(
            err.contains("the gyroscope samples have 1 gap, the longest 1000000.010 s"),
            jump > 0.0,
            "{name}: {err}"
        );
    }
}
