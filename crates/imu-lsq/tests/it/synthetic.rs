//! Each method recovers a known synthetic truth within a few reported standard deviations,
//! and the reported standard deviations match the scatter over many seeds.

use crate::common;

use common::*;
use imu_lsq::{
    InputKind, LsqError, MpOptions, RlsOptions, Setup, SpsOptions, Warning, mp, rls, sps,
};
use imu_model::{EARTH_RATE_RADPS, ErrorModel, SensorKind};

#[test]
fn mp_recovers_truth_for_every_model_and_input() {
    for model in [ErrorModel::BiasOnly, ErrorModel::NineParam] {
        for input in [InputKind::Raw, InputKind::Mean] {
            let mut rng = rng(11);
            let truth = phone_truth(model);
            let mut dirs = random_directions(&mut rng, 23);
            dirs.extend(cube_attitudes().into_iter().take(6));
            let p = poses(&mut rng, &truth, &dirs, G, 200, 0.01);
            let check_dirs = random_directions(&mut rng, 5);
            let check = poses(&mut rng, &truth, &check_dirs, G, 200, 0.01);
            let mut s = setup(model, input);
            s.check_poses = &check;
            let res = mp(&p, &s, &MpOptions::default()).unwrap();
            assert!(
                res.converged && res.iterations < 15,
                "{} iterations",
                res.iterations
            );
            assert_within(&res, &truth.params(model).unwrap());
            assert_eq!(res.poses_used, 29);
            assert_eq!(res.samples_used, 29 * 200);
            // |a| - g for white noise of 0.01 per axis has an RMS of about 0.01.
            let rc = res.rmse_check.unwrap();
            assert!((rc - 0.01).abs() < 0.0015, "rmse_check {rc}");
            assert!(
                (res.rmse_fit - 0.01).abs() < 0.0015,
                "rmse_fit {}",
                res.rmse_fit
            );
            if input == InputKind::Raw {
                assert!(
                    (res.sigma0 - 0.01).abs() < 0.001,
                    "RD sigma0 {} should be the noise",
                    res.sigma0
                );
            }
        }
    }
}

#[test]
fn sps_and_rls_recover_truth_when_levelled() {
    for model in [ErrorModel::NineParam, ErrorModel::TwelveParam] {
        for input in [InputKind::Raw, InputKind::Mean] {
            let mut rng = rng(5);
            let truth = phone_truth(model);
            let p = sps_poses(&mut rng, &truth, 0.0, 300, 0.01);
            let s = setup(model, input);
            let res = sps(&p, &s, &SpsOptions::default()).unwrap();
            assert_within(&res, &truth.params(model).unwrap());
            assert_eq!(res.faces.len(), 6);
            let res = rls(&p, &s, &RlsOptions::default()).unwrap();
            assert_within(&res, &truth.params(model).unwrap());
        }
    }
}

#[test]
fn levelling_error_hurts_sps_but_not_mp() {
    // The study's finding: SPS depends on levelling, MP does not.
    let mut rng = rng(99);
    let truth = phone_truth(ErrorModel::NineParam);
    let tilted = sps_poses(&mut rng, &truth, 2.0, 300, 0.01);
    let s = setup(ErrorModel::NineParam, InputKind::Mean);
    let res_sps = sps(&tilted, &s, &SpsOptions::default()).unwrap();
    let err_sps = (res_sps.calibration.m - truth.m).abs().max();
    let mut dirs = cube_attitudes();
    dirs.truncate(18);
    let p = poses(&mut rng, &truth, &dirs, G, 300, 0.01);
    let res_mp = mp(&p, &s, &MpOptions::default()).unwrap();
    let err_mp = (res_mp.calibration.m - truth.m).abs().max();
    assert!(err_sps > 5.0 * err_mp, "SPS error {err_sps} vs MP {err_mp}");
}

