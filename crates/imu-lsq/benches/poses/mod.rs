//! The synthetic poses of the estimator benches and of `examples/mp_repeat.rs`: the
//! 9-parameter phone of the tests, its true readings of given directions at local gravity
//! plus uniform noise of 0.035 m/s^2 peak to peak, from a deterministic generator (no RNG
//! crate, the same poses on every machine).

use imu_model::{Calibration, ErrorModel, StaticPose};
use nalgebra::Vector3;

/// Local gravity of the poses, m/s^2.
pub const G: f64 = 9.794263;

/// Deterministic pseudo-noise (a 64-bit LCG) in [-0.5, 0.5).
pub struct Lcg(pub u64);

impl Lcg {
    /// The next value.
    pub fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 11) as f64 / (1u64 << 53) as f64) - 0.5
    }
}

/// The sensor's true calibration (9 parameters).
pub fn truth() -> Calibration {
    Calibration::from_params(
        ErrorModel::NineParam,
        &[
            0.0957, -0.0638, 0.1122, 0.9816, 0.9722, 1.0074, 0.0114, 0.0298, -0.0239,
        ],
    )
    .expect("nine parameters")
}

/// A pose for each direction, `per_pose` noisy readings of it.
pub fn poses(dirs: &[Vector3<f64>], per_pose: usize, rng: &mut Lcg) -> Vec<StaticPose> {
    let t = truth();
    dirs.iter()
        .enumerate()
        .map(|(i, d)| {
            let l = t.forward(&(d.normalize() * G));
            let s = (0..per_pose)
                .map(|_| l + Vector3::new(rng.next(), rng.next(), rng.next()) * 0.035)
                .collect();
            StaticPose::new(format!("pose {i}"), s)
        })
        .collect()
}

/// 23 random directions for MP.
pub fn mp_directions(rng: &mut Lcg) -> Vec<Vector3<f64>> {
    (0..23)
        .map(|_| Vector3::new(rng.next(), rng.next(), rng.next()))
        .collect()
}
