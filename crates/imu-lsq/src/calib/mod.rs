//! The calibration methods of method.md section 5, built on the general estimators:
//! [`sps`] (six-position static, Gauss-Markov), [`rls`] (recursive least squares on the
//! inverse model) and [`mp`] (multi-position, Gauss-Helmert on `|M^-1 (l - B)| = r`).
//!
//! Each takes the poses of one sensor and a [`Setup`] (sensor, model, input kind, reference
//! magnitude, check poses) and returns a [`CalibrationResult`].

mod faces;
mod gyro_bias;
mod mp;
mod plan;
mod rls;
mod robust;
mod rotations;
mod sps;
mod start;

use std::fmt;
use std::str::FromStr;

use imu_model::{Calibration, Corrector, ErrorModel, SensorKind, SpsFace, StaticPose};
use nalgebra::{DMatrix, Matrix3, Vector3};

use crate::LsqError;

pub use faces::{FaceMatch, match_faces};
use faces::{SixFaces, six_faces};
pub use gyro_bias::{EarthRateKnowledge, GyroBiasOptions, gyro_bias};
pub use mp::{MpOptions, mp};
pub use plan::{
    DesignCriterion, DesignStep, Turn, TurnNoise, TurnStep, greedy_design, greedy_turns,
    pose_information, predicted_std, turn_information,
};
pub use rls::{RlsOptions, rls};
pub(crate) use robust::PoseWeighting;
pub use robust::{Robust, SampleWeights};
pub use rotations::{RotationOptions, RotationPair, gyro_rotations, integrate};
pub use sps::{SpsOptions, sps};
pub use start::ellipsoid_start;

/// How the poses' samples enter an adjustment (method.md section 3).
///
/// ```
/// use imu_lsq::InputKind;
/// assert_eq!("md".parse::<InputKind>().unwrap(), InputKind::Mean);
/// assert_eq!(InputKind::Denoised.to_string(), "dd");
/// ```
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize,
)]
pub enum InputKind {
    /// RD: every sample an observation, unit weight.
    #[serde(rename = "rd")]
    Raw,
    /// MD: each pose's mean, weighted by the inverse covariance of the mean.
    #[default]
    #[serde(rename = "md")]
    Mean,
    /// DD: samples that were wavelet-denoised before they came here; treated as RD.
    #[serde(rename = "dd")]
    Denoised,
}

impl InputKind {
    /// All kinds, in the order of the paper's table 3.
    pub const ALL: [InputKind; 3] = [Self::Raw, Self::Denoised, Self::Mean];

    /// The short name (`rd`, `md`, `dd`).
    pub const fn short_name(self) -> &'static str {
        match self {
            Self::Raw => "rd",
            Self::Mean => "md",
            Self::Denoised => "dd",
        }
    }
}

impl fmt::Display for InputKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.short_name())
    }
}

impl FromStr for InputKind {
    type Err = LsqError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.trim().to_ascii_lowercase().as_str() {
            "rd" | "raw" => Ok(Self::Raw),
            "md" | "mean" => Ok(Self::Mean),
            "dd" | "denoised" => Ok(Self::Denoised),
            _ => Err(LsqError::InvalidOption(format!(
                "unknown input `{s}`; use rd, md or dd"
            ))),
        }
    }
}

/// The three calibration methods.
///
/// ```
/// use imu_lsq::Method;
/// assert_eq!("mp".parse::<Method>().unwrap(), Method::Mp);
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Method {
    /// Six-position static.
    Sps,
    /// Recursive least squares.
    Rls,
    /// Multi-position.
    Mp,
    /// Gyroscope from the rotations between still poses (imu_tk's method).
    Rotations,
}

impl Method {
    /// All methods, in the order of the paper's table 4.
    pub const ALL: [Method; 3] = [Self::Sps, Self::Rls, Self::Mp];

    /// The short name (`sps`, `rls`, `mp`).
    pub const fn short_name(self) -> &'static str {
        match self {
            Self::Sps => "sps",
            Self::Rls => "rls",
            Self::Mp => "mp",
            Self::Rotations => "rotations",
        }
    }
}

impl fmt::Display for Method {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.short_name())
    }
}