/// Monte Carlo: observed scatter / reported std within four of its sampling standard
/// errors of 1 (`1 / sqrt(2 (n - 1))` for `n` seeds: 0.8-1.2 at 200) for every parameter,
/// so that stds 28 % too small (sigma0 over n instead of the redundancy) fail.
fn monte_carlo(method: &str, input: InputKind, seeds: u64, samples: usize) {
    let model = ErrorModel::NineParam;
    let truth = phone_truth(model);
    let u = model.param_count();
    let mut est: Vec<Vec<f64>> = vec![Vec::new(); u];
    let mut rep: Vec<Vec<f64>> = vec![Vec::new(); u];
    for seed in 0..seeds {
        let mut rng = rng(1000 + seed);
        let s = setup(model, input);
        let res = match method {
            "mp" => {
                let dirs = random_directions(&mut rng, 23);
                let p = poses(&mut rng, &truth, &dirs, G, samples, 0.01);
                mp(&p, &s, &MpOptions::default()).unwrap()
            }
            "sps" => sps(
                &sps_poses(&mut rng, &truth, 0.0, samples, 0.01),
                &s,
                &SpsOptions::default(),
            )
            .unwrap(),
            _ => rls(
                &sps_poses(&mut rng, &truth, 0.0, samples, 0.01),
                &s,
                &RlsOptions::default(),
            )
            .unwrap(),
        };
        for i in 0..u {
            est[i].push(res.params[i]);
            rep[i].push(res.std[i]);
        }
    }
    for i in 0..u {
        let n = est[i].len() as f64;
        let mean = est[i].iter().sum::<f64>() / n;
        let sd = (est[i].iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
        let reported = (rep[i].iter().map(|s| s * s).sum::<f64>() / n).sqrt();
        let ratio = sd / reported;
        let half = 4.0 / (2.0 * (n - 1.0)).sqrt();
        assert!(
            (1.0 - half..=1.0 + half).contains(&ratio),
            "{method} {input} {}: observed {sd:.3e} vs reported {reported:.3e} (ratio {ratio:.2})",
            model.param_names()[i]
        );
    }
}

/// With absolute weights the stated stds never shrink below the a-priori ones by chance.
/// Over `sessions` simulated sessions with few degrees of freedom, the RMS over sessions of
/// `(estimate - truth) / stated std` lies within four sampling errors of 1 for every
/// parameter. (Scaled by a sigma0 below 1 as well, the RMS is 1.73 at 3 degrees of freedom
/// and 1.22 at 6: the stds of 14 % and 4 % of sessions halved or worse.)
fn standardised_errors_rms(method: &str, sessions: u64) {
    let model = if method == "sps" {
        ErrorModel::TwelveParam
    } else {
        ErrorModel::NineParam
    };
    let truth = phone_truth(model);
    let want = truth.params(model).unwrap();
    let u = model.param_count();
    let mut sum_z2 = vec![0.0; u];
    let mut redundancy = 0;
    for seed in 0..sessions {
        let mut rng = rng(7000 + seed);
        let s = setup(model, InputKind::Mean);
        let res = if method == "sps" {
            sps(
                &sps_poses(&mut rng, &truth, 0.0, 50, 0.01),
                &s,
                &SpsOptions::default(),
            )
            .unwrap()
        } else {
            let dirs = random_directions(&mut rng, 12);
            mp(
                &poses(&mut rng, &truth, &dirs, G, 100, 0.01),
                &s,
                &MpOptions::default(),
            )
            .unwrap()
        };
        redundancy = res.redundancy;
        for i in 0..u {
            sum_z2[i] += ((res.params[i] - want[i]) / res.std[i]).powi(2);
        }
    }
    assert_eq!(redundancy, if method == "sps" { 6 } else { 3 });
    let n = sessions as f64;
    let half = 4.0 / (2.0 * (n - 1.0)).sqrt();
    for (name, z2) in model.param_names().iter().zip(&sum_z2) {
        let rms = (z2 / n).sqrt();
        assert!(
            (1.0 - half..=1.0 + half).contains(&rms),
            "{method} md {name}: RMS standardised error {rms:.3} over {sessions} sessions of {redundancy} degrees of freedom (limit 1 +- {half:.3})"
        );
    }
}

#[test]
fn mp_md_stds_hold_at_three_degrees_of_freedom() {
    standardised_errors_rms("mp", 400);
}

#[test]
fn sps_md_stds_hold_at_six_degrees_of_freedom() {
    standardised_errors_rms("sps", 600);
}

#[test]
fn monte_carlo_mp_md() {
    monte_carlo("mp", InputKind::Mean, 200, 100);
}

#[test]
fn monte_carlo_mp_rd() {
    monte_carlo("mp", InputKind::Raw, 100, 50);
}

#[test]
fn monte_carlo_sps_md() {
    monte_carlo("sps", InputKind::Mean, 200, 100);
}

#[test]
fn monte_carlo_rls_rd() {
    monte_carlo("rls", InputKind::Raw, 150, 50);
}

#[test]
fn twelve_parameter_mp_shows_the_unobservable_rotation() {
    let mut rng = rng(3);
    let truth = phone_truth(ErrorModel::NineParam);
    let dirs = random_directions(&mut rng, 23);
    let p = poses(&mut rng, &truth, &dirs, G, 200, 0.01);
    let s = setup(ErrorModel::TwelveParam, InputKind::Mean);
    let res = mp(&p, &s, &MpOptions::default()).unwrap();
    let unobs: Vec<&Warning> = res
        .warnings
        .iter()
        .filter(|w| matches!(w, Warning::Unobservable { .. }))
        .collect();
    assert_eq!(unobs.len(), 3, "{:?}", res.warnings);
    let names = ErrorModel::TwelveParam.param_names();
    let idx = |n: &str| names.iter().position(|x| *x == n).unwrap();
    for (a, b) in [("mxy", "myx"), ("mxz", "mzx"), ("myz", "mzy")] {
        let rho = res.correlation[(idx(a), idx(b))];
        assert!(rho.abs() > 0.99, "{a}/{b}: rho {rho}");
    }
    // The magnitudes are still fitted as well as by the nine-parameter model.
    let s9 = setup(ErrorModel::NineParam, InputKind::Mean);
    let res9 = mp(&p, &s9, &MpOptions::default()).unwrap();
    assert!(
        (res.rmse_fit - res9.rmse_fit).abs() < 1e-4,
        "{} vs {}",
        res.rmse_fit,
        res9.rmse_fit
    );
    // Refusing the prior gives the rank error with the combinations named.
    let mut strict = MpOptions::default();
    strict.iteration.rank_policy = imu_lsq::RankPolicy::Error;
    match mp(&p, &s, &strict).unwrap_err() {
        LsqError::RankDeficient {
            rank,
            unknowns,
            combinations,
        } => {
            assert_eq!((rank, unknowns), (9, 12));
            assert_eq!(combinations.len(), 3);
        }
        e => panic!("unexpected {e}"),
    }
}

#[test]
fn eight_poses_are_too_few_for_nine_parameters() {
    let mut rng = rng(8);
    let truth = phone_truth(ErrorModel::NineParam);
    let dirs = random_directions(&mut rng, 8);
    let p = poses(&mut rng, &truth, &dirs, G, 50, 0.01);
    let err = mp(
        &p,
        &setup(ErrorModel::NineParam, InputKind::Mean),
        &MpOptions::default(),
    )
    .unwrap_err();
    assert_eq!(
        err,
        LsqError::TooFewPoses {
            needed: 9,
            got: 8,
            distinct: false
        }
    );
    // Twelve poses but only six distinct attitudes (each recorded twice).
    let mut dirs: Vec<_> = cube_attitudes().into_iter().take(6).collect();
    dirs.extend(dirs.clone());
    let p = poses(&mut rng, &truth, &dirs, G, 50, 0.01);
    let err = mp(
        &p,
        &setup(ErrorModel::NineParam, InputKind::Raw),
        &MpOptions::default(),
    )
    .unwrap_err();
    assert!(
        matches!(
            err,
            LsqError::TooFewPoses {
                needed: 9,
                distinct: true,
                ..
            }
        ),
        "{err}"
    );
}

#[test]
fn mp_converges_from_raw_counts() {
    // Xsens-like raw counts: 33000 counts of bias, 415 counts per m/s^2, 3 counts of noise.
    let mut rng = rng(21);
    let truth = imu_model::Calibration::from_params(
        ErrorModel::NineParam,
        &[
            33124.2, 33275.2, 32364.4, 414.48, 412.10, 414.54, 1.463, 3.723, 8.831,
        ],
    )
    .unwrap();
    let dirs = random_directions(&mut rng, 30);
    let p = poses(&mut rng, &truth, &dirs, 9.81744, 100, 3.0);
    for input in [InputKind::Raw, InputKind::Mean] {
        let mut s = setup(ErrorModel::NineParam, input);
        s.reference_magnitude = 9.81744;
        let res = mp(&p, &s, &MpOptions::default()).unwrap();
        assert_within(&res, &truth.params(ErrorModel::NineParam).unwrap());
    }
}

#[test]
fn gyroscope_bias_from_earth_rate() {
    let mut rng = rng(77);
    let truth =
        imu_model::Calibration::from_params(ErrorModel::BiasOnly, &[1.066e-4, -1.33e-4, 5.49e-5])
            .unwrap();
    let dirs = random_directions(&mut rng, 23);
    // A good MEMS gyro: 2e-5 rad/s noise per sample; MD averages it down.
    let p = poses(&mut rng, &truth, &dirs, EARTH_RATE_RADPS, 2000, 2e-5);
    let mut s = Setup::new(SensorKind::Gyroscope, EARTH_RATE_RADPS);
    s.input = InputKind::Mean;
    let res = mp(&p, &s, &MpOptions::default()).unwrap();
    assert_within(&res, &truth.params(ErrorModel::BiasOnly).unwrap());
    // Asking for nine parameters is allowed, but warned about.
    s.model = ErrorModel::NineParam;
    let p9 = poses(
        &mut rng,
        &phone_truth(ErrorModel::NineParam).map_bias(|_| 1e-4),
        &dirs,
        EARTH_RATE_RADPS,
        2000,
        2e-5,
    );
    let res = mp(&p9, &s, &MpOptions::default()).expect("a result, with its warning");
    assert!(
        res.warnings
            .iter()
            .any(|w| matches!(w, Warning::GyroScaleUnobservable { .. })),
        "{:?}",
        res.warnings
    );
}

trait MapBias {
    fn map_bias(self, f: impl Fn(f64) -> f64) -> Self;
}

impl MapBias for imu_model::Calibration {
    fn map_bias(mut self, f: impl Fn(f64) -> f64) -> Self {
        self.b = self.b.map(f);
        self
    }
}

/// The chi-square test of sigma0 flags the levelling error SPS cannot see, and passes MP.
#[test]
fn variance_test_flags_misfit() {
    let mut rng = rng(77);
    let truth = phone_truth(ErrorModel::NineParam);
    let s = setup(ErrorModel::NineParam, InputKind::Mean);
    let tilted = sps_poses(&mut rng, &truth, 2.0, 300, 0.01);
    let r = sps(&tilted, &s, &SpsOptions::default()).unwrap();
    let t = r.variance_test.expect("MD has absolute weights");
    assert!(t.p_value < 1e-6, "p {}", t.p_value);
    assert!(
        r.warnings
            .iter()
            .any(|w| matches!(w, Warning::ModelMisfit { .. }))
    );
    let dirs = random_directions(&mut rng, 23);
    let p = poses(&mut rng, &truth, &dirs, G, 300, 0.01);
    let r = mp(&p, &s, &MpOptions::default()).unwrap();
    let t = r.variance_test.unwrap();
    assert_eq!(t.dof, 14);
    assert!(t.p_value > 1e-3, "p {}", t.p_value);
    assert!(
        !r.warnings
            .iter()
            .any(|w| matches!(w, Warning::ModelMisfit { .. }))
    );
    // Unit weights (RD) have no absolute scale to test.
    let mut rd = s;
    rd.input = InputKind::Raw;
    assert!(
        mp(&p, &rd, &MpOptions::default())
            .unwrap()
            .variance_test
            .is_none()
    );
}

/// Given the sample noise, RD's weights are absolute: sigma0 near 1, the same stds as unit
/// weights (the scale cancels), and a chi-square test.
#[test]
fn sample_noise_makes_rd_weights_absolute() {
    use imu_model::nalgebra::Vector3;
    let mut rng = rng(12);
    let truth = phone_truth(ErrorModel::NineParam);
    let dirs = random_directions(&mut rng, 23);
    let p = poses(&mut rng, &truth, &dirs, G, 300, 0.01);
    let mut s = setup(ErrorModel::NineParam, InputKind::Raw);
    let unit = mp(&p, &s, &MpOptions::default()).unwrap();
    assert!(unit.variance_test.is_none());
    s.sample_noise = Some(Vector3::repeat(0.01));
    let abs = mp(&p, &s, &MpOptions::default()).unwrap();
    assert!((abs.sigma0 - 1.0).abs() < 0.05, "sigma0 {}", abs.sigma0);
    for (a, b) in abs.std.iter().zip(&unit.std) {
        assert!((a / b - 1.0).abs() < 1e-6, "{a} vs {b}");
    }
    let t = abs.variance_test.expect("absolute weights are tested");
    assert!(t.p_value > 1e-3, "p {}", t.p_value);
    // SPS and RLS, levelled: the same.
    let faces = sps_poses(&mut rng, &truth, 0.0, 300, 0.01);
    for r in [
        sps(&faces, &s, &SpsOptions::default()).unwrap(),
        rls(&faces, &s, &RlsOptions::default()).unwrap(),
    ] {
        assert!(
            (r.sigma0 - 1.0).abs() < 0.05,
            "{}: sigma0 {}",
            r.method,
            r.sigma0
        );
    }
    // A sample noise given three times too large: sigma0 near 1/3, flagged by the lower
    // tail of the test (the upper tail alone never fired), and neither tail when right.
    s.sample_noise = Some(Vector3::repeat(0.03));
    let pessimistic = mp(&p, &s, &MpOptions::default()).unwrap();
    assert!((pessimistic.sigma0 - 1.0 / 3.0).abs() < 0.02);
    let lower = |r: &imu_lsq::CalibrationResult| {
        r.warnings
            .iter()
            .any(|w| matches!(w, Warning::WeightsTooPessimistic { .. }))
    };
    let misfit = |r: &imu_lsq::CalibrationResult| {
        r.warnings
            .iter()
            .any(|w| matches!(w, Warning::ModelMisfit { .. }))
    };
    assert!(lower(&pessimistic) && !misfit(&pessimistic));
    assert!(!lower(&abs) && !misfit(&abs));
    s.sample_noise = Some(Vector3::new(0.01, 0.0, 0.01));
    assert!(matches!(
        mp(&p, &s, &MpOptions::default()),
        Err(LsqError::InvalidOption(_))
    ));
}

/// A real sensor's bias wanders between poses (bias instability): the sample covariance
/// over n then claims pose means far more precise than they are, sigma0 is far above 1 and
/// the test rejects good data. With the covariance of each mean given (here its true value,
/// white noise over n plus the pose-to-pose bias scatter), sigma0 is near 1 again and the
/// stds are honest.
#[test]
fn md_with_known_mean_covariances_survives_bias_instability() {
    use imu_model::nalgebra::{Matrix3, Vector3};
    use rand_distr::{Distribution, Normal};
    let truth = phone_truth(ErrorModel::NineParam);
    let (sigma, n, drift) = (0.01, 400, 2e-3);
    let s = setup(ErrorModel::NineParam, InputKind::Mean);
    let (mut z2, mut cnt, mut plain_s0, mut given_s0) = (0.0, 0usize, 0.0, 0.0);
    let seeds = 30;
    for seed in 0..seeds {
        let mut rng = rng(900 + seed);
        let dirs = random_directions(&mut rng, 23);
        let jump = Normal::new(0.0, drift).unwrap();
        let p: Vec<imu_model::StaticPose> = poses(&mut rng, &truth, &dirs, G, n, sigma)
            .into_iter()
            .map(|p| {
                let d = Vector3::new(
                    jump.sample(&mut rng),
                    jump.sample(&mut rng),
                    jump.sample(&mut rng),
                );
                let samples = p.samples.iter().map(|v| v + d).collect();
                imu_model::StaticPose::new(p.label, samples)
            })
            .collect();
        let plain = mp(&p, &s, &MpOptions::default()).unwrap();
        plain_s0 += plain.sigma0 / seeds as f64;
        assert!(
            plain
                .warnings
                .iter()
                .any(|w| matches!(w, Warning::ModelMisfit { .. }))
        );
        let known = Matrix3::identity() * (sigma * sigma / n as f64 + drift * drift);
        let given: Vec<_> = p
            .into_iter()
            .map(|p| p.with_mean_covariance(known))
            .collect();
        let r = mp(&given, &s, &MpOptions::default()).unwrap();
        given_s0 += r.sigma0 / seeds as f64;
        let t = truth.params(ErrorModel::NineParam).unwrap();
        for (i, ti) in t.iter().enumerate() {
            // Standardised by the a-priori std (sigma0 = 1): the weights are now right.
            let sd = (r.covariance[(i, i)] / r.sigma0.powi(2)).sqrt();
            let z = (r.params[i] - ti) / sd;
            z2 += z * z;
            cnt += 1;
        }
    }
    assert!(plain_s0 > 3.0, "sigma0 with sample covariances {plain_s0}");
    assert!(
        (0.85..1.15).contains(&given_s0),
        "sigma0 with given covariances {given_s0}"
    );
    let rms_z = (z2 / cnt as f64).sqrt();
    assert!((0.8..1.25).contains(&rms_z), "RMS z {rms_z}");
}
