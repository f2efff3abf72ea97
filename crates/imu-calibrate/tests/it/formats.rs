//! The files other tools read and write, against those tools' own conventions: imucal's
//! JSON against readings imucal itself corrected (fixtures/imucal, made by imucal 2.6.0
//! with `fixtures/imucal/generate.py`), OpenVINS's chain file against its correction
//! formula, Kalibr's `imu.yaml` against the keys its reader requires, and the device file
//! and report through JSON.

use imu_calibrate::device::{DeviceCalibration, SensorEntry};
use imu_calibrate::imucal::ImucalFerraris;
use imu_calibrate::kalibr::{KalibrImu, OpenVinsChain, lower_times_rotation};
use imu_calibrate::nalgebra::{Matrix3, Vector3};
use imu_calibrate::{
    CalibrateError, Calibration, ErrorModel, InputUnit, Recording, SensorCalibration, SensorKind,
    Settings, Units,
};

fn fixture(name: &str) -> std::path::PathBuf {
    std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures")
        .join(name)
}

fn vectors(v: &serde_json::Value) -> Vec<Vector3<f64>> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|r| Vector3::from_fn(|i, _| r[i].as_f64().unwrap()))
        .collect()
}

/// The factor from an imucal unit to SI (raw counts: 1).
fn si(unit: &str) -> f64 {
    match unit {
        "g" => imu_calibrate::nalgebra::convert(9.80665),
        "deg/s" => std::f64::consts::PI / 180.0,
        _ => 1.0,
    }
}

/// The readings of a case (in the file's raw unit) corrected through our device file as
/// `apply` corrects them, in SI; the gyroscope's with the corrected accelerometer's
/// readings of the same moments as their specific force.
fn ours(
    dev: &DeviceCalibration,
    sensor: SensorKind,
    raw: &[Vector3<f64>],
    specific_force: Option<&[Vector3<f64>]>,
) -> Vec<Vector3<f64>> {
    let c = dev.corrector(sensor, None).unwrap();
    match specific_force {
        None => raw.iter().map(|r| c.correct(r)).collect(),
        Some(f) => raw
            .iter()
            .zip(f)
            .map(|(r, a)| c.correct_with_specific_force(r, a))
            .collect(),
    }
}

fn close(a: &[Vector3<f64>], b: &[Vector3<f64>], rel: f64, what: &str) {
    assert_eq!(a.len(), b.len());
    for (x, y) in a.iter().zip(b) {
        assert!(
            (x - y).norm() <= rel * y.norm().max(1e-300),
            "{what}: {x} vs {y}"
        );
    }
}