impl FromStr for Method {
    type Err = LsqError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.trim().to_ascii_lowercase().as_str() {
            "sps" => Ok(Self::Sps),
            "rls" => Ok(Self::Rls),
            "mp" => Ok(Self::Mp),
            "rotations" => Ok(Self::Rotations),
            _ => Err(LsqError::InvalidOption(format!(
                "unknown method `{s}`; use sps, rls or mp"
            ))),
        }
    }
}

/// What every method needs to know besides the poses.
#[derive(Clone, Copy, Debug)]
pub struct Setup<'a> {
    /// The sensor the poses belong to.
    pub sensor: SensorKind,
    /// The error model to estimate.
    pub model: ErrorModel,
    /// How the samples enter the adjustment.
    pub input: InputKind,
    /// `r`: local gravity (accelerometer) or Earth rate or a table rate (gyroscope), in the
    /// true-value units (m/s^2 or rad/s).
    pub reference_magnitude: f64,
    /// Poses kept out of the estimate to judge it (RMSE on check data).
    pub check_poses: &'a [StaticPose],
    /// RD/DD: the std of one sample per axis, in the observations' units (e.g. from the
    /// Allan white-noise density `N` as `N sqrt(rate)`). Given, the samples' weights are
    /// absolute: `sigma0` is near 1 when the model fits, and the chi-square test applies.
    /// `None`: unit weights.
    pub sample_noise: Option<Vector3<f64>>,
    /// Robust weights: Huber's or Tukey's for outlying samples within a pose (every method),
    /// Huber's for outlying poses (MP); see [`Robust`].
    pub robust: Robust,
}

impl<'a> Setup<'a> {
    /// A setup with the sensor's default model, MD input and no check poses.
    ///
    /// ```
    /// use imu_lsq::{InputKind, Setup};
    /// use imu_model::{ErrorModel, SensorKind};
    /// let s = Setup::new(SensorKind::Accelerometer, 9.80665);
    /// assert_eq!((s.model, s.input), (ErrorModel::NineParam, InputKind::Mean));
    /// ```
    pub fn new(sensor: SensorKind, reference_magnitude: f64) -> Self {
        Self {
            sensor,
            model: sensor.default_model(),
            input: InputKind::Mean,
            reference_magnitude,
            check_poses: &[],
            sample_noise: None,
            robust: Robust::None,
        }
    }

    /// Whether the weights are absolute (MD: inverse covariances of the means; RD with a
    /// sample noise), so that `sigma0` should be near 1 and the chi-square test applies.
    pub(crate) fn absolute_weights(&self) -> bool {
        self.input == InputKind::Mean
            || (self.input == InputKind::Raw && self.sample_noise.is_some())
    }

    /// The cofactor of one raw sample: `diag(sample_noise^2)`, or the identity.
    pub(crate) fn sample_cofactor(&self) -> Matrix3<f64> {
        match self.sample_noise {
            Some(s) => Matrix3::from_diagonal(&s.component_mul(&s)),
            None => Matrix3::identity(),
        }
    }

    fn validate(&self) -> Result<(), LsqError> {
        if let Some(s) = self.sample_noise
            && !s.iter().all(|v| *v > 0.0 && v.is_finite())
        {
            return Err(LsqError::InvalidOption(format!(
                "sample noise must be positive and finite on every axis, got {s:?}"
            )));
        }
        if !(self.reference_magnitude > 0.0 && self.reference_magnitude.is_finite()) {
            return Err(LsqError::InvalidOption(format!(
                "reference magnitude must be positive and finite, got {}",
                self.reference_magnitude
            )));
        }
        Ok(())
    }
}

