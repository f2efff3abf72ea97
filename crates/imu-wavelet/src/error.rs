//! The error type of `imu-wavelet`.

/// What can go wrong in a transform or a denoising.
///
/// ```
/// use imu_wavelet::{Wavelet, WaveletError};
/// assert!(matches!(Wavelet::from_name("db42"), Err(WaveletError::UnknownWavelet(_))));
/// ```
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum WaveletError {
    /// The wavelet name is not one this crate has.
    #[error(
        "unknown wavelet `{0}`; available: haar, db1-db20, sym2-sym20, coif1-coif5, and the biorthogonal bior1.1-bior6.8 and rbio1.1-rbio6.8 as PyWavelets names them"
    )]
    UnknownWavelet(String),
    /// The signal-extension mode name is unknown.
    #[error(
        "unknown signal-extension mode `{0}`; use zero, constant, symmetric, reflect, periodic, periodization, smooth, antisymmetric or antireflect"
    )]
    UnknownMode(String),
    /// The threshold rule name is unknown.
    #[error("unknown threshold rule `{0}`; use soft, hard or garrote")]
    UnknownThreshold(String),
    /// No samples.
    #[error("the signal is empty: there is nothing to transform")]
    Empty,
    /// A decomposition level above the maximum for the signal length.
    #[error(
        "level {level} is above the maximum {max} for {len} samples with the {wavelet} wavelet (filter length {filter_len}); use a level of at most {max} or a shorter wavelet"
    )]
    LevelTooHigh {
        /// Requested level.
        level: usize,
        /// Maximum level, `floor(log2(N / (L - 1)))`.
        max: usize,
        /// Signal length.
        len: usize,
        /// Wavelet name.
        wavelet: &'static str,
        /// Filter length.
        filter_len: usize,
    },
    /// A signal shorter than one level of the wavelet needs: nothing to denoise by.
    #[error(
        "{len} samples are too few to denoise with the {wavelet} wavelet: one level needs at least {min_len} with its filter of length {filter_len}, 2 (L - 1); record longer or use a shorter wavelet"
    )]
    TooShortToDenoise {
        /// Signal length.
        len: usize,
        /// Wavelet name.
        wavelet: &'static str,
        /// Filter length.
        filter_len: usize,
        /// The fewest samples one level takes, `2 (L - 1)` for filter length `L`.
        min_len: usize,
    },
    /// Denoising asked at level 0, which leaves the signal as it is.
    #[error("level 0 leaves the signal as it is: denoising needs a level of at least 1")]
    ZeroLevel,
    /// A NaN or infinite sample.
    #[error("sample {index} is {value}, not a finite number; clean the signal first")]
    NonFinite {
        /// Index of the first bad sample.
        index: usize,
        /// Its value.
        value: f64,
    },
    /// A mode that needs more samples than given.
    #[error("the {mode} mode needs at least 2 samples, got {len}")]
    TooShortForMode {
        /// The mode.
        mode: &'static str,
        /// Signal length.
        len: usize,
    },
    /// Coefficient arrays whose lengths do not belong to one decomposition.
    #[error("coefficient arrays do not fit together: {0}")]
    CoefficientShape(String),
}
