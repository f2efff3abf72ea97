//! Synthetic ground truth for the crate-level tests: phone-sized error parameters, poses in
//! known attitudes, white noise.

#![allow(dead_code)]

use imu_model::{Calibration, ErrorModel, SpsFace, StaticPose};
use nalgebra::{Rotation3, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha12Rng;
use rand_distr::{Distribution, Normal};

pub const G: f64 = 9.794263;

pub fn rng(seed: u64) -> ChaCha12Rng {
    ChaCha12Rng::seed_from_u64(seed)
}

/// Phone-sized truth (biases ~0.1 m/s^2, scale 0.97-1.01, misalignment +-0.03).
pub fn phone_truth(model: ErrorModel) -> Calibration {
    let p = [
        0.0957, -0.0638, 0.1122, 0.9816, 0.9722, 1.0074, 0.0114, 0.0298, -0.0239, -0.0121, 0.0187,
        0.0093,
    ];
    Calibration::from_params(model, &p[..model.param_count()]).unwrap()
}

/// The 26 attitudes of a cube: 6 faces, 12 edges, 8 corners (unit directions of `up`).
pub fn cube_attitudes() -> Vec<Vector3<f64>> {
    let mut v = Vec::new();
    for x in -1..=1 {
        for y in -1..=1 {
            for z in -1..=1 {
                if (x, y, z) != (0, 0, 0) {
                    v.push(Vector3::new(x as f64, y as f64, z as f64).normalize());
                }
            }
        }
    }
    v
}

/// `n` random unit directions, uniform on the sphere.
pub fn random_directions(rng: &mut ChaCha12Rng, n: usize) -> Vec<Vector3<f64>> {
    let nd = Normal::new(0.0, 1.0).unwrap();
    (0..n)
        .map(|_| Vector3::new(nd.sample(rng), nd.sample(rng), nd.sample(rng)).normalize())
        .collect()
}

/// A static pose: `samples` outputs of `truth` for the true value `dir * r`, with white
/// noise of std `sigma` per axis.
pub fn pose(
    rng: &mut ChaCha12Rng,
    label: String,
    truth: &Calibration,
    dir: &Vector3<f64>,
    r: f64,
    samples: usize,
    sigma: f64,
) -> StaticPose {
    let nd = Normal::new(0.0, sigma).unwrap();
    let l = truth.forward(&(dir * r));
    let s = (0..samples)
        .map(|_| l + Vector3::new(nd.sample(rng), nd.sample(rng), nd.sample(rng)))
        .collect();
    StaticPose::new(label, s)
}

pub fn poses(
    rng: &mut ChaCha12Rng,
    truth: &Calibration,
    dirs: &[Vector3<f64>],
    r: f64,
    samples: usize,
    sigma: f64,
) -> Vec<StaticPose> {
    dirs.iter()
        .enumerate()
        .map(|(i, d)| pose(rng, format!("pose {i}"), truth, d, r, samples, sigma))
        .collect()
}

/// The six table-2 faces, each tilted by a random levelling error of `level_deg` (std).
pub fn sps_poses(
    rng: &mut ChaCha12Rng,
    truth: &Calibration,
    level_deg: f64,
    samples: usize,
    sigma: f64,
) -> Vec<StaticPose> {
    let tilt = Normal::new(0.0, level_deg.to_radians().max(1e-300)).unwrap();
    SpsFace::ALL
        .iter()
        .map(|f| {
            let rot = Rotation3::from_euler_angles(tilt.sample(rng), tilt.sample(rng), 0.0);
            let d = if level_deg > 0.0 {
                rot * f.direction()
            } else {
                f.direction()
            };
            pose(rng, f.to_string(), truth, &d, G, samples, sigma)
        })
        .collect()
}

/// Draws a value in [lo, hi).
pub fn uniform(rng: &mut ChaCha12Rng, lo: f64, hi: f64) -> f64 {
    rng.random_range(lo..hi)
}

/// Two-sided 1e-5 quantile of Student's t with `r` degrees of freedom: how many a-posteriori
/// standard deviations an estimate may be from the truth when `sigma0` is estimated from `r`
/// redundant observations. Values from `scipy.stats.t.ppf(1 - 0.5e-5, r)`; between table
/// entries the smaller `r` (the larger, conservative quantile) is used. The normal limit is
/// 4.417.
pub fn t_quantile_1e5(r: usize) -> f64 {
    const TABLE: [(usize, f64); 18] = [
        (3, 60.4),
        (4, 27.77),
        (5, 17.9),
        (6, 13.56),
        (7, 11.21),
        (8, 9.78),
        (9, 8.83),
        (10, 8.15),
        (12, 7.26),
        (14, 6.71),
        (15, 6.5),
        (20, 5.85),
        (25, 5.51),
        (30, 5.3),
        (40, 5.05),
        (60, 4.82),
        (100, 4.65),
        (1000, 4.44),
    ];
    TABLE
        .iter()
        .rev()
        .find(|(n, _)| *n <= r)
        .map(|t| t.1)
        .unwrap_or(f64::INFINITY)
}

/// Normal two-sided 1e-5 quantile.
pub const Z_1E5: f64 = 4.417;

/// An accelerometer setup at `G` with this model and input.
pub fn setup(model: ErrorModel, input: imu_lsq::InputKind) -> imu_lsq::Setup<'static> {
    let mut s = imu_lsq::Setup::new(imu_model::SensorKind::Accelerometer, G);
    s.model = model;
    s.input = input;
    s
}

/// Each estimate within the t-quantile (two-sided 1e-5) of its a-posteriori std; for MD,
/// whose weights are absolute (inverse covariances of the means), also within the normal
/// quantile of its a-priori std (`sigma0 = 1`).
pub fn assert_within(res: &imu_lsq::CalibrationResult, truth: &[f64]) {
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
        if res.input == imu_lsq::InputKind::Mean {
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
