//! Bad input gives typed errors with clear messages, never a panic or a NaN.

use crate::common;

use common::*;
use imu_lsq::{
    InputKind, LsqError, MpOptions, RlsOptions, Setup, SpsOptions, Warning, mp, rls, sps,
};
use imu_model::{ErrorModel, SensorKind, SpsFace, StaticPose};
use nalgebra::Vector3;

#[test]
fn nan_sample_is_reported_with_pose_and_index() {
    let mut rng = rng(1);
    let truth = phone_truth(ErrorModel::NineParam);
    let mut p = poses(&mut rng, &truth, &cube_attitudes(), G, 10, 0.01);
    p[4].samples[7] = Vector3::new(0.0, f64::NAN, 9.8);
    let err = mp(
        &p,
        &Setup::new(SensorKind::Accelerometer, G),
        &MpOptions::default(),
    )
    .unwrap_err();
    assert!(
        matches!(&err, LsqError::NonFiniteSample { label, index: 7, .. } if label == "pose 4"),
        "{err}"
    );
    assert!(err.to_string().contains("pose `pose 4` sample 7"));
}

#[test]
fn constant_pose_in_md_is_an_error_not_an_infinite_weight() {
    let mut rng = rng(2);
    let truth = phone_truth(ErrorModel::NineParam);
    let mut p = poses(&mut rng, &truth, &cube_attitudes(), G, 10, 0.01);
    let stuck = p[3].samples[0];
    p[3].samples = vec![stuck; 10];
    let err = mp(
        &p,
        &Setup::new(SensorKind::Accelerometer, G),
        &MpOptions::default(),
    )
    .unwrap_err();
    assert!(
        matches!(&err, LsqError::DegeneratePose { label } if label == "pose 3"),
        "{err}"
    );
    // RD does not need the covariance and runs.
    let mut s = Setup::new(SensorKind::Accelerometer, G);
    s.input = InputKind::Raw;
    assert!(mp(&p, &s, &MpOptions::default()).is_ok());
}

#[test]
fn one_stuck_axis_is_regularised_with_a_warning() {
    let mut rng = rng(3);
    let truth = phone_truth(ErrorModel::NineParam);
    let dirs = cube_attitudes();
    let mut p = poses(&mut rng, &truth, &dirs, G, 10, 0.01);
    // The stuck axis is the one gravity lies along in pose 13 (screen up): there it is the
    // whole of the pose's condition.
    assert_eq!(dirs[13], Vector3::z());
    let z = p[13].samples[0].z;
    for s in &mut p[13].samples {
        s.z = z;
    }
    let res = mp(
        &p,
        &Setup::new(SensorKind::Accelerometer, G),
        &MpOptions::default(),
    )
    .unwrap();
    assert!(
        res.warnings
            .iter()
            .any(|w| matches!(w, Warning::CovarianceRegularised { label } if label == "pose 13"))
    );
    // The stuck axis must not turn one reading into a near-infinite weight: the weights stay
    // honest (the global test accepts sigma0) and the estimate lies within its a-priori
    // stds of the truth, as with a healthy pose. (The stated stds are scaled by sigma0, so
    // a dishonest weight would widen them: they are no measure here.)
    let test = res.variance_test.expect("MD weights are absolute");
    assert!(
        test.p_value > 1e-3 && test.p_value_lower > 1e-3,
        "sigma0 {}: the regularised pose's weight is not honest ({test:?})",
        res.sigma0
    );
    let truth = truth.params(ErrorModel::NineParam).unwrap();
    for (i, ((name, est, _), tru)) in res.named().into_iter().zip(&truth).enumerate() {
        let prior_std = (res.covariance[(i, i)] / (res.sigma0 * res.sigma0)).sqrt();
        assert!(
            (est - tru).abs() <= Z_1E5 * prior_std,
            "{name}: {est} vs truth {tru} ({:.2} a-priori std)",
            (est - tru) / prior_std
        );
    }
}

#[test]
fn empty_pose_and_bad_reference() {
    let p = vec![StaticPose::new("empty", vec![])];
    let err = sps(
        &p,
        &Setup::new(SensorKind::Accelerometer, G),
        &SpsOptions::default(),
    )
    .unwrap_err();
    assert!(err.to_string().contains("`empty` has no samples"), "{err}");
    let p = vec![StaticPose::new("a", vec![Vector3::x()])];
    let err = mp(
        &p,
        &Setup::new(SensorKind::Accelerometer, -1.0),
        &MpOptions::default(),
    )
    .unwrap_err();
    assert!(matches!(err, LsqError::InvalidOption(_)), "{err}");
}

#[test]
fn sps_leaves_out_corners_and_names_missing_faces() {
    let mut rng = rng(4);
    let truth = phone_truth(ErrorModel::NineParam);
    let mut p = sps_poses(&mut rng, &truth, 0.0, 20, 0.01);
    p.push(pose(
        &mut rng,
        "corner".into(),
        &truth,
        &Vector3::new(1.0, 1.0, 1.0).normalize(),
        G,
        20,
        0.01,
    ));
    let res = sps(
        &p,
        &Setup::new(SensorKind::Accelerometer, G),
        &SpsOptions::default(),
    )
    .unwrap();
    assert!(
        res.warnings
            .iter()
            .any(|w| matches!(w, Warning::PoseLeftOut { label, .. } if label == "corner"))
    );
    assert_eq!(res.poses_used, 6);
    p.remove(SpsFace::YDown as usize);
    let err = rls(
        &p,
        &Setup::new(SensorKind::Accelerometer, G),
        &RlsOptions::default(),
    )
    .unwrap_err();
    assert_eq!(
        err,
        LsqError::MissingFaces {
            missing: vec![SpsFace::YDown]
        }
    );
}

