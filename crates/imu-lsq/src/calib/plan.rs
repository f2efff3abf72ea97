//! Planning a multi-position session: the information a still pose adds to MP, and a
//! greedy choice of the next attitudes.
//!
//! For MP on pose means (method.md 5.3) a pose enters one condition
//! `f = |M^-1 (l - B)| - r = 0` with weight `1 / m`, `m = b^T C_l b` (`b = df/dl`, `C_l` the
//! covariance of the pose's mean). At the current estimate a pose whose true specific force
//! points along the unit vector `u` (sensor frame) reads `l = M r u + B`, so its row of
//! the design, `a = df/dx`, and `m` depend only on `u`, the estimate and the pose's noise:
//! the information `N + a a^T / m` after any further pose, and so the covariance
//! `N^-1` (absolute weights: `sigma0 = 1`), is known before the pose is recorded.
//!
//! The choice is greedy over candidate directions: D-optimal (the largest
//! `det(N + a a^T / m)`, i.e. the largest predicted variance `a^T N^-1 a / m` of the new
//! condition: it shrinks the volume of the confidence ellipsoid most and does not depend on
//! the parameters' units) or, given a target std per parameter, the smallest worst ratio of
//! predicted std to target.

use imu_model::{Calibration, ErrorModel};
use nalgebra::{DMatrix, DVector, Matrix3, Vector3};

use crate::LsqError;

/// The information one still pose adds to an MP fit: `a a^T / m` (`u x u`).
///
/// `direction` is the true specific force's direction in the sensor frame (any length),
/// `r` the reference magnitude, `mean_covariance` the covariance of the pose's mean.
///
/// ```
/// use imu_lsq::pose_information;
/// use imu_model::{Calibration, ErrorModel};
/// use nalgebra::{Matrix3, Vector3};
/// let ideal = Calibration { m: Matrix3::identity(), b: Vector3::zeros() };
/// let c = Matrix3::identity() * 1e-6;
/// let n = pose_information(ErrorModel::NineParam, &ideal, 9.8, &Vector3::z(), &c).unwrap();
/// // Flat, screen up: the pose speaks of bz and sz (df/dbz = -1, df/dszz = -9.8), nothing else.
/// assert!((n[(2, 2)] - 1e6).abs() < 1e-3 && (n[(5, 5)] - 9.8 * 9.8 * 1e6).abs() < 1.0);
/// assert!(n[(0, 0)].abs() < 1e-9 && n[(3, 3)].abs() < 1e-9);
/// ```
pub fn pose_information(
    model: ErrorModel,
    estimate: &Calibration,
    r: f64,
    direction: &Vector3<f64>,
    mean_covariance: &Matrix3<f64>,
) -> Result<DMatrix<f64>, LsqError> {
    let (a, m) = condition_row(model, estimate, r, direction, mean_covariance)?;
    Ok(&a * a.transpose() / m)
}

/// `(df/dx, m)` of a pose along `direction`.
fn condition_row(
    model: ErrorModel,
    estimate: &Calibration,
    r: f64,
    direction: &Vector3<f64>,
    mean_covariance: &Matrix3<f64>,
) -> Result<(DVector<f64>, f64), LsqError> {
    let norm = direction.norm();
    if !(norm > 0.0 && norm.is_finite() && r > 0.0 && r.is_finite()) {
        return Err(LsqError::InvalidOption(format!(
            "a planned pose needs a direction and a positive reference, got {direction:?} and {r}"
        )));
    }
    let corrector = estimate.corrector()?;
    // At the estimate the corrected reading is exactly r u.
    let a_vec = direction / norm * r;
    let q = corrector.m_inverse();
    let g = q.transpose() * a_vec / r;
    let u = model.param_count();
    let row = DVector::from_fn(u, |i, _| match ErrorModel::m_position(i) {
        None => -g[i],
        Some((rr, c)) => -g[rr] * a_vec[c],
    });
    let m = (g.transpose() * mean_covariance * g)[(0, 0)];
    if !(m > 0.0 && m.is_finite()) {
        return Err(LsqError::InvalidOption(
            "the covariance of a planned pose's mean must be positive definite".into(),
        ));
    }
    Ok((row, m))
}

/// How [`greedy_design`] chooses the next pose.
#[derive(Clone, Debug, PartialEq)]
pub enum DesignCriterion {
    /// The largest determinant of the information (the smallest confidence volume).
    DOptimal,
    /// The smallest `max_j std_j / target_j` (one target per parameter, in its units).
    WorstStd(Vec<f64>),
}

/// One pose of a design: which candidate, and the predicted std of every parameter once it
/// is recorded (with those before it).
#[derive(Clone, Debug, PartialEq)]
pub struct DesignStep {
    /// Index into the candidates.
    pub candidate: usize,
    /// Predicted std of each parameter after this pose, in the parameters' units.
    pub std: Vec<f64>,
}

