//! What a run tells its user besides the numbers: warnings and errors with a stable code, a
//! message in the domain's words, and, where a setting would address it, which setting and
//! value ([`Hint`]). Each front end words a hint its own way (a flag on the command line, a
//! keyword in Python); no message of this crate names either.
//!
//! ```
//! use imu_calibrate::{Hint, Setting, Warning, WarningCode};
//! let w = Warning::new(WarningCode::StandardGravity, "no location fixes")
//!     .with_hint(Hint::new(Setting::Gravity));
//! let json = serde_json::to_string(&w).unwrap();
//! assert_eq!(
//!     json,
//!     r#"{"code":"standard_gravity","message":"no location fixes","hint":{"setting":"gravity"}}"#
//! );
//! assert_eq!(serde_json::from_str::<Warning>(&json).unwrap(), w);
//! ```

use std::fmt;

use serde::{Deserialize, Serialize};

/// A setting a user gives, named for what it is. The serde name (`accel_units`) is the one
/// JSON spelling; [`Setting::describe`] words it for a message.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
#[non_exhaustive]
pub enum Setting {
    /// The unit of the accelerometer's readings.
    AccelUnits,
    /// The unit of the gyroscope's readings.
    GyroUnits,
    /// The sample rate of a text log without a time column, Hz.
    SampleRate,
    /// The column layout of a text log.
    Columns,
    /// The format of a log.
    Format,
    /// The site's latitude, degrees.
    Latitude,
    /// The site's height above the ellipsoid, m.
    Height,
    /// Local gravity, m/s^2.
    Gravity,
    /// The error model.
    Model,
    /// The sensor to calibrate.
    Sensor,
    /// The calibration method.
    Method,
    /// The length of the still period at the start of a recording, s.
    InitStill,
    /// The accelerometer calibration that gives the rotation method its frame.
    AccelCalibration,
    /// Where the rotation method takes the gyroscope's bias from.
    GyroBias,
    /// The calibration file a calibration writes (not its report).
    CalibrationFile,
    /// The IMU's message rate for Kalibr's files, Hz.
    UpdateRate,
    /// Kalibr's `imu.yaml` of the sensors' noise figures.
    KalibrNoise,
    /// The gyroscope's still model: bias, or bias and g-sensitivity.
    GyroModel,
    /// A calibration that corrects a still log's readings (raw counts) into SI before
    /// their noise figures.
    StillCalibration,
    /// The gyroscope's nominal scale for readings in raw counts, counts per rad/s.
    GyroScale,
    /// Whether existing outputs may be replaced.
    ReplaceOutputs,
    /// How long a followed log may stay unchanged before the session ends, s.
    FollowIdle,
    /// The `sensor_msgs/Imu` topic of a ROS bag to read.
    RosTopic,
}

impl Setting {
    /// Every setting, for a front end to check that it words each.
    pub const ALL: [Setting; 23] = [
        Self::AccelUnits,
        Self::GyroUnits,
        Self::SampleRate,
        Self::Columns,
        Self::Format,
        Self::Latitude,
        Self::Height,
        Self::Gravity,
        Self::Model,
        Self::Sensor,
        Self::Method,
        Self::InitStill,
        Self::AccelCalibration,
        Self::GyroBias,
        Self::CalibrationFile,
        Self::UpdateRate,
        Self::KalibrNoise,
        Self::GyroModel,
        Self::StillCalibration,
        Self::GyroScale,
        Self::ReplaceOutputs,
        Self::FollowIdle,
        Self::RosTopic,
    ];

    /// The setting in a message's words: "the accelerometer's units".
    pub fn describe(self) -> &'static str {
        match self {
            Self::AccelUnits => "the accelerometer's units",
            Self::GyroUnits => "the gyroscope's units",
            Self::SampleRate => "the sample rate",
            Self::Columns => "the column layout",
            Self::Format => "the log's format",
            Self::Latitude => "the site's latitude",
            Self::Height => "the site's height",
            Self::Gravity => "local gravity",
            Self::Model => "the error model",
            Self::Sensor => "the sensor",
            Self::Method => "the method",
            Self::InitStill => "the initial still period",
            Self::AccelCalibration => "the accelerometer calibration",
            Self::GyroBias => "the gyroscope bias source",
            Self::CalibrationFile => "the calibration file",
            Self::UpdateRate => "the IMU's message rate",
            Self::KalibrNoise => "Kalibr's noise figures (imu.yaml)",
            Self::GyroModel => "the gyroscope's model (bias, or bias and g-sensitivity)",
            Self::StillCalibration => {
                "the calibration that converts the still log's raw counts to SI"
            }
            Self::GyroScale => "the gyroscope's nominal scale (counts per rad/s)",
            Self::ReplaceOutputs => "replacing existing outputs",
            Self::FollowIdle => "how long a followed log may stay unchanged",
            Self::RosTopic => "the bag's Imu topic",
        }
    }
}

