//! The error type of the crate.

use std::path::PathBuf;

use imu_model::SensorKind;

/// Everything that can stop a calibration, a reading or a file conversion.
///
/// The message says what was wrong, where, and what to do:
///
/// ```
/// use imu_calibrate::{CalibrateError, Recording, SensorKind};
/// let empty = Recording::from_samples(SensorKind::Accelerometer, &[], &[], Default::default());
/// assert!(matches!(empty, Err(CalibrateError::InvalidInput(_))));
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
    /// The readings contradict the unit they were declared (or assumed) in.
    #[error("{source_name}: {detail}")]
    Unit {
        /// The recording.
        source_name: String,
        /// What the data look like and the unit to declare.
        detail: String,
    },
    /// Samples or settings that cannot be used (lengths that differ, a value out of range).
    #[error("{0}")]
    InvalidInput(String),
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
        "{source_name}: no static segments found; the device must lie still for at least {min_duration_s} s in each pose (see `imu-calib inspect`)"
    )]
    NoPoses {
        /// The recording.
        source_name: String,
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
    /// Every requested fit failed; each reason is given.
    #[error("no method could run: {}", .0.join("; "))]
    NoFit(Vec<String>),
}

impl CalibrateError {
    /// A [`CalibrateError::File`] error.
    pub(crate) fn file(path: impl Into<PathBuf>, detail: impl Into<String>) -> Self {
        Self::File {
            path: path.into(),
            detail: detail.into(),
        }
    }
}
