//! The observations the estimators share: design rows, pose checks, pose means with their
//! covariances, and the magnitude residuals and misfits of a calibration.

use imu_model::{Corrector, ErrorModel, StaticPose};
use nalgebra::{DMatrix, Matrix3, Vector3};

use super::Warning;
use crate::LsqError;

/// The three design rows (row-major `3 x u`) of a model linear in `M`-shaped and bias-shaped
/// unknowns: row `r` has `bias` at bias slot `r` and `v_c` at the slot of entry `(r, c)`.
/// SPS uses it for `l = M a + B` (`v = a`, `bias = 1`), RLS for `a = Q l - B'`
/// (`v = l`, `bias = -1`).
pub(crate) fn design_rows(model: ErrorModel, v: &Vector3<f64>, bias: f64, out: &mut [f64]) {
    let u = model.param_count();
    out[..3 * u].fill(0.0);
    for r in 0..3 {
        out[r * u + r] = bias;
    }
    for i in 3..u {
        if let Some((r, c)) = ErrorModel::m_position(i) {
            out[r * u + i] = v[c];
        }
    }
}

/// Checks that every pose is non-empty, finite and within any sensor's range
/// ([`imu_model::MAX_ABS_READING`]), so that no sum of readings can overflow.
pub(crate) fn validate_poses(poses: &[StaticPose]) -> Result<(), LsqError> {
    for p in poses {
        if p.is_empty() {
            return Err(imu_model::ModelError::EmptyPose(p.label.clone()).into());
        }
        check_readings(&p.label, &p.samples)?;
    }
    Ok(())
}

/// Refuses a sample that is not finite or beyond any sensor's range.
pub(crate) fn check_readings(label: &str, samples: &[Vector3<f64>]) -> Result<(), LsqError> {
    match samples
        .iter()
        .enumerate()
        .find(|(_, s)| !s.iter().all(|v| v.abs() <= imu_model::MAX_ABS_READING))
    {
        Some((index, s)) => Err(LsqError::NonFiniteSample {
            label: label.to_string(),
            index,
            value: [s.x, s.y, s.z],
        }),
        None => Ok(()),
    }
}

/// A pose reduced to its mean, with the covariance of that mean (MD input).
#[derive(Clone, Copy, Debug)]
pub(crate) struct MeanObservation {
    pub mean: Vector3<f64>,
    pub cofactor: Matrix3<f64>,
}

/// Reduces poses to means from their (plain or robust) statistics; a singular covariance is
/// regularised with a warning, a zero one is an error.
pub(crate) fn mean_observations(
    poses: &[&StaticPose],
    stats: &[imu_model::PoseStatistics],
    warnings: &mut Vec<Warning>,
) -> Result<Vec<MeanObservation>, LsqError> {
    poses
        .iter()
        .zip(stats)
        .map(|(p, st)| mean_observation(&p.label, st, warnings))
        .collect()
}

/// One pose's mean and the covariance of that mean, from its statistics; a singular
/// covariance is regularised with a warning, a zero one (constant samples) is an error.
pub(crate) fn mean_observation(
    label: &str,
    st: &imu_model::PoseStatistics,
    warnings: &mut Vec<Warning>,
) -> Result<MeanObservation, LsqError> {
    let mut c = st.covariance_of_mean;
    let trace = c.trace();
    // Below this the spread is rounding of identical samples, not noise.
    let floor = 3.0 * (1e-10 * st.mean.norm()).powi(2);
    if trace.is_nan() || trace <= floor {
        return Err(LsqError::DegeneratePose {
            label: label.to_string(),
        });
    }
    // Eigenvalues only when the cheap bound cannot clear the covariance: with
    // `l_hi <= tr` and `l_mid l_hi <= tr^2 / 4`, `l_lo >= 4 det / tr^2`.
    let det = c.determinant();
    let clear = det.is_finite() && 4.0 * det / (trace * trace) > 1e-10 * trace;
    let (lo, hi) = if clear {
        (1.0, 1.0)
    } else {
        let eig = c.symmetric_eigenvalues();
        (eig.min(), eig.max())
    };
    if lo <= 1e-10 * hi {
        // An axis that reads one value throughout (stuck, or quantised coarser than its
        // noise) is not made more precise by averaging: its mean is as uncertain as one
        // reading. Each such direction gets one sample's variance of the noisiest axis.
        let one_sample = st.covariance.symmetric_eigenvalues().max();
        let eig = c.symmetric_eigen();
        let floor = 1e-10 * hi;
        let values = eig
            .eigenvalues
            .map(|l| if l <= floor { one_sample.max(l) } else { l });
        c = eig.eigenvectors * Matrix3::from_diagonal(&values) * eig.eigenvectors.transpose();
        warnings.push(Warning::CovarianceRegularised {
            label: label.to_string(),
        });
    }
    Ok(MeanObservation {
        mean: st.mean,
        cofactor: c,
    })
}

