//! A gyroscope with a known g-sensitivity, through the library as a front end uses it:
//! calibrated with `GyroModel::BiasG` (G within its stds of the truth, the F-test finding
//! it), written into a device file with the accelerometer, read back, and applied to the
//! log with the accelerometer's specific force: the still readings come out at zero rate,
//! where the bias-only calibration leaves `G a` in.

use imu_calibrate::device::DeviceCalibration;
use imu_calibrate::nalgebra::{Matrix3, Vector3};
use imu_calibrate::{
    G_SENSITIVITY_NAMES, GyroModel, InputUnit, Recording, SensorKind, Settings, calibrate,
    doc_support,
};

fn truth() -> (Matrix3<f64>, Vector3<f64>) {
    (
        Matrix3::new(1.2e-4, -3e-5, 5e-5, 2e-5, -9e-5, 4e-5, -6e-5, 8e-5, 1.5e-4),
        Vector3::new(3e-3, -2e-3, 1e-3),
    )
}

fn recording() -> Recording {
    let (g, b) = truth();
    let (t, a, w) = doc_support::imu(&g, &b);
    Recording::from_imu((&t, &a), (&t, &w), Default::default()).unwrap()
}

/// The mean corrected rate over each still pose's samples, rad/s.
fn still_means(dev: &DeviceCalibration, rec: &Recording) -> Vec<Vector3<f64>> {
    let c = dev.corrector(SensorKind::Gyroscope, None).unwrap();
    let force = dev
        .specific_force(&rec.log, InputUnit::MetersPerSecondSquared)
        .unwrap();
    let gyro = rec.log.stream_for(SensorKind::Gyroscope).unwrap();
    rec.segments(SensorKind::Gyroscope)
        .iter()
        .map(|s| {
            let r = gyro.range(s.start_ns, s.end_ns);
            let sum: Vector3<f64> = gyro.samples[r.clone()]
                .iter()
                .zip(&gyro.timestamps_ns[r.clone()])
                .map(|(l, t)| c.correct_converted_with_specific_force(l, &force.at(*t)))
                .sum();
            sum / r.len() as f64
        })
        .collect()
}

#[test]
fn a_known_g_sensitivity_is_estimated_written_and_applied() {
    let rec = recording();
    let (g, b) = truth();
    let accel = calibrate(&rec, &Settings::new(SensorKind::Accelerometer)).unwrap();
    let mut s = Settings::new(SensorKind::Gyroscope);
    s.gyro_model = GyroModel::BiasG;
    let gyro = calibrate(&rec, &s).unwrap();
    let fit = gyro.preferred().unwrap();
    let e = fit.estimate.as_ref().unwrap();
    let test = e.g_test.expect("14 poses: the G test runs");
    assert!(test.significant, "{test:?}");
    let truth: Vec<f64> = b
        .iter()
        .copied()
        .chain((0..9).map(|k| g[(k / 3, k % 3)]))
        .collect();
    let names: Vec<&str> = ["bx", "by", "bz"]
        .into_iter()
        .chain(G_SENSITIVITY_NAMES)
        .collect();
    let p = e.parameters.to_map();
    let sd = e.std.to_map();
    for (name, t) in names.iter().zip(&truth) {
        let (v, s) = (p[*name], sd[*name]);
        assert!((v - t).abs() < 4.5 * s, "{name}: {v} ± {s} vs {t}");
    }
    // Through the device file and back.
    let dev = DeviceCalibration::from_report(&accel)
        .unwrap()
        .with_report(&gyro, None)
        .unwrap();
    let dev = DeviceCalibration::from_json(&dev.to_json()).unwrap();
    let read = dev.sensor_calibration(SensorKind::Gyroscope).unwrap();
    let g_read = read.g_sensitivity.unwrap();
    assert!((g_read - g).amax() < 4.5 * 2e-5, "{g_read}");
    // Applied: every still pose at zero rate (the simulation has no Earth rate) within a
    // few of a pose mean's noise (1e-3 / sqrt(3) / sqrt(500) = 2.6e-5 rad/s) plus the
    // estimates' own error.
    let worst = still_means(&dev, &rec)
        .iter()
        .map(|m| m.amax())
        .fold(0.0, f64::max);
    assert!(worst < 1.5e-4, "worst still mean {worst:.2e} rad/s");
    // The bias-only calibration of the same sensor leaves G a (about 1.5e-3 rad/s) in, and
    // its report says the g-sensitivity is significant.
    let bias_only = calibrate(&rec, &Settings::new(SensorKind::Gyroscope)).unwrap();
    let warned = bias_only
        .preferred()
        .unwrap()
        .estimate
        .as_ref()
        .unwrap()
        .warnings
        .iter()
        .any(|w| w.code == imu_calibrate::WarningCode::GSensitivitySignificant);
    assert!(warned);
    let plain = DeviceCalibration::from_report(&accel)
        .unwrap()
        .with_report(&bias_only, None)
        .unwrap();
    let worst_plain = still_means(&plain, &rec)
        .iter()
        .map(|m| m.amax())
        .fold(0.0, f64::max);
    assert!(
        worst_plain > 5.0 * worst,
        "{worst_plain:.2e} vs {worst:.2e}"
    );
}

#[test]
fn the_specific_force_needs_an_accelerometer_in_m_per_s2_or_its_calibration() {
    let rec = recording();
    let (g, _) = truth();
    let mut s = Settings::new(SensorKind::Gyroscope);
    s.gyro_model = GyroModel::BiasG;
    let gyro_only = DeviceCalibration::from_report(&calibrate(&rec, &s).unwrap()).unwrap();
    // Readings in m/s^2: the accelerometer as read.
    let f = gyro_only
        .specific_force(&rec.log, InputUnit::MetersPerSecondSquared)
        .unwrap();
    assert!((f.at(0).norm() - 9.80665).abs() < 0.3);
    // Raw counts with no accelerometer calibration to make them m/s^2: refused, with the
    // file to make as the hint.
    let err = gyro_only
        .specific_force(&rec.log, InputUnit::Counts)
        .unwrap_err();
    assert_eq!(
        err.hint().map(|h| h.setting),
        Some(imu_calibrate::Setting::CalibrationFile),
        "{err}"
    );
    // A log without an accelerometer.
    let (t, _, w) = doc_support::imu(&g, &Vector3::zeros());
    let only_gyro =
        Recording::from_samples(SensorKind::Gyroscope, &t, &w, Default::default()).unwrap();
    let err = gyro_only
        .specific_force(&only_gyro.log, InputUnit::MetersPerSecondSquared)
        .unwrap_err();
    assert!(err.to_string().contains("no accelerometer"), "{err}");
    // Python's and a stream's path: rows without their specific force are refused.
    let c = gyro_only.corrector(SensorKind::Gyroscope, None).unwrap();
    assert!(c.g_sensitivity().is_some());
    assert!(c.correct_rows_with_specific_force(&w[..3], None).is_err());
    assert!(
        c.correct_rows_with_specific_force(&w[..3], Some(&w[..2]))
            .is_err()
    );
}
