//! The planner's predicted stds against the scatter of real MP fits on simulated sessions of
//! the planned design (Monte Carlo: the independent truth for a covariance).

use crate::common;
use common::*;
use imu_lsq::{DesignCriterion, InputKind, MpOptions, Setup, greedy_design, mp};
use imu_model::{ErrorModel, SensorKind};
use nalgebra::{DMatrix, Matrix3, Vector3};

fn cube() -> Vec<Vector3<f64>> {
    let mut d = Vec::new();
    for x in -1i32..=1 {
        for y in -1i32..=1 {
            for z in -1i32..=1 {
                if (x, y, z) != (0, 0, 0) {
                    d.push(Vector3::new(x as f64, y as f64, z as f64).normalize());
                }
            }
        }
    }
    d
}

#[test]
fn predicted_std_is_the_scatter_of_mp_on_the_planned_design() {
    let (sigma, per_pose, runs) = (0.01, 200usize, 300usize);
    // Nine parameters: the twelve-parameter model's rotation is not observable from
    // magnitudes, which the planner reports as stds that stay at the prior's scale.
    for model in [ErrorModel::NineParam] {
        let truth = phone_truth(model);
        let u = model.param_count();
        let cands = cube();
        let mean_cov = Matrix3::identity() * (sigma * sigma / per_pose as f64);
        let plan = greedy_design(
            model,
            &truth,
            G,
            &mean_cov,
            &DMatrix::zeros(u, u),
            &cands,
            u + 6,
            &DesignCriterion::DOptimal,
            |_| false,
        )
        .unwrap();
        let dirs: Vec<Vector3<f64>> = plan.iter().map(|s| cands[s.candidate]).collect();
        let predicted = &plan.last().unwrap().std;
        let want = truth.params(model).unwrap();
        let mut rng = rng(2020);
        let mut s = Setup::new(SensorKind::Accelerometer, G);
        s.model = model;
        s.input = InputKind::Mean;
        let mut sum2 = vec![0.0; u];
        let mut reported = vec![0.0; u];
        for _ in 0..runs {
            let p = poses(&mut rng, &truth, &dirs, G, per_pose, sigma);
            let r = mp(&p, &s, &MpOptions::default()).unwrap();
            for i in 0..u {
                sum2[i] += (r.params[i] - want[i]).powi(2);
                // The a-priori part: the stated std is max(1, sigma0) times it.
                reported[i] += r.std[i] / r.sigma0.max(1.0) / runs as f64;
            }
        }
        for i in 0..u {
            let observed = (sum2[i] / runs as f64).sqrt();
            let ratio = observed / predicted[i];
            // 300 runs: the observed std is within 4 % (1 sigma) of the true one.
            assert!(
                (0.8..1.25).contains(&ratio),
                "{model} param {i}: observed {observed:.3e}, predicted {:.3e}",
                predicted[i]
            );
            // MP's own a-priori std (from the sample covariances) agrees with the prediction.
            assert!(
                (reported[i] / predicted[i] - 1.0).abs() < 0.1,
                "{model} param {i}: reported {:.3e}, predicted {:.3e}",
                reported[i],
                predicted[i]
            );
        }
    }
}

/// A D-optimal design from scratch is never worse than the six faces plus corners users
/// record by habit, pose for pose, in the determinant it maximises; and with targets the
/// design stops at the first pose that meets them all.
#[test]
fn greedy_designs_beat_a_fixed_recipe_and_stop_at_their_targets() {
    let model = ErrorModel::NineParam;
    let truth = phone_truth(model);
    let cands = cube();
    let c = Matrix3::identity() * 1e-6;
    let zero = DMatrix::zeros(9, 9);
    let plan = greedy_design(
        model,
        &truth,
        G,
        &c,
        &zero,
        &cands,
        14,
        &DesignCriterion::DOptimal,
        |_| false,
    )
    .unwrap();
    let info = |dirs: &[Vector3<f64>]| {
        dirs.iter().fold(DMatrix::<f64>::zeros(9, 9), |n, d| {
            n + imu_lsq::pose_information(model, &truth, G, d, &c).unwrap()
        })
    };
    let planned: Vec<Vector3<f64>> = plan.iter().map(|s| cands[s.candidate]).collect();
    // The habit: six faces, then corners.
    let habit: Vec<Vector3<f64>> = cands
        .iter()
        .filter(|d| d.iter().filter(|v| v.abs() > 0.1).count() != 2)
        .copied()
        .take(14)
        .collect();
    assert_eq!(habit.len(), 14);
    let logdet = |n: DMatrix<f64>| {
        n.cholesky()
            .unwrap()
            .l()
            .diagonal()
            .iter()
            .map(|v| 2.0 * v.ln())
            .sum::<f64>()
    };
    assert!(logdet(info(&planned)) >= logdet(info(&habit)) - 1e-9);
    // Targets of 1.2x the D-optimal design's final stds: met, and the design stops there.
    let targets: Vec<f64> = plan.last().unwrap().std.iter().map(|s| 1.2 * s).collect();
    let t2 = targets.clone();
    let t3 = targets.clone();
    let worst = greedy_design(
        model,
        &truth,
        G,
        &c,
        &zero,
        &cands,
        40,
        &DesignCriterion::WorstStd(targets),
        move |s| s.iter().zip(&t2).all(|(a, b)| a <= b),
    )
    .unwrap();
    let last = &worst.last().unwrap().std;
    assert!(last.iter().zip(&t3).all(|(a, b)| a <= b));
    if worst.len() > 1 {
        let before = &worst[worst.len() - 2].std;
        assert!(before.iter().zip(&t3).any(|(a, b)| a > b));
    }
    assert!(worst.len() < 40);
}

