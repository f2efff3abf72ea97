//! Gyroscope scale and misalignment without a rate table (Tedaldi, Pretto & Menegatti 2014,
//! the imu_tk method): between two consecutive still poses the gyroscope's integrated,
//! corrected rotation must carry the first pose's gravity direction onto the second's.
//!
//! With the corrected rate `w = M^-1 (l - B)` (bias `B` known from a still period), the
//! rotation over motion `k` is `D_k = prod exp([w dt])`, integrated by RK4 on the unit
//! quaternion with the rates interpolated linearly between the log's own sample times.
//! Gravity is fixed in the world, so in the body frame after the motion it reads
//! `u_{k+1} = D_k^T u_k`. The residual of motion `k` is `D_k^T u_k - u_{k+1}` (unit
//! vectors from the calibrated accelerometer), and `M` minimises their sum of squares by
//! Levenberg-Marquardt with central-difference Jacobians. Covariance `sigma0^2 (J^T J)^-1`,
//! `sigma0^2 = r^T r / (3K - u)`.
//!
//! Because the accelerometer defines the frame, the rotation between the two triads is
//! observable here: the 12-parameter model (a full `M`) is the natural one; the
//! 9-parameter model keeps `M` lower triangular.

use imu_model::nalgebra::{DMatrix, DVector, Quaternion, UnitQuaternion, Vector3};
use imu_model::{Calibration, ErrorModel, SensorKind};

use super::{CalibrationResult, InputKind, Method, Robust, Warning};
use crate::LsqError;
use crate::normal::correlation;

/// One motion between two still poses.
#[derive(Clone, Debug, PartialEq)]
pub struct RotationPair {
    /// Gravity direction (unit) in the body frame in the pose before, from the calibrated
    /// accelerometer.
    pub before: Vector3<f64>,
    /// Gravity direction in the pose after.
    pub after: Vector3<f64>,
    /// Gyroscope sample times from the end of the first pose to the start of the second, ns.
    pub timestamps_ns: Vec<i64>,
    /// Raw gyroscope samples at those times.
    pub samples: Vec<Vector3<f64>>,
}

/// Options of [`gyro_rotations`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RotationOptions {
    /// Stop after this many Levenberg-Marquardt iterations.
    pub max_iterations: usize,
    /// Converged when every entry of the undamped (Gauss-Newton) step is below 1e-3 of its
    /// standard deviation, or below `sqrt(tolerance) / 100` of the entry it corrects: the
    /// test is on the step the data ask for, never on a step that the damping shrank.
    pub tolerance: f64,
    /// A sample period longer than this many median periods inside a motion is a gap: the
    /// integration cannot bridge it, and the motion is left out (with a warning).
    pub gap_factor: f64,
    /// Raw readings at or beyond this magnitude on any axis are saturated: the motion is
    /// left out (with a warning).
    pub saturation: Option<f64>,
}

impl Default for RotationOptions {
    fn default() -> Self {
        Self {
            max_iterations: 100,
            tolerance: 1e-12,
            gap_factor: 5.0,
            saturation: None,
        }
    }
}

/// Integrates corrected rates over one motion (RK4 on the quaternion, rates linear between
/// samples); returns the rotation from the body frame at the end to that at the start.
pub fn integrate(
    pair: &RotationPair,
    m_inv: &imu_model::nalgebra::Matrix3<f64>,
    bias: &Vector3<f64>,
) -> UnitQuaternion<f64> {
    let mut q = Quaternion::identity();
    let f = |q: &Quaternion<f64>, w: &Vector3<f64>| q * Quaternion::from_parts(0.0, *w) * 0.5;
    let rate = |l: &Vector3<f64>| m_inv * (l - bias);
    for i in 1..pair.samples.len() {
        let dt = (pair.timestamps_ns[i] - pair.timestamps_ns[i - 1]) as f64 * 1e-9;
        let w0 = rate(&pair.samples[i - 1]);
        let w1 = rate(&pair.samples[i]);
        let wm = (w0 + w1) * 0.5;
        let k1 = f(&q, &w0);
        let k2 = f(&(q + k1 * (dt / 2.0)), &wm);
        let k3 = f(&(q + k2 * (dt / 2.0)), &wm);
        let k4 = f(&(q + k3 * dt), &w1);
        q += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (dt / 6.0);
        q = q.normalize();
    }
    UnitQuaternion::new_normalize(q)
}

pub(crate) fn m_positions(model: ErrorModel) -> Vec<(usize, usize)> {
    (3..model.param_count())
        .filter_map(ErrorModel::m_position)
        .collect()
}

fn residuals(
    pairs: &[RotationPair],
    m_entries: &[f64],
    pos: &[(usize, usize)],
    bias: &Vector3<f64>,
) -> Option<DVector<f64>> {
    let mut m = imu_model::nalgebra::Matrix3::identity();
    for (v, (r, c)) in m_entries.iter().zip(pos) {
        m[(*r, *c)] = *v;
    }
    let m_inv = m.try_inverse()?;
    let mut out = DVector::zeros(3 * pairs.len());
    for (k, p) in pairs.iter().enumerate() {
        let d = integrate(p, &m_inv, bias);
        let pred = d.inverse() * p.before;
        let r = pred - p.after;
        out.fixed_rows_mut::<3>(3 * k).copy_from(&r);
    }
    Some(out)
}

