//! The calibration methods of method.md section 5, built on the general estimators:
//! [`sps`] (six-position static, Gauss-Markov), [`rls`] (recursive least squares on the
//! inverse model) and [`mp`] (multi-position, Gauss-Helmert on `|M^-1 (l - B)| = r`).
//!
//! Each takes the poses of one sensor and a [`Setup`] (sensor, model, input kind, reference
//! magnitude, check poses) and returns a [`CalibrationResult`].

mod faces;
mod gyro_bias;
mod gyro_g;
mod mp;
mod observations;
mod plan;
mod result;
mod rls;
mod robust;
mod rotations;
mod sps;
mod start;
mod turns;
mod warning;

use std::fmt;
use std::str::FromStr;

use imu_model::{ErrorModel, Moments, SensorKind, StaticPose};
use nalgebra::{Matrix3, Vector3};

use crate::LsqError;

pub use faces::{FaceMatch, match_faces};
use faces::{SixFaces, six_faces};
pub use gyro_bias::{EarthRateKnowledge, GyroBiasOptions, gyro_bias};
pub use gyro_g::{G_HEADING_FREE_Z, G_TEST_ALPHA, GSensitivityTest};
pub use mp::{MpOptions, mp};
pub(crate) use observations::{
    check_readings, design_rows, ensure_finite, magnitude_residuals, magnitude_rms,
    mean_observation, mean_observations, rms, validate_poses,
};
pub use plan::{
    DesignCriterion, DesignStep, Turn, TurnNoise, TurnStep, greedy_design, greedy_turns,
    pose_information, predicted_std, turn_information,
};
pub use result::{CalibrationResult, MDB_DELTA_0, PoseReliability, VarianceTest, W_TEST_CRITICAL};
pub(crate) use result::{Finish, name_worst_pose};
pub use rls::{RlsOptions, rls};
pub(crate) use robust::PoseWeighting;
pub use robust::{Robust, SampleWeights};
pub use rotations::{RotationOptions, RotationPair, gyro_rotations, integrate};
pub use sps::{SpsOptions, sps};
pub use start::ellipsoid_start;
pub use turns::{TurnsOptions, gyro_turns};
pub use warning::Warning;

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
    /// Gyroscope from whole turns about each axis between still poses (Ferraris, imucal).
    Turns,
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
            Self::Turns => "turns",
        }
    }

    /// Whether the method calibrates the gyroscope from the motions between still poses
    /// (rotations, turns), on its own and on raw samples.
    pub const fn from_motions(self) -> bool {
        matches!(self, Self::Rotations | Self::Turns)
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
            "turns" => Ok(Self::Turns),
            _ => Err(LsqError::InvalidOption(format!(
                "unknown method `{s}`; use sps, rls, mp, rotations or turns"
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
    /// DD: the [`Moments`] of each pose's samples before they were denoised, in the order of
    /// the poses given. Denoising takes most of the noise out of the samples but hardly any
    /// out of the estimate (it keeps each pose's mean, which the estimate rests on), so a
    /// variance factor from the denoised samples' scatter makes the stds several times too
    /// small. Given, the within-pose scatter of each method's `v^T P v` is taken from these
    /// instead of from the denoised samples (the scatter about each pose's mean along the
    /// method's residual: `v^T P v = n e_mean^T W e_mean + tr(W S)` for the scatter `S`), and
    /// the stds are those of the same design with the raw samples' noise. `None`: the
    /// denoised samples' own scatter, with [`Warning::CorrelatedSamples`].
    pub undenoised: Option<&'a [Moments]>,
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
            undenoised: None,
        }
    }

    /// Whether the variance factor of a DD fit takes the scatter of the samples before
    /// denoising ([`Setup::undenoised`]): given, and no robust weights (which reweigh the
    /// denoised samples).
    pub(crate) fn corrects_denoised(&self) -> bool {
        self.input == InputKind::Denoised
            && self.undenoised.is_some()
            && self.robust == Robust::None
    }

    /// [`Setup::undenoised`] of each of the `used` poses (borrowed from `poses`, one moments
    /// for each of which must be given), where [`Setup::corrects_denoised`].
    pub(crate) fn undenoised_of(
        &self,
        poses: &[StaticPose],
        used: &[&StaticPose],
    ) -> Result<Option<Vec<&'a Moments>>, LsqError> {
        let raw = match self.undenoised {
            Some(m) if self.corrects_denoised() => m,
            _ => return Ok(None),
        };
        if raw.len() != poses.len() {
            return Err(LsqError::InvalidOption(format!(
                "{} poses but the moments of {} before denoising",
                poses.len(),
                raw.len()
            )));
        }
        used.iter()
            .map(|u| {
                poses
                    .iter()
                    .position(|p| std::ptr::eq(p, *u))
                    .map(|i| &raw[i])
                    .ok_or(LsqError::InvalidOption(
                        "a pose fitted is not one of the poses given".into(),
                    ))
            })
            .collect::<Result<Vec<_>, _>>()
            .map(Some)
    }

    /// Whether the weights are absolute (MD: inverse covariances of the means; RD with a
    /// sample noise, and DD with one whose variance factor takes the scatter from before
    /// the denoising), so that `sigma0` should be near 1 and the chi-square test applies.
    pub(crate) fn absolute_weights(&self) -> bool {
        self.input == InputKind::Mean
            || (self.sample_noise.is_some()
                && (self.input == InputKind::Raw || self.corrects_denoised()))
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