#[test]
fn imucal_files_correct_readings_as_imucal_does() {
    let cases: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(fixture("imucal/corrected.json")).unwrap())
            .unwrap();
    for case in cases["cases"].as_array().unwrap() {
        let file = case["file"].as_str().unwrap();
        let text = std::fs::read_to_string(fixture(&format!("imucal/{file}"))).unwrap();
        let info = ImucalFerraris::from_json(&text).unwrap();
        let dev = info.to_device().unwrap();
        let (acc, gyr) = (vectors(&case["acc_raw"]), vectors(&case["gyr_raw"]));
        let want_acc: Vec<Vector3<f64>> = vectors(&case["acc_corrected"]);
        let g = si(case["gyr_unit"].as_str().unwrap());
        let want_gyr: Vec<Vector3<f64>> = vectors(&case["gyr_corrected"])
            .iter()
            .map(|v| v * g)
            .collect();
        let got_acc = ours(&dev, SensorKind::Accelerometer, &acc, None);
        let got_gyr = ours(&dev, SensorKind::Gyroscope, &gyr, Some(&got_acc));
        close(&got_acc, &want_acc, 1e-12, file);
        close(&got_gyr, &want_gyr, 1e-12, file);
        // Written back, the file corrects them the same way, by imucal's own formula
        // R^-1 K^-1 (raw - b), and reads back as the same calibration (K_ga too).
        let written = ImucalFerraris::from_device(&dev).unwrap();
        let m = |r: &[[f64; 3]; 3]| Matrix3::from_fn(|i, j| r[i][j]);
        let k = m(&written.K_a);
        assert!(
            k == Matrix3::from_diagonal(&k.diagonal()),
            "K_a is diagonal"
        );
        let by_formula: Vec<Vector3<f64>> = acc
            .iter()
            .map(|r| {
                let raw = r * si(&info.from_acc_unit) / si(&written.from_acc_unit);
                m(&written.R_a).try_inverse().unwrap()
                    * k.try_inverse().unwrap()
                    * (raw - Vector3::from(written.b_a))
                    / si(&written.acc_unit)
            })
            .collect();
        close(
            &by_formula,
            &want_acc,
            1e-12,
            "written imucal file, imucal's formula",
        );
        let again = ImucalFerraris::from_json(&written.to_json())
            .unwrap()
            .to_device()
            .unwrap();
        close(
            &ours(&again, SensorKind::Gyroscope, &gyr, Some(&got_acc)),
            &want_gyr,
            1e-12,
            "round trip",
        );
        for (a, b) in written
            .K_ga
            .iter()
            .flatten()
            .zip(info.K_ga.iter().flatten())
        {
            assert!(
                (a - b).abs() <= 1e-15 * b.abs().max(1e-300),
                "K_ga {a} vs {b}"
            );
        }
    }
    // The set holds a file with imucal's g-sensitivity, which the gyroscope's correction
    // must not drop.
    assert!(cases["cases"].as_array().unwrap().iter().any(|c| {
        let f = c["file"].as_str().unwrap();
        let text = std::fs::read_to_string(fixture(&format!("imucal/{f}"))).unwrap();
        let info = ImucalFerraris::from_json(&text).unwrap();
        info.K_ga.iter().flatten().any(|v| v.abs() > 1e-3)
    }));
}

/// The gyroscope's g-sensitivity of [`device`], rad/s per m/s^2.
fn g_sensitivity() -> Matrix3<f64> {
    Matrix3::new(1e-4, -2e-5, 3e-5, 4e-5, -1.5e-4, 2e-5, -3e-5, 6e-5, 2e-4)
}

/// A 12-parameter accelerometer and a 9-parameter gyroscope with a g-sensitivity, both in
/// SI.
fn device() -> DeviceCalibration {
    let acc = Calibration::from_params(
        ErrorModel::TwelveParam,
        &[
            0.07, -0.03, 0.008, 0.98, 1.02, 0.99, 0.004, 0.015, -0.024, -0.011, 0.02, 0.007,
        ],
    )
    .unwrap();
    let gyr = Calibration::from_params(
        ErrorModel::NineParam,
        &[2e-3, -1e-3, 5e-4, 1.01, 0.995, 1.003, 0.002, -0.004, 0.006],
    )
    .unwrap();
    let mut dev = DeviceCalibration::new();
    for (s, m, c) in [
        (SensorKind::Accelerometer, ErrorModel::TwelveParam, acc),
        (SensorKind::Gyroscope, ErrorModel::NineParam, gyr),
    ] {
        let mut sc = SensorCalibration::new(s, m, Units::si(s), c).unwrap();
        if s == SensorKind::Gyroscope {
            sc = sc.with_g_sensitivity(g_sensitivity()).unwrap();
        }
        dev.set(s, SensorEntry::from_calibration(&sc, InputUnit::si(s)));
    }
    dev
}

fn accel_bias(dev: &DeviceCalibration) -> Vector3<f64> {
    dev.sensor_calibration(SensorKind::Accelerometer)
        .unwrap()
        .calibration
        .b
}

