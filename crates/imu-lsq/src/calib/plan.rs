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

/// A turn between two still poses, as the rotation method ([`crate::gyro_rotations`]) sees
/// it: from the pose whose up direction is `up_before`, about `axis`, by `angle_rad`
/// (right-handed, device frame).
#[derive(Clone, Debug, PartialEq)]
pub struct Turn {
    /// The up direction (unit; the accelerometer's reading direction) before the turn.
    pub up_before: Vector3<f64>,
    /// The axis turned about (unit).
    pub axis: Vector3<f64>,
    /// The angle, rad.
    pub angle_rad: f64,
}

impl Turn {
    /// The up direction after the turn: gravity stays put in the world, so in the device
    /// frame it turns the other way, `R(axis, -angle) up`.
    ///
    /// ```
    /// use imu_lsq::Turn;
    /// use nalgebra::Vector3;
    /// let t = Turn { up_before: Vector3::z(), axis: Vector3::y(), angle_rad: std::f64::consts::FRAC_PI_2 };
    /// // Screen up, turned a quarter about the long axis: the left edge is now up.
    /// assert!((t.up_after() - Vector3::new(-1.0, 0.0, 0.0)).norm() < 1e-12);
    /// ```
    pub fn up_after(&self) -> Vector3<f64> {
        let r = nalgebra::UnitQuaternion::from_scaled_axis(self.axis.normalize() * self.angle_rad);
        r.inverse() * self.up_before
    }
}

/// The noise and timing a planned turn is predicted with.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub struct TurnNoise {
    /// Variance of one component of a still pose's up direction (the accelerometer's sample
    /// variance over `g^2 N`).
    pub direction_variance: f64,
    /// The gyroscope's white noise, rad/s per sample.
    pub gyro_std_radps: f64,
    /// The gyroscope's sample rate, Hz.
    pub rate_hz: f64,
    /// How fast the device is turned, rad/s.
    pub turn_rate_radps: f64,
}

impl TurnNoise {
    /// Noise of a phone: accelerometer `accel_std` (m/s^2 per sample) over `samples` per
    /// pose at gravity `g`, gyroscope `gyro_std` (rad/s per sample) at `rate_hz`, turned at
    /// 1 rad/s.
    pub fn new(accel_std: f64, samples: usize, g: f64, gyro_std: f64, rate_hz: f64) -> Self {
        Self {
            direction_variance: accel_std * accel_std / (g * g * samples.max(1) as f64),
            gyro_std_radps: gyro_std,
            rate_hz,
            turn_rate_radps: 1.0,
        }
    }

    /// Variance of one component of a turn's residual `D^T u_before - u_after`: both poses'
    /// directions, and the angle the gyroscope's noise integrates to over the turn
    /// (`sigma_g^2 T / rate`).
    fn residual_variance(&self, angle_rad: f64) -> f64 {
        let t = angle_rad.abs() / self.turn_rate_radps;
        2.0 * self.direction_variance + self.gyro_std_radps.powi(2) * t / self.rate_hz
    }
}

