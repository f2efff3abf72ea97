//! The gyroscope, Allan and denoising on the shipped logs: rotations (against imu_tk),
//! Allan deviation of a still log, `denoise --text` against PyWavelets.

use super::*;

/// `denoise --text` through the binary against PyWavelets (fixtures/wavelet/generate.py).
#[test]
fn denoise_text_matches_pywavelets() {
    let fx: Value = serde_json::from_str(
        &std::fs::read_to_string(fixture("wavelet/pywt_reference.json")).unwrap(),
    )
    .unwrap();
    let case = fx["denoise"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["wavelet"] == "db4" && c["rule"] == "soft")
        .unwrap();
    let x: Vec<f64> = case["x"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    let y: Vec<f64> = case["y"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("in.csv");
    let output = dir.path().join("out.csv");
    let mut text = String::from("ax,copy\n");
    for v in &x {
        text += &format!("{v},{v}\n");
    }
    std::fs::write(&input, text).unwrap();
    let level = case["level"].as_u64().unwrap().to_string();
    cli()
        .args([
            "denoise",
            "--wavelet",
            "db4",
            "--threshold",
            "soft",
            "--level",
            &level,
            "--text",
        ])
        .arg(&input)
        .arg("--out")
        .arg(&output)
        .assert()
        .success();
    let out = std::fs::read_to_string(&output).unwrap();
    assert_eq!(out.lines().count(), y.len() + 1, "a header and every row");
    let mut lines = out.lines();
    assert_eq!(lines.next(), Some("ax,copy"), "header kept");
    for (i, line) in lines.enumerate() {
        let f: Vec<f64> = line.split(',').map(|v| v.parse().unwrap()).collect();
        assert!(
            (f[0] - y[i]).abs() < 1e-10 && (f[1] - y[i]).abs() < 1e-10,
            "row {i}"
        );
    }
}

/// The example's gyroscope has M = I: the rotation method finds the identity within its stds
/// and the MP bias near the truth.
#[test]
fn gyro_rotations_on_the_example() {
    let v = run_json(&[
        "calibrate",
        fixture("example.sqlite").to_str().unwrap(),
        "--sensor",
        "gyro",
        "--method",
        "rotations",
    ]);
    assert_eq!(v["method"], "rotations");
    assert_eq!(
        v["reference_source"],
        "gravity directions of the calibrated accelerometer"
    );
    assert_eq!(v["model"], "12");
    for (name, id) in [
        ("sx", 1.0),
        ("sy", 1.0),
        ("sz", 1.0),
        ("myx", 0.0),
        ("mzx", 0.0),
        ("mzy", 0.0),
        ("mxy", 0.0),
        ("mxz", 0.0),
        ("myz", 0.0),
    ] {
        let est = v["parameters"][name].as_f64().unwrap();
        let std = v["std"][name].as_f64().unwrap();
        assert!((est - id).abs() < 4.5 * std, "{name}: {est} ± {std}");
    }
    let t = truth();
    for name in ["bx", "by", "bz"] {
        let est = v["parameters"][name].as_f64().unwrap();
        let std = v["std"][name].as_f64().unwrap();
        let tv = t["gyro"]["parameters"][name].as_f64().unwrap();
        assert!((est - tv).abs() < 4.5 * std, "{name}: {est} vs {tv}");
    }
    // The accelerometer is refused for this method.
    cli()
        .args([
            "calibrate",
            fixture("example.sqlite").to_str().unwrap(),
            "--sensor",
            "accel",
            "--method",
            "rotations",
        ])
        .assert()
        .failure()
        .code(1);
}

/// A still log of white noise (std 0.02 at 100 Hz) has white-noise density 0.02 / sqrt(100).
#[test]
fn allan_on_a_still_log() {
    use imu_io_oars::{Log, Stream, StreamKind, write_oars};
    use imu_model::nalgebra::Vector3;
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("still.sqlite");
    let mut normal = crate::common::normal_source(5);
    let n = 60_000i64;
    let t: Vec<i64> = (0..n).map(|i| i * 10_000_000).collect();
    let v: Vec<Vector3<f64>> = (0..n)
        .map(|_| Vector3::new(0.02 * normal(), 0.02 * normal(), 9.8 + 0.02 * normal()))
        .collect();
    // A gyroscope of white noise 0.001 rad/s at 100 Hz: density 1e-4 rad/s/sqrt(Hz).
    let g: Vec<Vector3<f64>> = (0..n)
        .map(|_| Vector3::new(0.001 * normal(), 0.001 * normal(), 0.001 * normal()))
        .collect();
    let mut log = Log::default();
    log.streams.insert(
        StreamKind::Accelerometer,
        Stream::new(StreamKind::Accelerometer, t.clone(), v),
    );
    // Kalibr's file needs both sensors: an accelerometer alone is refused, with the reason.
    let alone = dir.path().join("accel-only.sqlite");
    write_oars(&alone, &log).unwrap();
    let out = cli()
        .arg("allan")
        .arg(&alone)
        .args(["--sensor", "accel", "-q", "--kalibr"])
        .arg(dir.path().join("never.yaml"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("both sensors") && err.contains("no gyro"),
        "{err}"
    );
    assert!(!dir.path().join("never.yaml").exists());
    log.streams.insert(
        StreamKind::Gyroscope,
        Stream::new(StreamKind::Gyroscope, t, g),
    );
    write_oars(&path, &log).unwrap();
    let kalibr = dir.path().join("imu.yaml");
    let plot = dir.path().join("adev.svg");
    let v = {
        let out = cli()
            .arg("allan")
            .arg(&path)
            .args(["--sensor", "accel", "--json", "-q", "--kalibr"])
            .arg(&kalibr)
            .arg("--plot")
            .arg(&plot)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        serde_json::from_slice::<Value>(&out.stdout).unwrap()
    };
    for axis in ["x", "y", "z"] {
        let nd = v[axis]["white_noise_density"].as_f64().unwrap();
        assert!((nd - 0.002).abs() < 0.0001, "{axis}: {nd}");
        assert_eq!(
            v[axis]["tau"].as_array().unwrap().len(),
            v[axis]["adev"].as_array().unwrap().len()
        );
        // White noise only: no rate random walk to see.
        assert!(v[axis]["rate_random_walk"].is_null(), "{axis}");
    }
    // The YAML's figures are the JSON's, and finite (no NaN in a file Kalibr reads); it
    // holds every key Kalibr's IMU reader requires, for both sensors.
    let yaml: serde_norway::Value =
        serde_norway::from_str(&std::fs::read_to_string(&kalibr).unwrap()).unwrap();
    let figure = |key: &str| -> f64 {
        yaml[key]
            .as_f64()
            .unwrap_or_else(|| panic!("no number {key} in {yaml:?}"))
    };
    assert_eq!(yaml["rostopic"].as_str(), Some("/imu0"));
    assert!((figure("update_rate") - 100.0).abs() < 1e-6);
    let nd = figure("accelerometer_noise_density");
    let json_nd = v["kalibr"]["accelerometer_noise_density"].as_f64().unwrap();
    assert!((nd - json_nd).abs() <= 1e-12 * json_nd, "{nd} vs {json_nd}");
    assert!((nd - 0.002).abs() < 0.0001);
    let gd = figure("gyroscope_noise_density");
    assert!((gd - 1e-4).abs() < 5e-6, "{gd}");
    for key in ["accelerometer_random_walk", "gyroscope_random_walk"] {
        let rw = figure(key);
        assert!(rw.is_finite() && rw > 0.0, "{key}: {yaml:?}");
    }
    // White noise only: each random walk is the bound, and the file says so.
    let text = std::fs::read_to_string(&kalibr).unwrap();
    assert_eq!(text.matches("upper bound").count(), 2, "{text}");
    assert!(std::fs::read_to_string(&plot).unwrap().contains("<svg"));
}

/// The Xsens set writes the accelerometer and the gyroscope to two files; `--with` joins them,
/// and `--method rotations` then reaches imu_tk's gyroscope calibration. The two frames differ
/// by a rotation (imu_tk's accelerometer is upper-triangular, ours lower-triangular), so the
/// comparison is on the rotation-invariant `M M^T` (`M` maps rad/s to counts): imu_tk's is
/// `K T^-1` from its published inverse scales `K` and misalignment `T`
/// (fixtures/README.md).
#[test]
fn rotations_from_two_files_reach_imu_tk() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/imu_tk_xsens");
    assert!(
        dir.join("xsens_acc.txt").exists(),
        "this test reads the real Xsens set from {}",
        dir.display()
    );
    let (acc, gyro) = (dir.join("xsens_acc.txt"), dir.join("xsens_gyro.txt"));
    let v = run_json(&[
        "calibrate",
        acc.to_str().unwrap(),
        "--format",
        "text",
        "--columns",
        "t,ax,ay,az",
        "--with",
        gyro.to_str().unwrap(),
        "--with-columns",
        "t,gx,gy,gz",
        "--units",
        "counts",
        "--gravity",
        "9.81744",
        "--window",
        "1.01",
        "--init-still",
        "50",
        "--sensor",
        "gyro",
        "--method",
        "rotations",
        "--gyro-scale-guess",
        "4770",
        "--gyro-bias",
        "first",
    ]);
    let p = |n: &str| v["parameters"][n].as_f64().unwrap();
    let m = imu_model::nalgebra::Matrix3::new(
        p("sx"),
        p("mxy"),
        p("mxz"),
        p("myx"),
        p("sy"),
        p("myz"),
        p("mzx"),
        p("mzy"),
        p("sz"),
    );
    let k = imu_model::nalgebra::Matrix3::from_diagonal(&imu_model::nalgebra::Vector3::new(
        4777.96, 4764.21, 4773.66,
    ));
    let t = imu_model::nalgebra::Matrix3::<f64>::new(
        1.0, 0.00593634, 0.00111101, 0.00808812, 1.0, -0.0535569, 0.0253067, -0.0025513, 1.0,
    );
    let reference = k * t.try_inverse().unwrap();
    let (ours, theirs) = (m * m.transpose(), reference * reference.transpose());
    for i in 0..3 {
        let (a, b) = (ours[(i, i)].sqrt(), theirs[(i, i)].sqrt());
        assert!(
            ((a - b) / b).abs() < 5e-4,
            "row {i}: |M row| {a} vs imu_tk {b}"
        );
    }
    let rel = (ours - theirs).abs().max() / theirs.abs().max();
    assert!(
        rel < 1e-3,
        "M M^T differs by {rel:.2e} of its largest entry"
    );
    // A second file with a stream the log has already is a clear error.
    let out = cli()
        .args([
            "inspect",
            acc.to_str().unwrap(),
            "--columns",
            "t,ax,ay,az",
            "--with",
        ])
        .arg(&acc)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(
        err.contains("both files have the accelerometer stream"),
        "{err}"
    );
    // Bias from the first still pose, as imu_tk's (32777.14 / 32459.80 / 32511.85).
    for (n, b) in [("bx", 32777.14), ("by", 32459.80), ("bz", 32511.85)] {
        assert!((p(n) - b).abs() < 0.5, "{n}: {} vs {b}", p(n));
    }
}
