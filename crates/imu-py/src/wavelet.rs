//! Wavelet denoising and the transform itself, as PyWavelets gives them.

use imu_calibrate::CalibrateError;
use numpy::{IntoPyArray, PyArray1, PyReadonlyArray1};
use pyo3::prelude::*;

use crate::args::*;

/// Denoises a signal as PyWavelets' `wavedec`, threshold and `waverec` do; returns the
/// signal and the thresholds per level.
#[pyfunction]
#[pyo3(signature = (x, wavelet="db4", level=None, mode="symmetric", threshold="soft"))]
pub(crate) fn denoise<'py>(
    py: Python<'py>,
    x: PyReadonlyArray1<'py, f64>,
    wavelet: &str,
    level: Option<usize>,
    mode: &str,
    threshold: &str,
) -> PyResult<(Bound<'py, PyArray1<f64>>, Vec<f64>)> {
    let x = signal(&x)?;
    let mut d = imu_calibrate::DenoiseSettings::default();
    d.wavelet = wavelet.into();
    d.level = level;
    d.mode = mode.into();
    d.threshold = threshold.into();
    let opts = d.options().map_err(py_err)?;
    let (y, report) = py
        .detach(|| imu_calibrate::wavelet::denoise(x, &opts))
        .map_err(|e| py_err(CalibrateError::Wavelet(e)))?;
    Ok((y.into_pyarray(py), report.thresholds))
}

/// `pywt.wavedec(x, wavelet, mode, level)`: `[cA_n, cD_n, ..., cD_1]`.
#[pyfunction]
#[pyo3(signature = (x, wavelet, mode="symmetric", level=None))]
pub(crate) fn wavedec<'py>(
    py: Python<'py>,
    x: PyReadonlyArray1<'py, f64>,
    wavelet: &str,
    mode: &str,
    level: Option<usize>,
) -> PyResult<Vec<Bound<'py, PyArray1<f64>>>> {
    use imu_calibrate::wavelet as wt;
    let x = signal(&x)?;
    let lists = py
        .detach(|| -> Result<Vec<Vec<f64>>, wt::WaveletError> {
            let w = wt::Wavelet::from_name(wavelet)?;
            Ok(wt::wavedec(x, &w, mode.parse()?, level)?.to_list())
        })
        .map_err(|e| py_err(CalibrateError::Wavelet(e)))?;
    Ok(lists.into_iter().map(|c| c.into_pyarray(py)).collect())
}

/// `pywt.waverec(coeffs, wavelet, mode)`.
#[pyfunction]
#[pyo3(signature = (coeffs, wavelet, mode="symmetric"))]
pub(crate) fn waverec<'py>(
    py: Python<'py>,
    coeffs: Vec<Vec<f64>>,
    wavelet: &str,
    mode: &str,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    use imu_calibrate::wavelet as wt;
    let y = py
        .detach(|| -> Result<Vec<f64>, wt::WaveletError> {
            let w = wt::Wavelet::from_name(wavelet)?;
            wt::waverec(&coeffs, &w, mode.parse()?)
        })
        .map_err(|e| py_err(CalibrateError::Wavelet(e)))?;
    Ok(y.into_pyarray(py))
}
