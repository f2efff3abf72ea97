//! The gyroscope's scale and misalignment from known-angle turns, as Ferraris (1995) and
//! imucal calibrate it: a full turn about each device axis between two still poses.
//!
//! A turn about a device axis `e_k` by the angle `theta` gives
//! `v = integral (l - B) dt = M integral w dt = M e_k theta`, so `v / theta` is column `k` of
//! `M`, whatever the turn's speed and whether the axis is vertical (the gravity-direction
//! method learns nothing from a turn about the vertical). Each motion's `v` is integrated
//! with the trapezoid rule; its number of turns is `|v| / (2 pi s)` with `s` the nominal
//! scale, its axis the largest component of `v`, its sign that component's (a positive
//! scale). A motion that is not a whole number of turns (within
//! [`TurnsOptions::tolerance`]) is left out and named; several turns about one axis are
//! averaged. A hand-held turn whose axis wobbles integrates to slightly less than its angle
//! (as in imucal); Earth rate over a turn of a few seconds is below 1e-4 of it.
//!
//! The covariance: `v` carries each sample's noise (trapezoid weights `d_i`:
//! `sum d_i^2 C`) and the bias's, fully correlated over the turn (`T^2 C_B`, and the
//! cross-covariance `-T/theta C_B` between a column and the bias).

use imu_model::{Calibration, ErrorModel, SensorKind};
use nalgebra::{DMatrix, Matrix3, Vector3};

use super::{InputKind, Method, Robust, RotationPair, Warning};
use crate::{CalibrationResult, LsqError, correlation};

/// Options of [`gyro_turns`].
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub struct TurnsOptions {
    /// How far from a whole number of turns a motion may be and still count, and how large a
    /// share of it may lie off its axis (default 0.15: a hand's full turn with a scale error
    /// of several percent; a full turn and a half turn about another axis in one motion is
    /// 1.12 turns with 0.45 off its axis, and is left out).
    pub tolerance: f64,
}

impl Default for TurnsOptions {
    fn default() -> Self {
        Self { tolerance: 0.15 }
    }
}

/// One turn as a column of `M`: the column, its noise covariance, and `T / theta` (how the
/// bias enters it).
type Column = (Vector3<f64>, Matrix3<f64>, f64);

/// One turn's integral and its covariance.
struct Integrated {
    v: Vector3<f64>,
    cov: Matrix3<f64>,
    duration_s: f64,
}

fn integrate_turn(p: &RotationPair, bias: &Vector3<f64>, sample_cov: &Matrix3<f64>) -> Integrated {
    let t = &p.timestamps_ns;
    let mut v = Vector3::zeros();
    let mut weights = vec![0.0; t.len()];
    for i in 0..t.len().saturating_sub(1) {
        let dt = (t[i + 1] - t[i]) as f64 * 1e-9;
        v += (p.samples[i] + p.samples[i + 1] - 2.0 * bias) * (dt / 2.0);
        weights[i] += dt / 2.0;
        weights[i + 1] += dt / 2.0;
    }
    let w2: f64 = weights.iter().map(|w| w * w).sum();
    Integrated {
        v,
        cov: sample_cov * w2,
        duration_s: (t[t.len() - 1] - t[0]) as f64 * 1e-9,
    }
}

