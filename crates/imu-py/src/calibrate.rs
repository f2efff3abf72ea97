//! Reading a log and calibrating: from arrays, from a log file, from a recording as read.

use imu_calibrate::options::{CalibrationOptions, LogOptions};
use imu_calibrate::{CalibrateError, Recording, SensorKind};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;

use crate::args::*;

/// Calibrates from arrays: `accel` (timestamps ns, xyz) and optionally `gyro`; the report
/// as JSON.
pub fn calibrate_json(
    t: &[i64],
    xyz: &[[f64; 3]],
    gyro: Option<(&[i64], &[[f64; 3]])>,
    opts: &CalibrationOptions,
) -> Result<String, CalibrateError> {
    let run = opts.run_on_samples((t, xyz), gyro)?;
    serde_json::to_string(&run.report).map_err(|e| bad(format!("the report: {e}")))
}

/// Calibrates from arrays; returns the report as JSON (the Python layer parses it).
#[pyfunction]
#[pyo3(signature = (t, acc, gyro_t=None, gyro=None, options_json="{}"))]
pub(crate) fn calibrate_arrays(
    py: Python<'_>,
    t: PyReadonlyArray1<'_, i64>,
    acc: PyReadonlyArray2<'_, f64>,
    gyro_t: Option<PyReadonlyArray1<'_, i64>>,
    gyro: Option<PyReadonlyArray2<'_, f64>>,
    options_json: &str,
) -> PyResult<String> {
    let opts = options_from_json(options_json)?;
    let (t, acc) = (times(&t, "t")?, rows(&acc, "values")?);
    let g = match (&gyro_t, &gyro) {
        (Some(gt), Some(g)) => Some((times(gt, "gyro_t")?, rows(g, "gyro")?)),
        (None, None) => None,
        _ => {
            return Err(bad_input("give both gyro_t and gyro, or neither"));
        }
    };
    py.detach(|| calibrate_json(t, acc, g, &opts))
        .map_err(py_err)
}

/// Calibrates a log file (as `imu-calib calibrate`); returns the report as JSON and, when
/// `html_call` names the call (for the page's provenance), the page of the result as
/// `imu-calib calibrate --report` writes it.
#[pyfunction]
#[pyo3(signature = (path, options_json="{}", html_call=None))]
pub(crate) fn calibrate_log(
    py: Python<'_>,
    path: std::path::PathBuf,
    options_json: &str,
    html_call: Option<String>,
) -> PyResult<(String, Option<String>)> {
    let opts: CalibrationOptions = options_from_json(options_json)?;
    py.detach(|| -> Result<(String, Option<String>), CalibrateError> {
        let outcome = opts.request()?.run(&path, None)?;
        let run = &outcome.calibrated;
        run.report.preferred()?;
        let page = html_call
            .map(|call| {
                let made = imu_calibrate::html::Provenance::of_call(call, Some(&path))?;
                run.html(&outcome.recording, &made)
            })
            .transpose()?;
        let json =
            serde_json::to_string(&run.report).map_err(|e| bad(format!("the report: {e}")))?;
        Ok((json, page))
    })
    .map_err(py_err)
}

/// A log's streams: `(kind, timestamps_ns, values)` per stream, the findings (text), the
/// location fixes `(t_ns, lat, lon, alt)`, the format, and for the accelerometer and the
/// gyroscope the stream a calibration takes (its kind, where there is one) and the unit the
/// readings were read in.
type LogArrays<'py> = (
    Vec<(String, Bound<'py, PyArray1<i64>>, Bound<'py, PyArray2<f64>>)>,
    Vec<String>,
    Vec<Fix>,
    String,
    [(Option<String>, String); 2],
    NativeRecording,
);

/// A recording as read (its streams, units, fixes, events and analysis), held for
/// [`calibrate_recording`]: the Python `Recording` carries it.
#[pyclass(frozen, module = "imu_calib._native")]
pub(crate) struct NativeRecording {
    rec: Recording,
}

/// A location fix as Python sees it: `(t_ns, latitude_deg, longitude_deg, altitude_m)`.
type Fix = (i64, f64, f64, Option<f64>);

/// Reads a log into numpy arrays (readings in SI, or counts).
#[pyfunction]
#[pyo3(signature = (path, options_json="{}"))]
pub(crate) fn read_log<'py>(
    py: Python<'py>,
    path: std::path::PathBuf,
    options_json: &str,
) -> PyResult<LogArrays<'py>> {
    let opts: LogOptions = options_from_json(options_json)?;
    let rec = py
        .detach(|| Recording::read(&path, &opts.read_settings()?))
        .map_err(py_err)?;
    let mut streams = Vec::new();
    for (kind, s) in &rec.log.streams {
        let t = s.timestamps_ns.clone().into_pyarray(py);
        let flat: Vec<f64> = s.samples.iter().flat_map(|v| [v.x, v.y, v.z]).collect();
        let v = flat.into_pyarray(py).reshape([s.len(), 3])?;
        streams.push((kind.table().to_string(), t, v));
    }
    let findings = rec
        .analysis
        .findings
        .iter()
        .map(imu_calibrate::finding_text)
        .collect();
    let fixes = rec
        .log
        .location
        .iter()
        .map(|f| {
            (
                f.timestamp_ns,
                f.latitude_deg,
                f.longitude_deg,
                f.altitude_m,
            )
        })
        .collect();
    // Each sensor's stream a calibration takes, and the unit its readings were read in.
    let used = [SensorKind::Accelerometer, SensorKind::Gyroscope].map(|k| {
        let kind = rec.log.stream_kind_for(k);
        (
            kind.map(|s| s.table().to_string()),
            rec.input_unit(k).to_string(),
        )
    });
    let format = rec.log.format.clone();
    Ok((
        streams,
        findings,
        fixes,
        format,
        used,
        NativeRecording { rec },
    ))
}

/// Calibrates a recording as read (`imu_calib.calibrate(rec)`): its streams in the units
/// they were read in, its fixes and its events, as `calibrate_log` would; the poses given
/// as `(label, start_s, end_s)` (seconds as `inspect` prints them) replace the detector's.
#[pyfunction]
#[pyo3(signature = (recording, options_json="{}"))]
pub(crate) fn calibrate_recording(
    py: Python<'_>,
    recording: &NativeRecording,
    options_json: &str,
) -> PyResult<String> {
    let opts: CalibrationOptions = options_from_json(options_json)?;
    py.detach(|| -> Result<String, CalibrateError> {
        let run = opts.run_on_recording(&recording.rec)?;
        serde_json::to_string(&run.report).map_err(|e| bad(format!("the report: {e}")))
    })
    .map_err(py_err)
}