/// Predicted std of every parameter from information `n` plus a weak prior of std
/// `prior_sigma` on every parameter (what MP's default rank policy adds along directions
/// the data do not reach); a std near `prior_sigma` means "not determined yet".
///
/// ```
/// use imu_lsq::predicted_std;
/// use nalgebra::DMatrix;
/// let n = DMatrix::from_diagonal_element(2, 2, 1e6);
/// let s = predicted_std(&n, 1.0).unwrap();
/// assert!((s[0] - 1e-3).abs() < 1e-9);
/// ```
pub fn predicted_std(n: &DMatrix<f64>, prior_sigma: f64) -> Result<Vec<f64>, LsqError> {
    let u = n.nrows();
    let with_prior = n + DMatrix::identity(u, u) / (prior_sigma * prior_sigma);
    let c = crate::dense::spd_inverse(&with_prior).ok_or(LsqError::NonFinite(
        "the planned information is not positive definite",
    ))?;
    Ok((0..u).map(|i| c[(i, i)].max(0.0).sqrt()).collect())
}

/// Up to `count` next poses chosen greedily from `candidates` (directions in the sensor
/// frame; a candidate may be chosen again once the design holds as many distinct ones as
/// there are unknowns, MP's rule), starting from the information `start` (zero
/// for a session from scratch). Stops early once `stop` holds for the predicted stds.
///
/// ```
/// use imu_lsq::{greedy_design, DesignCriterion};
/// use imu_model::{Calibration, ErrorModel};
/// use nalgebra::{DMatrix, Matrix3, Vector3};
/// let ideal = Calibration { m: Matrix3::identity(), b: Vector3::zeros() };
/// // The 26 directions of a cube's faces, edges and corners.
/// let mut dirs = Vec::new();
/// for x in -1..=1 { for y in -1..=1 { for z in -1..=1 {
///     if (x, y, z) != (0, 0, 0) { dirs.push(Vector3::new(x as f64, y as f64, z as f64)); }
/// }}}
/// let c = Matrix3::identity() * 1e-6;
/// let plan = greedy_design(ErrorModel::NineParam, &ideal, 9.8, &c, &DMatrix::zeros(9, 9),
///     &dirs, 12, &DesignCriterion::DOptimal, |_| false).unwrap();
/// assert_eq!(plan.len(), 12);
/// // Twelve poses determine all nine parameters to about the noise of a mean (1e-3).
/// assert!(plan[11].std.iter().all(|s| *s < 5e-3));
/// ```
#[allow(clippy::too_many_arguments)]
pub fn greedy_design(
    model: ErrorModel,
    estimate: &Calibration,
    r: f64,
    mean_covariance: &Matrix3<f64>,
    start: &DMatrix<f64>,
    candidates: &[Vector3<f64>],
    count: usize,
    criterion: &DesignCriterion,
    stop: impl Fn(&[f64]) -> bool,
) -> Result<Vec<DesignStep>, LsqError> {
    let u = model.param_count();
    if start.nrows() != u || start.ncols() != u {
        return Err(LsqError::InvalidOption(format!(
            "start information is {}x{}, the {model} model has {u} parameters",
            start.nrows(),
            start.ncols()
        )));
    }
    if candidates.is_empty() {
        return Err(LsqError::InvalidOption("no candidate attitudes".into()));
    }
    if let DesignCriterion::WorstStd(t) = criterion
        && (t.len() != u || t.iter().any(|v| v.is_nan() || *v <= 0.0 || v.is_infinite()))
    {
        return Err(LsqError::InvalidOption(format!(
            "the worst-std criterion needs {u} positive targets, got {t:?}"
        )));
    }
    let rows = candidates
        .iter()
        .map(|d| condition_row(model, estimate, r, d, mean_covariance))
        .collect::<Result<Vec<_>, _>>()?;
    // The prior keeps the covariance finite while the design is incomplete; it is the same
    // weak prior MP itself adds along unobservable directions.
    let prior = DMatrix::<f64>::identity(u, u);
    let mut n = start.clone();
    let mut steps = Vec::new();
    for _ in 0..count {
        let c = crate::dense::spd_inverse(&(&n + &prior)).ok_or(LsqError::NonFinite(
            "the planned information is not positive definite",
        ))?;
        let mut best: Option<(usize, f64, DMatrix<f64>)> = None;
        // MP asks for as many distinct attitudes as unknowns: no candidate is taken twice
        // before that many are in the design.
        let distinct = {
            let mut seen: Vec<usize> = steps.iter().map(|s: &DesignStep| s.candidate).collect();
            seen.sort_unstable();
            seen.dedup();
            seen
        };
        for (k, (a, m)) in rows.iter().enumerate() {
            if distinct.len() < u
                && distinct.len() < rows.len()
                && distinct.binary_search(&k).is_ok()
            {
                continue;
            }
            // Sherman-Morrison: C' = C - C a a^T C / (m + a^T C a).
            let ca = &c * a;
            let q = a.dot(&ca);
            let c_new = &c - &ca * ca.transpose() / (m + q);
            let score = match criterion {
                DesignCriterion::DOptimal => q / m,
                DesignCriterion::WorstStd(t) => -(0..u)
                    .map(|i| c_new[(i, i)].max(0.0).sqrt() / t[i])
                    .fold(0.0, f64::max),
            };
            if best.as_ref().is_none_or(|(_, s, _)| score > *s) {
                best = Some((k, score, c_new));
            }
        }
        let Some((k, _, c_new)) = best else { break };
        let (a, m) = &rows[k];
        n += a * a.transpose() / *m;
        let std: Vec<f64> = (0..u).map(|i| c_new[(i, i)].max(0.0).sqrt()).collect();
        let done = stop(&std);
        steps.push(DesignStep { candidate: k, std });
        if done {
            break;
        }
    }
    Ok(steps)
}
