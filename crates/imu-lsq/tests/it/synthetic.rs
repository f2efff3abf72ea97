//! Each method recovers a known synthetic truth within a few reported standard deviations,
//! and the reported standard deviations match the scatter over many seeds.

use crate::common;

use common::*;
use imu_lsq::{
    InputKind, LsqError, MpOptions, PARALLEL_MIN_OBSERVATIONS, RlsOptions, Setup, SpsOptions,
    Warning, mp, rls, sps,
};
use imu_model::{EARTH_RATE_RADPS, ErrorModel, SensorKind};

fn setup(model: ErrorModel, input: InputKind) -> Setup<'static> {
    let mut s = Setup::new(SensorKind::Accelerometer, G);
    s.model = model;
    s.input = input;
    s
}

/// Each estimate within the t-quantile (two-sided 1e-5) of its a-posteriori std; for MD,
/// whose weights are absolute (inverse covariances of the means), also within the normal
/// quantile of its a-priori std (`sigma0 = 1`).
fn assert_within(res: &imu_lsq::CalibrationResult, truth: &[f64]) {
    let k = t_quantile_1e5(res.redundancy);
    for (i, ((name, est, std), tru)) in res.named().into_iter().zip(truth).enumerate() {
        assert!(std > 0.0 && std.is_finite(), "{name}: std {std}");
        assert!(
            (est - tru).abs() <= k * std,
            "{} {} {name}: {est} vs truth {tru} ({:.2} std, limit {k})",
            res.method,
            res.input,
            (est - tru) / std
        );
        if res.input == InputKind::Mean {
            let prior_std = (res.covariance[(i, i)] / (res.sigma0 * res.sigma0)).sqrt();
            assert!(
                (est - tru).abs() <= Z_1E5 * prior_std,
                "{} md {name}: {est} vs truth {tru} ({:.2} a-priori std)",
                res.method,
                (est - tru) / prior_std
            );
        }
    }
}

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

/// The gyroscope truth of the rotation tests.
fn rotation_truth() -> imu_model::Calibration {
    imu_model::Calibration::from_params(
        ErrorModel::TwelveParam,
        &[
            2e-3, -1e-3, 5e-4, 1.012, 0.991, 1.004, 0.006, -0.012, 0.008, 0.004, -0.007, 0.011,
        ],
    )
    .unwrap()
}

/// 30 hand turns between 31 still attitudes, as the gyroscope of `truth` records them
/// (2e-3 rad/s noise, jittered 100 Hz), with each pose's gravity direction.
fn rotation_pairs(seed: u64, truth: &imu_model::Calibration) -> Vec<imu_lsq::RotationPair> {
    use imu_lsq::RotationPair;
    use imu_model::nalgebra::{Rotation3, Unit, Vector3};
    use rand_distr::{Distribution, Normal};
    let mut rng = rng(seed);
    let noise = Normal::new(0.0, 2e-3).unwrap();
    let jitter = Normal::new(0.0, 2e-4).unwrap();
    let mut att: Vec<Rotation3<f64>> = vec![Rotation3::identity()];
    for _ in 0..30 {
        let axis = Unit::new_normalize(random_directions(&mut rng, 1)[0]);
        let angle = uniform(&mut rng, 0.8, 2.5);
        let last = *att.last().unwrap();
        att.push(last * Rotation3::from_axis_angle(&axis, angle));
    }
    let up = Vector3::z();
    let mut pairs = Vec::new();
    for k in 0..att.len() - 1 {
        let rel = att[k].inverse() * att[k + 1];
        let (axis, angle) = rel.axis_angle().unwrap();
        let duration: f64 = 2.0;
        let (mut t, mut ts, mut samples) = (0.0_f64, Vec::new(), Vec::new());
        while t <= duration + 0.01 {
            let u = (t / duration).clamp(0.0, 1.0);
            let ds = 0.5 * std::f64::consts::PI * (std::f64::consts::PI * u).sin() / duration;
            let w = axis.into_inner() * angle * ds;
            let e = Vector3::new(
                noise.sample(&mut rng),
                noise.sample(&mut rng),
                noise.sample(&mut rng),
            );
            samples.push(truth.forward(&w) + e);
            ts.push((t * 1e9).round() as i64);
            t += 0.01 + jitter.sample(&mut rng);
        }
        pairs.push(RotationPair {
            before: att[k].inverse() * up,
            after: att[k + 1].inverse() * up,
            timestamps_ns: ts,
            samples,
        });
    }
    pairs
}

