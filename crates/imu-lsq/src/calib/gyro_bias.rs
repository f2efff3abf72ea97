//! The gyroscope bias from still poses, with the estimate the data support.
//!
//! A still gyroscope measures `l_k = b + w_k + e_k`, where `w_k` is Earth's rotation seen in
//! pose `k`'s sensor frame: `|w_k| = w_ie` (7.292115e-5 rad/s), its vertical component
//! `w_ie sin(phi)` along the pose's "up" (which the accelerometer measures, as the direction
//! of the specific force) and a horizontal component of magnitude `w_ie cos(phi)` whose
//! direction depends on the heading, which nothing in a still recording measures.
//!
//! Two estimates, chosen from the data before iterating:
//!
//! - **Magnitude condition** (the multi-position method, `|l_k - b| = w_ie`): only
//!   meaningful when the noise of a pose mean is well below Earth rate, so that the
//!   magnitudes carry information about `b`. Used when the RMS per-axis standard error of
//!   the pose means is at most [`GyroBiasOptions::resolvable_fraction`] of `w_ie` and the
//!   iteration converges.
//! - **Pose means less the known Earth rate** otherwise (every MEMS gyroscope in a phone):
//!   `y_k = l_k - w_ie sin(phi) u_k` with `u_k` the unit "up" of pose `k`, and
//!   `b = (sum W_k)^-1 sum W_k y_k`, `W_k = (C_k + H_k)^-1`, where `C_k` is the covariance of
//!   the pose mean and `H_k = (w_ie cos(phi))^2 / 2 (I - u_k u_k^T)` the covariance of the
//!   unresolved horizontal part for a heading uniform on the circle. Without a latitude the
//!   vertical part is unknown too (`H_k = w_ie^2 / 3 I`); without an "up", likewise. The
//!   covariance of `b` is `(sum W_k)^-1`: it assumes the headings differ between poses; if
//!   every pose faced the same way, up to `w_ie cos(phi)` of the bias stays unresolved,
//!   which the result's warning states. Where the means scatter more than that
//!   (`sigma0 > 1`: bias instability, a moved pose) the covariance is scaled by `sigma0^2`;
//!   it is never scaled down.
//!
//! Either way the result says which estimate was used and why
//! ([`Warning::GyroBiasFromPoseMeans`] for the second).

use imu_model::{
    Calibration, EARTH_RATE_RADPS, ErrorModel, GyroModel, STANDARD_GRAVITY_MPS2, SensorKind,
    StaticPose,
};
use nalgebra::{Matrix3, Vector3};

use super::gyro_g::{self, PoseMean};
use super::robust::PoseWeighting;
use super::{
    Finish, InputKind, Method, MpOptions, Setup, Warning, ensure_finite, magnitude_rms, mp,
    validate_poses,
};
use crate::{CalibrationResult, GSensitivityTest, LsqError};

/// Options of [`gyro_bias`].
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub struct GyroBiasOptions {
    /// The magnitude condition is tried only when the RMS per-axis standard error of the
    /// pose means is at most this fraction of Earth rate (default 0.2: the magnitudes then
    /// vary by a few times their noise across attitudes).
    pub resolvable_fraction: f64,
    /// Options of the multi-position fit, when it is tried.
    pub mp: MpOptions,
    /// Whether the g-sensitivity `G` is estimated too ([`GyroModel::BiasG`]: always from
    /// the pose means, never the magnitude condition). Either way, with five or more poses
    /// of known specific force, the result carries the F-test of `G`.
    pub model: GyroModel,
}

impl Default for GyroBiasOptions {
    fn default() -> Self {
        Self {
            resolvable_fraction: 0.2,
            mp: MpOptions::default(),
            model: GyroModel::Bias,
        }
    }
}

/// What is known of Earth's rotation in each pose.
#[derive(Clone, Debug, PartialEq)]
pub struct EarthRateKnowledge {
    /// Geodetic latitude of the site, degrees (from location fixes or the user).
    pub latitude_deg: Option<f64>,
    /// The unit "up" of each pose in the gyroscope's frame (the direction of the
    /// accelerometer's mean in that pose), one per pose, `None` where unknown.
    pub up: Vec<Option<Vector3<f64>>>,
    /// The gyroscope's units per rad/s: 1 for rad/s, the nominal scale for raw counts (e.g.
    /// 4770). With any other value than 1 the bias-only magnitude condition (which assumes
    /// unit scale) is never tried.
    pub units_per_radps: f64,
    /// The readings are raw counts. With [`EarthRateKnowledge::units_per_radps`] 1 their
    /// scale is then unknown, and so is Earth rate in their units: none of it is removed
    /// or allowed for, and the warning says so.
    pub readings_in_counts: bool,
    /// Local gravity, m/s^2: a pose's specific force is this along its "up" (for the
    /// g-sensitivity; the accelerometer's scale errors tilt an "up" by well under a degree,
    /// which changes `G a` by under 2 %).
    pub gravity_mps2: f64,
}