#[test]
fn openvins_chain_corrects_readings_as_openvins_does() {
    let dev = device();
    let mut imu = KalibrImu::new("/imu0", 200.0);
    imu.accelerometer_noise_density = 2e-3;
    imu.accelerometer_random_walk = 3e-4;
    imu.gyroscope_noise_density = 1.7e-4;
    imu.gyroscope_random_walk = 2e-6;
    let text = OpenVinsChain::from_device(&dev, &imu)
        .unwrap()
        .to_yaml("test");
    assert!(text.starts_with("%YAML:1.0\n"), "OpenCV's header first");
    // Every key OpenVINS reads, under imu0, read by a YAML reader (without OpenCV's header).
    let body = text.split_once('\n').unwrap().1;
    let v: serde_norway::Value = serde_norway::from_str(body).unwrap();
    let imu0 = &v["imu0"];
    for key in [
        "T_i_b",
        "accelerometer_noise_density",
        "accelerometer_random_walk",
        "gyroscope_noise_density",
        "gyroscope_random_walk",
        "rostopic",
        "time_offset",
        "update_rate",
        "model",
        "Tw",
        "R_IMUtoGYRO",
        "Ta",
        "R_IMUtoACC",
        "Tg",
    ] {
        assert!(!imu0[key].is_null(), "imu0.{key} missing:\n{text}");
    }
    let mat = |key: &str| Matrix3::from_fn(|i, j| imu0[key][i][j].as_f64().unwrap());
    // OpenVINS's loader: D = T^-1, R_XtoIMU = R_IMUtoX^T, and a = R_ACCtoIMU D_a (a_m - b_a),
    // w = R_GYROtoIMU D_w (w_m - T_g a - b_g).
    let (ta, ra, tw, rw) = (mat("Ta"), mat("R_IMUtoACC"), mat("Tw"), mat("R_IMUtoGYRO"));
    assert!(mat("Tg") == g_sensitivity());
    for t in [ta, tw] {
        assert!(
            t.upper_triangle() == Matrix3::from_diagonal(&t.diagonal()),
            "T lower-triangular: {t}"
        );
        assert!(t.diagonal().iter().all(|d| *d > 0.0));
    }
    for r in [ra, rw] {
        assert!((r * r.transpose() - Matrix3::identity()).norm() < 1e-12 && r.determinant() > 0.0);
    }
    let readings = [
        Vector3::new(0.3, -9.7, 1.2),
        Vector3::new(9.9, 0.1, -0.4),
        Vector3::new(-2.0, 3.0, 8.9),
    ];
    // The gyroscope's readings with the specific force of the accelerometer's reading of
    // the same moment.
    let accel = dev.corrector(SensorKind::Accelerometer, None).unwrap();
    let gyro = dev.corrector(SensorKind::Gyroscope, None).unwrap();
    for sensor in [SensorKind::Accelerometer, SensorKind::Gyroscope] {
        let c = dev.sensor_calibration(sensor).unwrap().calibration;
        let (t, r, tg) = if sensor == SensorKind::Accelerometer {
            (ta, ra, Matrix3::zeros())
        } else {
            (tw, rw, mat("Tg"))
        };
        for (l, a_m) in readings.iter().zip(readings.iter().rev()) {
            let a = ra.transpose() * ta.try_inverse().unwrap() * (a_m - accel_bias(&dev));
            let theirs = r.transpose() * t.try_inverse().unwrap() * (l - tg * a - c.b);
            let ours = match sensor {
                SensorKind::Accelerometer => accel.correct(l),
                _ => gyro.correct_with_specific_force(l, &accel.correct(a_m)),
            };
            assert!(
                (theirs - ours).norm() < 1e-12 * ours.norm(),
                "{sensor}: {theirs} vs {ours}"
            );
        }
    }
    // The 9-parameter gyroscope is already in the gauge: R = I, T = M.
    assert!(rw == Matrix3::identity());
    let back = OpenVinsChain::from_yaml(&text).unwrap();
    let c = dev
        .sensor_calibration(SensorKind::Accelerometer)
        .unwrap()
        .calibration;
    assert!(
        (back
            .calibration(SensorKind::Accelerometer, [c.b.x, c.b.y, c.b.z])
            .m
            - c.m)
            .norm()
            < 1e-14
    );
}

#[test]
fn a_mirrored_matrix_has_no_lower_times_rotation() {
    let m = Matrix3::from_diagonal(&Vector3::new(1.0, -1.0, 1.0));
    let err = lower_times_rotation(&m).unwrap_err();
    assert!(
        matches!(&err, CalibrateError::Format(m) if m.contains("determinant -1.000e0")),
        "{err}"
    );
}

