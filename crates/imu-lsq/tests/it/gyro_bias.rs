//! The gyroscope bias on simulated still sessions against their known truth, over a sweep
//! of biases (0 to 100 times Earth rate) and noise levels (a navigation-grade gyroscope,
//! whose magnitudes resolve the bias, to phone gyroscopes whose pose means are as noisy as
//! Earth rate), with random attitudes and headings: the bias always comes out, within its
//! stated std, and says which estimate it is.

use crate::common;

use common::rng;
use imu_lsq::{EarthRateKnowledge, GyroBiasOptions, InputKind, Setup, Warning, gyro_bias};
use imu_model::{EARTH_RATE_RADPS, SensorKind, StaticPose};
use nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector3};
use rand_chacha::ChaCha12Rng;
use rand_distr::{Distribution, Normal};

pub(crate) const LAT_DEG: f64 = 35.7025;
/// The specific force of a still pose, m/s^2 (what `EarthRateKnowledge` takes by default).
pub(crate) const G_MPS2: f64 = imu_model::STANDARD_GRAVITY_MPS2;

/// One still session: `k` random attitudes (uniform rotations, so random headings), the
/// gyroscope's samples `b + G a + R^T w_n + noise` (`a = g R^T z` the specific force) and
/// the accelerometer's "up" `R^T z`.
pub(crate) fn session(
    rng: &mut ChaCha12Rng,
    b: Vector3<f64>,
    g_sensitivity: &Matrix3<f64>,
    sigma: f64,
    samples: usize,
    k: usize,
) -> (Vec<StaticPose>, Vec<Option<Vector3<f64>>>) {
    let phi = LAT_DEG.to_radians();
    // East-north-up: Earth rate points north and up.
    let w_n = Vector3::new(0.0, phi.cos(), phi.sin()) * EARTH_RATE_RADPS;
    let nd = Normal::new(0.0, 1.0).unwrap();
    let noise = Normal::new(0.0, sigma).unwrap();
    let mut poses = Vec::new();
    let mut ups = Vec::new();
    for i in 0..k {
        // A uniform random rotation: a unit quaternion from four normal deviates.
        let r = UnitQuaternion::from_quaternion(Quaternion::new(
            nd.sample(rng),
            nd.sample(rng),
            nd.sample(rng),
            nd.sample(rng),
        ));
        let w_b = r.inverse() * w_n + g_sensitivity * (r.inverse() * Vector3::z() * G_MPS2);
        let s: Vec<Vector3<f64>> = (0..samples)
            .map(|_| {
                b + w_b + Vector3::new(noise.sample(rng), noise.sample(rng), noise.sample(rng))
            })
            .collect();
        poses.push(StaticPose::new(format!("pose {i}"), s));
        ups.push(Some(r.inverse() * Vector3::z()));
    }
    (poses, ups)
}

pub(crate) fn random_bias(rng: &mut ChaCha12Rng, times_earth_rate: f64) -> Vector3<f64> {
    let nd = Normal::new(0.0, 1.0).unwrap();
    let d = Vector3::new(nd.sample(rng), nd.sample(rng), nd.sample(rng)).normalize();
    d * times_earth_rate * EARTH_RATE_RADPS
}

