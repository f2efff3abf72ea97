//! # imu-wavelet
//!
//! Discrete wavelet transform denoising, the DD input of `../shared/method.md` section 4:
//! Mallat decomposition, thresholding of the detail coefficients, reconstruction, agreeing
//! with PyWavelets (`wavedec`/`waverec`) at the signal edges in every extension mode.
//!
//! Not built yet (issue 4): this crate holds no code so far.