impl Default for EarthRateKnowledge {
    fn default() -> Self {
        Self {
            latitude_deg: None,
            up: Vec::new(),
            units_per_radps: 1.0,
            readings_in_counts: false,
            gravity_mps2: STANDARD_GRAVITY_MPS2,
        }
    }
}

impl EarthRateKnowledge {
    /// The "up" of each gyroscope pose from the accelerometer's mean in the same pose
    /// (`None` where the accelerometer has no samples there), in any units: the means are
    /// taken about a rough centre (a sphere fit over the poses), which removes a raw
    /// sensor's offset; scale errors of a few percent tilt an "up" by well under a degree.
    ///
    /// ```
    /// use imu_lsq::EarthRateKnowledge;
    /// use nalgebra::Vector3;
    /// // Raw counts with an offset of 32768 and 415 counts per m/s^2.
    /// let dirs = [Vector3::x(), -Vector3::x(), Vector3::y(), -Vector3::y(), Vector3::z(), -Vector3::z()];
    /// let means: Vec<Option<Vector3<f64>>> =
    ///     dirs.iter().map(|d| Some(Vector3::repeat(32768.0) + d * 9.8 * 415.0)).collect();
    /// let k = EarthRateKnowledge::from_accelerometer(Some(45.0), &means);
    /// assert!((k.up[2].unwrap() - Vector3::y()).norm() < 1e-9);
    /// ```
    pub fn from_accelerometer(
        latitude_deg: Option<f64>,
        accel_means: &[Option<Vector3<f64>>],
    ) -> Self {
        let known: Vec<Vector3<f64>> = accel_means.iter().flatten().copied().collect();
        let centre = if known.len() >= 6 {
            super::start::rough_center(&known)
        } else {
            Vector3::zeros()
        };
        Self {
            latitude_deg,
            up: accel_means
                .iter()
                .map(|m| {
                    m.map(|m| (m - centre).normalize())
                        .filter(|u| u.iter().all(|v| v.is_finite()))
                })
                .collect(),
            ..Self::default()
        }
    }
}

