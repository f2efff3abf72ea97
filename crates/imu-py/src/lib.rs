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

mod args;
mod calibrate;
mod device;
mod noise;
mod wavelet;

pub use calibrate::calibrate_json;

/// The module's blocks on transparent huge pages, as numpy's own large arrays are: their
/// first touch mapped 2 MiB at a time (`imu_calibrate::alloc`). The arrays it returns are
/// among them (`into_pyarray` hands numpy the vector, freed here when numpy is done).
#[global_allocator]
static ALLOCATOR: imu_calibrate::alloc::HugePageAlloc = imu_calibrate::alloc::HugePageAlloc;

use pyo3::prelude::*;

/// The native module `imu_calib._native`.
#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("SETTINGS", args::settings())?;
    m.add_function(wrap_pyfunction!(calibrate::calibrate_arrays, m)?)?;
    m.add_function(wrap_pyfunction!(calibrate::calibrate_log, m)?)?;
    m.add_function(wrap_pyfunction!(calibrate::calibrate_recording, m)?)?;
    m.add_function(wrap_pyfunction!(noise::stability, m)?)?;
    m.add_function(wrap_pyfunction!(wavelet::wavedec, m)?)?;
    m.add_function(wrap_pyfunction!(device::sensor_matrices, m)?)?;
    m.add_function(wrap_pyfunction!(wavelet::waverec, m)?)?;
    m.add_function(wrap_pyfunction!(noise::edf_simple, m)?)?;
    m.add_function(wrap_pyfunction!(noise::confidence_interval, m)?)?;
    m.add_class::<calibrate::NativeRecording>()?;
    m.add_function(wrap_pyfunction!(calibrate::read_log, m)?)?;
    m.add_function(wrap_pyfunction!(device::apply, m)?)?;
    m.add_function(wrap_pyfunction!(device::device_file, m)?)?;
    m.add_function(wrap_pyfunction!(device::normalize_calibration, m)?)?;
    m.add_function(wrap_pyfunction!(wavelet::denoise, m)?)?;
    m.add_function(wrap_pyfunction!(noise::allan, m)?)?;
    m.add_function(wrap_pyfunction!(noise::still_noise, m)?)?;
    m.add_function(wrap_pyfunction!(device::export, m)?)?;
    Ok(())
}
