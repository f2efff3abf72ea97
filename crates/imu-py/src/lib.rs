//! # imu-py
//!
//! The Python bindings of imu-calib: a thin PyO3 layer over [`imu_calibrate`] (the same
//! entry point as the `imu-calib` command, so a notebook gets the numbers the CLI prints),
//! the only crate of ours it depends on. The Python package `imu_calib` (in `python/`) wraps
//! this native module `imu_calib._native` with keyword arguments, numpy conversions and
//! type stubs; build it with `pip install ./crates/imu-py` (maturin).
//!
//! Arrays come in without copies where numpy's layout allows (C-contiguous float64
//! `(n, 3)` and int64 `(n,)`), the GIL is released while Rust computes, and errors become
//! typed Python exceptions (`BadInputError`, `NotEnoughPosesError`, `NotConvergedError`,
//! all `ImuCalibError`s) chosen by the library error's code, carrying its message with the
//! hint worded as a keyword argument.
//!
//! The functions are plain Rust too (the `pyfunction`s wrap them), so the crate's own
//! tests need no interpreter:
//!
//! ```
//! let report = _native::calibrate_json(
//!     &imu_calibrate::doc_support::attitudes().0,
//!     &imu_calibrate::doc_support::attitudes().1,
//!     None,
//!     &imu_calibrate::options::CalibrationOptions::default(),
//! )?;
//! assert!(report.contains("\"format\":\"imu-calib report\""));
//! # Ok::<(), imu_calibrate::CalibrateError>(())
//! ```

use imu_calibrate::device::DeviceCalibration;
use imu_calibrate::options::{CalibrationOptions, LogOptions, StillNoiseOptions};
use imu_calibrate::still::{AxisNoise, Taus};
use imu_calibrate::units::DeclaredUnits;
use imu_calibrate::{
    CalibrateError, ErrorCode, Hint, NoiseSource, ReadSettings, Recording, SensorKind, Setting,
};
use numpy::{
    IntoPyArray, PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2,
    PyUntypedArrayMethods,
};
use pyo3::prelude::*;

/// An exception of the Python package (`imu_calib._errors`, where they are defined so that
/// they pickle and subclass the built-ins they mean), by class name.
fn exception(py: Python<'_>, class: &str, msg: String) -> PyErr {
    match py
        .import("imu_calib._errors")
        .and_then(|m| m.getattr(class))
        .and_then(|c| c.cast_into::<pyo3::types::PyType>().map_err(PyErr::from))
    {
        Ok(ty) => PyErr::from_type(ty, msg),
        Err(e) => e,
    }
}

/// A `BadInputError`: samples, files or settings the native layer cannot use.
fn bad_input(msg: impl Into<String>) -> PyErr {
    Python::attach(|py| exception(py, "BadInputError", msg.into()))
}

/// The Python exception for a library error: its class by the error's code, the hint
/// worded as a keyword argument; `code`, `setting` and `value` as attributes.
fn py_err(e: CalibrateError) -> PyErr {
    let mut msg = e.to_string();
    let hint = e.hint();
    if let Some(h) = &hint {
        msg = format!("{msg} ({})", keyword_words(h));
    }
    let missing = match &e {
        CalibrateError::Io(imu_calibrate::io::IoError::NotFound(p)) => Some(p.clone()),
        _ => None,
    };
    Python::attach(|py| {
        let class = match e.code() {
            ErrorCode::NotEnoughPoses => "NotEnoughPosesError",
            ErrorCode::NotConverged => "NotConvergedError",
            _ if missing.is_some() => "MissingFileError",
            _ => "BadInputError",
        };
        let err = exception(py, class, msg);
        let v = err.value(py);
        if let Some(p) = &missing {
            let _ = v.setattr("filename", p.display().to_string());
        }
        let code = serde_json::to_value(e.code()).ok();
        let _ = v.setattr("code", code.as_ref().and_then(|c| c.as_str()));
        let setting = hint.as_ref().and_then(|h| keyword(h.setting));
        let _ = v.setattr("setting", setting);
        let _ = v.setattr("value", hint.and_then(|h| h.value));
        err
    })
}