#[test]
fn kalibr_yaml_holds_what_kalibr_reads_and_weights_a_calibration() {
    let mut imu = KalibrImu::new("/imu0", 100.0);
    imu.accelerometer_noise_density = 1.2e-3;
    imu.accelerometer_random_walk = 4e-5;
    imu.gyroscope_noise_density = 1e-4;
    imu.gyroscope_random_walk = 1e-6;
    let text = imu.to_yaml("a comment\nover two lines");
    assert!(text.starts_with("# a comment\n# over two lines\n"));
    let v: serde_norway::Value = serde_norway::from_str(&text).unwrap();
    for key in [
        "rostopic",
        "update_rate",
        "accelerometer_noise_density",
        "accelerometer_random_walk",
        "gyroscope_noise_density",
        "gyroscope_random_walk",
    ] {
        assert!(!v[key].is_null(), "{key}");
    }
    // A file with a zero or missing figure is refused with its name.
    let bad: String = text
        .lines()
        .map(|l| {
            if l.starts_with("gyroscope_random_walk:") {
                "gyroscope_random_walk: 0.0\n".to_string()
            } else {
                format!("{l}\n")
            }
        })
        .collect();
    assert_ne!(bad, text, "{text}");
    let err = KalibrImu::from_yaml(&bad).unwrap_err().to_string();
    assert!(err.contains("gyroscope_random_walk"), "{err}");
    // Its figures weigh a fit: sigma0 is then near 1 when the noise is the file's.
    let (t, vals) = imu_calibrate::doc_support::attitudes();
    let rec =
        Recording::from_samples(SensorKind::Accelerometer, &t, &vals, Default::default()).unwrap();
    // The attitudes' noise is uniform +-0.01: std 0.01/sqrt(3) per sample at 100 Hz.
    let mut k = KalibrImu::new("/imu0", 100.0);
    k.accelerometer_noise_density = 0.01 / 3f64.sqrt() / 10.0;
    k.accelerometer_random_walk = 1e-12;
    k.gyroscope_noise_density = 1.0;
    k.gyroscope_random_walk = 1.0;
    let noise = k.noise_source(SensorKind::Accelerometer, "k.yaml");
    let mut s = Settings::new(SensorKind::Accelerometer);
    s.inputs = vec![
        imu_calibrate::InputKind::Raw,
        imu_calibrate::InputKind::Mean,
    ];
    let run = imu_calibrate::Calibrator::new(&s)
        .noise(&noise)
        .run(&rec)
        .unwrap();
    // RD: thousands of redundant samples, so sigma0 is near 1 when the weights are right.
    let rd = run
        .report
        .fit(imu_calibrate::Method::Mp, imu_calibrate::InputKind::Raw)
        .unwrap();
    let s0 = rd.estimate.as_ref().unwrap().sigma0;
    assert!((0.95..1.05).contains(&s0), "rd: sigma0 {s0}");
    // MD: each pose mean's variance is N^2/tau + K^2 tau/3 at the pose's length (MD has
    // only 5 redundant conditions here: its sigma0 is too loose a check).
    let (n, kk) = (k.accelerometer_noise_density, k.accelerometer_random_walk);
    for p in &run.poses {
        let tau = p.len() as f64 / 100.0;
        let want = n * n / tau + kk * kk * tau / 3.0;
        let got = p.mean_covariance.unwrap();
        for a in 0..3 {
            assert!(
                (got[(a, a)] - want).abs() < 1e-9 * want,
                "{}: {got}",
                p.label
            );
        }
    }
}

