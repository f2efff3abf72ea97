//! The gyroscope's still model fitted to pose means, with or without its g-sensitivity, and
//! the test that says whether the g-sensitivity is there.
//!
//! Pose `k`'s mean less the known part of Earth rate is `y_k = B + G a_k + e_k`, with `a_k`
//! the specific force of the pose (m/s^2) and `e_k` of covariance `W_k^-1` (the mean's
//! noise and the unresolved horizontal Earth rate, [`gyro_bias`](crate::gyro_bias)). Both
//! models are linear in their unknowns `x = (B, vec G)` (`G` row-major, nine entries):
//! `y_k = A_k x` with `A_k = [I | I (x) a_k^T]`, so
//! `x = (sum A_k^T W_k A_k)^-1 sum A_k^T W_k y_k` with that inverse as the cofactor.
//!
//! Whether `G` is significant is the F-test of the nested models: with `Omega` the weighted
//! residual sums and `r = 3K - 12` the redundancy with `G`,
//! `F = ((Omega_bias - Omega_g) / 9) / (Omega_g / r)` follows `F(9, r)` when `G = 0`, however
//! wrong the noise's scale (the ratio does not depend on it). `G` counts as significant when
//! `P(F(9, r) >= F) < ` [`G_TEST_ALPHA`] and some entry of `G` exceeds
//! [`G_HEADING_FREE_Z`] times its heading-free std (below): in poses that share a heading
//! the unresolved Earth rate is a function of the attitude too, which a small `G` can
//! mimic (the shipped example, which has no `G`, gives F = 4.4, p = 2e-4, and no entry
//! beyond 1.5 heading-free stds).
//!
//! The weights treat the unresolved horizontal Earth rate as random over headings, which
//! holds when the poses' headings differ. When they do not (a phone turned over on a
//! table keeps its heading), that part is one systematic error: an unknown's error from it
//! is `sum_k (P_k K_k^T e_j)^T h_k` with `h_k` the horizontal rate in pose `k`, at most
//! `w_ie cos(phi) sum_k |P_k K_k^T e_j|` whatever the headings. The heading-free std is
//! `sqrt(noise variance + that bound^2)`: the worst RMS error over headings.

use nalgebra::{DMatrix, DVector, Matrix3, Vector3};

use crate::LsqError;

/// The significance level of the g-sensitivity's F-test.
pub const G_TEST_ALPHA: f64 = 0.01;

/// How many heading-free stds an entry of `G` must exceed to count (module docs).
pub const G_HEADING_FREE_Z: f64 = 3.0;

/// The F-test of a gyroscope's g-sensitivity on pose means: does `G a` explain the means'
/// scatter with attitude beyond their noise?
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub struct GSensitivityTest {
    /// The statistic `F`.
    pub f: f64,
    /// Its degrees of freedom: 9 and the redundancy with `G`.
    pub dof: (usize, usize),
    /// `P(F(9, r) >= F)`.
    pub p_value: f64,
    /// sigma0 of the bias-only fit.
    pub sigma0_bias: f64,
    /// sigma0 of the fit with `G`.
    pub sigma0_bias_g: f64,
    /// The largest `|G_ij|` over its heading-free std.
    pub heading_free_z: f64,
}

impl GSensitivityTest {
    /// Whether `G` is significant: at [`G_TEST_ALPHA`], and beyond what the unresolved
    /// Earth rate could mimic (module docs).
    ///
    /// ```
    /// use imu_lsq::GSensitivityTest;
    /// // 38 poses: the bias-only fit leaves four times the residual of the fit with G.
    /// let t = GSensitivityTest::from_sums(4.0 * 102.0, 102.0, 38, 40.0).unwrap();
    /// assert!(t.significant() && t.dof == (9, 102));
    /// assert!(!GSensitivityTest::from_sums(102.0 + 9.0, 102.0, 38, 40.0).unwrap().significant());
    /// // As large a misfit, from a G within its heading-free std.
    /// assert!(!GSensitivityTest::from_sums(4.0 * 102.0, 102.0, 38, 1.5).unwrap().significant());
    /// ```
    pub fn significant(&self) -> bool {
        self.p_value < G_TEST_ALPHA && self.heading_free_z > G_HEADING_FREE_Z
    }