/// Rotation-based gyroscope calibration recovers a known full M within its stds.
#[test]
fn gyro_rotations_recover_scale_and_misalignment() {
    use imu_lsq::{RotationOptions, gyro_rotations};
    use imu_model::nalgebra::Matrix3;
    let truth = rotation_truth();
    let pairs = rotation_pairs(31, &truth);
    let res = gyro_rotations(
        &pairs,
        ErrorModel::TwelveParam,
        truth.b,
        Matrix3::identity() * 1e-12,
        Matrix3::identity(),
        &RotationOptions::default(),
    )
    .unwrap();
    let tp = truth.params(ErrorModel::TwelveParam).unwrap();
    let names = ErrorModel::TwelveParam.param_names();
    for (i, tv) in tp.iter().enumerate().skip(3) {
        let (est, sd) = (res.params[i], res.std[i]);
        assert!(sd > 0.0 && sd < 5e-3, "{i}: std {sd}");
        let k = t_quantile_1e5(res.redundancy);
        assert!(
            (est - tv).abs() < k * sd,
            "{}: {est} vs {tv} ({:.1} std)",
            names[i],
            (est - tv) / sd
        );
    }
    // Too few pairs, and a gap inside a motion, are clear errors.
    let err = gyro_rotations(
        &pairs[..3],
        ErrorModel::TwelveParam,
        truth.b,
        Matrix3::zeros(),
        Matrix3::identity(),
        &RotationOptions::default(),
    )
    .unwrap_err();
    assert!(matches!(err, LsqError::TooFewPoses { .. }), "{err}");
    let mut gap = pairs.clone();
    let p = &mut gap[4];
    p.timestamps_ns.drain(50..80);
    p.samples.drain(50..80);
    // A motion with a gap is left out, named, and the fit goes on from the rest.
    let with_gap = gyro_rotations(
        &gap,
        ErrorModel::TwelveParam,
        truth.b,
        Matrix3::zeros(),
        Matrix3::identity(),
        &RotationOptions::default(),
    )
    .unwrap();
    assert!(
        with_gap.warnings.iter().any(|w| matches!(
            w,
            Warning::PoseLeftOut { label, reason } if label == "motion 5" && reason.contains("a gap")
        )),
        "{:?}",
        with_gap.warnings
    );
    assert_eq!(with_gap.poses_used, res.poses_used - 1);
    for (i, tv) in tp.iter().enumerate().skip(3) {
        let k = t_quantile_1e5(with_gap.redundancy);
        assert!(
            (with_gap.params[i] - tv).abs() < k * with_gap.std[i],
            "{}",
            names[i]
        );
    }
    // An iteration stopped before the undamped step is small is reported as not
    // converged, never as a result.
    let stuck = gyro_rotations(
        &pairs,
        ErrorModel::TwelveParam,
        truth.b,
        Matrix3::zeros(),
        Matrix3::identity() * 1e-9,
        &RotationOptions {
            max_iterations: 2,
            ..RotationOptions::default()
        },
    );
    assert!(
        matches!(stuck, Err(LsqError::NotConverged { .. })),
        "{stuck:?}"
    );
}

