//! RLS calibration (method.md 5.2, eq. 9-16): the inverse model `a = Q l - B'` updated
//! observation by observation, then `M = Q^-1`, `B = M B'`.
//!
//! The unknowns `Phi` use the parameter layout with `Q`'s entries in `M`'s places and `B'`
//! in the bias places; row `r` of `H` has `-1` at `B'_r` and `l_c` at `Q_rc` (eq. 12-13).
//! The covariance of `Phi` is the final `P` scaled by the a posteriori variance factor (the
//! paper gives none); `sigma0` weighs each residual by `Q C_l Q^T`, the observation noise
//! carried through the inverse model, and it is carried to `(M, B)` by the exact Jacobian of
//! `M = Q^-1` (`dM = -M dQ M`) and `B = M B'` (`dB = -M dQ B + M dB'`).

use imu_model::{Calibration, ErrorModel, StaticPose};
use nalgebra::{DMatrix, Matrix3, SMatrix, SVector, Vector3};

use super::{
    Finish, InputKind, Method, PoseWeighting, Setup, SixFaces, design_rows, mean_observations,
    six_faces,
};
use crate::{CalibrationResult, LsqError, RecursiveLeastSquares};

/// Options of the RLS method.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RlsOptions {
    /// Face matching tolerance, as for SPS.
    pub face_tolerance_deg: f64,
    /// Start covariance `P_0 = p0 I` around the start `Q = I`, `B' = 0`, in the
    /// preconditioned units (design columns of unit RMS, cofactors of unit mean scale).
    pub p0: f64,
    /// Forgetting factor in `(0, 1]`.
    pub forgetting: f64,
}

impl Default for RlsOptions {
    fn default() -> Self {
        Self {
            face_tolerance_deg: 15.0,
            p0: 1e8,
            forgetting: 1.0,
        }
    }
}

/// `H` (`3 x U`) of the inverse model for observation `l` (eq. 12-13).
fn inverse_design<const U: usize>(model: ErrorModel, l: &Vector3<f64>) -> SMatrix<f64, 3, U> {
    let mut buf = [0.0; 36];
    design_rows(model, l, -1.0, &mut buf);
    SMatrix::<f64, 3, U>::from_row_slice(&buf[..3 * U])
}

/// Recursive least-squares calibration of the poses that match table 2.
///
/// ```
/// use imu_lsq::{rls, InputKind, RlsOptions, Setup};
/// use imu_model::{Calibration, ErrorModel, SensorKind, SpsFace, StaticPose};
/// let g = 9.8;
/// let truth = Calibration::from_params(ErrorModel::NineParam,
///     &[0.06, 0.03, 0.01, 0.99, 0.98, 0.993, 0.011, 0.031, -0.022]).unwrap();
/// let poses: Vec<StaticPose> = SpsFace::ALL.iter()
///     .map(|f| StaticPose::new(f.to_string(), vec![truth.forward(&f.reference(g)); 3]))
///     .collect();
/// let mut setup = Setup::new(SensorKind::Accelerometer, g);
/// setup.input = InputKind::Raw;
/// let res = rls(&poses, &setup, &RlsOptions::default()).unwrap();
/// assert!((res.calibration.m - truth.m).norm() < 1e-6);
/// ```
pub fn rls(
    poses: &[StaticPose],
    setup: &Setup<'_>,
    options: &RlsOptions,
) -> Result<CalibrationResult, LsqError> {
    match setup.model {
        ErrorModel::BiasOnly => run::<3>(poses, setup, options),
        ErrorModel::NineParam => run::<9>(poses, setup, options),
        ErrorModel::TwelveParam => run::<12>(poses, setup, options),
    }
}

