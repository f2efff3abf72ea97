//! The gyroscope's rotation method on simulated turns: scale and misalignment recovered,
//! and stds that match the Monte Carlo scatter.

use crate::common;

use common::*;
use imu_lsq::{LsqError, Warning};
use imu_model::ErrorModel;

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
