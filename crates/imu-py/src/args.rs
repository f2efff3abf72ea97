//! How Python's arguments and errors cross into the library: arrays without copies, the
//! options as the library's types, and each library error or warning as its code, message
//! and hint, which the package (`imu_calib._errors`) turns into its exception or warning
//! and words as keyword arguments.

use imu_calibrate::{CalibrateError, Hint, SensorKind, Setting};
use numpy::{PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::prelude::*;

/// A hint as the package takes it: `(setting, value, also)`, settings by their JSON names.
type PyHint = (Option<String>, Option<String>, Vec<String>);

fn py_hint(h: Hint) -> PyHint {
    (
        json_name(h.setting),
        h.value,
        h.also.into_iter().filter_map(json_name).collect(),
    )
}

/// The JSON name of a code or a setting (`not_enough_poses`, `accel_units`).
fn json_name(v: impl serde::Serialize) -> Option<String> {
    serde_json::to_value(v)
        .ok()
        .and_then(|c| c.as_str().map(String::from))
}

/// The package's exception for an error (`imu_calib._errors._from_native` chooses its class
/// by the error's code and words its hint as keyword arguments).
fn exception(
    code: Option<String>,
    msg: String,
    hint: Option<Hint>,
    filename: Option<String>,
) -> PyErr {
    Python::attach(|py| {
        match py
            .import("imu_calib._errors")
            .and_then(|m| m.call_method1("_from_native", (code, msg, hint.map(py_hint), filename)))
        {
            Ok(e) => PyErr::from_value(e),
            Err(e) => e,
        }
    })
}

/// A library warning as the package takes it: `(code, message, hint)`.
pub(crate) type PyWarning = (Option<String>, String, Option<PyHint>);

pub(crate) fn py_warning(w: &imu_calibrate::Warning) -> PyWarning {
    (
        json_name(w.code),
        w.message.clone(),
        w.hint.clone().map(py_hint),
    )
}

/// A `BadInputError`: samples, files or settings the native layer cannot use.
pub(crate) fn bad_input(msg: impl Into<String>) -> PyErr {
    exception(None, msg.into(), None, None)
}

/// The Python exception for a library error, with `code`, `setting` and `value`.
pub(crate) fn py_err(e: CalibrateError) -> PyErr {
    let filename = match &e {
        CalibrateError::Io(imu_calibrate::io::IoError::NotFound(p)) => {
            Some(p.display().to_string())
        }
        _ => None,
    };
    exception(json_name(e.code()), e.to_string(), e.hint(), filename)
}

/// Each setting's JSON name and its words, for the package to word the hints it has no
/// keyword for.
pub(crate) fn settings() -> std::collections::BTreeMap<String, &'static str> {
    Setting::ALL
        .iter()
        .filter_map(|s| Some((json_name(s)?, s.describe())))
        .collect()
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

/// A signal's samples, without a copy.
pub(crate) fn signal<'a>(x: &'a PyReadonlyArray1<'_, f64>) -> PyResult<&'a [f64]> {
    x.as_slice()
        .map_err(|_| bad_input("x: not contiguous; pass numpy.ascontiguousarray(x)"))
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
