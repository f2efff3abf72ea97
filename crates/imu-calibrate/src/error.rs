//! The error type of the crate.

use std::path::PathBuf;

use imu_io_oars::IoError;
use imu_lsq::LsqError;
use imu_model::{InputUnit, SensorKind};

use crate::{ErrorCode, ErrorRecord, Hint, Setting};

/// Everything that can stop a calibration, a reading or a file conversion.
///
/// The message says what was wrong, where, and what to do, in the domain's words; where a
/// setting would help, [`CalibrateError::hint`] says which (and each front end words it:
/// no message names a flag or a keyword). [`CalibrateError::code`] is its stable kind:
///
/// ```
/// use imu_calibrate::{CalibrateError, ErrorCode, Recording, SensorKind};
/// let empty = Recording::from_samples(SensorKind::Accelerometer, &[], &[], Default::default());
/// let err = empty.unwrap_err();
/// assert!(matches!(err, CalibrateError::InvalidInput(_)));
/// assert_eq!(err.code(), ErrorCode::InvalidInput);
/// assert_eq!(err.hint(), None);
/// ```
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum CalibrateError {
    /// The log could not be read or analysed.
    #[error(transparent)]
    Io(#[from] imu_io_oars::IoError),
    /// An estimator refused the data or did not converge.
    #[error(transparent)]
    Lsq(#[from] imu_lsq::LsqError),
    /// A calibration or a unit that the model refuses.
    #[error(transparent)]
    Model(#[from] imu_model::ModelError),
    /// Denoising failed.
    #[error(transparent)]
    Wavelet(#[from] imu_wavelet::WaveletError),
    /// The Allan deviation of a still recording could not be computed.
    #[error(transparent)]
    Allan(#[from] imu_allan::AllanError),
    /// An output that cannot be written ([`crate::output`]).
    #[error(transparent)]
    Output(#[from] crate::output::OutputError),
    /// The readings contradict the unit they were declared (or assumed) in.
    #[error("{source_name}: {detail}")]
    Unit {
        /// The recording.
        source_name: String,
        /// The sensor.
        sensor: SensorKind,
        /// What the data look like.
        detail: String,
        /// The unit they look like, where one of the known units fits.
        likely: Option<InputUnit>,
    },
    /// Samples or settings that cannot be used (lengths that differ, a value out of range).
    #[error("{0}")]
    InvalidInput(String),
    /// A setting that does not suit the recording, or one the recording needs.
    #[error("{detail}")]
    NeedsSetting {
        /// What is wrong, in the domain's words.
        detail: String,
        /// The setting to give (and its value, where known).
        hint: Hint,
    },
    /// The recording has no stream of the sensor to calibrate.
    #[error("{source_name}: the recording has no {sensor} stream")]
    NoStream {
        /// The recording.
        source_name: String,
        /// The sensor asked for.
        sensor: SensorKind,
    },
    /// No still pose was found.
    #[error(
        "{source_name}: no static segments found in the {}'s {samples} sample{} over {duration_s:.3} s; the device must lie still for at least {min_duration_s} s in each pose (inspect the recording to see what the detector found)",
        sensor.name(),
        if *samples == 1 { "" } else { "s" }
    )]
    NoPoses {
        /// The recording.
        source_name: String,
        /// The sensor whose poses were asked for.
        sensor: SensorKind,
        /// Its samples in the recording.
        samples: usize,
        /// From its first sample to its last, s.
        duration_s: f64,
        /// The shortest segment kept, s.
        min_duration_s: f64,
    },
    /// A file of poses, calibrations or noise figures that cannot be used.
    #[error("{path}: {detail}")]
    File {
        /// The file.
        path: PathBuf,
        /// What is wrong with it.
        detail: String,
    },
    /// A file in a format this crate reads, with content it cannot use.
    #[error("{0}")]
    Format(String),
    /// A followed file that stayed unreadable until the feed's idle time ran out
    /// ([`crate::feed::RecordingFeed`]).
    #[error("{path}: the log did not become readable within the idle time of {idle_s} s: {source}")]
    NeverReadable {
        /// The file.
        path: PathBuf,
        /// The idle time, s.
        idle_s: f64,
        /// Why it could not be read, the last time.
        source: Box<CalibrateError>,
    },
    /// The system refused a thread the work needs a thread of its own for (a limit on
    /// processes or threads, or on memory).
    #[error("{what}: no thread could be started for it: {source}")]
    Thread {
        /// What the thread was for.
        what: String,
        /// The system's refusal.
        source: std::io::Error,
    },
    /// A figure could not be drawn.
    #[cfg(feature = "plot")]
    #[error(transparent)]
    Plot(#[from] imu_plot::PlotError),
    /// Every requested fit failed; each reason is given (prefixed `method/input: `).
    #[error("no method could run: {}", join(.0))]
    NoFit(Vec<ErrorRecord>),
}

fn join(reasons: &[ErrorRecord]) -> String {
    let texts: Vec<&str> = reasons.iter().map(|r| r.message.as_str()).collect();
    texts.join("; ")
}

impl CalibrateError {
    /// The error's stable kind.
    pub fn code(&self) -> ErrorCode {
        match self {
            Self::Io(e) => match e {
                IoError::NotFound(_)
                | IoError::Unreadable { .. }
                | IoError::NotText { .. }
                | IoError::NotSqlite(_)
                | IoError::SqliteDisabled(_)
                | IoError::FolderWithoutLog(_)
                | IoError::SqliteAsText(_)
                | IoError::SqliteOnPipe(_)
                | IoError::RosDisabled(_) => ErrorCode::File,
                IoError::Spec(_)
                | IoError::NoTimeBase { .. }
                | IoError::NoColumnNames { .. }
                | IoError::NotFromText(_)
                | IoError::UnknownFormat(_)
                | IoError::DuplicateStream { .. }
                | IoError::RosTopic { .. } => ErrorCode::InvalidInput,
                IoError::OutputExists(_) | IoError::Write { .. } | IoError::DiskFull(_) => {
                    ErrorCode::Output
                }
                _ => ErrorCode::BadLog,
            },
            Self::Lsq(e) => match e {
                LsqError::TooFewPoses { .. }
                | LsqError::RankDeficient { .. }
                | LsqError::NoRedundancy { .. }
                | LsqError::MissingFaces { .. }
                | LsqError::MissingTurns { .. }
                | LsqError::TooFewObservations { .. } => ErrorCode::NotEnoughPoses,
                LsqError::NotConverged { .. } | LsqError::NonFinite(_) => ErrorCode::NotConverged,
                _ => ErrorCode::InvalidInput,
            },
            Self::Model(_) => ErrorCode::Model,
            Self::Wavelet(_) => ErrorCode::Denoise,
            Self::Allan(_) => ErrorCode::Allan,
            Self::Output(_) => ErrorCode::Output,
            #[cfg(feature = "plot")]
            Self::Plot(_) => ErrorCode::Output,
            Self::Unit { .. } => ErrorCode::Units,
            Self::InvalidInput(_) | Self::NeedsSetting { .. } => ErrorCode::InvalidInput,
            Self::NoStream { .. } => ErrorCode::BadLog,
            Self::NoPoses { .. } => ErrorCode::NotEnoughPoses,
            // The input could not be read as asked.
            Self::File { .. } | Self::Format(_) | Self::Thread { .. } => ErrorCode::File,
            Self::NoFit(reasons) => no_fit_code(reasons),
            Self::NeverReadable { source, .. } => source.code(),
        }
    }

    /// The setting (and value) that would address the error, for a front end to word.
    pub fn hint(&self) -> Option<Hint> {
        match self {
            Self::Io(e) => crate::diagnostics::io_hint(e),
            Self::Unit {
                sensor,
                likely: Some(u),
                ..
            } => Some(Hint::with_value(
                match sensor {
                    SensorKind::Accelerometer => Setting::AccelUnits,
                    SensorKind::Gyroscope => Setting::GyroUnits,
                },
                u.to_string(),
            )),
            Self::NeedsSetting { hint, .. } => Some(hint.clone()),
            Self::Output(e) => Self::hint_of_output(e),
            Self::NeverReadable { source, .. } => {
                Some(source.hint().unwrap_or(Hint::new(Setting::FollowIdle)))
            }
            Self::NoFit(reasons) => {
                let first = reasons.first()?.hint.clone()?;
                reasons
                    .iter()
                    .all(|r| r.hint.as_ref() == Some(&first))
                    .then_some(first)
            }
            _ => None,
        }
    }

    /// The setting that would address an output error: replacing, for an output that
    /// exists.
    pub(crate) fn hint_of_output(e: &crate::output::OutputError) -> Option<Hint> {
        use crate::output::OutputError;
        matches!(e, OutputError::Exists(_) | OutputError::Appeared(_))
            .then(|| Hint::new(Setting::ReplaceOutputs))
    }

    /// A [`CalibrateError::File`] error.
    pub(crate) fn file(path: impl Into<PathBuf>, detail: impl Into<String>) -> Self {
        Self::File {
            path: path.into(),
            detail: detail.into(),
        }
    }
}

/// The kind of a run in which no fit could run: the reasons' kind where they agree, else the
/// most telling of theirs.
fn no_fit_code(reasons: &[ErrorRecord]) -> ErrorCode {
    let first = reasons.first().map_or(ErrorCode::InvalidInput, |r| r.code);
    if reasons.iter().all(|r| r.code == first) {
        return first;
    }
    [ErrorCode::NotEnoughPoses, ErrorCode::NotConverged]
        .into_iter()
        .find(|c| reasons.iter().any(|r| r.code == *c))
        .unwrap_or(ErrorCode::InvalidInput)
}