/// The turn planner for the rotation method: its predicted stds against the scatter of
/// `gyro_rotations` on simulated sessions of the planned turns (each pose's up direction
/// from a noisy accelerometer mean, the gyroscope's samples noisy), and its design against
/// turns about the vertical with the device lying flat (z up), which teach the 9-parameter
/// model nothing (about a vertical x or y they do inform misalignments: the doctest of
/// `turn_information`).
#[test]
fn predicted_turn_std_is_the_scatter_of_the_rotation_method() {
    use imu_lsq::{RotationOptions, RotationPair, Turn, TurnNoise, greedy_turns, gyro_rotations};
    use rand_distr::{Distribution, Normal};
    let model = ErrorModel::NineParam;
    let (accel_std, samples, gyro_std, rate) = (0.01, 500usize, 0.003, 100.0);
    let noise = TurnNoise::new(accel_std, samples, G, gyro_std, rate);
    let plan = greedy_turns(
        model,
        &Matrix3::identity(),
        &Vector3::z(),
        10,
        &noise,
        &DesignCriterion::DOptimal,
        |_| false,
    )
    .unwrap();
    let predicted = &plan.last().unwrap().std;
    // The simulated gyroscope: scale and misalignment of a phone's.
    #[rustfmt::skip]
    let m = Matrix3::new(
        1.012, 0.0, 0.0,
        0.006, 0.991, 0.0,
        -0.012, 0.008, 1.004,
    );
    let truth = [
        m[(0, 0)],
        m[(1, 1)],
        m[(2, 2)],
        m[(1, 0)],
        m[(2, 0)],
        m[(2, 1)],
    ];
    let runs = 200;
    let dir_noise = Normal::new(0.0, noise.direction_variance.sqrt()).unwrap();
    let gyro_noise = Normal::new(0.0, gyro_std).unwrap();
    let mut est = vec![Vec::new(); 6];
    for run in 0..runs {
        let mut rng = rng(9000 + run);
        let mut ups = vec![Vector3::z()];
        for s in &plan {
            ups.push(s.turn.up_after());
        }
        let measured: Vec<Vector3<f64>> = ups
            .iter()
            .map(|u| {
                let e = Vector3::new(
                    dir_noise.sample(&mut rng),
                    dir_noise.sample(&mut rng),
                    dir_noise.sample(&mut rng),
                );
                (u + e).normalize()
            })
            .collect();
        let pairs: Vec<RotationPair> = plan
            .iter()
            .enumerate()
            .map(|(k, s)| {
                let Turn {
                    axis, angle_rad, ..
                } = &s.turn;
                let duration = angle_rad.abs() / noise.turn_rate_radps;
                let n = (duration * rate).ceil() as usize + 1;
                let w = axis * angle_rad.signum() * noise.turn_rate_radps;
                let dt = duration / (n - 1) as f64;
                RotationPair {
                    before: measured[k],
                    after: measured[k + 1],
                    timestamps_ns: (0..n)
                        .map(|i| (i as f64 * dt * 1e9).round() as i64)
                        .collect(),
                    samples: (0..n)
                        .map(|_| {
                            m * w
                                + Vector3::new(
                                    gyro_noise.sample(&mut rng),
                                    gyro_noise.sample(&mut rng),
                                    gyro_noise.sample(&mut rng),
                                )
                        })
                        .collect(),
                }
            })
            .collect();
        let r = gyro_rotations(
            &pairs,
            model,
            Vector3::zeros(),
            Matrix3::identity() * 1e-12,
            Matrix3::identity(),
            &RotationOptions::default(),
        )
        .unwrap();
        for (e, p) in est.iter_mut().zip(&r.params[3..]) {
            e.push(*p);
        }
    }
    let n = runs as f64;
    for i in 0..6 {
        let mean = est[i].iter().sum::<f64>() / n;
        let sd = (est[i].iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
        let ratio = sd / predicted[i];
        let name = model.param_names()[3 + i];
        // The sampling error of a std from 200 runs is 5 %: 4 of those either side.
        let half = 4.0 / (2.0 * (n - 1.0)).sqrt();
        assert!(
            (1.0 - half..=1.0 + half).contains(&ratio),
            "{name}: scatter {sd:.3e}, predicted {:.3e} (ratio {ratio:.2})",
            predicted[i]
        );
        assert!(
            (mean - truth[i]).abs() < 4.0 * sd / n.sqrt(),
            "{name}: mean {mean} vs truth {}",
            truth[i]
        );
    }
    // Every step's predicted std is the one after all turns so far: non-increasing.
    for w in plan.windows(2) {
        assert!(
            w[1].std
                .iter()
                .zip(&w[0].std)
                .all(|(a, b)| *a <= *b * (1.0 + 1e-9))
        );
    }
    // Lying flat and turned about the vertical only, nothing is learnt (the prior's std).
    let about_up: Vec<Turn> = (0..10)
        .map(|_| Turn {
            up_before: Vector3::z(),
            axis: Vector3::z(),
            angle_rad: std::f64::consts::FRAC_PI_2,
        })
        .collect();
    let mut info = DMatrix::<f64>::zeros(6, 6);
    for t in &about_up {
        info += imu_lsq::turn_information(model, &Matrix3::identity(), t, &noise).unwrap();
    }
    let flat = imu_lsq::predicted_std(&info, 1.0).unwrap();
    assert!(flat.iter().all(|s| *s > 0.99), "{flat:?}");
}