#[test]
fn reports_and_device_files_round_trip_through_json() {
    let (t, v) = imu_calibrate::doc_support::attitudes();
    let rec =
        Recording::from_samples(SensorKind::Accelerometer, &t, &v, Default::default()).unwrap();
    let run = imu_calibrate::Calibrator::new(&Settings::all(SensorKind::Accelerometer))
        .run(&rec)
        .unwrap();
    let json = serde_json::to_string(&run.report).unwrap();
    let back: imu_calibrate::CalibrationReport = serde_json::from_str(&json).unwrap();
    assert_eq!(back, run.report);
    assert_eq!(run.report.fits.len(), 9);
    // The covariance's diagonal is the std squared.
    for f in &run.report.fits {
        let e = f.estimate.as_ref().unwrap();
        for (i, (_, s)) in e.std.0.iter().enumerate() {
            let var = e.covariance.matrix[i][i];
            assert!(
                (var.sqrt() - s).abs() <= 1e-12 * s,
                "{} {}",
                f.method,
                f.input
            );
        }
    }
    let dev = DeviceCalibration::from_report(&run.report).unwrap();
    assert_eq!(
        dev.sensor(SensorKind::Accelerometer).unwrap().method,
        Some(imu_calibrate::Method::Mp)
    );
    let again = DeviceCalibration::from_json(&dev.to_json()).unwrap();
    assert_eq!(again, dev);
    // A newer version than this build reads is refused with what to do.
    let v = imu_calibrate::device::DEVICE_FORMAT_VERSION;
    let newer = dev.to_json().replace(
        &format!("\"format_version\": {v}"),
        &format!("\"format_version\": {}", v + 1),
    );
    let err = DeviceCalibration::from_json(&newer)
        .unwrap_err()
        .to_string();
    assert!(err.contains("newer") && err.contains("upgrade"), "{err}");
    // The report itself is not a calibration file, and says which is.
    let err = DeviceCalibration::from_json(&json).unwrap_err().to_string();
    assert!(
        err.contains("a calibration report, not a calibration file"),
        "{err}"
    );
}

/// Kalibr's random walk where a recording shows none: an upper bound the true `K` lies
/// below in 95 % of recordings. Monte Carlo on rate random walk alone (11 minutes at
/// 100 Hz, `K` known): the bound falls below `K` in at most 5 % of 200 runs, within four
/// sampling errors, and its median is within 3 `K`. (The line through the curve's last
/// point, about one degree of freedom, falls below `K` in a large share of runs.)
#[test]
fn random_walk_bound_holds_at_its_confidence() {
    use imu_calibrate::kalibr::{RANDOM_WALK_BOUND_CONFIDENCE, random_walk_bound};
    use rand::SeedableRng;
    use rand_distr::{Distribution, Normal};
    let (k, rate, n, runs) = (2e-4, 100.0, 66_000usize, 200);
    let step = Normal::new(0.0, k / f64::sqrt(rate)).unwrap();
    let mut rng = rand_chacha::ChaCha12Rng::seed_from_u64(31);
    let (mut below, mut last_point_below) = (0, 0);
    let mut ratios = Vec::with_capacity(runs);
    for _ in 0..runs {
        let mut y = 0.0;
        let samples: Vec<f64> = (0..n)
            .map(|_| {
                y += step.sample(&mut rng);
                y
            })
            .collect();
        let a = imu_allan::overlapping_adev(&samples, rate, imu_allan::Taus::Octave).unwrap();
        let bound = random_walk_bound(&a).unwrap();
        let last = a.tau_s.len() - 1;
        below += usize::from(bound < k);
        last_point_below += usize::from(a.adev[last] * (3.0 / a.tau_s[last]).sqrt() < k);
        ratios.push(bound / k);
    }
    let p = 1.0 - RANDOM_WALK_BOUND_CONFIDENCE;
    let limit = p + 4.0 * (p * (1.0 - p) / runs as f64).sqrt();
    let share = below as f64 / runs as f64;
    assert!(
        share <= limit,
        "the bound fell below K in {below} of {runs} runs (at most {limit:.3} expected)"
    );
    // What the bound replaces: the last point alone is no bound.
    assert!(last_point_below > runs / 3, "{last_point_below}");
    // Conservative, not absurd: the median bound within three times K.
    ratios.sort_by(f64::total_cmp);
    let median = ratios[runs / 2];
    assert!(median < 3.0, "median bound {median} K");
}