fn run<const U: usize>(
    poses: &[StaticPose],
    setup: &Setup<'_>,
    options: &RlsOptions,
) -> Result<CalibrationResult, LsqError> {
    let model = setup.model;
    let SixFaces {
        used,
        faces,
        refs,
        mut warnings,
    } = six_faces(poses, setup, options.face_tolerance_deg)?;
    super::sps::face_tilts(
        &used,
        &faces,
        super::SpsOptions::default().tilt_warning_deg,
        &mut warnings,
    );
    // Entries of Q not estimated: the identity for bias-only, zero otherwise.
    let fixed_q = if model == ErrorModel::BiasOnly {
        Matrix3::identity()
    } else {
        Matrix3::zeros()
    };
    let mut x0 = SVector::<f64, U>::zeros();
    for i in 3..U {
        if let Some((r, c)) = ErrorModel::m_position(i) {
            x0[i] = if r == c { 1.0 } else { 0.0 };
        }
    }
    // Preconditioning. A vague prior (P0 = 1e8) against cofactors of 1e-9 (means of long
    // poses) or design columns of 3e4 (raw counts) would leave the first updates to cancel 16
    // digits. So the filter runs on an equivalent problem: unknowns Phi' = D Phi with D the RMS
    // of each design column (1 for the biases), cofactors divided by their mean scale c, the
    // observations as they are (a common factor on every cofactor does not move the
    // estimate). Then N^-1 = c D^-1 P' D^-1 is the cofactor matrix in the original units.
    let mut col_ss = Vector3::<f64>::zeros();
    let mut r_scale = 0.0;
    let mut count = 0usize;
    // Observations as (l, z, R): every sample (R = I) or every pose mean (R = C_mean).
    let sample_r = setup.sample_cofactor();
    let weighting = PoseWeighting::new(&used, setup.robust, &mut warnings)?;
    let means = match setup.input {
        InputKind::Mean => Some(mean_observations(&used, &weighting.stats, &mut warnings)?),
        InputKind::Raw | InputKind::Denoised => None,
    };
    type Visit<'v> =
        &'v mut dyn FnMut(&Vector3<f64>, &Vector3<f64>, &Matrix3<f64>) -> Result<(), LsqError>;
    let for_each = |f: Visit<'_>| -> Result<(), LsqError> {
        for (k, (a, pose)) in refs.iter().zip(&used).enumerate() {
            match &means {
                Some(m) => f(&m[k].mean, a, &m[k].cofactor)?,
                None => {
                    for s in &pose.samples {
                        // A zero robust weight (Tukey) drops the sample.
                        let w = weighting.weight(k, s);
                        if w > 0.0 {
                            f(s, a, &(sample_r * w.recip()))?;
                        }
                    }
                }
            }
        }
        Ok(())
    };
    for_each(&mut |l, _, r| {
        col_ss += l.component_mul(l);
        r_scale += r.trace() / 3.0;
        count += 1;
        Ok(())
    })?;
    let col_rms = (col_ss / count.max(1) as f64).map(f64::sqrt);
    let r_scale = r_scale / count.max(1) as f64;
    if !(r_scale > 0.0 && r_scale.is_finite()) || col_rms.iter().any(|v| v.is_nan() || *v <= 0.0) {
        return Err(LsqError::NonFinite(
            "RLS scaling (an axis reads zero throughout?)",
        ));
    }
    let d = SVector::<f64, U>::from_fn(|i, _| match ErrorModel::m_position(i) {
        None => 1.0,
        Some((_, c)) => col_rms[c],
    });
    let d_inv_v = d.map(|v| 1.0 / v);
    let r_scale_inv = r_scale.recip();
    let d_inv = SMatrix::<f64, U, U>::from_diagonal(&d_inv_v);
    let mut filter =
        RecursiveLeastSquares::<U>::new(x0.component_mul(&d), options.p0, options.forgetting)?;
    for_each(&mut |l, a, r| {
        // Unknowns scaled by D, cofactors by 1/c; observations as they are. A common factor
        // on every cofactor leaves the estimate unchanged. (H D^-1: column j by 1 / d_j.)
        let mut h = inverse_design::<U>(model, l);
        for (j, dj) in d_inv_v.iter().enumerate() {
            h.column_mut(j).scale_mut(*dj);
        }
        let z = a - fixed_q * l;
        filter.update(&h, &z, &(r * r_scale_inv))
    })?;
    let phi = d_inv * filter.x();
    // P' = (sum H'^T (R/c)^-1 H')^-1 = D N^-1 D / c, so N^-1 = c D^-1 P' D^-1.
    let p_orig = d_inv * filter.p() * d_inv * r_scale;
    // Phi -> (Q, B') -> (M, B).
    let mut q = fixed_q;
    let mut bp = Vector3::zeros();
    for i in 0..U {
        match ErrorModel::m_position(i) {
            None => bp[i] = phi[i],
            Some((r, c)) => q[(r, c)] = phi[i],
        }
    }
    // A posteriori variance factor from the final state's residuals. The noise lives in the
    // observations `l`, so the residual `e = a - Q l + B'` has the covariance `Q C_l Q^T`
    // (not `C_l`: in raw counts the two differ by the scale squared). `vtpv_l` weighs by
    // `C_l` as the filter did: the covariance `P vtpv_l / r` is the same either way (a common
    // factor on every cofactor cancels), but sigma0 and its chi-square test need the
    // propagated weights.
    let (mut vtpv_l, mut vtpv) = (0.0, 0.0);
    let mut n_obs = 0usize;
    // The weights of an observation of cofactor `r`: `C_l^-1` and `(Q C_l Q^T)^-1`.
    let weights = |r: &Matrix3<f64>| -> Result<(Matrix3<f64>, Matrix3<f64>), LsqError> {
        let inverse = |m: Matrix3<f64>| {
            m.try_inverse()
                .ok_or(LsqError::NonFinite("RLS observation covariance"))
        };
        Ok((inverse(*r)?, inverse(q * r * q.transpose())?))
    };
    // The weights of the last cofactor seen: a pose's samples share one (up to a robust
    // weight, which only scales it).
    let mut cached: Option<(Matrix3<f64>, Matrix3<f64>, Matrix3<f64>)> = None;
    for_each(&mut |l, a, r| {
        let e = a - fixed_q * l - inverse_design::<U>(model, l) * phi;
        let (w_l, w) = match &cached {
            Some((rc, w_l, w)) if rc == r => (*w_l, *w),
            _ => {
                let (w_l, w) = weights(r)?;
                cached = Some((*r, w_l, w));
                (w_l, w)
            }
        };
        vtpv_l += (e.transpose() * w_l * e)[(0, 0)];
        vtpv += (e.transpose() * w * e)[(0, 0)];
        n_obs += 3;
        Ok(())
    })?;
    // DD: the within-pose scatter of the samples before denoising (Setup::undenoised).
    // The residual is affine in the observation, e = e0 + J l, so a pose's samples add
    // tr(J^T W J S) for their scatter S about its mean.
    if let Some(raw) = setup.undenoised_of(poses, &used)? {
        let e_at = |l: &Vector3<f64>| -fixed_q * l - inverse_design::<U>(model, l) * phi;
        let e0 = e_at(&Vector3::zeros());
        let j = Matrix3::from_columns(&[
            e_at(&Vector3::x()) - e0,
            e_at(&Vector3::y()) - e0,
            e_at(&Vector3::z()) - e0,
        ]);
        let (w_l, w) = weights(&sample_r)?;
        for (raw, st) in raw.iter().zip(&weighting.stats) {
            let ds = raw.scatter - st.covariance * st.count.saturating_sub(1) as f64;
            vtpv_l += (j.transpose() * w_l * j * ds).trace();
            vtpv += (j.transpose() * w * j * ds).trace();
        }
    }
    let redundancy = n_obs.saturating_sub(U);
    let (s0sq_l, s0sq) = if redundancy > 0 {
        (vtpv_l / redundancy as f64, vtpv / redundancy as f64)
    } else {
        (f64::NAN, f64::NAN)
    };
    let m = q
        .try_inverse()
        .ok_or(imu_model::ModelError::SingularMatrix { rcond: 0.0 })?;
    let b = m * bp;
    let calibration = Calibration { m, b };
    // Jacobian d(params)/d(Phi).
    let mut jac = DMatrix::<f64>::zeros(U, U);
    for j in 0..U {
        let (dm, db) = match ErrorModel::m_position(j) {
            None => {
                let mut e = Vector3::zeros();
                e[j] = 1.0;
                (Matrix3::zeros(), m * e)
            }
            Some((r, c)) => {
                let mut e = Matrix3::zeros();
                e[(r, c)] = 1.0;
                (-m * e * m, -m * e * b)
            }
        };
        for i in 0..U {
            jac[(i, j)] = match ErrorModel::m_position(i) {
                None => db[i],
                Some((r, c)) => dm[(r, c)],
            };
        }
    }
    let p = DMatrix::from_column_slice(U, U, p_orig.as_slice());
    // `P` carries the filter's weights in the units of `l`, and `s0sq_l` the same factor
    // inverted, so `J P J^T s0sq_l` is the covariance; divided by the variance factor of the
    // propagated weights it is the a-priori covariance.
    // (Residuals of exactly zero, noise-free data, leave no ratio: the covariance is then
    // zero with relative weights whatever it is.)
    let ratio = if s0sq > 0.0 { s0sq_l / s0sq } else { 1.0 };
    let apriori = &jac * p * jac.transpose() * ratio;
    let cond = crate::dense::spd_inverse(&DMatrix::from_column_slice(U, U, p_orig.as_slice()))
        .map_or(f64::INFINITY, |info| crate::dense::scaled_condition(&info));
    let iterations = filter.updates();
    Finish {
        setup,
        method: Method::Rls,
        used,
    }
    .result(
        calibration,
        apriori,
        s0sq,
        s0sq.sqrt(),
        redundancy,
        iterations,
        cond,
        faces,
        warnings,
    )
}