pub(crate) fn jacobian(
    pairs: &[RotationPair],
    x: &[f64],
    pos: &[(usize, usize)],
    bias: &Vector3<f64>,
) -> Option<DMatrix<f64>> {
    let u = x.len();
    let mut j = DMatrix::zeros(3 * pairs.len(), u);
    let mut xp = x.to_vec();
    for c in 0..u {
        let h = 1e-6
            * x[c]
                .abs()
                .max(1e-3 * x.iter().map(|v| v.abs()).fold(0.0, f64::max));
        xp[c] = x[c] + h;
        let rp = residuals(pairs, &xp, pos, bias)?;
        xp[c] = x[c] - h;
        let rm = residuals(pairs, &xp, pos, bias)?;
        xp[c] = x[c];
        j.set_column(c, &((rp - rm) / (2.0 * h)));
    }
    Some(j)
}

/// Estimates the gyroscope's `M` from rotations between still poses, the bias given.
///
/// `m0` is the start for `M` (the identity for SI data; for raw counts, the nominal scale,
/// e.g. `4770 I` counts per rad/s). `bias_cov` is the covariance of the given bias (from the
/// still period: sample covariance / N); it is reported, not re-estimated.
pub fn gyro_rotations(
    pairs: &[RotationPair],
    model: ErrorModel,
    bias: Vector3<f64>,
    bias_cov: imu_model::nalgebra::Matrix3<f64>,
    m0: imu_model::nalgebra::Matrix3<f64>,
    opts: &RotationOptions,
) -> Result<CalibrationResult, LsqError> {
    if model == ErrorModel::BiasOnly {
        return Err(LsqError::InvalidOption("the rotation method estimates scale and misalignment: use the 9- or 12-parameter model".into()));
    }
    let pos = m_positions(model);
    let u = pos.len();
    // Each motion gives two independent constraints (a unit vector).
    let needed = u.div_ceil(2) + 1;
    if pairs.len() < needed {
        return Err(LsqError::TooFewPoses {
            needed: needed + 1,
            got: pairs.len() + 1,
            distinct: false,
        });
    }
    // Motions that cannot be integrated are left out, named in the warnings.
    let mut warnings = Vec::new();
    let mut kept: Vec<RotationPair> = Vec::with_capacity(pairs.len());
    for (k, p) in pairs.iter().enumerate() {
        let label = format!("motion {}", k + 1);
        if p.samples.len() != p.timestamps_ns.len() {
            return Err(LsqError::InvalidOption(format!(
                "{label}: {} samples for {} timestamps",
                p.samples.len(),
                p.timestamps_ns.len()
            )));
        }
        super::check_readings(&label, &p.samples)?;
        if !(p.before.iter().chain(p.after.iter()).all(|v| v.is_finite())) {
            return Err(LsqError::NonFinite("gravity direction of a pose"));
        }
        if let Some(reason) = unusable_motion(p, opts) {
            warnings.push(Warning::PoseLeftOut { label, reason });
            continue;
        }
        kept.push(p.clone());
    }
    let pairs = &kept[..];
    if pairs.len() < needed {
        return Err(LsqError::TooFewPoses {
            needed: needed + 1,
            got: pairs.len() + 1,
            distinct: false,
        });
    }
    let mut x: Vec<f64> = pos.iter().map(|(r, c)| m0[(*r, *c)]).collect();
    let cost = |r: &DVector<f64>| r.norm_squared();
    let mut r = residuals(pairs, &x, &pos, &bias)
        .ok_or(imu_model::ModelError::SingularMatrix { rcond: 0.0 })?;
    let mut lambda = 1e-3;
    let mut iterations = 0;
    let mut converged = false;
    let mut last_step = f64::INFINITY;
    loop {
        let j = jacobian(pairs, &x, &pos, &bias)
            .ok_or(LsqError::NonFinite("Jacobian of the rotation residuals"))?;
        let jtj = j.transpose() * &j;
        let g = j.transpose() * &r;
        // Convergence on the undamped step, what the data still ask to change, in units of
        // each parameter's standard deviation (the integration's rounding leaves a step of
        // about 1e-8 of a parameter, far below its std), or relative to the parameter.
        if let Some((gn, inv)) = crate::dense::spd_solve_inverse(&jtj, &(-&g)) {
            let s0sq = cost(&r) / (2 * pairs.len()).saturating_sub(u).max(1) as f64;
            last_step = gn
                .iter()
                .enumerate()
                .map(|(i, s)| s.abs() / (s0sq * inv[(i, i)]).sqrt().max(1e-300))
                .fold(0.0, f64::max);
            let relative = gn
                .iter()
                .zip(&x)
                .map(|(s, v)| s.abs() / v.abs().max(1e-12))
                .fold(0.0, f64::max);
            if last_step <= 1e-3 || relative <= opts.tolerance.sqrt() * 1e-2 {
                converged = true;
                break;
            }
        }
        if iterations >= opts.max_iterations {
            break;
        }
        iterations += 1;
        let c0 = cost(&r);
        let mut improved = false;
        for _ in 0..20 {
            let mut a = jtj.clone();
            for d in 0..u {
                a[(d, d)] += lambda * jtj[(d, d)].max(1e-300);
            }
            let Some(step) = crate::dense::spd_solve(&a, &(-&g)) else {
                lambda *= 10.0;
                continue;
            };
            let xn: Vec<f64> = x.iter().zip(step.iter()).map(|(a, b)| a + b).collect();
            if let Some(rn) = residuals(pairs, &xn, &pos, &bias)
                && cost(&rn) < c0
            {
                x = xn;
                r = rn;
                lambda = (lambda / 10.0).max(1e-12);
                improved = true;
                break;
            }
            lambda *= 10.0;
        }
        if !improved {
            // No damped step lowers the cost while the undamped one is not small: stuck,
            // not converged.
            break;
        }
    }
    if !converged {
        return Err(LsqError::NotConverged {
            iterations,
            last_correction: last_step,
        });
    }
    let j = jacobian(pairs, &x, &pos, &bias)
        .ok_or(LsqError::NonFinite("Jacobian of the rotation residuals"))?;
    let n_obs = 3 * pairs.len();
    let redundancy = (2 * pairs.len()).saturating_sub(u);
    let s0sq = cost(&r) / redundancy.max(1) as f64;
    let jtj = j.transpose() * &j;
    let qxx = crate::dense::spd_inverse(&jtj).ok_or(LsqError::RankDeficient {
        rank: u - 1,
        unknowns: u,
        combinations: vec!["(the motions do not excite every axis: rotate about all three)".into()],
    })?;
    let mut m = imu_model::nalgebra::Matrix3::identity();
    for (v, (rr, c)) in x.iter().zip(&pos) {
        m[(*rr, *c)] = *v;
    }
    let calibration = Calibration { m, b: bias };
    let params = calibration.params(model)?;
    let np = params.len();
    let mut cov = DMatrix::zeros(np, np);
    for a in 0..3 {
        for b in 0..3 {
            cov[(a, b)] = bias_cov[(a, b)];
        }
    }
    for a in 0..u {
        for b in 0..u {
            cov[(3 + a, 3 + b)] = qxx[(a, b)] * s0sq;
        }
    }
    let condition_number = crate::dense::scaled_condition(&jtj);
    let rms = (cost(&r) / n_obs as f64).sqrt();
    super::ensure_finite(&params, &cov, s0sq.sqrt())?;
    Ok(CalibrationResult {
        method: Method::Rotations,
        input: InputKind::Raw,
        sensor: SensorKind::Gyroscope,
        model,
        reference_magnitude: f64::NAN,
        calibration,
        std: (0..np).map(|i| cov[(i, i)].max(0.0).sqrt()).collect(),
        correlation: correlation(&cov),
        covariance: cov,
        params,
        sigma0: s0sq.sqrt(),
        redundancy,
        iterations,
        converged,
        condition_number,
        poses_used: pairs.len() + 1,
        samples_used: pairs.iter().map(|p| p.samples.len()).sum(),
        rmse_fit: rms,
        rmse_check: None,
        check_residuals: Vec::new(),
        faces: Vec::new(),
        variance_test: None,
        robust: Robust::None,
        reliability: Vec::new(),
        g_sensitivity: None,
        g_test: None,
        heading_free_std: Vec::new(),
        warnings,
    })
}

/// Why a motion cannot be integrated (a gap, saturation, too few samples), or `None`.
pub(super) fn unusable_motion(p: &RotationPair, opts: &RotationOptions) -> Option<String> {
    if p.samples.len() < 2 {
        return Some(format!(
            "{} gyroscope samples between the poses: too few to integrate",
            p.samples.len()
        ));
    }
    let mut dt: Vec<i64> = p.timestamps_ns.windows(2).map(|w| w[1] - w[0]).collect();
    if dt.iter().any(|d| *d <= 0) {
        return Some("its timestamps do not increase".into());
    }
    dt.sort_unstable();
    let med = dt[dt.len() / 2] as f64;
    if let Some(big) = dt.last().filter(|d| **d as f64 > opts.gap_factor * med) {
        return Some(format!(
            "a gap of {:.3} s in the gyroscope samples; the rotation cannot be integrated across it",
            *big as f64 * 1e-9
        ));
    }
    if let Some(sat) = opts.saturation
        && p.samples.iter().any(|s| s.iter().any(|v| v.abs() >= sat))
    {
        return Some(format!(
            "the gyroscope saturates (|reading| >= {sat}); turn the device more slowly"
        ));
    }
    None
}