#[test]
fn gyro_bias_always_comes_out_within_its_std() {
    let mut rng = rng(2026);
    let mut rows = Vec::new();
    for &times in &[0.0, 1.0, 10.0, 33.0, 100.0] {
        // Per-sample noise, rad/s: a navigation-grade gyroscope, a good MEMS one, phones.
        for &sigma in &[2e-5, 3e-4, 1.2e-3, 3e-3] {
            let mut z2 = 0.0;
            let mut worst: f64 = 0.0;
            let mut pose_means = 0;
            let runs = 20;
            for _ in 0..runs {
                let b = random_bias(&mut rng, times);
                let (poses, up) = session(&mut rng, b, &Matrix3::zeros(), sigma, 400, 23);
                let setup = Setup {
                    input: InputKind::Mean,
                    ..Setup::new(SensorKind::Gyroscope, EARTH_RATE_RADPS)
                };
                let know = EarthRateKnowledge {
                    latitude_deg: Some(LAT_DEG),
                    up,
                    ..Default::default()
                };
                let r = gyro_bias(&poses, &setup, &know, &GyroBiasOptions::default())
                    .unwrap_or_else(|e| panic!("bias {times} w_ie, noise {sigma}: {e}"));
                if std::env::var("GYRO_DEBUG").is_ok() {
                    println!(
                        "{times} {sigma} it {} sigma0 {:.3} err {:?} std {:?}",
                        r.iterations,
                        r.sigma0,
                        (r.calibration.b - b).as_slice(),
                        r.std
                    );
                }
                assert!(r.converged);
                let from_means = r.warnings.iter().any(|w| {
                    matches!(
                        w,
                        Warning::GyroBiasFromPoseMeans {
                            vertical_removed: true,
                            ..
                        }
                    )
                });
                pose_means += usize::from(from_means);
                for a in 0..3 {
                    let z = (r.calibration.b[a] - b[a]) / r.std[a];
                    z2 += z * z;
                    worst = worst.max(z.abs());
                }
            }
            let rms_z = (z2 / (3 * runs) as f64).sqrt();
            rows.push((times, sigma, pose_means, rms_z, worst, runs));
        }
    }
    println!("bias/w_ie  noise(rad/s)  from-means  rms-z  worst-z");
    for (t, s, m, z, w, _) in &rows {
        println!("{t:>8}  {s:>12.1e}  {m:>10}  {z:>5.2}  {w:>7.2}");
    }
    for (times, sigma, pose_means, rms_z, worst, runs) in rows {
        // The stated std is honest: standardised errors scatter by about 1.
        assert!(
            (0.6..1.5).contains(&rms_z),
            "bias {times} w_ie, noise {sigma}: RMS standardised error {rms_z:.2}"
        );
        assert!(
            worst < 4.5,
            "bias {times} w_ie, noise {sigma}: {worst:.1} std"
        );
        // Which estimate: the magnitude condition for the quiet gyroscope, the pose means
        // for the phones (400 samples of 1.2e-3 rad/s: a mean known to 6e-5 rad/s).
        if sigma <= 2e-5 {
            assert_eq!(pose_means, 0, "noise {sigma}");
        }
        if sigma >= 1.2e-3 {
            assert_eq!(pose_means, runs, "noise {sigma}");
        }
    }
}

/// Without the accelerometer's up or a latitude the whole of Earth rate is unresolved, and
/// the std says so (it is at least Earth rate over the square root of the poses).
#[test]
fn without_up_or_latitude_the_std_holds_all_of_earth_rate() {
    let mut rng = rng(7);
    let b = random_bias(&mut rng, 30.0);
    let (poses, up) = session(&mut rng, b, &Matrix3::zeros(), 1.2e-3, 400, 23);
    let setup = Setup::new(SensorKind::Gyroscope, EARTH_RATE_RADPS);
    for know in [
        EarthRateKnowledge {
            latitude_deg: None,
            up: up.clone(),
            ..Default::default()
        },
        EarthRateKnowledge {
            latitude_deg: Some(LAT_DEG),
            up: vec![None; up.len()],
            ..Default::default()
        },
    ] {
        let r = gyro_bias(&poses, &setup, &know, &GyroBiasOptions::default()).unwrap();
        assert!(r.warnings.iter().any(|w| matches!(
            w,
            Warning::GyroBiasFromPoseMeans {
                vertical_removed: false,
                unresolved_radps,
                ..
            } if (*unresolved_radps - EARTH_RATE_RADPS).abs() < 1e-12
        )));
        for a in 0..3 {
            assert!(r.std[a] > EARTH_RATE_RADPS / (3.0 * 23f64).sqrt());
            assert!((r.calibration.b[a] - b[a]).abs() < 4.0 * r.std[a]);
        }
    }
    // With both, the vertical part is removed and the std is smaller.
    let r = gyro_bias(
        &poses,
        &setup,
        &EarthRateKnowledge {
            latitude_deg: Some(LAT_DEG),
            up,
            ..Default::default()
        },
        &GyroBiasOptions::default(),
    )
    .unwrap();
    let with = r.std.iter().sum::<f64>();
    let r0 = gyro_bias(
        &poses,
        &setup,
        &EarthRateKnowledge {
            latitude_deg: None,
            up: vec![None; 23],
            ..Default::default()
        },
        &GyroBiasOptions::default(),
    )
    .unwrap();
    assert!(with < r0.std.iter().sum::<f64>());
}