/// The information `J^T J / sigma^2` one turn adds to the rotation method's estimate of
/// the gyroscope's `M` entries (`u x u`, `u` = 6 for the 9-parameter model, 9 for the
/// 12-parameter), at the gyroscope `m` (the identity for a nominal one). The Jacobian is
/// [`crate::gyro_rotations`]' own, of a turn simulated at a constant rate.
///
/// ```
/// use imu_lsq::{turn_information, Turn, TurnNoise};
/// use imu_model::ErrorModel;
/// use nalgebra::{Matrix3, Vector3};
/// let noise = TurnNoise::new(0.01, 500, 9.81, 0.003, 100.0);
/// let ideal = Matrix3::identity();
/// let info = |up_before, axis| {
///     let t = Turn { up_before, axis, angle_rad: 1.5708 };
///     turn_information(ErrorModel::NineParam, &ideal, &t, &noise).unwrap()
/// };
/// // Lying flat and tipped over about x: the x scale is seen.
/// let tipped = info(Vector3::z(), Vector3::x());
/// let unit = tipped[(0, 0)];
/// assert!(unit > 0.0);
/// // Turned about the vertical, gravity stays put but for the tilt a misalignment gives
/// // the axis the gyroscope reports; a scale only changes the angle. The entries seen, of
/// // (sx, sy, sz, myx, mzx, mzy):
/// let seen = |up: Vector3<f64>| -> Vec<usize> {
///     let m = info(up, up);
///     (0..6).filter(|&i| m[(i, i)] > 1e-6 * unit).collect()
/// };
/// assert_eq!(seen(Vector3::z()), Vec::<usize>::new()); // z up: nothing, sz included
/// assert_eq!(seen(Vector3::x()), [3, 4]); // x up: myx and mzx
/// assert_eq!(seen(Vector3::y()), [5]); // y up: mzy
/// ```
pub fn turn_information(
    model: ErrorModel,
    m: &Matrix3<f64>,
    turn: &Turn,
    noise: &TurnNoise,
) -> Result<DMatrix<f64>, LsqError> {
    let pos = super::rotations::m_positions(model);
    if pos.is_empty() {
        return Err(LsqError::InvalidOption(
            "the rotation method estimates scale and misalignment: use the 9- or 12-parameter model".into(),
        ));
    }
    let ok = |v: f64| v > 0.0 && v.is_finite();
    if !(ok(noise.rate_hz)
        && ok(noise.turn_rate_radps)
        && noise.direction_variance >= 0.0
        && noise.gyro_std_radps >= 0.0
        && turn.angle_rad.is_finite()
        && turn.angle_rad != 0.0
        && ok(turn.axis.norm())
        && ok(turn.up_before.norm()))
    {
        return Err(LsqError::InvalidOption(format!(
            "a planned turn needs an axis, a non-zero angle, an up direction and positive rates: {turn:?}, {noise:?}"
        )));
    }
    let axis = turn.axis.normalize();
    let duration = turn.angle_rad.abs() / noise.turn_rate_radps;
    let n = ((duration * noise.rate_hz).ceil() as usize).max(2) + 1;
    let dt_ns = duration * 1e9 / (n - 1) as f64;
    let w = axis * (turn.angle_rad.signum() * noise.turn_rate_radps);
    let reading = m * w;
    let pair = super::RotationPair {
        before: turn.up_before.normalize(),
        after: Turn {
            up_before: turn.up_before.normalize(),
            axis,
            angle_rad: turn.angle_rad,
        }
        .up_after(),
        timestamps_ns: (0..n).map(|i| (i as f64 * dt_ns).round() as i64).collect(),
        samples: vec![reading; n],
    };
    let x: Vec<f64> = pos.iter().map(|(r, c)| m[(*r, *c)]).collect();
    let j = super::rotations::jacobian(std::slice::from_ref(&pair), &x, &pos, &Vector3::zeros())
        .ok_or(LsqError::NonFinite("Jacobian of a planned turn"))?;
    let var = noise.residual_variance(turn.angle_rad);
    if !ok(var) {
        return Err(LsqError::InvalidOption(
            "a planned turn needs some noise (accelerometer or gyroscope) to weigh it".into(),
        ));
    }
    Ok(j.transpose() * j / var)
}

/// One turn of a [`greedy_turns`] sequence and the predicted std of every `M` entry after
/// it.
#[derive(Clone, Debug, PartialEq)]
pub struct TurnStep {
    /// The turn.
    pub turn: Turn,
    /// Predicted std of each `M` entry after it (with those before), in the order of the
    /// model's parameters from the fourth on.
    pub std: Vec<f64>,
}