    /// The test from the weighted residual sums of the two fits over `poses` pose means
    /// and the largest `|G_ij|` over its heading-free std; `None` without redundancy
    /// (under five poses) or with sums that are not finite.
    pub fn from_sums(
        omega_bias: f64,
        omega_g: f64,
        poses: usize,
        heading_free_z: f64,
    ) -> Option<Self> {
        use statrs::distribution::{ContinuousCDF, FisherSnedecor};
        let r = (3 * poses).checked_sub(12).filter(|r| *r > 0)?;
        let r0 = 3 * poses - 3;
        if !(omega_bias.is_finite() && omega_g.is_finite() && omega_g > 0.0) {
            return None;
        }
        let f = ((omega_bias - omega_g).max(0.0) / 9.0) / (omega_g / r as f64);
        let dist = FisherSnedecor::new(9.0, r as f64).ok()?;
        Some(Self {
            f,
            dof: (9, r),
            p_value: dist.sf(f),
            sigma0_bias: (omega_bias / r0 as f64).sqrt(),
            sigma0_bias_g: (omega_g / r as f64).sqrt(),
            heading_free_z,
        })
    }
}

/// One pose mean for the linear fit.
pub(crate) struct PoseMean {
    /// The mean less the known part of Earth rate.
    pub y: Vector3<f64>,
    /// Its weight (inverse covariance).
    pub w: Matrix3<f64>,
    /// The pose's specific force, m/s^2, where known.
    pub a: Option<Vector3<f64>>,
    /// The covariance of the mean's own noise.
    pub noise: Matrix3<f64>,
    /// The unresolved part of Earth rate: its magnitude, and the projector onto the
    /// directions it can take (`I - u u^T` for the horizontal part, `I` for all of it).
    pub unresolved: (f64, Matrix3<f64>),
}

/// The weighted least-squares fit of the bias (and `G`).
pub(crate) struct LinearFit {
    /// `B`, then `G` row-major when fitted.
    pub x: DVector<f64>,
    /// `(sum A^T W A)^-1`.
    pub cofactor: DMatrix<f64>,
    /// `sum e^T W e`.
    pub omega: f64,
    /// Condition number of the normal matrix scaled to unit diagonal.
    pub condition_number: f64,
    /// Per unknown: the variance from the means' own noise (before any sigma0 scaling).
    pub noise_variance: Vec<f64>,
    /// Per unknown: the largest error the unresolved Earth rate can cause, whatever each
    /// pose's heading, `sum_k |w_k| |P_k K_k^T e_j|` (`K_k` the gain of pose `k`).
    pub heading_bound: Vec<f64>,
}

impl LinearFit {
    /// Each unknown's heading-free std, the noise part scaled by `max(1, sigma0^2)`.
    pub fn heading_free_std(&self, sigma0: f64) -> Vec<f64> {
        let factor = (sigma0 * sigma0).max(1.0);
        self.noise_variance
            .iter()
            .zip(&self.heading_bound)
            .map(|(v, b)| (v * factor + b * b).sqrt())
            .collect()
    }

    /// The bias.
    pub fn bias(&self) -> Vector3<f64> {
        Vector3::new(self.x[0], self.x[1], self.x[2])
    }

    /// `G`, when fitted.
    pub fn g(&self) -> Option<Matrix3<f64>> {
        (self.x.len() == 12).then(|| Matrix3::from_fn(|i, j| self.x[3 + 3 * i + j]))
    }
}

/// The design `A_k` of one pose: `[I | I (x) a^T]`, or `I` without `G`.
fn design(a: Option<&Vector3<f64>>, unknowns: usize) -> DMatrix<f64> {
    let mut d = DMatrix::zeros(3, unknowns);
    for i in 0..3 {
        d[(i, i)] = 1.0;
        if let Some(a) = a {
            for j in 0..3 {
                d[(i, 3 + 3 * i + j)] = a[j];
            }
        }
    }
    d
}

