//! Device files: correcting readings, making, reading and exporting a calibration.

use imu_calibrate::CalibrateError;
use imu_calibrate::device::DeviceCalibration;
use numpy::{IntoPyArray, PyArray2, PyArrayMethods, PyReadonlyArray2};
use pyo3::prelude::*;

use crate::args::*;

/// Corrects readings `(n, 3)` with a device calibration (JSON text, any version, or imucal's).
#[pyfunction]
#[pyo3(signature = (calibration_json, values, sensor="accel", specific_force=None))]
pub(crate) fn apply<'py>(
    py: Python<'py>,
    calibration_json: &str,
    values: PyReadonlyArray2<'py, f64>,
    sensor: &str,
    specific_force: Option<PyReadonlyArray2<'py, f64>>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let rows = rows(&values, "values")?;
    let force = specific_force
        .as_ref()
        .map(|f| self::rows(f, "specific_force"))
        .transpose()?;
    let out = py
        .detach(|| -> Result<Vec<f64>, CalibrateError> {
            let dev = DeviceCalibration::from_any_json(calibration_json)?;
            let c = dev.corrector(sensor_of(sensor)?, None)?;
            Ok(c.correct_rows_with_specific_force(rows, force)?
                .into_flattened())
        })
        .map_err(py_err)?;
    let n = rows.len();
    out.into_pyarray(py).reshape([n, 3])
}

/// A device calibration file (JSON) from a report (JSON): its preferred fit, with the
/// sensor's noise figures from `noise_from` (a Kalibr `imu.yaml`, or a still log read in the
/// report's units).
#[pyfunction]
#[pyo3(signature = (report_json, noise_from=None))]
pub(crate) fn device_file(
    py: Python<'_>,
    report_json: &str,
    noise_from: Option<std::path::PathBuf>,
) -> PyResult<String> {
    let report: imu_calibrate::CalibrationReport = serde_json::from_str(report_json)
        .map_err(|e| bad_input(format!("not a calibration report: {e}")))?;
    py.detach(|| DeviceCalibration::of_report(&report, noise_from.as_deref()))
        .map(|d| d.to_json())
        .map_err(py_err)
}

/// Reads any version of a calibration file (or imucal's JSON); returns format 3 JSON.
#[pyfunction]
pub(crate) fn normalize_calibration(text: &str) -> PyResult<String> {
    Ok(DeviceCalibration::from_any_json(text)
        .map_err(py_err)?
        .to_json())
}

/// A sensor's model in a device file as matrices: `M` (rows), `B`, the g-sensitivity `G`
/// where there is one, and the readings' unit; the entry checked as every read checks it.
#[pyfunction]
pub(crate) fn sensor_matrices(calibration_json: &str, sensor: &str) -> PyResult<SensorMatrices> {
    (|| -> Result<SensorMatrices, CalibrateError> {
        let dev = DeviceCalibration::from_any_json(calibration_json)?;
        let kind = sensor_of(sensor)?;
        let c = dev.sensor_calibration(kind)?;
        let rows = |m: &imu_calibrate::nalgebra::Matrix3<f64>| m.transpose().into();
        let units_in = dev.sensor(kind).map(|e| e.units_in.to_string());
        Ok((
            rows(&c.calibration.m),
            c.calibration.b.into(),
            c.g_sensitivity.as_ref().map(rows),
            units_in.unwrap_or_default(),
        ))
    })()
    .map_err(py_err)
}

/// `M` (rows), `B`, `G` (rows, where fitted) and the readings' unit.
type SensorMatrices = ([[f64; 3]; 3], [f64; 3], Option<[[f64; 3]; 3]>, String);

/// A device calibration (JSON, any version) in the file another tool reads: `openvins`,
/// `kalibr` or `imucal`; `noise_from` is a Kalibr imu.yaml or a still log of both sensors
/// (else the device file's own figures). Returns the text and the warnings.
#[pyfunction]
#[pyo3(signature = (calibration_json, to, noise_from=None, rostopic=None, update_rate=None))]
pub(crate) fn export(
    calibration_json: &str,
    to: &str,
    noise_from: Option<std::path::PathBuf>,
    rostopic: Option<String>,
    update_rate: Option<f64>,
) -> PyResult<(String, Vec<PyWarning>)> {
    use imu_calibrate::export::{ExportOptions, export};
    (|| -> Result<(String, Vec<PyWarning>), CalibrateError> {
        let dev = DeviceCalibration::from_any_json(calibration_json)?;
        let mut o = ExportOptions::new(format!(
            "from imu_calib.export (imu-calib {})",
            env!("CARGO_PKG_VERSION")
        ));
        if let Some(p) = noise_from {
            o = o.noise_from(p, &dev)?;
        }
        o.rostopic = rostopic;
        o.update_rate_hz = update_rate;
        export(&dev, to.parse()?, &o).map(|e| (e.text, e.warnings.iter().map(py_warning).collect()))
    })()
    .map_err(py_err)
}
