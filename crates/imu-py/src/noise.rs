//! A still signal's noise: the deviations allantools gives, their confidence intervals, and
//! a still log's noise figures and Kalibr file.

use imu_calibrate::CalibrateError;
use imu_calibrate::device::DeviceCalibration;
use imu_calibrate::options::StillNoiseOptions;
use imu_calibrate::still::{AxisNoise, Taus};
use numpy::{IntoPyArray, PyArray1, PyReadonlyArray1};
use pyo3::prelude::*;

use crate::args::*;

/// The overlapping Allan deviation as allantools' `oadev` returns it (taus, deviations,
/// errors `adev / sqrt(n)`, counts), and the noise figures.
type AllanOut<'py> = (
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<u64>>,
    (f64, f64, f64, bool, Option<f64>),
);

/// One of allantools' deviations (`kind`: `oadev`, `mdev`, `tdev`, `hdev`, `ohdev`) of a
/// signal at `rate` Hz, at the cluster times `taus` or `given` (as [`allan`]): `(taus, dev,
/// error, n)`.
#[pyfunction]
#[pyo3(signature = (x, rate, kind, taus="octave", given=None))]
pub(crate) fn stability<'py>(
    py: Python<'py>,
    x: PyReadonlyArray1<'py, f64>,
    rate: f64,
    kind: &str,
    taus: &str,
    given: Option<Vec<f64>>,
) -> PyResult<StabilityOut<'py>> {
    use imu_calibrate::still::Deviation;
    let x = signal(&x)?;
    let kind: Deviation = kind.parse().map_err(bad_input)?;
    let taus = taus_of(taus, given)?;
    let c = py
        .detach(|| imu_calibrate::still::stability(x, rate, taus, kind))
        .map_err(|e| py_err(e.into()))?;
    let n: Vec<u64> = c.terms.iter().map(|n| *n as u64).collect();
    Ok((
        c.tau_s.into_pyarray(py),
        c.dev.into_pyarray(py),
        c.error.into_pyarray(py),
        n.into_pyarray(py),
    ))
}

/// allantools' `edf_simple(N, m, alpha)` for each `m`: the equivalent degrees of freedom
/// of an overlapping Allan variance from `n` phase points.
#[pyfunction]
pub(crate) fn edf_simple(n: f64, m: Vec<f64>, alpha: i32) -> PyResult<Vec<f64>> {
    use imu_calibrate::still::PowerLawNoise;
    let noise = PowerLawNoise::try_from(alpha).map_err(bad_input)?;
    Ok(m.iter()
        .map(|m| imu_calibrate::still::edf_simple(n, *m, noise))
        .collect())
}

/// allantools' `confidence_interval(dev, edf, ci)` for each pair: `(low, high)`.
#[pyfunction]
pub(crate) fn confidence_interval(
    dev: Vec<f64>,
    edf: Vec<f64>,
    ci: f64,
) -> PyResult<Vec<(f64, f64)>> {
    if dev.len() != edf.len() {
        return Err(bad_input(format!(
            "{} deviations but {} degrees of freedom: give one each",
            dev.len(),
            edf.len()
        )));
    }
    Ok(dev
        .iter()
        .zip(&edf)
        .map(|(d, e)| imu_calibrate::still::confidence_interval(*d, *e, ci))
        .collect())
}

/// A deviation curve for Python: taus, deviations, errors, counts.
type StabilityOut<'py> = (
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<u64>>,
);

/// allantools' `taus`: a keyword, or the cluster times `given` (s).
fn taus_of(name: &str, given: Option<Vec<f64>>) -> PyResult<Taus> {
    match given {
        Some(t) => Ok(Taus::Given(t)),
        None => Taus::named(name).map_err(bad_input),
    }
}

/// Allan deviation of a still signal at `rate` Hz, at allantools' cluster times: `taus`
/// `"octave"`, `"decade"` or `"all"`, or the cluster times `given` (s).
#[pyfunction]
#[pyo3(signature = (x, rate, taus="octave", given=None))]
pub(crate) fn allan<'py>(
    py: Python<'py>,
    x: PyReadonlyArray1<'py, f64>,
    rate: f64,
    taus: &str,
    given: Option<Vec<f64>>,
) -> PyResult<AllanOut<'py>> {
    let x = signal(&x)?;
    let taus = taus_of(taus, given)?;
    let a = py
        .detach(|| AxisNoise::of_samples(x, rate, taus))
        .map_err(py_err)?;
    let counts: Vec<u64> = a.terms.iter().map(|n| *n as u64).collect();
    let figures = (
        a.white_noise_density,
        a.bias_instability,
        a.bias_instability_tau,
        !a.bias_instability_is_upper_bound,
        a.rate_random_walk,
    );
    let err = a.adev_error();
    Ok((
        a.tau.into_pyarray(py),
        a.adev.into_pyarray(py),
        err.into_pyarray(py),
        counts.into_pyarray(py),
        figures,
    ))
}

/// A still log's noise: the sensor's per-axis Allan curves and figures (JSON, as
/// `imu-calib allan --json`), and Kalibr's `imu.yaml` of both sensors where a topic is
/// given; readings in raw counts corrected by `calibration` (a device file's JSON).
#[pyfunction]
#[pyo3(signature = (path, calibration=None, options_json="{}"))]
pub(crate) fn still_noise(
    py: Python<'_>,
    path: std::path::PathBuf,
    calibration: Option<&str>,
    options_json: &str,
) -> PyResult<(String, Option<String>)> {
    let opts: StillNoiseOptions = options_from_json(options_json)?;
    py.detach(|| -> Result<(String, Option<String>), CalibrateError> {
        let dev = calibration
            .map(DeviceCalibration::from_any_json)
            .transpose()?;
        let out = opts.run(&path, dev.as_ref(), None)?;
        let json = serde_json::to_string(&out.noise).map_err(|e| bad(format!("the noise: {e}")))?;
        Ok((json, out.kalibr.map(|(imu, comment)| imu.to_yaml(&comment))))
    })
    .map_err(py_err)
}