/// The keyword argument of a setting, where the Python functions take one.
fn keyword(s: Setting) -> Option<&'static str> {
    Some(match s {
        Setting::AccelUnits => "accel_units",
        Setting::GyroUnits => "gyro_units",
        Setting::SampleRate => "rate",
        Setting::Columns => "columns",
        Setting::Format => "format",
        Setting::Latitude => "latitude",
        Setting::Height => "height",
        Setting::Gravity => "gravity",
        Setting::Model => "model",
        Setting::Sensor => "sensor",
        Setting::Method => "method",
        Setting::UpdateRate => "update_rate",
        Setting::GyroModel => "gyro_model",
        Setting::StillCalibration => "calibration",
        Setting::RosTopic => "topic",
        _ => return None,
    })
}

/// `pass accel_units="g"`: a hint in Python's words.
fn keyword_words(h: &Hint) -> String {
    let Some(k) = keyword(h.setting) else {
        return match h.setting {
            Setting::CalibrationFile => "make it with device_file(report)".into(),
            Setting::KalibrNoise => "make it with kalibr_imu_yaml(still_log)".into(),
            s => format!("set {s}"),
        };
    };
    let mut words = match h.value.as_deref() {
        Some(v) if v.parse::<f64>().is_ok() => format!("pass {k}={v}"),
        Some(v) => format!("pass {k}=\"{v}\""),
        None => format!("pass {k}=..."),
    };
    for s in &h.also {
        match keyword(*s) {
            Some(k) => words += &format!(" and {k}=..."),
            None => words += &format!(" and set {s}"),
        }
    }
    words
}

fn bad(msg: impl Into<String>) -> CalibrateError {
    CalibrateError::InvalidInput(msg.into())
}

fn sensor_of(s: &str) -> Result<SensorKind, CalibrateError> {
    s.parse::<SensorKind>()
        .map_err(|_| bad(format!("sensor `{s}`: give \"accel\" or \"gyro\"")))
}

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

/// The `(n, 3)` rows of a C-contiguous float64 array, without a copy.
fn rows<'a>(a: &'a PyReadonlyArray2<'_, f64>, what: &str) -> PyResult<&'a [[f64; 3]]> {
    if a.shape()[1] != 3 {
        return Err(bad_input(format!(
            "{what}: shape {:?}; give an (n, 3) array of x, y, z",
            a.shape()
        )));
    }
    let flat = a.as_slice().map_err(|_| {
        bad_input(format!(
            "{what}: not C-contiguous; pass numpy.ascontiguousarray({what}, dtype=float)"
        ))
    })?;
    let (rows, rest) = flat.as_chunks::<3>();
    debug_assert!(rest.is_empty());
    Ok(rows)
}

fn times<'a>(a: &'a PyReadonlyArray1<'_, i64>, what: &str) -> PyResult<&'a [i64]> {
    a.as_slice().map_err(|_| {
        bad_input(format!(
            "{what}: not contiguous; pass numpy.ascontiguousarray({what}, dtype=numpy.int64)"
        ))
    })
}

/// Calibrates from arrays; returns the report as JSON (the Python layer parses it).
#[pyfunction]
#[pyo3(signature = (t, acc, gyro_t=None, gyro=None, options_json="{}"))]
fn calibrate_arrays(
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
fn calibrate_log(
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
                let mut made = imu_calibrate::html::Provenance::default();
                made.command_line = Some(call);
                made.input = Some(imu_calibrate::html::InputFile::of(&path)?);
                run.html(&outcome.recording, &made)
            })
            .transpose()?;
        let json =
            serde_json::to_string(&run.report).map_err(|e| bad(format!("the report: {e}")))?;
        Ok((json, page))
    })
    .map_err(py_err)
}