/// `|corrected| - r` of every sample of the poses.
pub(crate) fn magnitude_residuals(c: &Corrector, poses: &[&StaticPose], r: f64) -> Vec<f64> {
    let mut out = Vec::with_capacity(poses.iter().map(|p| p.len()).sum());
    for p in poses {
        out.extend(p.samples.iter().map(|s| c.correct(s).norm() - r));
    }
    out
}

/// RMS of `|corrected| - r` over every sample of the poses, without storing them; NaN
/// without samples.
pub(crate) fn magnitude_rms(c: &Corrector, poses: &[&StaticPose], r: f64) -> f64 {
    let (mut ss, mut n) = (0.0, 0usize);
    for p in poses {
        ss += magnitude_square_sum(c.m_inverse(), c.bias(), &p.samples, r);
        n += p.len();
    }
    if n == 0 {
        f64::NAN
    } else {
        (ss / n as f64).sqrt()
    }
}

/// `sum (|Q (s - b)| - r)^2` over `samples`: eight samples at a time in lanes, so that the
/// square roots vectorise, compiled a second time for AVX2 (chosen at run time).
#[multiversion::multiversion(targets("x86_64+avx2+fma"))]
fn magnitude_square_sum(
    q: &Matrix3<f64>,
    b: &Vector3<f64>,
    samples: &[Vector3<f64>],
    r: f64,
) -> f64 {
    const L: usize = 8;
    let mut ss = [0.0f64; L];
    let mut chunks = samples.chunks_exact(L);
    for ch in &mut chunks {
        let x: [f64; L] = std::array::from_fn(|k| ch[k].x - b.x);
        let y: [f64; L] = std::array::from_fn(|k| ch[k].y - b.y);
        let z: [f64; L] = std::array::from_fn(|k| ch[k].z - b.z);
        for k in 0..L {
            let ax = q.m11 * x[k] + q.m12 * y[k] + q.m13 * z[k];
            let ay = q.m21 * x[k] + q.m22 * y[k] + q.m23 * z[k];
            let az = q.m31 * x[k] + q.m32 * y[k] + q.m33 * z[k];
            let e = (ax * ax + ay * ay + az * az).sqrt() - r;
            ss[k] += e * e;
        }
    }
    for s in chunks.remainder() {
        let e = (q * (s - b)).norm() - r;
        ss[0] += e * e;
    }
    ss.iter().sum()
}

/// Root mean square; NaN for an empty slice.
pub(crate) fn rms(v: &[f64]) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt()
}

/// A result is never made of numbers that cannot be trusted: NaN or infinite parameters,
/// covariance or `sigma0` make the fit a failed one.
pub(crate) fn ensure_finite(
    params: &[f64],
    covariance: &DMatrix<f64>,
    sigma0: f64,
) -> Result<(), LsqError> {
    if !params.iter().all(|v| v.is_finite()) {
        return Err(LsqError::NonFinite("the parameters"));
    }
    if !(sigma0.is_finite() && covariance.iter().all(|v| v.is_finite())) {
        return Err(LsqError::NonFinite("the parameters' covariance"));
    }
    Ok(())
}