impl fmt::Display for Setting {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.describe())
    }
}

/// The setting (and, where one is known, the value) that would address a warning or an
/// error.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[non_exhaustive]
pub struct Hint {
    /// The setting.
    pub setting: Setting,
    /// The value to give it, in the words the settings take (`g`, `12`, `first`); `None`
    /// where it is the user's to find (a latitude, a sample rate).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub value: Option<String>,
    /// Other settings needed as well (their values the user's to find), so that one
    /// message names every one still missing.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub also: Vec<Setting>,
}

impl Hint {
    /// A hint without a value.
    pub fn new(setting: Setting) -> Self {
        Self {
            setting,
            value: None,
            also: Vec::new(),
        }
    }

    /// A hint with the value to give.
    pub fn with_value(setting: Setting, value: impl Into<String>) -> Self {
        Self {
            setting,
            value: Some(value.into()),
            also: Vec::new(),
        }
    }

    /// The same hint, with another setting needed as well.
    pub fn and(mut self, setting: Setting) -> Self {
        self.also.push(setting);
        self
    }
}

/// The hint of an error a front end holds as a `dyn Error` (an `anyhow` chain, say): the
/// first [`crate::CalibrateError`], [`ErrorRecord`] or [`imu_io_oars::IoError`] in it that
/// has one.
///
/// ```
/// use imu_calibrate::{hint_of, Format, ReadSettings, Recording, Setting};
/// let dir = std::env::temp_dir();
/// let err = Recording::read(&dir, &ReadSettings::with_format(Format::Auto)).unwrap_err();
/// assert_eq!(hint_of(&err).map(|h| h.setting), Some(Setting::Format));
/// ```
pub fn hint_of(e: &(dyn std::error::Error + 'static)) -> Option<Hint> {
    let mut cause = Some(e);
    while let Some(c) = cause {
        let hint = if let Some(e) = c.downcast_ref::<crate::CalibrateError>() {
            e.hint()
        } else if let Some(e) = c.downcast_ref::<imu_io_oars::IoError>() {
            io_hint(e)
        } else if let Some(e) = c.downcast_ref::<ErrorRecord>() {
            e.hint.clone()
        } else if let Some(e) = c.downcast_ref::<crate::output::OutputError>() {
            crate::CalibrateError::hint_of_output(e)
        } else {
            None
        };
        if hint.is_some() {
            return hint;
        }
        cause = c.source();
    }
    None
}

/// The setting that would address a reading error.
pub(crate) fn io_hint(e: &imu_io_oars::IoError) -> Option<Hint> {
    use imu_io_oars::IoError;
    match e {
        IoError::NoTimeBase { .. } => Some(Hint::new(Setting::SampleRate)),
        IoError::NoColumnNames {
            proposal,
            needs_rate,
            ..
        } => {
            let h = match proposal {
                Some(p) => Hint::with_value(Setting::Columns, p.clone()),
                None => Hint::new(Setting::Columns),
            };
            Some(if *needs_rate {
                h.and(Setting::SampleRate)
            } else {
                h
            })
        }
        IoError::NotFromText(_) => Some(Hint::new(Setting::Columns)),
        IoError::NotSqlite(_) | IoError::FolderWithoutLog(_) | IoError::UnknownFormat(_) => {
            Some(Hint::new(Setting::Format))
        }
        IoError::SqliteAsText(_) => Some(Hint::with_value(Setting::Format, "oars")),
        IoError::RosTopic { imu_topics, .. } => Some(match &imu_topics[..] {
            [one] => Hint::with_value(Setting::RosTopic, one.clone()),
            _ => Hint::new(Setting::RosTopic),
        }),
        IoError::Unreadable { source, .. } if source.kind() == std::io::ErrorKind::IsADirectory => {
            Some(Hint::new(Setting::Format))
        }
        _ => None,
    }
}

/// What kind of warning: one stable code for each thing the user should know.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
#[non_exhaustive]
pub enum WarningCode {
    /// Another pose matched a face already matched; both are used.
    DuplicateFace,
    /// A parameter combination the data cannot determine.
    Unobservable,
    /// Gyroscope scale and misalignment asked for from Earth rate alone.
    GyroScaleUnobservable,
    /// A pose's mean covariance was singular and regularised.
    CovarianceRegularised,
    /// DD stds from the denoised samples' own scatter (robust weights): too small.
    CorrelatedSamples,
    /// The chi-square test rejects sigma0 = 1.
    ModelMisfit,
    /// An SPS/RLS face is off level.
    FaceOffLevel,
    /// The 12-parameter model fits the faces markedly better.
    TwelveParamFitsBetter,
    /// sigma0 is far below 1: the weights are pessimistic.
    WeightsTooPessimistic,
    /// Samples within a pose were down-weighted enough to move its mean.
    OutlyingSamples,
    /// The gyroscope bias comes from the pose means (part of Earth rate unresolved).
    GyroBiasFromPoseMeans,
    /// The gyroscope's g-sensitivity is significant, and the bias-only model was fitted.
    GSensitivitySignificant,
    /// The g-sensitivity was fitted and is not significant.
    GSensitivityNotSignificant,
    /// A pose fails Baarda's w-test.
    PoseFailsWTest,
    /// The robust adjustment down-weighted a pose.
    OutlyingPose,
    /// A pose was left out of a fit.
    PoseLeftOut,
    /// A given gravity is outside what Earth's surface allows.
    GravityImplausible,
    /// Gravity is computed at 0 m: no height known.
    NoHeight,
    /// No location: standard gravity is used.
    StandardGravity,
    /// The sample noise comes from a noise source's white-noise density.
    SampleNoiseFromDensity,
    /// The pose means are weighed by the Allan variance at their length.
    MeanWeightsFromAllan,
    /// Some poses are longer than the still log's longest cluster time.
    PosesBeyondStillLog,
    /// A given pose was not still for much of its span.
    PoseNotStill,
    /// The rotation method calibrated the accelerometer on this log first.
    AccelerometerCalibratedHere,
    /// Where the rotation method's gyroscope bias came from.
    GyroBiasSource,
    /// A motion between poses was left out of the rotation method.
    MotionLeftOut,
    /// A plan's poses so far do not fit yet: it plans around the nominal sensor.
    PosesDoNotFitYet,
    /// A fit on the samples (RD, DD) is farther from the same method's fit on the pose
    /// means (MD) than its own stds allow.
    InputsDisagree,
    /// An exported file holds the identity for a sensor the device file does not calibrate.
    IdentityWritten,
    /// A given section is one of imucal's rotation sections (`x_rot`, ...): a turn, not a
    /// still pose, so it is not a pose.
    RotationSectionLeftOut,
    /// A still log's samples have gaps, across which the Allan curves are wrong.
    StillLogGaps,
    /// A still log's sensor is still for less than nine tenths of it (the Allan curves take
    /// the motion as noise), or the log is too short for the still detector to tell.
    StillLogMoving,
    /// A malformed line of a followed stream was left out.
    LineLeftOut,
    /// A followed file was replaced or truncated: the session ends with what was read.
    LogReplaced,
    /// A followed file cannot be read (yet): waiting for it to change.
    LogUnreadable,
    /// A warning of an estimator this version does not code.
    Other,
}

/// Something the user should know about a result that is still valid.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[non_exhaustive]
pub struct Warning {
    /// What kind.
    pub code: WarningCode,
    /// What was found and what it means, in the domain's words.
    pub message: String,
    /// The setting that would address it.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub hint: Option<Hint>,
}

impl Warning {
    /// A warning without a hint.
    pub fn new(code: WarningCode, message: impl Into<String>) -> Self {
        Self {
            code,
            message: message.into(),
            hint: None,
        }
    }

    /// The same with a hint.
    pub fn with_hint(mut self, hint: Hint) -> Self {
        self.hint = Some(hint);
        self
    }
}

impl fmt::Display for Warning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

/// A report of the layout before warnings had codes held plain strings; they read back as
/// [`WarningCode::Other`].
impl<'de> Deserialize<'de> for Warning {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let (code, message, hint) = coded_or_text(d)?;
        Ok(Self {
            code: code.unwrap_or(WarningCode::Other),
            message,
            hint,
        })
    }
}