/// The options of the Python layer, as JSON, into the library's options type.
fn options_from_json<T: serde::de::DeserializeOwned>(text: &str) -> PyResult<T> {
    serde_json::from_str(text).map_err(|e| bad_input(format!("options: {e}")))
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
struct NativeRecording {
    rec: Recording,
}

/// A location fix as Python sees it: `(t_ns, latitude_deg, longitude_deg, altitude_m)`.
type Fix = (i64, f64, f64, Option<f64>);

/// Reads a log into numpy arrays (readings in SI, or counts).
#[pyfunction]
#[pyo3(signature = (path, options_json="{}"))]
fn read_log<'py>(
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
        (
            rec.log
                .streams
                .iter()
                .find(|(_, s)| rec.log.stream_for(k).is_some_and(|u| std::ptr::eq(*s, u)))
                .map(|(kind, _)| kind.table().to_string()),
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
fn calibrate_recording(
    py: Python<'_>,
    recording: &NativeRecording,
    options_json: &str,
) -> PyResult<String> {
    let opts: CalibrationOptions = options_from_json(options_json)?;
    py.detach(|| -> Result<String, CalibrateError> {
        let settings = opts.settings()?;
        let given;
        let rec = match opts.pose_spans()? {
            Some(spans) => {
                // Seconds as inspect prints them, as in a pose file: from the time origin.
                let t0 = recording.rec.time_origin_ns();
                let spans: Vec<_> = spans
                    .into_iter()
                    .map(|(l, a, b)| (l, a + t0, b + t0))
                    .collect();
                let mut r = recording.rec.clone();
                r.set_poses(&spans, "poses")?;
                given = r;
                &given
            }
            None => &recording.rec,
        };
        let run = imu_calibrate::Calibrator::new(&settings).run(rec)?;
        run.report.preferred()?;
        serde_json::to_string(&run.report).map_err(|e| bad(format!("the report: {e}")))
    })
    .map_err(py_err)
}

/// Corrects readings `(n, 3)` with a device calibration (JSON text, any version, or imucal's).
#[pyfunction]
#[pyo3(signature = (calibration_json, values, sensor="accel", specific_force=None))]
fn apply<'py>(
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
fn device_file(
    py: Python<'_>,
    report_json: &str,
    noise_from: Option<std::path::PathBuf>,
) -> PyResult<String> {
    let report: imu_calibrate::CalibrationReport = serde_json::from_str(report_json)
        .map_err(|e| bad_input(format!("not a calibration report: {e}")))?;
    py.detach(|| -> Result<String, CalibrateError> {
        let mut rs = ReadSettings::default();
        rs.units = DeclaredUnits::default().with(report.sensor, report.input_units);
        let noise = noise_from
            .map(|p| NoiseSource::read(p, &rs, report.sensor))
            .transpose()?;
        Ok(DeviceCalibration::new()
            .with_report(&report, noise.as_ref())?
            .to_json())
    })
    .map_err(py_err)
}

/// Reads any version of a calibration file (or imucal's JSON); returns format 3 JSON.
#[pyfunction]
fn normalize_calibration(text: &str) -> PyResult<String> {
    Ok(DeviceCalibration::from_any_json(text)
        .map_err(py_err)?
        .to_json())
}

/// Denoises a signal as PyWavelets' `wavedec`, threshold and `waverec` do; returns the
/// signal and the thresholds per level.
#[pyfunction]
#[pyo3(signature = (x, wavelet="db4", level=None, mode="symmetric", threshold="soft"))]
fn denoise<'py>(
    py: Python<'py>,
    x: PyReadonlyArray1<'py, f64>,
    wavelet: &str,
    level: Option<usize>,
    mode: &str,
    threshold: &str,
) -> PyResult<(Bound<'py, PyArray1<f64>>, Vec<f64>)> {
    let x = x
        .as_slice()
        .map_err(|_| bad_input("x: not contiguous; pass numpy.ascontiguousarray(x)"))?;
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

/// A sensor's model in a device file as matrices: `M` (rows), `B`, the g-sensitivity `G`
/// where there is one, and the readings' unit; the entry checked as every read checks it.
#[pyfunction]
fn sensor_matrices(calibration_json: &str, sensor: &str) -> PyResult<SensorMatrices> {
    (|| -> Result<SensorMatrices, CalibrateError> {
        let dev = DeviceCalibration::from_any_json(calibration_json)?;
        let kind = sensor_of(sensor)?;
        let c = dev.sensor_calibration(kind)?;
        let rows = |m: &imu_calibrate::nalgebra::Matrix3<f64>| -> [[f64; 3]; 3] {
            [0, 1, 2].map(|i| [m[(i, 0)], m[(i, 1)], m[(i, 2)]])
        };
        let b = c.calibration.b;
        let units_in = dev
            .sensor(kind)
            .map(|e| e.units_in.to_string())
            .unwrap_or_default();
        Ok((
            rows(&c.calibration.m),
            [b.x, b.y, b.z],
            c.g_sensitivity.as_ref().map(rows),
            units_in,
        ))
    })()
    .map_err(py_err)
}

/// `M` (rows), `B`, `G` (rows, where fitted) and the readings' unit.
type SensorMatrices = ([[f64; 3]; 3], [f64; 3], Option<[[f64; 3]; 3]>, String);

/// `pywt.wavedec(x, wavelet, mode, level)`: `[cA_n, cD_n, ..., cD_1]`.
#[pyfunction]
#[pyo3(signature = (x, wavelet, mode="symmetric", level=None))]
fn wavedec<'py>(
    py: Python<'py>,
    x: PyReadonlyArray1<'py, f64>,
    wavelet: &str,
    mode: &str,
    level: Option<usize>,
) -> PyResult<Vec<Bound<'py, PyArray1<f64>>>> {
    use imu_calibrate::wavelet as wt;
    let x = x
        .as_slice()
        .map_err(|_| bad_input("x: not contiguous; pass numpy.ascontiguousarray(x)"))?;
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
fn waverec<'py>(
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
fn stability<'py>(
    py: Python<'py>,
    x: PyReadonlyArray1<'py, f64>,
    rate: f64,
    kind: &str,
    taus: &str,
    given: Option<Vec<f64>>,
) -> PyResult<StabilityOut<'py>> {
    use imu_calibrate::still::Deviation;
    let x = x
        .as_slice()
        .map_err(|_| bad_input("x: not contiguous; pass numpy.ascontiguousarray(x)"))?;
    let kind = match kind {
        "oadev" => Deviation::OverlappingAllan,
        "mdev" => Deviation::ModifiedAllan,
        "tdev" => Deviation::Time,
        "hdev" => Deviation::Hadamard,
        "ohdev" => Deviation::OverlappingHadamard,
        other => return Err(bad_input(format!("deviation `{other}` is not computed"))),
    };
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
fn edf_simple(n: f64, m: Vec<f64>, alpha: i32) -> PyResult<Vec<f64>> {
    use imu_calibrate::still::PowerLawNoise;
    let noise = PowerLawNoise::try_from(alpha).map_err(bad_input)?;
    Ok(m.iter()
        .map(|m| imu_calibrate::still::edf_simple(n, *m, noise))
        .collect())
}

