//! Closed-form start values for the multi-position method: an algebraic ellipsoid fit.
//!
//! A static triad's outputs lie on the ellipsoid `(l - B)^T W (l - B) = r^2` with
//! `W = Q^T Q`, `Q = M^-1`. In coordinates centred and scaled for conditioning,
//! `p = (l - c) / s`, the quadric `p^T A p + 2 g^T p = 1` is linear in its nine
//! coefficients; its centre is `p0 = -A^-1 g` and `W' = A / (1 + p0^T A p0)`. Back in `l`:
//! `B = c + s p0`, `W = r^2 W' / s^2`. `Q` is then the factor of `W` of the model's shape:
//! lower triangular (from a Cholesky factor of the index-reversed `W`) for nine parameters,
//! the symmetric square root for twelve.

use imu_model::{Calibration, ErrorModel};
use nalgebra::{DMatrix, DVector, Matrix3, SVector, Vector3};

use crate::LsqError;

/// Start values from pose means: an ellipsoid fit (9 or 12 parameters, at least nine
/// poses), a sphere fit (bias only, at least four), or the mean of the means (bias only,
/// fewer poses, or when `|l - B|` is dominated by noise as for a gyroscope; pass
/// `sphere = false`).
///
/// ```
/// use imu_lsq::ellipsoid_start;
/// use imu_model::{Calibration, ErrorModel};
/// use nalgebra::Vector3;
/// // Raw counts: 33000 counts offset, 415 counts per m/s^2.
/// let truth = Calibration::from_params(ErrorModel::NineParam,
///     &[33124.0, 33275.0, 32364.0, 414.5, 412.1, 414.5, 1.46, 3.69, 8.83]).unwrap();
/// let dirs = [[1.,0.,0.],[-1.,0.,0.],[0.,1.,0.],[0.,-1.,0.],[0.,0.,1.],[0.,0.,-1.],
///             [1.,1.,0.],[1.,0.,1.],[0.,1.,1.],[-1.,-1.,1.],[1.,-1.,-1.]];
/// let means: Vec<Vector3<f64>> = dirs.iter()
///     .map(|d| truth.forward(&(Vector3::from(*d).normalize() * 9.81))).collect();
/// let start = ellipsoid_start(ErrorModel::NineParam, &means, 9.81, true).unwrap();
/// assert!((start.m - truth.m).norm() < 1e-6 && (start.b - truth.b).norm() < 1e-6);
/// ```
pub fn ellipsoid_start(
    model: ErrorModel,
    means: &[Vector3<f64>],
    r: f64,
    sphere: bool,
) -> Result<Calibration, LsqError> {
    let n = means.len();
    if n == 0 {
        return Err(LsqError::NoStartValues("no poses".into()));
    }
    let c = means.iter().sum::<Vector3<f64>>() / n as f64;
    if model == ErrorModel::BiasOnly {
        if !sphere || n < 4 {
            return Ok(Calibration {
                m: Matrix3::identity(),
                b: c,
            });
        }
        return sphere_fit(means, c).map(|(b, _)| Calibration {
            m: Matrix3::identity(),
            b,
        });
    }
    if n < 9 {
        return Err(LsqError::TooFewPoses {
            needed: 9,
            got: n,
            distinct: false,
        });
    }
    let s = (means.iter().map(|m| (m - c).norm_squared()).sum::<f64>() / n as f64).sqrt();
    if !(s > 0.0 && s.is_finite()) {
        return Err(LsqError::NoStartValues("all pose means coincide".into()));
    }
    let row = |m: &Vector3<f64>| {
        let p = (m - c) / s;
        [
            p.x * p.x,
            p.y * p.y,
            p.z * p.z,
            2.0 * p.x * p.y,
            2.0 * p.x * p.z,
            2.0 * p.y * p.z,
            2.0 * p.x,
            2.0 * p.y,
            2.0 * p.z,
        ]
    };
    // The normal equations where their factor shows a condition below 1e8 (a well-spread
    // design: the start's error is then far below the noise); otherwise QR, then the SVD.
    let normal = crate::dense::normal_lstsq(means.iter().map(|m| (row(m), 1.0)), 1e8);
    let a = || DMatrix::from_fn(n, 9, |i, j| row(&means[i])[j]);
    let ones = DVector::repeat(n, 1.0);
    let t = match normal.or_else(|| {
        crate::dense::well_conditioned_lstsq(&a(), &ones, 1e9)
            .map(|x| SVector::from_column_slice(x.as_slice()))
    }) {
        Some(x) => x,
        None => {
            let a = a();
            // The QR factor could not show `s_max / s_min < 1e9`: the SVD decides.
            let fit = crate::dense::lstsq(&a, &ones, 1e-12)
                .ok_or_else(|| LsqError::NoStartValues("non-finite pose means".into()))?;
            if fit.s_min.is_nan() || fit.s_min <= 1e-9 * fit.s_max || a.nrows() < a.ncols() {
                let rank = crate::dense::lstsq(&a, &ones, 1e-9).map_or(0, |f| f.rank);
                return Err(LsqError::TooFewPoses {
                    needed: 9,
                    got: rank,
                    distinct: true,
                });
            }
            SVector::from_column_slice(fit.x.as_slice())
        }
    };
    let aq = Matrix3::new(t[0], t[3], t[4], t[3], t[1], t[5], t[4], t[5], t[2]);
    let g = Vector3::new(t[6], t[7], t[8]);
    let aq_inv = aq
        .try_inverse()
        .ok_or_else(|| LsqError::NoStartValues("degenerate quadric".into()))?;
    let p0 = -aq_inv * g;
    let k = 1.0 + p0.dot(&(aq * p0));
    let w = aq * (r * r / (k * s * s));
    let b = c + p0 * s;
    let q = match model {
        ErrorModel::NineParam => lower_factor(&w)?,
        _ => symmetric_sqrt(&w)?,
    };
    let m = q
        .try_inverse()
        .ok_or_else(|| LsqError::NoStartValues("singular scale".into()))?;
    Ok(Calibration { m, b })
}