/// Something the caller should know about a result that is still valid.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum Warning {
    /// A pose was not used.
    PoseLeftOut {
        /// The pose's label.
        label: String,
        /// Why.
        reason: String,
    },
    /// Another pose matched a table-2 face already matched: a face recorded twice (before
    /// and after a turn, say). Both are used, as observations of the same face.
    DuplicateFace {
        /// The face.
        face: SpsFace,
        /// The pose that matched first.
        first: String,
        /// The pose that matched it again.
        again: String,
    },
    /// A parameter combination the data cannot determine (held by a weak prior).
    Unobservable {
        /// The combination, e.g. `0.707 mxy - 0.707 myx`.
        combination: String,
    },
    /// Scale and misalignment of a gyroscope asked for from Earth rate alone.
    GyroScaleUnobservable {
        /// The model asked for.
        model: ErrorModel,
    },
    /// A pose's mean covariance was singular (an axis read one value throughout): that
    /// direction was given one sample's variance of the pose's noisiest axis.
    CovarianceRegularised {
        /// The pose's label.
        label: String,
    },
    /// Denoised (DD) samples are correlated; the standard deviations assume independent
    /// samples and are too small.
    CorrelatedSamples,
    /// The chi-square test rejects sigma0 = 1: the model does not fit the data to the
    /// precision their weights claim.
    ModelMisfit {
        /// sigma0.
        sigma0: f64,
        /// The test's p-value.
        p_value: f64,
    },
    /// An SPS/RLS face whose mean points away from its table-2 direction: levelling error
    /// (with the misalignment, which six faces cannot tell from it).
    FaceOffLevel {
        /// The face.
        face: SpsFace,
        /// The pose.
        label: String,
        /// The angle between the pose's mean (about the bias) and the face's direction.
        tilt_deg: f64,
    },
    /// The 9-parameter SPS fit misfits and the 12-parameter one of the same faces fits
    /// markedly better: the sensor has an upper misalignment the 9-parameter model lacks.
    TwelveParamFitsBetter {
        /// sigma0 of the 9-parameter fit.
        sigma0_nine: f64,
        /// sigma0 of the 12-parameter fit.
        sigma0_twelve: f64,
    },
    /// The chi-square test finds sigma0 far below 1: the residuals are smaller than the
    /// weights claim (a `sample_noise` given too large, or correlated samples averaged as if
    /// independent).
    WeightsTooPessimistic {
        /// sigma0.
        sigma0: f64,
        /// `P(chi^2 <= statistic)`.
        p_value: f64,
    },
    /// The robust adjustment down-weighted samples within a pose enough to move its mean.
    OutlyingSamples {
        /// The pose's label.
        label: String,
        /// Samples with a weight below one half.
        downweighted: usize,
        /// How far the plain mean is from the robust one, in standard errors (widened by the
        /// samples' lag-1 correlation).
        shift_sigma: f64,
    },
    /// The gyroscope bias is the pose means less the known part of Earth rate, because the
    /// magnitude condition cannot resolve it ([`gyro_bias`]).
    GyroBiasFromPoseMeans {
        /// Why the magnitude condition was not used.
        reason: String,
        /// Whether Earth rate's vertical component was removed from every pose (a latitude
        /// and every pose's "up" were known).
        vertical_removed: bool,
        /// The part of Earth rate left unresolved, rad/s: `w_ie cos(latitude)`, or `w_ie`.
        unresolved_radps: f64,
    },
    /// A pose's w-test exceeds its critical value: its mean does not fit the others.
    PoseFailsWTest {
        /// The pose.
        label: String,
        /// The w-test statistic.
        w: f64,
        /// Its minimal detectable bias.
        mdb: f64,
    },
    /// The robust adjustment down-weighted a pose to below half its weight.
    OutlyingPose {
        /// The pose's label.
        label: String,
        /// Its final weight (1 = full).
        weight: f64,
    },
}

