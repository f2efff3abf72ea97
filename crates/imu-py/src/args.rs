//! How Python's arguments and errors cross into the library: arrays without copies, the
//! options as the library's types, and each library error as the package's exception with
//! its hint worded as a keyword argument.

use imu_calibrate::{CalibrateError, ErrorCode, Hint, SensorKind, Setting};
use numpy::{PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::prelude::*;

/// An exception of the Python package (`imu_calib._errors`, where they are defined so that
/// they pickle and subclass the built-ins they mean), by class name.
pub(crate) fn exception(py: Python<'_>, class: &str, msg: String) -> PyErr {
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
pub(crate) fn bad_input(msg: impl Into<String>) -> PyErr {
    Python::attach(|py| exception(py, "BadInputError", msg.into()))
}

/// The Python exception for a library error: its class by the error's code, the hint
/// worded as a keyword argument; `code`, `setting` and `value` as attributes.
pub(crate) fn py_err(e: CalibrateError) -> PyErr {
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
pub(crate) fn keyword(s: Setting) -> Option<&'static str> {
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
pub(crate) fn keyword_words(h: &Hint) -> String {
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

pub(crate) fn bad(msg: impl Into<String>) -> CalibrateError {
    CalibrateError::InvalidInput(msg.into())
}

pub(crate) fn sensor_of(s: &str) -> Result<SensorKind, CalibrateError> {
    s.parse::<SensorKind>()
        .map_err(|_| bad(format!("sensor `{s}`: give \"accel\" or \"gyro\"")))
}

/// The `(n, 3)` rows of a C-contiguous float64 array, without a copy.
pub(crate) fn rows<'a>(a: &'a PyReadonlyArray2<'_, f64>, what: &str) -> PyResult<&'a [[f64; 3]]> {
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

pub(crate) fn times<'a>(a: &'a PyReadonlyArray1<'_, i64>, what: &str) -> PyResult<&'a [i64]> {
    a.as_slice().map_err(|_| {
        bad_input(format!(
            "{what}: not contiguous; pass numpy.ascontiguousarray({what}, dtype=numpy.int64)"
        ))
    })
}

/// The options of the Python layer, as JSON, into the library's options type.
pub(crate) fn options_from_json<T: serde::de::DeserializeOwned>(text: &str) -> PyResult<T> {
    serde_json::from_str(text).map_err(|e| bad_input(format!("options: {e}")))
}