/// A rough centre of the pose means (the bias, to within scale errors): a sphere fit's
/// centre, or the mean of the means when fewer than four poses or the fit fails.
pub(crate) fn rough_center(means: &[Vector3<f64>]) -> Vector3<f64> {
    let c = means.iter().sum::<Vector3<f64>>() / means.len().max(1) as f64;
    if means.len() < 4 {
        return c;
    }
    sphere_fit(means, c).map(|(b, _)| b).unwrap_or(c)
}

/// Sphere fit `|l|^2 = 2 B . l + (rho^2 - |B|^2)`, linear in `(B, k)`.
fn sphere_fit(means: &[Vector3<f64>], c: Vector3<f64>) -> Result<(Vector3<f64>, f64), LsqError> {
    let n = means.len();
    let row = |m: &Vector3<f64>| {
        let d = m - c;
        ([2.0 * d.x, 2.0 * d.y, 2.0 * d.z, 1.0], d.norm_squared())
    };
    let sol = match crate::dense::normal_lstsq(means.iter().map(row), 1e8) {
        Some(x) => x,
        None => {
            let a = DMatrix::from_fn(n, 4, |i, j| row(&means[i]).0[j]);
            let y = DVector::from_fn(n, |i, _| row(&means[i]).1);
            let x = match crate::dense::well_conditioned_lstsq(&a, &y, 1e9) {
                Some(x) => x,
                None => {
                    crate::dense::lstsq(&a, &y, 1e-12)
                        .ok_or_else(|| LsqError::NoStartValues("non-finite pose means".into()))?
                        .x
                }
            };
            SVector::from_column_slice(x.as_slice())
        }
    };
    let b = Vector3::new(sol[0], sol[1], sol[2]);
    let rho2 = sol[3] + b.norm_squared();
    if rho2.is_nan() || rho2 <= 0.0 {
        return Err(LsqError::NoStartValues("sphere fit gave no radius".into()));
    }
    Ok((c + b, rho2.sqrt()))
}

/// Lower-triangular `Q` with `Q^T Q = W`: with `J` the exchange matrix, `J W J = R^T R`
/// (Cholesky, `R` upper), and `Q = J R J`.
fn lower_factor(w: &Matrix3<f64>) -> Result<Matrix3<f64>, LsqError> {
    let j = Matrix3::new(0.0, 0.0, 1.0, 0.0, 1.0, 0.0, 1.0, 0.0, 0.0);
    let chol = (j * w * j)
        .cholesky()
        .ok_or_else(|| LsqError::NoStartValues("the fitted quadric is not an ellipsoid".into()))?;
    let r = chol.l().transpose();
    Ok(j * r * j)
}

fn symmetric_sqrt(w: &Matrix3<f64>) -> Result<Matrix3<f64>, LsqError> {
    let e = w.symmetric_eigen();
    if e.eigenvalues.iter().any(|&v| v.is_nan() || v <= 0.0) {
        return Err(LsqError::NoStartValues(
            "the fitted quadric is not an ellipsoid".into(),
        ));
    }
    let d = Matrix3::from_diagonal(&e.eigenvalues.map(f64::sqrt));
    Ok(e.eigenvectors * d * e.eigenvectors.transpose())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lower_factor_is_lower_and_exact() {
        let q = Matrix3::new(2.0, 0.0, 0.0, 0.3, 1.5, 0.0, -0.2, 0.1, 0.9);
        let w = q.transpose() * q;
        let f = lower_factor(&w).unwrap();
        assert!((f - q).norm() < 1e-12, "{f}");
    }

    #[test]
    fn too_few_poses_for_an_ellipsoid() {
        let means = vec![Vector3::new(1.0, 0.0, 0.0); 8];
        assert!(matches!(
            ellipsoid_start(ErrorModel::NineParam, &means, 1.0, true),
            Err(LsqError::TooFewPoses {
                needed: 9,
                got: 8,
                ..
            })
        ));
    }
}