/// The gyroscope's full `M` from whole turns about its three axes (module docs): `motions`
/// are the gyroscope's readings between consecutive still poses (their directions are not
/// used), `bias` and `bias_cov` the still bias and its covariance, `sample_cov` one
/// reading's noise covariance, `scale_guess` the nominal units per rad/s (1 for rad/s).
///
/// ```
/// use imu_lsq::{gyro_turns, RotationPair, TurnsOptions};
/// use nalgebra::{Matrix3, Vector3};
/// // A gyroscope of M = diag(1.02, 0.99, 1.01) turned once about each axis in 4 s.
/// let m = Matrix3::from_diagonal(&Vector3::new(1.02, 0.99, 1.01));
/// let b = Vector3::new(1e-3, -2e-3, 5e-4);
/// let motions: Vec<RotationPair> = (0..3).map(|k| {
///     let t: Vec<i64> = (0..=400).map(|i| i * 10_000_000).collect();
///     let w = Vector3::ith(k, std::f64::consts::TAU / 4.0);
///     let samples = t.iter().map(|_| m * w + b).collect();
///     RotationPair { before: Vector3::z(), after: Vector3::z(), timestamps_ns: t, samples }
/// }).collect();
/// let r = gyro_turns(&motions, b, Matrix3::zeros(), Matrix3::identity() * 1e-6, 1.0,
///                    &TurnsOptions::default()).unwrap();
/// assert!((r.calibration.m - m).amax() < 1e-12);
/// ```
pub fn gyro_turns(
    motions: &[RotationPair],
    bias: Vector3<f64>,
    bias_cov: Matrix3<f64>,
    sample_cov: Matrix3<f64>,
    scale_guess: f64,
    options: &TurnsOptions,
) -> Result<CalibrationResult, LsqError> {
    if !(scale_guess.is_finite() && scale_guess.abs() > 0.0) {
        return Err(LsqError::InvalidOption(format!(
            "the nominal gyroscope scale must be finite and non-zero, got {scale_guess}"
        )));
    }
    let mut warnings = Vec::new();
    // Per axis: the columns and their covariances, and the bias cross-covariance factor.
    let mut per_axis: [Vec<Column>; 3] = Default::default();
    let mut samples_used = 0;
    for (k, p) in motions.iter().enumerate() {
        let label = format!("motion {}", k + 1);
        if let Some(reason) = super::rotations::unusable_motion(p, &Default::default()) {
            warnings.push(Warning::MotionLeftOut { label, reason });
            continue;
        }
        let int = integrate_turn(p, &bias, &sample_cov);
        let turns = int.v.norm() / (std::f64::consts::TAU * scale_guess.abs());
        let whole = turns.round();
        let axis = int.v.iamax();
        // The part of the turn off its axis, as a share of the whole.
        let off_axis = (int.v - Vector3::ith(axis, int.v[axis])).norm() / int.v.norm();
        if whole < 1.0 || (turns - whole).abs() > options.tolerance || off_axis > options.tolerance
        {
            warnings.push(Warning::NotAWholeTurn {
                label,
                turns,
                off_axis,
            });
            continue;
        }
        let theta = std::f64::consts::TAU * whole * int.v[axis].signum();
        per_axis[axis].push((
            int.v / theta,
            int.cov / (theta * theta),
            int.duration_s / theta,
        ));
        samples_used += p.samples.len();
    }
    let missing: Vec<&str> = ["x", "y", "z"]
        .iter()
        .zip(&per_axis)
        .filter(|(_, v)| v.is_empty())
        .map(|(n, _)| *n)
        .collect();
    if !missing.is_empty() {
        return Err(LsqError::MissingTurns {
            axes: missing.join(", "),
        });
    }
    let model = ErrorModel::TwelveParam;
    let mut m = Matrix3::zeros();
    let mut col_cov = [Matrix3::zeros(); 3];
    let mut col_bias = [0.0; 3];
    let (mut chi2, mut redundancy, mut rss, mut n_res) = (0.0, 0usize, 0.0, 0usize);
    for (axis, turns) in per_axis.iter().enumerate() {
        let n = turns.len() as f64;
        let mean = turns.iter().map(|t| t.0).sum::<Vector3<f64>>() / n;
        m.set_column(axis, &mean);
        col_cov[axis] = turns.iter().map(|t| t.1).sum::<Matrix3<f64>>() / (n * n);
        col_bias[axis] = turns.iter().map(|t| t.2).sum::<f64>() / n;
        // The turns about one axis scatter around their mean: sigma0's data.
        for (c, cov, _) in turns {
            let e = c - mean;
            rss += e.norm_squared();
            n_res += 3;
            if let Some(w) = cov.try_inverse() {
                chi2 += (e.transpose() * w * e)[(0, 0)] * n / (n - 1.0).max(1.0);
            }
        }
        redundancy += 3 * (turns.len() - 1);
    }
    let calibration = Calibration { m, b: bias };
    let params = calibration.params(model)?;
    // Parameter index of M's (row, column).
    let index = |r: usize, c: usize| {
        (3..12)
            .find(|&i| ErrorModel::m_position(i) == Some((r, c)))
            .unwrap_or(0)
    };
    let mut cov = DMatrix::zeros(12, 12);
    cov.view_mut((0, 0), (3, 3)).copy_from(&bias_cov);
    for c in 0..3 {
        for a in 0..3 {
            for b in 0..3 {
                // Within a column; between columns only through the shared bias.
                for c2 in 0..3 {
                    let v = if c == c2 { col_cov[c][(a, b)] } else { 0.0 }
                        + col_bias[c] * col_bias[c2] * bias_cov[(a, b)];
                    cov[(index(a, c), index(b, c2))] = v;
                }
                // Column c = (v - T B) / theta: cross-covariance -T/theta C_B.
                let x = -col_bias[c] * bias_cov[(a, b)];
                cov[(index(a, c), b)] = x;
                cov[(b, index(a, c))] = x;
            }
        }
    }
    let sigma0 = if redundancy > 0 {
        (chi2 / redundancy as f64).sqrt()
    } else {
        f64::NAN
    };
    let rmse_fit = if n_res > 0 {
        (rss / n_res as f64).sqrt()
    } else {
        0.0
    };
    super::ensure_finite(&params, &cov, if redundancy > 0 { sigma0 } else { 1.0 })?;
    let condition_number = {
        let s = m.singular_values();
        s.max() / s.min()
    };
    Ok(CalibrationResult {
        method: Method::Turns,
        input: InputKind::Raw,
        sensor: SensorKind::Gyroscope,
        model,
        reference_magnitude: f64::NAN,
        calibration,
        std: (0..12).map(|i| cov[(i, i)].max(0.0).sqrt()).collect(),
        correlation: correlation(&cov),
        covariance: cov,
        params,
        sigma0,
        redundancy,
        iterations: 1,
        converged: true,
        condition_number,
        poses_used: per_axis.iter().map(Vec::len).sum::<usize>() + 1,
        samples_used,
        rmse_fit,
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