impl fmt::Display for Warning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::PoseLeftOut { label, reason } => write!(f, "pose `{label}` left out: {reason}"),
            Self::DuplicateFace { face, first, again } => write!(
                f,
                "poses `{first}` and `{again}` both match {face}: both are used, as two observations of that face"
            ),
            Self::Unobservable { combination } => write!(
                f,
                "unobservable from magnitudes: {combination} (held at its start value by a weak prior; its std is sigma0 times the prior's)"
            ),
            Self::GyroScaleUnobservable { model } => write!(
                f,
                "the {model} gyroscope model from Earth rate: scale and misalignment are not observable under MEMS noise (method.md 5.3); use the bias-only model or a rate table"
            ),
            Self::CovarianceRegularised { label } => write!(
                f,
                "pose `{label}`: the covariance of its mean was singular (a stuck or coarsely quantised axis); that axis is weighted as one reading of the noisiest axis, since averaging does not make it more precise"
            ),
            Self::ModelMisfit { sigma0, p_value } => write!(
                f,
                "sigma0 = {sigma0:.3} (chi-square p = {p_value:.1e}): the residuals are larger than the pose means' own scatter allows; a levelling error (SPS/RLS), a moved pose, or errors the model lacks (temperature, non-linearity); the stds are scaled by sigma0"
            ),
            Self::GyroBiasFromPoseMeans {
                reason,
                vertical_removed,
                unresolved_radps,
            } => {
                if *vertical_removed {
                    f.write_str("gyroscope bias from the pose means with Earth rate's vertical component (w_ie sin(latitude), along the accelerometer's up) removed")?;
                } else {
                    f.write_str("gyroscope bias from the plain pose means (Earth rate not removed: no latitude, or no accelerometer in some pose; give the site's latitude)")?;
                }
                write!(
                    f,
                    ", because {reason}. Up to {unresolved_radps:.2e} rad/s of Earth rate ({}) is not resolved: the std assumes the poses' headings differ, and is too small by up to that amount if every pose faced the same way",
                    if *vertical_removed {
                        "its horizontal part"
                    } else {
                        "all of it"
                    }
                )
            }
            Self::FaceOffLevel {
                face,
                label,
                tilt_deg,
            } => write!(
                f,
                "{face} (`{label}`) points {tilt_deg:.2} deg from its direction: a levelling error (with the misalignment, which six faces cannot tell apart) that SPS and RLS take as scale and misalignment ({:.1e} of g on that axis); level the face better, or use MP",
                1.0 - tilt_deg.to_radians().cos()
            ),
            Self::TwelveParamFitsBetter {
                sigma0_nine,
                sigma0_twelve,
            } => write!(
                f,
                "the 12-parameter model fits these faces markedly better (sigma0 {sigma0_nine:.3} with 9 parameters, {sigma0_twelve:.3} with 12): the sensor has an upper misalignment the 9-parameter model lacks; use the 12-parameter model"
            ),
            Self::WeightsTooPessimistic { sigma0, p_value } => write!(
                f,
                "sigma0 = {sigma0:.3} (chi-square lower tail p = {p_value:.1e}): the residuals are smaller than the weights claim; the given sample noise is too large (or the samples are not independent); the stds are the a-priori ones, which are then pessimistic"
            ),
            Self::PoseFailsWTest { label, w, mdb } => write!(
                f,
                "pose `{label}` fails Baarda's w-test (|w| = {:.2} > {W_TEST_CRITICAL}): its mean does not fit the other poses (the smallest error the test finds there is {mdb:.2e}; for SPS/RLS a levelling error shows here too); check it or record it again",
                w.abs()
            ),
            Self::OutlyingPose { label, weight } => write!(
                f,
                "pose `{label}` is an outlier (robust weight {weight:.3}): bumped, moving or noisy; check it or record it again"
            ),
            Self::OutlyingSamples {
                label,
                downweighted,
                shift_sigma,
            } => write!(
                f,
                "pose `{label}`: {downweighted} samples down-weighted (a tap or burst inside the pose?); the plain mean would be {shift_sigma:.1} standard errors away"
            ),
            Self::CorrelatedSamples => f.write_str(
                "DD input: denoising correlates neighbouring samples, so these standard deviations (computed as for independent samples) are too small; judge DD by its RMSE on check data"
            ),
        }
    }
}