/// `{code, message, hint}`, or a plain message (the layout of version 2 reports).
#[allow(clippy::type_complexity)]
fn coded_or_text<'de, D, C>(d: D) -> Result<(Option<C>, String, Option<Hint>), D::Error>
where
    D: serde::Deserializer<'de>,
    C: Deserialize<'de>,
{
    #[derive(Deserialize)]
    #[serde(deny_unknown_fields)]
    struct Coded<C> {
        code: C,
        message: String,
        #[serde(default)]
        hint: Option<Hint>,
    }
    #[derive(Deserialize)]
    #[serde(untagged)]
    enum Either<C> {
        Coded(Coded<C>),
        Text(String),
    }
    Ok(match Either::<C>::deserialize(d)? {
        Either::Coded(c) => (Some(c.code), c.message, c.hint),
        Either::Text(message) => (None, message, None),
    })
}

impl From<&imu_lsq::Warning> for Warning {
    fn from(w: &imu_lsq::Warning) -> Self {
        use imu_lsq::Warning as W;
        let code = match w {
            W::PoseLeftOut { .. } => WarningCode::PoseLeftOut,
            W::DuplicateFace { .. } => WarningCode::DuplicateFace,
            W::Unobservable { .. } => WarningCode::Unobservable,
            W::GyroScaleUnobservable { .. } => WarningCode::GyroScaleUnobservable,
            W::CovarianceRegularised { .. } => WarningCode::CovarianceRegularised,
            W::CorrelatedSamples => WarningCode::CorrelatedSamples,
            W::ModelMisfit { .. } => WarningCode::ModelMisfit,
            W::FaceOffLevel { .. } => WarningCode::FaceOffLevel,
            W::TwelveParamFitsBetter { .. } => WarningCode::TwelveParamFitsBetter,
            W::WeightsTooPessimistic { .. } => WarningCode::WeightsTooPessimistic,
            W::OutlyingSamples { .. } => WarningCode::OutlyingSamples,
            W::GyroBiasFromPoseMeans { .. } => WarningCode::GyroBiasFromPoseMeans,
            W::GSensitivitySignificant { .. } => WarningCode::GSensitivitySignificant,
            W::GSensitivityNotSignificant { .. } => WarningCode::GSensitivityNotSignificant,
            W::PoseFailsWTest { .. } => WarningCode::PoseFailsWTest,
            W::NotAWholeTurn { .. } | W::MotionLeftOut { .. } => WarningCode::MotionLeftOut,
            W::OutlyingPose { .. } => WarningCode::OutlyingPose,
            _ => WarningCode::Other,
        };
        let hint = match w {
            W::TwelveParamFitsBetter { .. } => Some(Hint::with_value(Setting::Model, "12")),
            W::GyroScaleUnobservable { .. } => Some(Hint::with_value(Setting::Model, "bias")),
            W::GSensitivitySignificant { .. } => {
                Some(Hint::with_value(Setting::GyroModel, "bias+g"))
            }
            W::GSensitivityNotSignificant { .. } => {
                Some(Hint::with_value(Setting::GyroModel, "bias"))
            }
            W::GyroBiasFromPoseMeans {
                scale_unknown: true,
                ..
            } => Some(Hint::new(Setting::GyroScale)),
            W::GyroBiasFromPoseMeans {
                vertical_removed: false,
                ..
            } => Some(Hint::new(Setting::Latitude)),
            _ => None,
        };
        Self {
            code,
            message: w.to_string(),
            hint,
        }
    }
}