#[test]
fn gyro_raw_samples_below_their_noise_are_refused_with_the_reason() {
    let mut rng = rng(6);
    let truth =
        imu_model::Calibration::from_params(ErrorModel::BiasOnly, &[1e-4, -1e-4, 5e-5]).unwrap();
    let dirs = random_directions(&mut rng, 12);
    let p = poses(
        &mut rng,
        &truth,
        &dirs,
        imu_model::EARTH_RATE_RADPS,
        300,
        4e-4,
    );
    let mut s = Setup::new(SensorKind::Gyroscope, imu_model::EARTH_RATE_RADPS);
    s.input = InputKind::Raw;
    let err = mp(&p, &s, &MpOptions::default()).unwrap_err();
    assert!(matches!(err, LsqError::NoiseAboveReference { .. }), "{err}");
    assert!(err.to_string().contains("use mean-data (MD) input"));
    s.input = InputKind::Mean;
    assert!(mp(&p, &s, &MpOptions::default()).is_ok());
}

/// With robust weights too, bad poses give the same typed errors: a NaN sample names its
/// pose and index (every method), a constant pose in MD is degenerate, a one-sample pose
/// does not panic, and a bad threshold is an invalid option.
#[test]
fn robust_weights_keep_the_errors_typed() {
    use imu_lsq::Robust;
    let mut rng = rng(12);
    let truth = phone_truth(ErrorModel::NineParam);
    let mut six = sps_poses(&mut rng, &truth, 0.0, 50, 0.01);
    six[2].samples[7] = Vector3::new(f64::NAN, 0.0, 9.8);
    let mut cube = poses(&mut rng, &truth, &cube_attitudes(), G, 50, 0.01);
    cube[4].samples[7] = Vector3::new(0.0, f64::INFINITY, 9.8);
    for input in [InputKind::Raw, InputKind::Mean] {
        let mut s = Setup::new(SensorKind::Accelerometer, G);
        s.input = input;
        s.robust = Robust::TUKEY;
        for err in [
            sps(&six, &s, &SpsOptions::default()).unwrap_err(),
            rls(&six, &s, &RlsOptions::default()).unwrap_err(),
        ] {
            assert!(
                matches!(&err, LsqError::NonFiniteSample { index: 7, .. }),
                "{input}: {err}"
            );
        }
        let err = mp(&cube, &s, &MpOptions::default()).unwrap_err();
        assert!(
            matches!(&err, LsqError::NonFiniteSample { label, index: 7, .. } if label == "pose 4"),
            "{input}: {err}"
        );
    }
    let mut s = Setup::new(SensorKind::Accelerometer, G);
    s.robust = Robust::TUKEY;
    let mut stuck = poses(&mut rng, &truth, &cube_attitudes(), G, 10, 0.01);
    stuck[3].samples = vec![stuck[3].samples[0]; 10];
    let err = mp(&stuck, &s, &MpOptions::default()).unwrap_err();
    assert!(
        matches!(&err, LsqError::DegeneratePose { label } if label == "pose 3"),
        "{err}"
    );
    let mut single = poses(&mut rng, &truth, &cube_attitudes(), G, 10, 0.01);
    single[1].samples.truncate(1);
    s.input = InputKind::Raw;
    assert!(mp(&single, &s, &MpOptions::default()).is_ok());
    s.robust = Robust::Huber { k: 0.0 };
    let err = mp(&single, &s, &MpOptions::default()).unwrap_err();
    assert!(matches!(err, LsqError::InvalidOption(_)), "{err}");
}

/// As many pose means as unknowns: no redundancy, refused with the reason (not a
/// non-finite covariance); one pose more fits, and the samples of the same nine
/// poses fit too (their redundancy is in the samples).
#[test]
fn exactly_as_many_pose_means_as_unknowns_is_refused_by_name() {
    let mut rng = rng(11);
    let truth = phone_truth(ErrorModel::NineParam);
    let dirs = random_directions(&mut rng, 10);
    let p = poses(&mut rng, &truth, &dirs, G, 200, 0.01);
    let s = Setup::new(SensorKind::Accelerometer, G);
    let err = mp(&p[..9], &s, &MpOptions::default()).unwrap_err();
    assert!(
        matches!(
            err,
            LsqError::NoRedundancy {
                poses: 9,
                unknowns: 9
            }
        ),
        "{err}"
    );
    assert!(
        err.to_string()
            .contains("record at least one more attitude")
    );
    let ten = mp(&p, &s, &MpOptions::default()).unwrap();
    assert_eq!(ten.redundancy, 1);
    let mut raw = Setup::new(SensorKind::Accelerometer, G);
    raw.input = InputKind::Raw;
    assert!(mp(&p[..9], &raw, &MpOptions::default()).is_ok());
}