/// One calibration with everything needed to judge it.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct CalibrationResult {
    /// The method.
    pub method: Method,
    /// The input kind.
    pub input: InputKind,
    /// The sensor.
    pub sensor: SensorKind,
    /// The model.
    pub model: ErrorModel,
    /// The reference magnitude `r` used.
    pub reference_magnitude: f64,
    /// The estimated calibration.
    pub calibration: Calibration,
    /// Parameters in the model's layout ([`ErrorModel::param_names`]).
    pub params: Vec<f64>,
    /// Their standard deviations.
    pub std: Vec<f64>,
    /// Their covariance.
    pub covariance: DMatrix<f64>,
    /// Their correlation matrix (eq. 19).
    pub correlation: DMatrix<f64>,
    /// A posteriori standard deviation of unit weight.
    pub sigma0: f64,
    /// Redundancy (observations minus determined unknowns).
    pub redundancy: usize,
    /// Iterations (1 for the linear methods, the number of samples for RLS updates).
    pub iterations: usize,
    /// Whether the estimate converged.
    pub converged: bool,
    /// Condition number of the scaled normal matrix.
    pub condition_number: f64,
    /// Poses used in the estimate.
    pub poses_used: usize,
    /// Samples behind the observations (for MD, the samples behind the means).
    pub samples_used: usize,
    /// RMS of `|corrected| - r` over every sample of the poses used.
    pub rmse_fit: f64,
    /// RMS of `|corrected| - r` over every check sample, when check poses were given.
    pub rmse_check: Option<f64>,
    /// `|corrected| - r` of every check sample (for histograms).
    pub check_residuals: Vec<f64>,
    /// Which pose matched which face (SPS and RLS).
    pub faces: Vec<(SpsFace, String)>,
    /// The chi-square test of `sigma0^2 = 1`, where the weights are absolute (MD: inverse
    /// covariances of the means); `None` for unit weights.
    pub variance_test: Option<VarianceTest>,
    /// The robust weighting the estimate was made with.
    pub robust: Robust,
    /// Reliability of each pose (MP and SPS on pose means): redundancy number, Baarda's w-test and
    /// the minimal detectable bias; empty where not computed.
    pub reliability: Vec<PoseReliability>,
    /// Warnings.
    pub warnings: Vec<Warning>,
}

/// Baarda's reliability figures of one pose's condition, as geodetic adjustment reports
/// give them.
///
/// With the condition's linearised misclosure `f`, its variance `m = b^T Q_l b` (`b` its
/// derivative by the observation) and `a` its derivative by the unknowns, whose cofactor is
/// `Q_x`: the redundancy number `r = 1 - a^T Q_x a / m` (the share of an error in this pose
/// that shows in its own residual; 0 to 1, their sum is the redundancy), the w-test
/// `w = f / sqrt(m r)` (standard normal when the pose is good; beyond
/// [`W_TEST_CRITICAL`] it is named), and the minimal detectable bias
/// `MDB = delta_0 sqrt(m / r)` ([`MDB_DELTA_0`]): the smallest error of the pose's magnitude
/// the test finds with 80 % power.
#[derive(Clone, Debug, PartialEq)]
pub struct PoseReliability {
    /// The pose.
    pub label: String,
    /// Redundancy number.
    pub redundancy: f64,
    /// Standardised residual (w-test statistic).
    pub w: f64,
    /// Minimal detectable bias of the pose's magnitude, in the reference's units.
    pub mdb: f64,
}

/// Names the pose with the largest w-test beyond [`W_TEST_CRITICAL`], if any.
pub(crate) fn name_worst_pose(reliability: &[PoseReliability], warnings: &mut Vec<Warning>) {
    if let Some(worst) = reliability
        .iter()
        .filter(|r| r.w.abs() > W_TEST_CRITICAL)
        .max_by(|a, b| a.w.abs().total_cmp(&b.w.abs()))
    {
        warnings.push(Warning::PoseFailsWTest {
            label: worst.label.clone(),
            w: worst.w,
            mdb: worst.mdb,
        });
    }
}

/// Critical value of the w-test: two-sided, alpha = 0.001.
pub const W_TEST_CRITICAL: f64 = 3.29;
/// Non-centrality of the minimal detectable bias: alpha = 0.001, power 0.80.
pub const MDB_DELTA_0: f64 = 4.13;

/// The global test of the adjustment: `r sigma0^2 ~ chi^2(r)` when the weights are right.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VarianceTest {
    /// `r sigma0^2`.
    pub statistic: f64,
    /// Degrees of freedom `r`.
    pub dof: usize,
    /// `P(chi^2(r) >= statistic)`: small means the residuals are too large.
    pub p_value: f64,
    /// `P(chi^2(r) <= statistic)`: small means the residuals are too small for the weights
    /// (a sample noise given too large).
    pub p_value_lower: f64,
}

impl VarianceTest {
    /// The test for a variance factor from `dof` redundant observations.
    ///
    /// ```
    /// use imu_lsq::VarianceTest;
    /// let t = VarianceTest::new(1.0, 14).unwrap();
    /// assert!((t.p_value - 0.4497).abs() < 1e-3); // chi^2(14) upper tail at 14
    /// ```
    pub fn new(sigma0_squared: f64, dof: usize) -> Option<Self> {
        use statrs::distribution::{ChiSquared, ContinuousCDF};
        if dof == 0 || !sigma0_squared.is_finite() {
            return None;
        }
        let statistic = sigma0_squared * dof as f64;
        let chi = ChiSquared::new(dof as f64).ok()?;
        Some(Self {
            statistic,
            dof,
            p_value: chi.sf(statistic),
            p_value_lower: chi.cdf(statistic),
        })
    }
}