/// The gyroscope bias (bias-only model) from still poses: the magnitude condition where the
/// data resolve it, else the pose means less the known part of Earth rate (module docs).
///
/// ```
/// use imu_lsq::{gyro_bias, EarthRateKnowledge, GyroBiasOptions, Setup, Warning};
/// use imu_model::{EARTH_RATE_RADPS, SensorKind, StaticPose};
/// use nalgebra::Vector3;
/// // A phone gyroscope: bias 2e-3 rad/s, sample noise 1e-3 rad/s, 400 samples a pose,
/// // so a pose mean is known to 5e-5 rad/s, comparable to Earth rate.
/// let b = Vector3::new(2e-3, -1e-3, 5e-4);
/// let lat: f64 = 45.0;
/// let ups: [Vector3<f64>; 6] = [Vector3::z(), -Vector3::z(), Vector3::x(), -Vector3::x(), Vector3::y(), -Vector3::y()];
/// let poses: Vec<StaticPose> = ups.iter().enumerate().map(|(k, u)| {
///     // Earth rate in this pose: vertical along up, horizontal along some other axis.
///     let h = if u.z.abs() > 0.5 { Vector3::x() } else { Vector3::z() };
///     let w = *u * EARTH_RATE_RADPS * lat.to_radians().sin() + h * EARTH_RATE_RADPS * lat.to_radians().cos();
///     let s = (0..400).map(|i| b + w + Vector3::repeat(if i % 2 == 0 { 1e-3 } else { -1e-3 })).collect();
///     StaticPose::new(format!("pose {k}"), s)
/// }).collect();
/// let know = EarthRateKnowledge { latitude_deg: Some(lat), up: ups.iter().map(|u| Some(*u)).collect(),
///     ..Default::default() };
/// let r = gyro_bias(&poses, &Setup::new(SensorKind::Gyroscope, EARTH_RATE_RADPS), &know,
///                   &GyroBiasOptions::default()).unwrap();
/// assert!((r.calibration.b - b).amax() < 3.0 * r.std.iter().cloned().fold(0.0, f64::max));
/// assert!(r.warnings.iter().any(|w| matches!(w, Warning::GyroBiasFromPoseMeans { .. })));
/// ```
pub fn gyro_bias(
    poses: &[StaticPose],
    setup: &Setup<'_>,
    earth: &EarthRateKnowledge,
    options: &GyroBiasOptions,
) -> Result<CalibrationResult, LsqError> {
    if setup.sensor != SensorKind::Gyroscope || setup.model != ErrorModel::BiasOnly {
        return Err(LsqError::InvalidOption(
            "gyro_bias estimates the bias-only model of a gyroscope".into(),
        ));
    }
    if earth.up.len() != poses.len() {
        return Err(LsqError::InvalidOption(format!(
            "{} \"up\" directions for {} poses",
            earth.up.len(),
            poses.len()
        )));
    }
    if let Some(lat) = earth.latitude_deg
        && !(-90.0..=90.0).contains(&lat)
    {
        return Err(LsqError::InvalidOption(format!(
            "latitude {lat} is not within -90..90 degrees"
        )));
    }
    setup.validate()?;
    validate_poses(poses)?;
    if poses.len() < 2 {
        return Err(LsqError::TooFewPoses {
            needed: 2,
            got: poses.len(),
            distinct: false,
        });
    }
    if !(earth.units_per_radps.is_finite() && earth.units_per_radps > 0.0) {
        return Err(LsqError::InvalidOption(format!(
            "units per rad/s must be positive, got {}",
            earth.units_per_radps
        )));
    }
    // Earth rate in the gyroscope's units (unknown for counts of an unknown scale).
    let unit_scale = (earth.units_per_radps - 1.0).abs() < 1e-12;
    let scale_unknown = earth.readings_in_counts && unit_scale;
    let si = unit_scale && !earth.readings_in_counts;
    let w_ie = if scale_unknown {
        0.0
    } else {
        EARTH_RATE_RADPS * earth.units_per_radps
    };
    let unit = if earth.readings_in_counts {
        "counts"
    } else {
        "rad/s"
    };
    let used: Vec<&StaticPose> = poses.iter().collect();
    let mut warnings = Vec::new();
    let PoseWeighting { stats, .. } = PoseWeighting::new(&used, setup.robust, &mut warnings)?;
    // RMS per-axis standard error of the pose means.
    let mean_noise = (stats
        .iter()
        .map(|s| s.covariance_of_mean.trace() / 3.0)
        .sum::<f64>()
        / stats.len() as f64)
        .sqrt();
    if !mean_noise.is_finite() {
        return Err(LsqError::NonFinite("the covariance of a pose mean"));
    }
    let resolvable = si && mean_noise <= options.resolvable_fraction * w_ie;
    let why_not = if options.model == GyroModel::BiasG {
        "the g-sensitivity model is linear in the pose means".to_string()
    } else if resolvable {
        match mp(poses, setup, &options.mp) {
            Ok(r) => return Ok(r),
            Err(LsqError::NotConverged { .. }) => {
                "the magnitude condition did not converge".to_string()
            }
            Err(e) => return Err(e),
        }
    } else if !si {
        "the bias-only magnitude condition assumes rad/s, and the samples are in other units"
            .to_string()
    } else {
        format!(
            "the pose means' noise ({mean_noise:.2e} {unit} per axis) is not well below Earth rate ({w_ie:.3e} {unit}), so the magnitudes cannot fix the bias"
        )
    };
    let lat = earth
        .latitude_deg
        .map(f64::to_radians)
        .filter(|_| !scale_unknown);
    let mut means = Vec::with_capacity(stats.len());
    let mut vertical_removed = 0usize;
    for (st, up) in stats.iter().zip(&earth.up) {
        let up = up
            .filter(|u| u.iter().all(|v| v.is_finite()) && u.norm() > 0.5)
            .map(|u| u.normalize());
        let (y, h, unresolved) = match (lat, up) {
            (Some(phi), Some(u)) => {
                vertical_removed += 1;
                let horizontal = (w_ie * phi.cos()).powi(2) / 2.0;
                let p = Matrix3::identity() - u * u.transpose();
                (
                    st.mean - u * (w_ie * phi.sin()),
                    p * horizontal,
                    (w_ie * phi.cos().abs(), p),
                )
            }
            _ => (
                st.mean,
                Matrix3::identity() * (w_ie * w_ie / 3.0),
                (w_ie, Matrix3::identity()),
            ),
        };
        let w = (st.covariance_of_mean + h)
            .try_inverse()
            .ok_or(LsqError::NonFinite("the weight of a pose mean"))?;
        means.push(PoseMean {
            y,
            w,
            a: up.map(|u| u * earth.gravity_mps2),
            noise: st.covariance_of_mean,
            unresolved,
        });
    }
    let with_g = options.model == GyroModel::BiasG;
    let bias_only = gyro_g::fit(&means, false)?;
    // The fit with G: the model asked for, or the alternative the test weighs.
    let g_fit = if with_g {
        if means.len() <= 4 {
            return Err(LsqError::NoRedundancy {
                poses: means.len(),
                unknowns: 12,
            });
        }
        Some(gyro_g::fit(&means, true)?)
    } else if means.len() > 4 && means.iter().all(|m| m.a.is_some()) {
        gyro_g::fit(&means, true).ok()
    } else {
        None
    };
    let g_test = g_fit.as_ref().and_then(|f| {
        let r = 3 * means.len() - 12;
        let free = f.heading_free_std((f.omega / r as f64).sqrt());
        let z = (3..12).map(|j| f.x[j].abs() / free[j]).fold(0.0, f64::max);
        GSensitivityTest::from_sums(bias_only.omega, f.omega, means.len(), z)
    });
    let chosen = match (&g_fit, with_g) {
        (Some(g), true) => g,
        _ => &bias_only,
    };
    let unknowns = chosen.x.len();
    let dof = 3 * means.len() - unknowns;
    let sigma0 = (chosen.omega / dof as f64).sqrt();
    let unresolved = match lat {
        Some(phi) if vertical_removed == means.len() => w_ie * phi.cos().abs(),
        _ => w_ie,
    };
    warnings.push(Warning::GyroBiasFromPoseMeans {
        reason: why_not,
        vertical_removed: vertical_removed == means.len(),
        unresolved_radps: if scale_unknown {
            EARTH_RATE_RADPS
        } else {
            unresolved / earth.units_per_radps
        },
        counts_per_radps: earth.readings_in_counts.then_some(earth.units_per_radps),
        scale_unknown,
    });
    if let Some(t) = g_test {
        match (with_g, t.significant()) {
            (false, true) => warnings.push(Warning::GSensitivitySignificant { test: t }),
            (true, false) => warnings.push(Warning::GSensitivityNotSignificant { test: t }),
            _ => {}
        }
    }
    let b = chosen.bias();
    let bias_block = chosen.cofactor.view((0, 0), (3, 3)).into_owned();
    let mean_setup = Setup {
        input: InputKind::Mean,
        ..*setup
    };
    let mut r = Finish {
        setup: &mean_setup,
        method: Method::Mp,
        used,
    }
    .result(
        Calibration {
            m: Matrix3::identity(),
            b,
        },
        bias_block,
        sigma0 * sigma0,
        sigma0,
        dof,
        1,
        chosen.condition_number,
        Vec::new(),
        warnings,
    )?;
    if let Some(g) = chosen.g() {
        // As `Finish` scales the bias block: absolute weights, scaled only up.
        let covariance = &chosen.cofactor * (sigma0 * sigma0).max(1.0);
        ensure_finite(chosen.x.as_slice(), &covariance, sigma0)?;
        r.params = chosen.x.iter().copied().collect();
        r.std = (0..unknowns)
            .map(|i| covariance[(i, i)].max(0.0).sqrt())
            .collect();
        r.correlation = crate::correlation(&covariance);
        r.covariance = covariance;
        r.g_sensitivity = Some(g);
        // The fit's misfit with each pose's G a removed; check poses have no known
        // specific force, so no check figure is given.
        let (mut ss, mut n) = (0.0, 0usize);
        for (p, m) in poses.iter().zip(&means) {
            let offset = b + g * m.a.unwrap_or_default();
            let c = Calibration {
                m: Matrix3::identity(),
                b: offset,
            }
            .corrector()?;
            let rms = magnitude_rms(&c, &[p], setup.reference_magnitude);
            ss += rms * rms * p.len() as f64;
            n += p.len();
        }
        r.rmse_fit = (ss / n as f64).sqrt();
        r.rmse_check = None;
        r.check_residuals.clear();
    }
    r.g_test = g_test;
    // The worst RMS error over headings, the noise part scaled as the covariance is.
    r.heading_free_std = chosen
        .heading_free_std(sigma0)
        .into_iter()
        .zip(&r.std)
        .map(|(h, s)| h.max(*s))
        .collect();
    r.input = setup.input;
    Ok(r)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn refuses_what_it_does_not_estimate() {
        let p = vec![StaticPose::new("a", vec![Vector3::zeros(); 3]); 3];
        let know = EarthRateKnowledge {
            up: vec![None; 3],
            ..Default::default()
        };
        let mut s = Setup::new(SensorKind::Gyroscope, EARTH_RATE_RADPS);
        s.model = ErrorModel::NineParam;
        let err = gyro_bias(&p, &s, &know, &GyroBiasOptions::default()).unwrap_err();
        assert!(
            matches!(&err, LsqError::InvalidOption(m) if m.contains("bias-only model")),
            "{err}"
        );
        let s = Setup::new(SensorKind::Gyroscope, EARTH_RATE_RADPS);
        let short = EarthRateKnowledge {
            latitude_deg: Some(100.0),
            up: vec![None; 3],
            ..Default::default()
        };
        let err = gyro_bias(&p, &s, &short, &GyroBiasOptions::default()).unwrap_err();
        assert!(
            matches!(&err, LsqError::InvalidOption(m) if m.contains("latitude 100")),
            "{err}"
        );
    }
}
