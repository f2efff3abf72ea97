//! The device file through the commands: both sensors in one file, `apply` correcting both
//! streams, earlier (format 1) files still read, `export` to OpenVINS, Kalibr and imucal,
//! and the generated shell completions and man page.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use imu_io_oars::{Format, ReadOptions, StreamKind, read_log};
use imu_model::SensorCalibration;

fn fixture(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures")
        .join(name)
}

fn run(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_imu-calib"))
        .args(args)
        .arg("-q")
        .current_dir(dir)
        .output()
        .unwrap()
}

fn ok(dir: &Path, args: &[&str]) -> Output {
    let o = run(dir, args);
    assert!(
        o.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    o
}

fn stream(path: &Path, kind: StreamKind) -> Vec<imu_model::nalgebra::Vector3<f64>> {
    read_log(path, Format::Auto, &ReadOptions::default())
        .unwrap()
        .streams[&kind]
        .samples
        .clone()
}

/// `a.json` (the accelerometer) and `dev.json` (both sensors, `comment`) from the example.
fn device_file(d: &Path, comment: &str) {
    let ex = fixture("example.sqlite");
    let ex = ex.to_str().unwrap();
    ok(
        d,
        &["calibrate", ex, "--sensor", "accel", "--out", "a.json"],
    );
    let args = [
        "calibrate",
        ex,
        "--sensor",
        "gyro",
        "--out",
        "dev.json",
        "--add-to",
        "a.json",
    ];
    ok(d, &[&args[..], &["--comment", comment]].concat());
}

#[test]
fn one_device_file_for_both_sensors_and_apply_corrects_both() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let example = fixture("example.sqlite");
    let ex = example.to_str().unwrap();
    device_file(d, "bench 3");
    let accel_file = std::fs::read_to_string(d.join("a.json")).unwrap();
    ok(d, &["apply", "dev.json", ex, "--out", "corrected.sqlite"]);
    // The earlier file is unchanged, and holds only the accelerometer.
    assert_eq!(
        std::fs::read_to_string(d.join("a.json")).unwrap(),
        accel_file
    );
    let dev: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("dev.json")).unwrap()).unwrap();
    assert_eq!(dev["comment"], "bench 3");
    // Each stream is its calibration's correction of the raw stream.
    let dev = imu_calibrate::device::DeviceCalibration::from_json(
        &std::fs::read_to_string(d.join("dev.json")).unwrap(),
    )
    .unwrap();
    for (sensor, kind) in [
        (
            imu_model::SensorKind::Accelerometer,
            StreamKind::Accelerometer,
        ),
        (imu_model::SensorKind::Gyroscope, StreamKind::Gyroscope),
    ] {
        let c: SensorCalibration = dev.sensor_calibration(sensor).unwrap();
        let raw = stream(&example, kind);
        let out = stream(&d.join("corrected.sqlite"), kind);
        assert_eq!(raw.len(), out.len());
        for (r, o) in raw.iter().zip(&out) {
            let want = c.calibration.correct(r).unwrap();
            assert!(
                (want - o).norm() <= 1e-12 * want.norm().max(1e-9),
                "{sensor}: {o} vs {want}"
            );
        }
    }
    // A CSV output holds one stream: with both sensors in the file, --sensor picks it.
    let o = run(d, &["apply", "dev.json", ex, "--out", "c.csv"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--sensor"));
    ok(
        d,
        &[
            "apply", "dev.json", ex, "--out", "g.csv", "--sensor", "gyro",
        ],
    );
}

#[test]
fn format_1_files_are_still_read() {
    // Files `calibrate --out` wrote before the device file existed (fixtures/calibration).
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let v1 = fixture("calibration/v1-accel.json");
    let ex = fixture("example.sqlite");
    ok(
        d,
        &[
            "apply",
            v1.to_str().unwrap(),
            ex.to_str().unwrap(),
            "--out",
            "c.sqlite",
        ],
    );
    let text = std::fs::read_to_string(&v1).unwrap();
    let old: SensorCalibration = serde_json::from_str(&text).unwrap();
    let raw = stream(&ex, StreamKind::Accelerometer);
    let out = stream(&d.join("c.sqlite"), StreamKind::Accelerometer);
    let want = old.calibration.correct(&raw[100]).unwrap();
    assert!((want - out[100]).norm() < 1e-12 * want.norm());
    // The gyroscope's, added to it: one device file from two format-1 files.
    let g1 = fixture("calibration/v1-gyro.json");
    let o = run(
        d,
        &[
            "apply",
            g1.to_str().unwrap(),
            ex.to_str().unwrap(),
            "--out",
            "g.sqlite",
            "--sensor",
            "accel",
        ],
    );
    assert_eq!(o.status.code(), Some(1));
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("only the gyroscope"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
}

#[test]
fn export_writes_what_openvins_kalibr_and_imucal_read() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let ex = fixture("example.sqlite");
    let ex = ex.to_str().unwrap();
    device_file(d, "export");
    std::fs::write(
        d.join("imu.yaml"),
        "rostopic: /phone/imu\nupdate_rate: 100.0\naccelerometer_noise_density: 0.002\naccelerometer_random_walk: 0.0003\ngyroscope_noise_density: 0.00017\ngyroscope_random_walk: 2.0e-6\n",
    )
    .unwrap();
    // Without noise figures OpenVINS's file cannot be written: the message says where to
    // get them.
    let o = run(
        d,
        &[
            "export",
            "dev.json",
            "--to",
            "openvins",
            "--out",
            "chain.yaml",
            "--update-rate",
            "100",
        ],
    );
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("allan --kalibr"));
    assert!(!d.join("chain.yaml").exists());
    ok(
        d,
        &[
            "export",
            "dev.json",
            "--to",
            "openvins",
            "--noise-from",
            "imu.yaml",
            "--out",
            "chain.yaml",
        ],
    );
    let text = std::fs::read_to_string(d.join("chain.yaml")).unwrap();
    let body = text.strip_prefix("%YAML:1.0\n").expect("OpenCV's header");
    let v: serde_norway::Value = serde_norway::from_str(body).unwrap();
    assert_eq!(v["imu0"]["rostopic"].as_str(), Some("/phone/imu"));
    assert_eq!(v["imu0"]["model"].as_str(), Some("kalibr"));
    // The accelerometer's 9-parameter M is lower-triangular: Ta is M, R_IMUtoACC is I.
    let dev = imu_calibrate::device::DeviceCalibration::from_json(
        &std::fs::read_to_string(d.join("dev.json")).unwrap(),
    )
    .unwrap();
    let m = dev
        .sensor_calibration(imu_model::SensorKind::Accelerometer)
        .unwrap()
        .calibration
        .m;
    for i in 0..3 {
        for j in 0..3 {
            assert_eq!(v["imu0"]["Ta"][i][j].as_f64(), Some(m[(i, j)]));
            let id = if i == j { 1.0 } else { 0.0 };
            assert_eq!(v["imu0"]["R_IMUtoACC"][i][j].as_f64(), Some(id));
        }
    }
    ok(
        d,
        &[
            "export",
            "dev.json",
            "--to",
            "kalibr",
            "--noise-from",
            "imu.yaml",
            "--out",
            "k.yaml",
            "--rostopic",
            "/imu1",
        ],
    );
    let k: serde_norway::Value =
        serde_norway::from_str(&std::fs::read_to_string(d.join("k.yaml")).unwrap()).unwrap();
    assert_eq!(k["rostopic"].as_str(), Some("/imu1"));
    assert_eq!(k["gyroscope_random_walk"].as_f64(), Some(2e-6));
    // imucal's file, read back by apply, corrects as the device file does.
    ok(
        d,
        &[
            "export",
            "dev.json",
            "--to",
            "imucal",
            "--out",
            "imucal.json",
        ],
    );
    ok(
        d,
        &["apply", "imucal.json", ex, "--out", "via-imucal.sqlite"],
    );
    ok(d, &["apply", "dev.json", ex, "--out", "direct.sqlite"]);
    for kind in [StreamKind::Accelerometer, StreamKind::Gyroscope] {
        let a = stream(&d.join("via-imucal.sqlite"), kind);
        let b = stream(&d.join("direct.sqlite"), kind);
        for (x, y) in a.iter().zip(&b) {
            assert!(
                (x - y).norm() <= 1e-12 * y.norm().max(1e-6),
                "{kind}: {x} vs {y}"
            );
        }
    }
}