impl CalibrationResult {
    /// `(name, value, std)` for every parameter.
    pub fn named(&self) -> Vec<(&'static str, f64, f64)> {
        self.model
            .param_names()
            .iter()
            .zip(self.params.iter().zip(&self.std))
            .map(|(n, (v, s))| (*n, *v, *s))
            .collect()
    }
}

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

/// Fills in the quality figures common to every method.
pub(crate) struct Finish<'a> {
    pub setup: &'a Setup<'a>,
    pub method: Method,
    pub used: Vec<&'a StaticPose>,
}

impl Finish<'_> {
    /// The result of a fit whose parameters have the a-priori covariance (or, with relative
    /// weights, the cofactor) `apriori` and the a-posteriori variance factor
    /// `variance_factor` (`sigma0^2`; `sigma0` as reported).
    ///
    /// The covariance is `variance_factor * apriori` with relative weights. With absolute
    /// weights sigma0 is a test statistic, not an estimate to rescale by: the covariance is
    /// `max(1, sigma0^2) * apriori`, the a-priori one unless the residuals are larger than
    /// the weights allow. Scaling by a sigma0 below 1 would shrink every std by chance
    /// (with 3 degrees of freedom, 14 % of sessions by half or more).
    #[allow(clippy::too_many_arguments)]
    pub fn result(
        self,
        calibration: Calibration,
        apriori: DMatrix<f64>,
        variance_factor: f64,
        sigma0: f64,
        redundancy: usize,
        iterations: usize,
        condition_number: f64,
        faces: Vec<(SpsFace, String)>,
        warnings: Vec<Warning>,
    ) -> Result<CalibrationResult, LsqError> {
        let setup = self.setup;
        // NaN (no redundancy) stays NaN: `NaN < 1` is false.
        let factor = if setup.absolute_weights() && variance_factor < 1.0 {
            1.0
        } else {
            variance_factor
        };
        let covariance = apriori * factor;
        let params = calibration.params(setup.model)?;
        ensure_finite(&params, &covariance, sigma0)?;
        let corrector = calibration.corrector()?;
        let r = setup.reference_magnitude;
        let rmse_fit = magnitude_rms(&corrector, &self.used, r);
        let check_refs: Vec<&StaticPose> = setup.check_poses.iter().collect();
        validate_poses(setup.check_poses)?;
        let check_residuals = magnitude_residuals(&corrector, &check_refs, r);
        let std = (0..params.len())
            .map(|i| covariance[(i, i)].max(0.0).sqrt())
            .collect();
        let mut warnings = warnings;
        if setup.input == InputKind::Denoised {
            warnings.push(Warning::CorrelatedSamples);
        }
        let variance_test = if setup.absolute_weights() {
            VarianceTest::new(sigma0 * sigma0, redundancy)
        } else {
            None
        };
        if let Some(t) = variance_test {
            if t.p_value < 1e-3 {
                warnings.push(Warning::ModelMisfit {
                    sigma0,
                    p_value: t.p_value,
                });
            } else if t.p_value_lower < 1e-3 {
                warnings.push(Warning::WeightsTooPessimistic {
                    sigma0,
                    p_value: t.p_value_lower,
                });
            }
        }
        Ok(CalibrationResult {
            method: self.method,
            input: setup.input,
            sensor: setup.sensor,
            model: setup.model,
            reference_magnitude: r,
            calibration,
            params,
            std,
            correlation: crate::correlation(&covariance),
            covariance,
            sigma0,
            redundancy,
            iterations,
            converged: true,
            condition_number,
            poses_used: self.used.len(),
            samples_used: self.used.iter().map(|p| p.len()).sum(),
            rmse_fit,
            rmse_check: (!check_residuals.is_empty()).then(|| rms(&check_residuals)),
            check_residuals,
            faces,
            variance_test,
            robust: setup.robust,
            reliability: Vec::new(),
            warnings,
        })
    }
}