/// Fits `y_k = B (+ G a_k)` to the pose means. With `G`, every pose needs its specific force
/// and the forces must not lie in one plane.
pub(crate) fn fit(poses: &[PoseMean], with_g: bool) -> Result<LinearFit, LsqError> {
    let u = if with_g { 12 } else { 3 };
    let mut n = DMatrix::<f64>::zeros(u, u);
    let mut rhs = DVector::<f64>::zeros(u);
    let mut designs = Vec::with_capacity(poses.len());
    for p in poses {
        let a = if with_g {
            Some(p.a.as_ref().ok_or_else(|| {
                LsqError::InvalidOption(
                    "the g-sensitivity needs every pose's specific force: a pose has no accelerometer reading".into(),
                )
            })?)
        } else {
            None
        };
        let d = design(a, u);
        let dtw = d.transpose() * p.w;
        n += &dtw * &d;
        rhs += dtw * p.y;
        designs.push(d);
    }
    // Scale to unit diagonal: the bias and G differ by the size of g.
    let scale = DVector::from_fn(u, |i, _| 1.0 / n[(i, i)].max(f64::MIN_POSITIVE).sqrt());
    let scaled = DMatrix::from_fn(u, u, |i, j| n[(i, j)] * scale[i] * scale[j]);
    let eig = scaled.clone().symmetric_eigenvalues();
    let (lo, hi) = (eig.min(), eig.max());
    let condition_number = hi / lo;
    // NaN counts as rank-deficient too.
    if lo.is_nan() || hi.is_nan() || lo <= hi * 1e-12 {
        return Err(LsqError::RankDeficient {
            rank: eig.iter().filter(|v| **v > hi * 1e-12).count(),
            unknowns: u,
            combinations: vec![
                "the g-sensitivity: the poses' attitudes lie in one plane (record attitudes that tilt every axis)".into(),
            ],
        });
    }
    let chol = scaled.cholesky().ok_or(LsqError::NonFinite(
        "the normal matrix of the gyroscope fit",
    ))?;
    let inv_scaled = chol.inverse();
    let cofactor = DMatrix::from_fn(u, u, |i, j| inv_scaled[(i, j)] * scale[i] * scale[j]);
    let x = &cofactor * &rhs;
    let (mut noise_variance, mut heading_bound) = (vec![0.0; u], vec![0.0; u]);
    for (p, d) in poses.iter().zip(&designs) {
        // The gain K_k = Q A_k^T W_k (u x 3): how pose k's mean enters the unknowns.
        let gain = &cofactor * d.transpose() * p.w;
        for j in 0..u {
            let k = Vector3::new(gain[(j, 0)], gain[(j, 1)], gain[(j, 2)]);
            noise_variance[j] += (k.transpose() * p.noise * k)[(0, 0)];
            heading_bound[j] += p.unresolved.0 * (p.unresolved.1 * k).norm();
        }
    }
    let omega = poses
        .iter()
        .zip(&designs)
        .map(|(p, d)| {
            let e = p.y - d * &x;
            let e = Vector3::new(e[0], e[1], e[2]);
            (e.transpose() * p.w * e)[(0, 0)]
        })
        .sum();
    Ok(LinearFit {
        x,
        cofactor,
        omega,
        condition_number,
        noise_variance,
        heading_bound,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn g_is_recovered_exactly_from_noiseless_means() {
        let g = Matrix3::new(1e-4, -2e-4, 3e-4, 0.5e-4, 2e-4, -1e-4, 0.0, 1e-4, 4e-4);
        let b = Vector3::new(0.01, -0.02, 0.005);
        let dirs = [
            Vector3::x(),
            -Vector3::x(),
            Vector3::y(),
            -Vector3::y(),
            Vector3::z(),
            -Vector3::z(),
        ];
        let poses: Vec<PoseMean> = dirs
            .iter()
            .map(|d| {
                let a = d * 9.8;
                PoseMean {
                    y: b + g * a,
                    w: Matrix3::identity() * 1e8,
                    a: Some(a),
                    noise: Matrix3::identity() * 1e-8,
                    unresolved: (0.0, Matrix3::identity()),
                }
            })
            .collect();
        let f = fit(&poses, true).unwrap();
        assert!((f.bias() - b).amax() < 1e-12);
        assert!((f.g().unwrap() - g).amax() < 1e-14);
        assert!(f.omega < 1e-12);
        // Attitudes in one plane (no z) leave G's third column undetermined.
        let flat: Vec<PoseMean> = poses.into_iter().take(4).collect();
        assert!(matches!(
            fit(&flat, true),
            Err(LsqError::RankDeficient { unknowns: 12, .. })
        ));
    }
}