/// Up to `count` turns for the rotation method, each starting where the one before ended
/// (the first at `start_up`), chosen greedily among quarter and half turns about the device
/// axes x, y, z: D-optimal, or the smallest worst std/target with
/// [`DesignCriterion::WorstStd`] (one target per `M` entry). Stops early once `stop` holds
/// for the predicted stds. The prior is the same weak one as [`greedy_design`]'s.
///
/// ```
/// use imu_lsq::{greedy_turns, DesignCriterion, TurnNoise};
/// use imu_model::ErrorModel;
/// use nalgebra::{Matrix3, Vector3};
/// let noise = TurnNoise::new(0.01, 500, 9.81, 0.003, 100.0);
/// let plan = greedy_turns(ErrorModel::NineParam, &Matrix3::identity(), &Vector3::z(), 8,
///     &noise, &DesignCriterion::DOptimal, |_| false).unwrap();
/// assert_eq!(plan.len(), 8);
/// // Every axis turned about at least once: every scale determined.
/// for a in 0..3 {
///     assert!(plan.iter().any(|s| s.turn.axis[a].abs() > 0.5));
/// }
/// assert!(plan[7].std.iter().all(|s| *s < 5e-3));
/// ```
pub fn greedy_turns(
    model: ErrorModel,
    m: &Matrix3<f64>,
    start_up: &Vector3<f64>,
    count: usize,
    noise: &TurnNoise,
    criterion: &DesignCriterion,
    stop: impl Fn(&[f64]) -> bool,
) -> Result<Vec<TurnStep>, LsqError> {
    let u = super::rotations::m_positions(model).len();
    if let DesignCriterion::WorstStd(t) = criterion
        && (t.len() != u || t.iter().any(|v| v.is_nan() || *v <= 0.0 || v.is_infinite()))
    {
        return Err(LsqError::InvalidOption(format!(
            "the worst-std criterion needs {u} positive targets (one per M entry), got {t:?}"
        )));
    }
    let prior = DMatrix::<f64>::identity(u, u);
    let mut n = DMatrix::<f64>::zeros(u, u);
    let mut up = start_up
        .try_normalize(f64::MIN_POSITIVE)
        .ok_or_else(|| LsqError::InvalidOption("the first pose needs an up direction".into()))?;
    let quarter = std::f64::consts::FRAC_PI_2;
    let mut steps = Vec::new();
    for _ in 0..count {
        // (worst std/target, log det, turn, information) of every candidate.
        let mut scored: Vec<(f64, f64, Turn, DMatrix<f64>)> = Vec::new();
        for axis in [Vector3::x(), Vector3::y(), Vector3::z()] {
            for angle in [quarter, -quarter, 2.0 * quarter] {
                let turn = Turn {
                    up_before: up,
                    axis,
                    angle_rad: angle,
                };
                let info = &n + turn_information(model, m, &turn, noise)?;
                let log_det = crate::dense::spd_log_det(&(&info + &prior))
                    .ok_or(LsqError::NonFinite("the planned information"))?;
                let worst = match criterion {
                    DesignCriterion::DOptimal => 0.0,
                    DesignCriterion::WorstStd(t) => predicted_std(&info, 1.0)?
                        .iter()
                        .zip(t)
                        .map(|(s, t)| s / t)
                        .fold(0.0, f64::max),
                };
                scored.push((worst, log_det, turn, info));
            }
        }
        // The smallest worst ratio; among turns that tie on it (no single turn lowers the
        // worst std while several entries are still undetermined), the largest determinant.
        let least = scored.iter().map(|s| s.0).fold(f64::INFINITY, f64::min);
        let Some((_, _, turn, info)) = scored
            .into_iter()
            .filter(|s| s.0 <= least * (1.0 + 1e-6))
            .max_by(|a, b| a.1.total_cmp(&b.1))
        else {
            break;
        };
        n = info;
        up = turn.up_after();
        let std = predicted_std(&n, 1.0)?;
        let done = stop(&std);
        steps.push(TurnStep { turn, std });
        if done {
            break;
        }
    }
    Ok(steps)
}
