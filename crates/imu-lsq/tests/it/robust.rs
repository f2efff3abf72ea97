//! Robust weights: a bumped pose and a tap inside a pose resisted, little cost on clean
//! data.

use crate::common;

use common::*;
use imu_lsq::{
    InputKind, LsqError, MpOptions, RlsOptions, Setup, SpsOptions, Warning, mp, rls, sps,
};
use imu_model::ErrorModel;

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