#[test]
fn completions_and_man_page() {
    let dir = tempfile::tempdir().unwrap();
    let o = ok(dir.path(), &["completions", "bash"]);
    let s = String::from_utf8_lossy(&o.stdout);
    assert!(
        s.contains("imu-calib") && s.contains("--sensor") && s.contains("export"),
        "{s}"
    );
    let o = ok(dir.path(), &["manpage"]);
    let s = String::from_utf8_lossy(&o.stdout);
    assert!(s.starts_with(".ie") || s.contains(".TH imu-calib 1"), "{s}");
    assert!(s.contains("calibrate"));
}

#[test]
fn dash_is_standard_input_and_output() {
    use assert_cmd::Command as Cmd;
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let ex = fixture("example.sqlite");
    let ex = ex.to_str().unwrap();
    let bin = || {
        let mut c = Cmd::cargo_bin("imu-calib").unwrap();
        c.current_dir(d).arg("-q");
        c
    };
    // `--out -`: the device file is standard output, and nothing else is.
    let o = bin()
        .args(["calibrate", ex, "--sensor", "accel", "--out", "-"])
        .output()
        .unwrap();
    assert!(o.status.success());
    let text = String::from_utf8(o.stdout).unwrap();
    let dev = imu_calibrate::device::DeviceCalibration::from_json(&text).unwrap();
    assert!(dev.accelerometer.is_some());
    assert_eq!(
        std::fs::read_dir(d).unwrap().count(),
        0,
        "no file, no staging folder"
    );
    // The calibration from standard input, the corrected stream (CSV) to standard output,
    // as `apply` to a file writes it.
    let o = bin()
        .args(["apply", "-", ex, "--out", "-"])
        .write_stdin(text.clone())
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    std::fs::write(d.join("dev.json"), &text).unwrap();
    bin()
        .args(["apply", "dev.json", ex, "--out", "file.csv"])
        .assert()
        .success();
    assert_eq!(o.stdout, std::fs::read(d.join("file.csv")).unwrap());
    // A text log from standard input: the same calibration as from the file.
    let from_file = bin()
        .args(["calibrate", "file.csv", "--sensor", "accel", "--json"])
        .args(["--columns", "t_ns,ax,ay,az"])
        .output()
        .unwrap();
    let from_stdin = bin()
        .args([
            "calibrate",
            "-",
            "--sensor",
            "accel",
            "--json",
            "--columns",
            "t_ns,ax,ay,az",
        ])
        .write_stdin(std::fs::read(d.join("file.csv")).unwrap())
        .output()
        .unwrap();
    assert!(
        from_stdin.status.success(),
        "{}",
        String::from_utf8_lossy(&from_stdin.stderr)
    );
    let p = |o: &Output| -> serde_json::Value {
        serde_json::from_slice::<serde_json::Value>(&o.stdout).unwrap()["fits"][0]["parameters"]
            .clone()
    };
    assert_eq!(p(&from_file), p(&from_stdin));
    // Both inputs from standard input cannot be.
    bin()
        .args(["apply", "-", "-", "--out", "x.csv"])
        .assert()
        .failure()
        .code(1);
}

/// A device file of the accelerometer alone exported for imucal or OpenVINS: the gyroscope
/// is written as the identity, and the export says so (it wrote it without a word).
#[test]
fn an_identity_written_for_a_missing_sensor_is_said() {
    let dir = tempfile::tempdir().unwrap();
    let src = fixture("calibration/v1-accel.json");
    let o = Command::new(env!("CARGO_BIN_EXE_imu-calib"))
        .arg("export")
        .arg(&src)
        .args(["--to", "imucal", "--out", "imucal.json"])
        .current_dir(dir.path())
        .output()
        .unwrap();
    assert!(o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("note: the device file holds no gyroscope calibration")
            && err.contains("identity"),
        "{err}"
    );
    // And imucal's file holds that identity.
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("imucal.json")).unwrap())
            .unwrap();
    assert_eq!(v["K_g"][0][0].as_f64(), Some(1.0));
}