/// allantools' `confidence_interval(dev, edf, ci)` for each pair: `(low, high)`.
#[pyfunction]
fn confidence_interval(dev: Vec<f64>, edf: Vec<f64>, ci: f64) -> PyResult<Vec<(f64, f64)>> {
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
    Ok(match (given, name) {
        (Some(t), _) => Taus::Given(t),
        (None, "octave") => Taus::Octave,
        (None, "decade") => Taus::Decade,
        (None, "all") => Taus::All,
        (None, other) => {
            return Err(bad_input(format!(
                "taus `{other}`: give \"octave\", \"decade\", \"all\" or an array of cluster times in s"
            )));
        }
    })
}

/// Allan deviation of a still signal at `rate` Hz, at allantools' cluster times: `taus`
/// `"octave"`, `"decade"` or `"all"`, or the cluster times `given` (s).
#[pyfunction]
#[pyo3(signature = (x, rate, taus="octave", given=None))]
fn allan<'py>(
    py: Python<'py>,
    x: PyReadonlyArray1<'py, f64>,
    rate: f64,
    taus: &str,
    given: Option<Vec<f64>>,
) -> PyResult<AllanOut<'py>> {
    let x = x
        .as_slice()
        .map_err(|_| bad_input("x: not contiguous; pass numpy.ascontiguousarray(x)"))?;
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
fn still_noise(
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

/// A device calibration (JSON, any version) in the file another tool reads: `openvins`,
/// `kalibr` or `imucal`; `noise_from` is a Kalibr imu.yaml or a still log of both sensors
/// (else the device file's own figures). Returns the text and the warnings.
#[pyfunction]
#[pyo3(signature = (calibration_json, to, noise_from=None, rostopic=None, update_rate=None))]
fn export(
    calibration_json: &str,
    to: &str,
    noise_from: Option<std::path::PathBuf>,
    rostopic: Option<String>,
    update_rate: Option<f64>,
) -> PyResult<(String, Vec<String>)> {
    use imu_calibrate::export::{ExportOptions, export};
    (|| -> Result<(String, Vec<String>), CalibrateError> {
        let dev = DeviceCalibration::from_any_json(calibration_json)?;
        let mut o = ExportOptions::new(format!(
            "from imu_calib.export (imu-calib {})",
            env!("CARGO_PKG_VERSION")
        ));
        o.noise = noise_from
            .map(|p| {
                imu_calibrate::kalibr::KalibrImu::from_noise_file(
                    p,
                    &Default::default(),
                    Some(&dev),
                )
            })
            .transpose()?;
        o.rostopic = rostopic;
        o.update_rate_hz = update_rate;
        export(&dev, to.parse()?, &o).map(|e| {
            (
                e.text,
                e.warnings.iter().map(|w| w.message.clone()).collect(),
            )
        })
    })()
    .map_err(py_err)
}

/// The native module `imu_calib._native`.
#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_function(wrap_pyfunction!(calibrate_arrays, m)?)?;
    m.add_function(wrap_pyfunction!(calibrate_log, m)?)?;
    m.add_function(wrap_pyfunction!(calibrate_recording, m)?)?;
    m.add_function(wrap_pyfunction!(stability, m)?)?;
    m.add_function(wrap_pyfunction!(wavedec, m)?)?;
    m.add_function(wrap_pyfunction!(sensor_matrices, m)?)?;
    m.add_function(wrap_pyfunction!(waverec, m)?)?;
    m.add_function(wrap_pyfunction!(edf_simple, m)?)?;
    m.add_function(wrap_pyfunction!(confidence_interval, m)?)?;
    m.add_class::<NativeRecording>()?;
    m.add_function(wrap_pyfunction!(read_log, m)?)?;
    m.add_function(wrap_pyfunction!(apply, m)?)?;
    m.add_function(wrap_pyfunction!(device_file, m)?)?;
    m.add_function(wrap_pyfunction!(normalize_calibration, m)?)?;
    m.add_function(wrap_pyfunction!(denoise, m)?)?;
    m.add_function(wrap_pyfunction!(allan, m)?)?;
    m.add_function(wrap_pyfunction!(still_noise, m)?)?;
    m.add_function(wrap_pyfunction!(export, m)?)?;
    Ok(())
}