/// One corrupted pose among 23 moves the robust MP estimate by less than its std, the
/// ordinary one by more, and the robust result names the pose.
#[test]
fn robust_mp_resists_one_bumped_pose() {
    use imu_lsq::Robust;
    for (input, kind) in [
        (InputKind::Mean, Robust::HUBER),
        (InputKind::Raw, Robust::HUBER),
        (InputKind::Mean, Robust::TUKEY),
        (InputKind::Raw, Robust::TUKEY),
    ] {
        let mut rng = rng(404);
        let truth = phone_truth(ErrorModel::NineParam);
        let dirs = random_directions(&mut rng, 23);
        let clean = poses(&mut rng, &truth, &dirs, G, 200, 0.01);
        let mut bad = clean.clone();
        // A bump: the phone sat on a crumb, 0.2 m/s^2 off along one axis.
        for s in &mut bad[9].samples {
            s.x += 0.2;
        }
        let s = setup(ErrorModel::NineParam, input);
        let mut robust = s;
        robust.robust = kind;
        let reference = mp(&clean, &s, &MpOptions::default()).unwrap();
        let plain = mp(&bad, &s, &MpOptions::default()).unwrap();
        let rob = mp(&bad, &robust, &MpOptions::default()).unwrap();
        let worst = |r: &imu_lsq::CalibrationResult| {
            r.params
                .iter()
                .zip(&reference.params)
                .zip(&r.std)
                .map(|((a, b), sd)| ((a - b) / sd).abs())
                .fold(0.0, f64::max)
        };
        assert!(
            worst(&rob) < 1.0,
            "{input}: robust moved {:.2} std",
            worst(&rob)
        );
        assert!(
            worst(&plain) > 1.0,
            "{input}: plain moved only {:.2} std",
            worst(&plain)
        );
        let named: Vec<&str> = rob
            .warnings
            .iter()
            .filter_map(|w| match w {
                Warning::OutlyingPose { label, .. } => Some(label.as_str()),
                _ => None,
            })
            .collect();
        assert_eq!(named, vec!["pose 9"], "{input}");
        // On clean data the robust option changes nothing that matters.
        let rob_clean = mp(&clean, &robust, &MpOptions::default()).unwrap();
        assert!(worst(&rob_clean) < 0.5, "{input}: {:.2}", worst(&rob_clean));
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

/// Long poses make MD cofactors tiny (1e-9); RLS must stay well conditioned: the same
/// estimate and stds as the batch SPS fit of the same means (a regression: a wrong
/// preconditioning once gave a std of 0 at 5000 samples and failed at 44000).
#[test]
fn rls_md_with_long_poses_matches_sps() {
    for n in [5000, 44_000] {
        let mut rng = rng(5);
        let truth = phone_truth(ErrorModel::NineParam);
        let p = sps_poses(&mut rng, &truth, 0.3, n, 0.012);
        let s = setup(ErrorModel::NineParam, InputKind::Mean);
        let r = rls(&p, &s, &RlsOptions::default()).unwrap();
        let q = sps(&p, &s, &SpsOptions::default()).unwrap();
        for i in 0..9 {
            assert!(r.std[i] > 0.0, "n {n} param {i}: std {}", r.std[i]);
            assert!(
                (r.std[i] / q.std[i] - 1.0).abs() < 0.15,
                "n {n} param {i}: {} vs {}",
                r.std[i],
                q.std[i]
            );
            assert!(
                (r.params[i] - q.params[i]).abs() < 0.2 * q.std[i],
                "n {n} param {i}"
            );
        }
    }
}

/// An undetected tap inside one pose (5 % of its samples, 1 m/s^2 off on two axes). With
/// Tukey's sample weights SPS, RLS and MP all stay within their std of the clean estimate,
/// for RD and MD, and the pose is named. On RD the tap pulls every ordinary method by more
/// than its std and Huber's bounded weights at least halve that. On MD the tap also
/// inflates the pose's covariance, which already down-weights it in the plain fit; Huber's
/// robust mean keeps a bias of about `e k s` but restores the small covariance, so on MD it
/// can be worse than plain (the reason the CLI's `--robust` uses Tukey).
#[test]
fn robust_methods_resist_a_tap_inside_a_pose() {
    use imu_lsq::Robust;
    let truth = phone_truth(ErrorModel::NineParam);
    let tap = |p: &mut imu_model::StaticPose| {
        let n = p.samples.len();
        for s in p.samples.iter_mut().skip(n / 2).take(n / 20) {
            s.x += 1.0;
            s.z -= 1.0;
        }
    };
    let mut rng = rng(505);
    let six = sps_poses(&mut rng, &truth, 0.0, 400, 0.01);
    let dirs = random_directions(&mut rng, 23);
    let many = poses(&mut rng, &truth, &dirs, G, 400, 0.01);
    type Fit =
        fn(&[imu_model::StaticPose], &Setup<'_>) -> Result<imu_lsq::CalibrationResult, LsqError>;
    let methods: [(&str, Fit, &Vec<imu_model::StaticPose>, usize); 3] = [
        ("sps", |p, s| sps(p, s, &SpsOptions::default()), &six, 2),
        ("rls", |p, s| rls(p, s, &RlsOptions::default()), &six, 2),
        ("mp", |p, s| mp(p, s, &MpOptions::default()), &many, 9),
    ];
    for (name, fit, clean, bad_index) in methods {
        for input in [InputKind::Mean, InputKind::Raw] {
            let mut bad = clean.clone();
            tap(&mut bad[bad_index]);
            let s = setup(ErrorModel::NineParam, input);
            let mut robust = s;
            robust.robust = Robust::TUKEY;
            let mut huber = s;
            huber.robust = Robust::HUBER;
            // Each estimator's pull: its estimate on the tapped poses against its own
            // estimate on the clean ones, in the clean plain fit's stds (what robustness
            // costs on clean data is `robust_costs_little_on_clean_data`'s business).
            let reference = fit(clean, &s).unwrap();
            let pull = |bad: &imu_lsq::CalibrationResult, good: &imu_lsq::CalibrationResult| {
                bad.params
                    .iter()
                    .zip(&good.params)
                    .zip(&reference.std)
                    .map(|((a, b), sd)| ((a - b) / sd).abs())
                    .fold(0.0, f64::max)
            };
            let plain = pull(&fit(&bad, &s).unwrap(), &reference);
            let rob = fit(&bad, &robust).unwrap();
            let tukey = pull(&rob, &fit(clean, &robust).unwrap());
            let hub = pull(&fit(&bad, &huber).unwrap(), &fit(clean, &huber).unwrap());
            if input == InputKind::Raw {
                assert!(
                    plain > 1.0,
                    "{name}/{input}: the tap moved plain only {:.2} std",
                    plain
                );
                assert!(
                    hub < 0.5 * plain,
                    "{name}/{input}: Huber {:.2} std vs plain {:.2}",
                    hub,
                    plain
                );
            }
            eprintln!(
                "{name}/{input}: plain {:.2}, Huber {:.2}, Tukey {:.2} std",
                plain, hub, tukey
            );
            assert!(tukey < 1.0, "{name}/{input}: robust moved {:.2} std", tukey);
            let named: Vec<&str> = rob
                .warnings
                .iter()
                .filter_map(|w| match w {
                    Warning::OutlyingSamples { label, .. } => Some(label.as_str()),
                    _ => None,
                })
                .collect();
            assert_eq!(named, vec![bad[bad_index].label.as_str()], "{name}/{input}");
        }
    }
}

/// What robustness costs on clean data, whether its stds are honest, and that it raises no
/// false alarms: over 60 seeds of
/// clean poses, the robust estimate's mean squared error (against the truth) is within 25 %
/// of the plain one's (efficiency above 80 %), and its reported stds match its scatter
/// (RMS standardised error 0.7-1.4), for MP on 23 pose means and SPS on six.
#[test]
fn robust_costs_little_on_clean_data() {
    use imu_lsq::Robust;
    let truth = phone_truth(ErrorModel::NineParam);
    let tp = truth.params(ErrorModel::NineParam).unwrap();
    for name in ["mp", "sps"] {
        let (mut mse_plain, mut mse_rob, mut z2, mut count) = (0.0, 0.0, 0.0, 0.0);
        for seed in 0..60 {
            let mut rng = rng(9000 + seed);
            let p = if name == "mp" {
                let dirs = random_directions(&mut rng, 23);
                poses(&mut rng, &truth, &dirs, G, 200, 0.01)
            } else {
                sps_poses(&mut rng, &truth, 0.0, 200, 0.01)
            };
            let s = setup(ErrorModel::NineParam, InputKind::Mean);
            let mut robust = s;
            robust.robust = Robust::TUKEY;
            let fit = |s: &Setup<'_>| match name {
                "mp" => mp(&p, s, &MpOptions::default()).unwrap(),
                _ => sps(&p, s, &SpsOptions::default()).unwrap(),
            };
            let (plain, rob) = (fit(&s), fit(&robust));
            // No false alarms on clean data.
            let named: Vec<&Warning> = rob
                .warnings
                .iter()
                .filter(|w| {
                    matches!(
                        w,
                        Warning::OutlyingPose { .. } | Warning::OutlyingSamples { .. }
                    )
                })
                .collect();
            assert!(named.is_empty(), "{name} seed {seed}: {named:?}");
            for (i, tv) in tp.iter().enumerate() {
                // Standardised by the plain fit's a-priori std (sigma0 = 1), the same scale
                // for both estimators.
                let sd = (plain.covariance[(i, i)] / plain.sigma0.powi(2)).sqrt();
                mse_plain += ((plain.params[i] - tv) / sd).powi(2);
                mse_rob += ((rob.params[i] - tv) / sd).powi(2);
                z2 += ((rob.params[i] - tv) / rob.std[i]).powi(2);
                count += 1.0;
            }
        }
        let ratio = mse_rob / mse_plain;
        let z = (z2 / count).sqrt();
        eprintln!("{name}: MSE robust / plain {ratio:.3}, RMS z {z:.3}");
        assert!(
            ratio < 1.25,
            "{name}: robust MSE {ratio:.3} x the plain one"
        );
        assert!((0.7..1.4).contains(&z), "{name}: robust RMS z {z:.3}");
    }
}

/// The Gauss-Helmert passes over the poses of an RD fit give the same result to the last
/// bit on one thread and on several (the sums are added up per pose, in pose order).
#[test]
fn mp_rd_is_bitwise_the_same_on_any_number_of_threads() {
    let mut rng = rng(606);
    let truth = phone_truth(ErrorModel::NineParam);
    let dirs = random_directions(&mut rng, 23);
    // A quarter more samples than the passes need before they use threads at all, so the
    // test keeps testing threads whatever the threshold is.
    let per_pose = (PARALLEL_MIN_OBSERVATIONS * 5 / 4).div_ceil(dirs.len());
    assert!(per_pose * dirs.len() > PARALLEL_MIN_OBSERVATIONS);
    let p = poses(&mut rng, &truth, &dirs, G, per_pose, 0.01);
    let s = setup(ErrorModel::NineParam, InputKind::Raw);
    let fit = |threads: usize| {
        let mut o = MpOptions::default();
        o.iteration.threads = threads;
        mp(&p, &s, &o).unwrap()
    };
    let one = fit(1);
    for threads in [2, 3, 7] {
        let many = fit(threads);
        assert!(
            one.params == many.params
                && one.std == many.std
                && one.sigma0.to_bits() == many.sigma0.to_bits(),
            "{threads} threads differ"
        );
    }
    assert_within(&one, &truth.params(ErrorModel::NineParam).unwrap());
}

/// The fit RMS of an MD fit (a vectorised pass, eight samples in lanes) against a plain
/// per-sample evaluation of `|M^-1 (l - B)| - r`, on poses whose lengths leave every
/// remainder of the lanes.
#[test]
fn mp_md_fit_rms_is_the_plain_per_sample_rms() {
    let mut rng = rng(607);
    let truth = phone_truth(ErrorModel::NineParam);
    let dirs = random_directions(&mut rng, 23);
    let mut p = poses(&mut rng, &truth, &dirs, G, 1000, 0.01);
    for (k, q) in p.iter_mut().enumerate() {
        q.samples.truncate(1000 - k % 8);
    }
    let one = mp(
        &p,
        &setup(ErrorModel::NineParam, InputKind::Mean),
        &MpOptions::default(),
    )
    .unwrap();
    // The fit RMS against a plain per-sample evaluation of |M^-1 (l - B)| - r.
    let c = one.calibration.corrector().unwrap();
    let (mut ss, mut n) = (0.0, 0usize);
    for q in &p {
        for l in &q.samples {
            ss += (c.correct(l).norm() - G).powi(2);
            n += 1;
        }
    }
    let plain = (ss / n as f64).sqrt();
    assert!(
        ((one.rmse_fit - plain) / plain).abs() < 1e-12,
        "{} vs {plain}",
        one.rmse_fit
    );
    assert_within(&one, &truth.params(ErrorModel::NineParam).unwrap());
}

/// SPS on samples runs on exact per-face sums; it must equal the adjustment with every
/// sample its own observation (built here from the public Gauss-Markov API), with and
/// without robust weights.
#[test]
fn sps_rd_equals_the_per_sample_adjustment() {
    use imu_lsq::{
        LinearObservations, ObservationBlock, RankPolicy, Robust, SampleWeights, Weight,
        gauss_markov,
    };
    use imu_model::{SpsFace, StaticPose};
    use nalgebra::Vector3;
    struct PerSample<'a> {
        model: ErrorModel,
        faces: Vec<(Vector3<f64>, &'a StaticPose, Option<SampleWeights>)>,
        sigma: f64,
    }
    impl LinearObservations for PerSample<'_> {
        fn unknowns(&self) -> usize {
            self.model.param_count()
        }
        fn for_each_block(&self, f: &mut dyn FnMut(ObservationBlock<'_>)) {
            let u = self.unknowns();
            for (a, pose, sw) in &self.faces {
                let mut design = vec![0.0; 3 * u];
                for r in 0..3 {
                    design[r * u + r] = 1.0;
                }
                for i in 3..u {
                    if let Some((r, c)) = ErrorModel::m_position(i) {
                        design[r * u + i] = a[c];
                    }
                }
                for s in &pose.samples {
                    let w = sw.as_ref().map_or(1.0, |sw| sw.weight(s)) / (self.sigma * self.sigma);
                    if w > 0.0 {
                        f(ObservationBlock {
                            design: &design,
                            values: s.as_slice(),
                            weight: Weight::Diagonal(&[w; 3]),
                        });
                    }
                }
            }
        }
    }
    let mut rng = rng(707);
    let truth = phone_truth(ErrorModel::TwelveParam);
    let mut six = sps_poses(&mut rng, &truth, 0.3, 500, 0.01);
    for s in six[3].samples.iter_mut().skip(100).take(25) {
        s.y += 0.8;
    }
    for robust in [Robust::None, Robust::TUKEY] {
        let mut s = setup(ErrorModel::TwelveParam, InputKind::Raw);
        s.robust = robust;
        s.sample_noise = Some(Vector3::repeat(0.01));
        let ours = sps(&six, &s, &SpsOptions::default()).unwrap();
        let faces = SpsFace::ALL
            .iter()
            .zip(&six)
            .map(|(f, p)| {
                let sw = (robust != Robust::None)
                    .then(|| SampleWeights::fit(&p.samples, robust).unwrap());
                (f.reference(G), p, sw)
            })
            .collect();
        let obs = PerSample {
            model: ErrorModel::TwelveParam,
            faces,
            sigma: 0.01,
        };
        let brute = gauss_markov(&obs, RankPolicy::Error, &[]).unwrap();
        let std = brute.std();
        for i in 0..12 {
            assert!(
                (ours.params[i] - brute.x[i]).abs() <= 1e-9 * std[i],
                "{robust:?} param {i}: {} vs {}",
                ours.params[i],
                brute.x[i]
            );
            assert!(
                (ours.std[i] / std[i] - 1.0).abs() < 1e-9,
                "{robust:?} std {i}"
            );
        }
        assert_eq!(ours.redundancy, brute.redundancy);
        assert!((ours.sigma0 / brute.sigma0_squared.sqrt() - 1.0).abs() < 1e-9);
    }
}

/// RLS on samples, one update per sample from a vague start, ends on the batch solution of
/// its inverse model `a = Q l - B'` (every sample its own observation, the public
/// Gauss-Markov API), carried to `(M, B) = (Q^-1, Q^-1 B')`: to 1e-9 relative.
#[test]
fn rls_rd_equals_the_batch_solution_of_its_model() {
    use imu_lsq::{LinearObservations, ObservationBlock, RankPolicy, Weight, gauss_markov};
    use imu_model::{Calibration, SpsFace, StaticPose};
    use nalgebra::{Matrix3, Vector3};
    struct Inverse<'a> {
        model: ErrorModel,
        faces: Vec<(Vector3<f64>, &'a StaticPose)>,
    }
    impl LinearObservations for Inverse<'_> {
        fn unknowns(&self) -> usize {
            self.model.param_count()
        }
        fn for_each_block(&self, f: &mut dyn FnMut(ObservationBlock<'_>)) {
            let u = self.unknowns();
            for (a, pose) in &self.faces {
                for l in &pose.samples {
                    let mut design = vec![0.0; 3 * u];
                    for r in 0..3 {
                        design[r * u + r] = -1.0;
                    }
                    for i in 3..u {
                        if let Some((r, c)) = ErrorModel::m_position(i) {
                            design[r * u + i] = l[c];
                        }
                    }
                    f(ObservationBlock {
                        design: &design,
                        values: a.as_slice(),
                        weight: Weight::Diagonal(&[1.0; 3]),
                    });
                }
            }
        }
    }
    let mut rng = rng(708);
    for model in [ErrorModel::NineParam, ErrorModel::TwelveParam] {
        let truth = phone_truth(model);
        let six = sps_poses(&mut rng, &truth, 0.3, 400, 0.01);
        let s = setup(model, InputKind::Raw);
        let ours = rls(&six, &s, &RlsOptions::default()).unwrap();
        let obs = Inverse {
            model,
            faces: SpsFace::ALL
                .iter()
                .zip(&six)
                .map(|(f, p)| (f.reference(G), p))
                .collect(),
        };
        let batch = gauss_markov(&obs, RankPolicy::Error, &[]).unwrap();
        let mut q = Matrix3::zeros();
        let mut bp = Vector3::zeros();
        for i in 0..model.param_count() {
            match ErrorModel::m_position(i) {
                None => bp[i] = batch.x[i],
                Some((r, c)) => q[(r, c)] = batch.x[i],
            }
        }
        let m = q.try_inverse().unwrap();
        let want = Calibration { m, b: m * bp }.params(model).unwrap();
        // The filter's vague prior (P0 = 1e8 in its scaled units) is the one difference:
        // against the data's information it moves the estimate by about 1e-8 of a std.
        for (i, w) in want.iter().enumerate() {
            assert!(
                (ours.params[i] - w).abs() <= 1e-9 * (1.0 + w.abs())
                    && (ours.params[i] - w).abs() <= 1e-7 * ours.std[i],
                "{model} param {i}: {} vs {w} (std {})",
                ours.params[i],
                ours.std[i]
            );
        }
    }
}

/// A face recorded twice is two observations of that face: SPS and RLS on RD use both,
/// which for unit-weighted samples is exactly the fit with the two poses' samples pooled
/// into one (the normal equations are the same), and the result names both poses.
#[test]
fn a_face_recorded_twice_is_used_twice() {
    let mut rng = rng(41);
    let truth = phone_truth(ErrorModel::NineParam);
    let mut faces = sps_poses(&mut rng, &truth, 0.0, 200, 0.01);
    let again = common::pose(
        &mut rng,
        "X up again".into(),
        &truth,
        &imu_model::SpsFace::XUp.direction(),
        G,
        150,
        0.01,
    );
    let mut pooled = faces.clone();
    let mut samples = pooled[0].samples.clone();
    samples.extend_from_slice(&again.samples);
    pooled[0] = imu_model::StaticPose::new(pooled[0].label.clone(), samples);
    faces.push(again);
    let s = setup(ErrorModel::NineParam, InputKind::Raw);
    let both = sps(&faces, &s, &SpsOptions::default()).unwrap();
    let one = sps(&pooled, &s, &SpsOptions::default()).unwrap();
    for (a, b) in both.params.iter().zip(&one.params) {
        assert!((a - b).abs() < 1e-10, "{a} vs {b}");
    }
    assert_eq!(both.faces.len(), 7);
    assert!(both.warnings.iter().any(|w| matches!(
        w,
        Warning::DuplicateFace { again, .. } if again == "X up again"
    )));
    let both = rls(&faces, &s, &RlsOptions::default()).unwrap();
    let one = rls(&pooled, &s, &RlsOptions::default()).unwrap();
    for (a, b) in both.params.iter().zip(&one.params) {
        assert!((a - b).abs() < 1e-8, "{a} vs {b}");
    }
}

/// SPS names a face tilted off level (and no levelled one), and when a sensor has the upper
/// misalignment the 9-parameter model lacks, says that 12 parameters fit markedly better.
#[test]
fn sps_names_tilted_faces_and_a_missing_upper_misalignment() {
    use imu_model::nalgebra::{Rotation3, Vector3};
    let mut rng = rng(5);
    let truth = phone_truth(ErrorModel::NineParam);
    let mut faces = sps_poses(&mut rng, &truth, 0.0, 300, 0.01);
    // Z up tilted by 6 degrees about x.
    let d = Rotation3::from_euler_angles(6f64.to_radians(), 0.0, 0.0) * Vector3::z();
    faces[4] = common::pose(&mut rng, "tilted".into(), &truth, &d, G, 300, 0.01);
    let r = sps(
        &faces,
        &setup(ErrorModel::NineParam, InputKind::Mean),
        &SpsOptions::default(),
    )
    .unwrap();
    let tilted: Vec<(&String, f64)> = r
        .warnings
        .iter()
        .filter_map(|w| match w {
            Warning::FaceOffLevel {
                label, tilt_deg, ..
            } => Some((label, *tilt_deg)),
            _ => None,
        })
        .collect();
    assert_eq!(tilted.len(), 1, "{tilted:?}");
    assert_eq!(tilted[0].0, "tilted");
    // Misalignment (up to 2 degrees here) adds to or takes from the tilt.
    assert!((tilted[0].1 - 6.0).abs() < 2.5, "{tilted:?}");
    // An upper misalignment (mxy = -0.0148, as a real six-face session had).
    let t12 = imu_model::Calibration::from_params(
        ErrorModel::TwelveParam,
        &[
            0.0957, -0.0638, 0.1122, 0.9816, 0.9722, 1.0074, 0.0114, 0.0298, -0.0239, -0.0148, 0.0,
            0.0,
        ],
    )
    .unwrap();
    let faces = sps_poses(&mut rng, &t12, 0.0, 300, 0.01);
    let nine = sps(
        &faces,
        &setup(ErrorModel::NineParam, InputKind::Mean),
        &SpsOptions::default(),
    )
    .unwrap();
    assert!(
        nine.warnings
            .iter()
            .any(|w| matches!(w, Warning::TwelveParamFitsBetter { .. })),
        "{:?}",
        nine.warnings
    );
    // A sensor the 9-parameter model describes: no such advice.
    let faces = sps_poses(&mut rng, &truth, 0.0, 300, 0.01);
    let clean = sps(
        &faces,
        &setup(ErrorModel::NineParam, InputKind::Mean),
        &SpsOptions::default(),
    )
    .unwrap();
    assert!(!clean.warnings.iter().any(|w| matches!(
        w,
        Warning::TwelveParamFitsBetter { .. } | Warning::FaceOffLevel { .. }
    )));
}

/// The rotation method's stds are honest: over 40 sessions the scatter of each scale and
/// misalignment estimate is its mean reported std within four sampling errors (one std too
/// large 50 times, as a bound from above alone allowed, or too small, fails).
#[test]
fn gyro_rotations_stds_match_their_monte_carlo_scatter() {
    use imu_lsq::{RotationOptions, gyro_rotations};
    use imu_model::nalgebra::Matrix3;
    let truth = rotation_truth();
    let seeds = 40;
    let mut est = vec![Vec::new(); 12];
    let mut rep = vec![Vec::new(); 12];
    for seed in 0..seeds {
        let pairs = rotation_pairs(500 + seed, &truth);
        let r = gyro_rotations(
            &pairs,
            ErrorModel::TwelveParam,
            truth.b,
            Matrix3::identity() * 1e-12,
            Matrix3::identity(),
            &RotationOptions::default(),
        )
        .unwrap();
        for i in 3..12 {
            est[i].push(r.params[i]);
            rep[i].push(r.std[i]);
        }
    }
    let n = seeds as f64;
    let half = 4.0 / (2.0 * (n - 1.0)).sqrt();
    for i in 3..12 {
        let mean = est[i].iter().sum::<f64>() / n;
        let sd = (est[i].iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
        let reported = (rep[i].iter().map(|s| s * s).sum::<f64>() / n).sqrt();
        let ratio = sd / reported;
        assert!(
            (1.0 - half..=1.0 + half).contains(&ratio),
            "{}: scatter {sd:.3e} vs std {reported:.3e} (ratio {ratio:.2})",
            ErrorModel::TwelveParam.param_names()[i]
        );
    }
}

/// Baarda's reliability figures of MP on pose means: the redundancy numbers add up to the
/// redundancy (the trace identity), clean poses' w-tests scatter as a standard normal, and a
/// pose bumped by three times its minimal detectable bias fails the test and is named.
#[test]
fn mp_reliability_figures() {
    let truth = phone_truth(ErrorModel::NineParam);
    let s = setup(ErrorModel::NineParam, InputKind::Mean);
    let (mut w2, mut n) = (0.0, 0usize);
    for seed in 0..20 {
        let mut rng = rng(700 + seed);
        let dirs = random_directions(&mut rng, 23);
        let p = poses(&mut rng, &truth, &dirs, G, 200, 0.01);
        let r = mp(&p, &s, &MpOptions::default()).unwrap();
        assert_eq!(r.reliability.len(), 23);
        let sum: f64 = r.reliability.iter().map(|x| x.redundancy).sum();
        // Up to the weak prior that holds unobservable directions (its share here: 1e-5).
        assert!(
            (sum - r.redundancy as f64).abs() < 1e-4,
            "{sum} vs {}",
            r.redundancy
        );
        for x in &r.reliability {
            assert!((0.0..=1.0).contains(&x.redundancy));
            w2 += x.w * x.w;
            n += 1;
        }
    }
    let rms_w = (w2 / n as f64).sqrt();
    assert!((0.85..1.15).contains(&rms_w), "RMS w {rms_w}");
    // Bump pose 7 along its own direction by three MDBs.
    let mut rng = rng(701);
    let dirs = random_directions(&mut rng, 23);
    let mut p = poses(&mut rng, &truth, &dirs, G, 200, 0.01);
    let clean = mp(&p, &s, &MpOptions::default()).unwrap();
    let mdb = clean.reliability[7].mdb;
    let shift = dirs[7] * 3.0 * mdb;
    let label = p[7].label.clone();
    let bumped: Vec<_> = p[7].samples.iter().map(|v| v + shift).collect();
    p[7] = imu_model::StaticPose::new(label.clone(), bumped);
    let r = mp(&p, &s, &MpOptions::default()).unwrap();
    assert!(r.reliability[7].w.abs() > imu_lsq::W_TEST_CRITICAL);
    assert!(r.warnings.iter().any(|w| matches!(
        w,
        Warning::PoseFailsWTest { label: l, .. } if *l == label
    )));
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

/// SPS on MD reports each face's redundancy (adding up to the redundancy, 18 - 9) and names
/// a face whose mean was moved sideways, where the other faces check it.
#[test]
fn sps_face_reliability() {
    use imu_model::nalgebra::Vector3;
    let truth = phone_truth(ErrorModel::NineParam);
    let mut rng = rng(77);
    let mut faces = sps_poses(&mut rng, &truth, 0.0, 300, 0.01);
    let s = setup(ErrorModel::NineParam, InputKind::Mean);
    let clean = sps(&faces, &s, &SpsOptions::default()).unwrap();
    assert_eq!(clean.reliability.len(), 6);
    let sum: f64 = clean.reliability.iter().map(|r| r.redundancy).sum();
    assert!((sum - clean.redundancy as f64).abs() < 1e-6, "{sum}");
    assert!(
        !clean
            .warnings
            .iter()
            .any(|w| matches!(w, Warning::PoseFailsWTest { .. }))
    );
    // X up moved by 0.2 m/s^2 along y: the y components of the six faces hold three
    // unknowns (by, myx, sy), so the other faces see it.
    let label = faces[0].label.clone();
    let moved: Vec<_> = faces[0]
        .samples
        .iter()
        .map(|v| v + Vector3::new(0.0, 0.2, 0.0))
        .collect();
    faces[0] = imu_model::StaticPose::new(label.clone(), moved);
    let r = sps(&faces, &s, &SpsOptions::default()).unwrap();
    assert!(
        r.warnings.iter().any(|w| matches!(
            w,
            Warning::PoseFailsWTest { label: l, .. } if *l == label
        )),
        "{:?}",
        r.reliability
    );
}
