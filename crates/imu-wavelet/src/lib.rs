//! # imu-wavelet
//!
//! Discrete wavelet transform denoising, the DD input of the repository's `docs/method.md`:
//! Mallat's multiresolution analysis (low- and high-pass filtering with downsampling by 2,
//! repeated on the low-pass output), thresholding of the detail coefficients, and
//! reconstruction by upsampling and the synthesis filters.
//!
//! The transforms agree with PyWavelets (`pywt.dwt`, `idwt`, `wavedec`, `waverec`) to
//! floating-point accuracy in all nine signal-extension modes, with the same coefficient
//! lengths and the same edge handling; the filter banks (Haar, Daubechies db1-db20, Symlets
//! sym2-sym20, Coiflets coif1-coif5, and the biorthogonal bior and rbio families) are generated
//! from PyWavelets
//! (`scripts/generate_filters.py`), and golden fixtures from PyWavelets check the rest.
//!
//! ```
//! use imu_wavelet::{denoise, DenoiseOptions, ThresholdRule, Wavelet};
//!
//! // A still accelerometer axis: 9.8 m/s^2 plus deterministic +-0.02 "noise".
//! let x: Vec<f64> = (0..1024).map(|i| 9.8 + 0.02 * ((i * 7919 % 13) as f64 / 6.0 - 1.0)).collect();
//! let opts = DenoiseOptions { wavelet: Wavelet::from_name("sym8")?, rule: ThresholdRule::Soft, ..Default::default() };
//! let (y, report) = denoise(&x, &opts)?;
//! assert_eq!(y.len(), x.len());
//! let spread = |v: &[f64]| v.iter().cloned().fold(f64::MIN, f64::max) - v.iter().cloned().fold(f64::MAX, f64::min);
//! assert!(spread(&y[100..900]) < spread(&x[100..900]));
//! println!("threshold {:.4} at {} levels", report.thresholds[0], report.level);
//! # Ok::<(), imu_wavelet::WaveletError>(())
//! ```

mod error;
mod filters;
mod threshold;
mod transform;
mod wavelet;

pub use error::WaveletError;
pub use threshold::{
    DEFAULT_MAX_LEVEL, DenoiseOptions, DenoiseReport, Denoiser, MAD_NORMAL, ThresholdRule, denoise,
    denoise_xyz, denoise_xyz_in_place, denoise_xyz_in_place_by_axis,
};
pub use transform::{
    Decomposition, PARALLEL_MIN_LEN, dwt, dwt_coeff_len, dwt_max_level, idwt, wavedec, waverec,
};
pub use wavelet::{Mode, Wavelet};

/// The README's example, compiled and run as a doctest.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;