/// Poses that share one heading (a phone turned over on a table): the horizontal Earth
/// rate is one systematic error, which the std (random headings) understates and sigma0
/// cannot reveal; the heading-free std covers it.
#[test]
fn the_heading_free_std_holds_when_every_pose_shares_one_heading() {
    let mut rng = rng(2029);
    let phi = LAT_DEG.to_radians();
    let w_n = Vector3::new(0.0, phi.cos(), phi.sin()) * EARTH_RATE_RADPS;
    let nd = Normal::new(0.0, 1.0).unwrap();
    let noise = Normal::new(0.0, 1.2e-3).unwrap();
    let runs = 200;
    let (mut z2, mut z2_free, mut worst_free) = (0.0, 0.0, 0.0_f64);
    for _ in 0..runs {
        let b = random_bias(&mut rng, 30.0);
        let heading = nd.sample(&mut rng) * 10.0;
        let (mut poses, mut up) = (Vec::new(), Vec::new());
        for i in 0..23 {
            let q = UnitQuaternion::from_quaternion(Quaternion::new(
                nd.sample(&mut rng),
                nd.sample(&mut rng),
                nd.sample(&mut rng),
                nd.sample(&mut rng),
            ));
            let (roll, pitch, _) = q.euler_angles();
            let r = UnitQuaternion::from_euler_angles(roll, pitch, heading);
            let w_b = r.inverse() * w_n;
            let s = (0..400)
                .map(|_| {
                    b + w_b
                        + Vector3::new(
                            noise.sample(&mut rng),
                            noise.sample(&mut rng),
                            noise.sample(&mut rng),
                        )
                })
                .collect();
            poses.push(StaticPose::new(format!("pose {i}"), s));
            up.push(Some(r.inverse() * Vector3::z()));
        }
        let setup = Setup {
            input: InputKind::Mean,
            ..Setup::new(SensorKind::Gyroscope, EARTH_RATE_RADPS)
        };
        let know = EarthRateKnowledge {
            latitude_deg: Some(LAT_DEG),
            up,
            ..Default::default()
        };
        let r = gyro_bias(&poses, &setup, &know, &GyroBiasOptions::default()).unwrap();
        assert_eq!(r.heading_free_std.len(), 3);
        for a in 0..3 {
            assert!(r.heading_free_std[a] >= r.std[a]);
            let e = r.calibration.b[a] - b[a];
            z2 += (e / r.std[a]).powi(2);
            let z = e / r.heading_free_std[a];
            z2_free += z * z;
            worst_free = worst_free.max(z.abs());
        }
    }
    let n = (3 * runs) as f64;
    let (rms, rms_free) = ((z2 / n).sqrt(), (z2_free / n).sqrt());
    println!("shared heading: RMS z {rms:.2} with the std, {rms_free:.2} heading-free");
    // The std (random headings) is too small here ...
    assert!(rms > 1.2, "RMS standardised error with the std {rms:.2}");
    // ... the heading-free std is not (it is a worst case: at most 1 within the band).
    let band = 4.0 / (2.0 * (n - 1.0)).sqrt();
    assert!(rms_free < 1.0 + band, "heading-free RMS z {rms_free:.2}");
    assert!(worst_free < 4.0, "heading-free worst z {worst_free:.2}");
}

/// Readings in raw counts: the note's figures are in counts; with the scale known Earth
/// rate's unresolved part is given in counts and rad/s (`w_ie cos(lat)` times the scale),
/// and with the scale unknown the note says that Earth rate in counts is unknown.
#[test]
fn counts_are_worded_as_counts() {
    let mut rng = rng(41);
    let scale = 4770.0;
    // A phone-grade gyroscope in counts: bias 30 counts, noise 2 counts per sample.
    let (poses, up) = session(
        &mut rng,
        Vector3::new(30.0, -12.0, 5.0),
        &Matrix3::zeros(),
        2.0,
        400,
        23,
    );
    let setup = Setup::new(SensorKind::Gyroscope, EARTH_RATE_RADPS);
    let note = |know: &EarthRateKnowledge| -> Warning {
        let r = gyro_bias(&poses, &setup, know, &GyroBiasOptions::default()).unwrap();
        r.warnings
            .into_iter()
            .find(|w| matches!(w, Warning::GyroBiasFromPoseMeans { .. }))
            .unwrap()
    };
    let known = EarthRateKnowledge {
        latitude_deg: Some(LAT_DEG),
        up: up.clone(),
        units_per_radps: scale,
        readings_in_counts: true,
        ..Default::default()
    };
    let w = note(&known);
    let horizontal = EARTH_RATE_RADPS * LAT_DEG.to_radians().cos();
    let text = w.to_string();
    assert!(
        text.contains(&format!(
            "{:.2e} counts ({horizontal:.2e} rad/s at 4770 counts per rad/s)",
            horizontal * scale
        )),
        "{text}"
    );
    let unknown = EarthRateKnowledge {
        latitude_deg: Some(LAT_DEG),
        up,
        readings_in_counts: true,
        ..Default::default()
    };
    let w = note(&unknown);
    assert!(
        matches!(
            w,
            Warning::GyroBiasFromPoseMeans {
                scale_unknown: true,
                vertical_removed: false,
                ..
            }
        ),
        "{w:?}"
    );
    let text = w.to_string();
    assert!(
        text.contains("raw counts of an unknown scale") && !text.contains("rad/s per axis"),
        "{text}"
    );
}