/// What kind of error: one stable code for each way a run can fail (the Python package's
/// exception classes follow it).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
#[non_exhaustive]
pub enum ErrorCode {
    /// A file or folder that is missing, unreadable, or not a log this crate reads.
    File,
    /// A log whose content cannot be used (a bad value, a missing table or column).
    BadLog,
    /// Readings that contradict their declared unit.
    Units,
    /// Samples or settings that cannot be used.
    InvalidInput,
    /// Too few poses, or poses that cannot determine the model.
    NotEnoughPoses,
    /// An estimate that did not converge or is not finite.
    NotConverged,
    /// A calibration the model refuses.
    Model,
    /// Denoising failed.
    Denoise,
    /// The Allan deviation could not be computed.
    Allan,
    /// An output could not be written.
    Output,
}

/// An error as the report and a front end's JSON carry it.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[non_exhaustive]
pub struct ErrorRecord {
    /// What kind.
    pub code: ErrorCode,
    /// What was wrong, where, and what to do.
    pub message: String,
    /// The setting that would address it.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub hint: Option<Hint>,
}

impl fmt::Display for ErrorRecord {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for ErrorRecord {}

impl ErrorRecord {
    /// The record of an error.
    pub fn of(e: impl Into<crate::CalibrateError>) -> Self {
        Self::from(&e.into())
    }

    /// The same with `context: ` before its message.
    pub fn prefixed(mut self, context: &str) -> Self {
        self.message = format!("{context}: {}", self.message);
        self
    }
}

impl From<&crate::CalibrateError> for ErrorRecord {
    fn from(e: &crate::CalibrateError) -> Self {
        Self {
            code: e.code(),
            message: e.to_string(),
            hint: e.hint(),
        }
    }
}

/// A report of the layout before errors had codes held plain strings; they read back as
/// [`ErrorCode::InvalidInput`].
impl<'de> Deserialize<'de> for ErrorRecord {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let (code, message, hint) = coded_or_text(d)?;
        Ok(Self {
            code: code.unwrap_or(ErrorCode::InvalidInput),
            message,
            hint,
        })
    }
}
