//! The gyroscope's g-sensitivity on simulated still sessions of known truth: `G` and the
//! bias come out within their stated stds (a Monte Carlo of the standardised errors), the
//! F-test finds a real `G` and rejects a zero one at about its level, and the bias-only fit
//! of a sensor that has `G` says so.

use crate::common::rng;
use crate::gyro_bias::{LAT_DEG, random_bias, session};

use imu_lsq::{
    EarthRateKnowledge, G_TEST_ALPHA, GyroBiasOptions, InputKind, Setup, Warning, gyro_bias,
};
use imu_model::{EARTH_RATE_RADPS, G_SENSITIVITY_NAMES, GyroModel, SensorKind};
use nalgebra::Matrix3;
use rand_chacha::ChaCha12Rng;
use rand_distr::{Distribution, Normal};

/// A phone gyroscope's g-sensitivity: entries of about 1e-4 rad/s per m/s^2 (|G a| about
/// 1e-3 rad/s, 14 times Earth rate; MEMS data sheets give 0.01-0.1 deg/s/g).
fn random_g(rng: &mut ChaCha12Rng) -> Matrix3<f64> {
    let nd = Normal::new(0.0, 1e-4).unwrap();
    Matrix3::from_fn(|_, _| nd.sample(rng))
}

fn fit(
    rng: &mut ChaCha12Rng,
    g: &Matrix3<f64>,
    model: GyroModel,
) -> (imu_lsq::CalibrationResult, Vec<f64>) {
    let b = random_bias(rng, 30.0);
    let (poses, up) = session(rng, b, g, 1.2e-3, 400, 23);
    let setup = Setup {
        input: InputKind::Mean,
        ..Setup::new(SensorKind::Gyroscope, EARTH_RATE_RADPS)
    };
    let know = EarthRateKnowledge {
        latitude_deg: Some(LAT_DEG),
        up,
        ..Default::default()
    };
    let mut o = GyroBiasOptions::default();
    o.model = model;
    let r = gyro_bias(&poses, &setup, &know, &o).unwrap();
    let mut truth: Vec<f64> = b.iter().copied().collect();
    if model == GyroModel::BiasG {
        truth.extend((0..9).map(|k| g[(k / 3, k % 3)]));
    }
    (r, truth)
}

#[test]
fn g_and_bias_come_out_within_their_stated_std() {
    let mut rng = rng(3101);
    let runs = 60;
    let mut z2 = [0.0; 12];
    let mut worst: f64 = 0.0;
    let mut found = 0;
    for _ in 0..runs {
        let g = random_g(&mut rng);
        let (r, truth) = fit(&mut rng, &g, GyroModel::BiasG);
        assert_eq!(r.params.len(), 12);
        assert_eq!(&r.param_names()[3..], G_SENSITIVITY_NAMES);
        assert_eq!(r.redundancy, 3 * 23 - 12);
        let est = r.g_sensitivity.unwrap();
        assert!(
            (est[(1, 2)] - r.params[3 + 5]).abs() == 0.0,
            "gyz is G[(1, 2)]"
        );
        for (i, t) in truth.iter().enumerate() {
            let z = (r.params[i] - t) / r.std[i];
            z2[i] += z * z;
            worst = worst.max(z.abs());
        }
        found += usize::from(r.g_test.unwrap().significant());
        assert!(
            !r.warnings
                .iter()
                .any(|w| matches!(w, Warning::GSensitivityNotSignificant { .. }))
        );
    }
    // RMS standardised error of each parameter within 1 +- 4/sqrt(2(n-1)).
    let band = 4.0 / (2.0 * (runs as f64 - 1.0)).sqrt();
    for (name, z2) in ["bx", "by", "bz"]
        .iter()
        .chain(&G_SENSITIVITY_NAMES)
        .zip(z2)
    {
        let rms = (z2 / runs as f64).sqrt();
        assert!(
            (rms - 1.0).abs() < band,
            "{name}: RMS standardised error {rms:.3} (band 1 +- {band:.3})"
        );
    }
    assert!(worst < 4.5, "worst standardised error {worst:.2}");
    // |G a| of 1e-3 rad/s against pose means known to 6e-5 rad/s: always found.
    assert_eq!(found, runs);
}

#[test]
fn the_f_test_holds_its_level_without_g_and_the_bias_only_fit_names_a_real_g() {
    let mut rng = rng(3102);
    let runs = 300;
    let mut false_alarms = 0;
    for _ in 0..runs {
        let (r, _) = fit(&mut rng, &Matrix3::zeros(), GyroModel::Bias);
        let t = r.g_test.expect("23 poses with known up: the test runs");
        assert_eq!(t.dof, (9, 3 * 23 - 12));
        false_alarms += usize::from(t.significant());
        assert_eq!(
            t.significant(),
            r.warnings
                .iter()
                .any(|w| matches!(w, Warning::GSensitivitySignificant { .. }))
        );
    }
    // Binomial(300, 0.01): mean 3, P(> 10) < 1e-3.
    assert!(
        false_alarms <= 10,
        "{false_alarms} of {runs} sessions without G found one at alpha {G_TEST_ALPHA}"
    );
    // With a real G, the bias-only fit keeps its bias but says that G is there.
    let g = random_g(&mut rng);
    let (r, _) = fit(&mut rng, &g, GyroModel::Bias);
    assert!(r.g_sensitivity.is_none() && r.params.len() == 3);
    assert!(r.g_test.unwrap().significant());
    assert!(
        r.warnings
            .iter()
            .any(|w| matches!(w, Warning::GSensitivitySignificant { .. })),
        "{:?}",
        r.warnings
    );
}

#[test]
fn attitudes_in_one_plane_cannot_give_g() {
    let mut rng = rng(3103);
    let b = random_bias(&mut rng, 30.0);
    let (mut poses, mut up) = session(&mut rng, b, &Matrix3::zeros(), 1.2e-3, 400, 6);
    // Every "up" in the device's x-y plane.
    for u in up.iter_mut().flatten() {
        u.z = 0.0;
        *u = u.normalize();
    }
    poses.truncate(6);
    let know = EarthRateKnowledge {
        latitude_deg: Some(LAT_DEG),
        up,
        ..Default::default()
    };
    let mut o = GyroBiasOptions::default();
    o.model = GyroModel::BiasG;
    let setup = Setup::new(SensorKind::Gyroscope, EARTH_RATE_RADPS);
    let err = gyro_bias(&poses, &setup, &know, &o).unwrap_err();
    assert!(
        matches!(err, imu_lsq::LsqError::RankDeficient { unknowns: 12, .. }),
        "{err}"
    );
    // The bias alone still comes out, without a test.
    let r = gyro_bias(&poses, &setup, &know, &GyroBiasOptions::default()).unwrap();
    assert!(r.g_test.is_none());
}
