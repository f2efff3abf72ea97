//! # imu-calibrate
//!
//! The one entry point of imu-calib: from samples (timestamps and xyz per sensor, in
//! declared units) or from a log file to a complete, serialisable [`CalibrationReport`]:
//! every fit's parameters, standard deviations, covariance, correlation, sigma0 and its
//! chi-square test, Baarda's reliability figures, the poses used and left out, the excluded
//! stretches, warnings, units, and the [`Settings`] that produced it. The `imu-calib`
//! command line is a front end to this crate; its `--json` is this report.
//!
//! The pipeline, each step a crate of its own:
//!
//! 1. [`Recording`]: streams read ([`imu_io_oars`]), units converted to SI and checked
//!    against the data ([`units`]), bad rows dropped and reported, still segments found;
//! 2. [`Settings`]: methods (SPS, RLS, MP), inputs (RD, MD, DD), error model, gravity,
//!    weights;
//! 3. [`calibrate`] / [`Calibrator`]: the reference magnitude, the weights, denoising
//!    ([`imu_wavelet`]), every fit ([`imu_lsq`]);
//! 4. files: the versioned [`device::DeviceCalibration`] (both sensors, read back by
//!    `apply`), Kalibr's `imu.yaml` and the OpenVINS `kalibr_imu_chain.yaml`
//!    ([`kalibr`]), imucal's JSON ([`imucal`]).
//!
//! ```
//! use imu_calibrate::{calibrate, Recording, SensorKind, Settings};
//! use imu_calibrate::device::DeviceCalibration;
//!
//! // 14 still attitudes of a simulated phone, 100 Hz, in m/s^2 (see `examples/`).
//! let (t, v) = imu_calibrate::doc_support::attitudes();
//! let rec = Recording::from_samples(SensorKind::Accelerometer, &t, &v, Default::default())?;
//! let report = calibrate(&rec, &Settings::new(SensorKind::Accelerometer))?;
//!
//! let fit = report.best().expect("MP on pose means ran");
//! let e = fit.estimate.as_ref().unwrap();
//! let sx = e.parameters.get("sx").unwrap();
//! assert!((sx - 0.9816).abs() < 3.0 * e.std.get("sx").unwrap() + 1e-4);
//!
//! // One file per device, versioned, that `imu-calib apply` and this crate read back.
//! let file = DeviceCalibration::from_report(&report)?;
//! let back = DeviceCalibration::from_json(&file.to_json())?;
//! let cal = back.sensor_calibration(SensorKind::Accelerometer)?;
//! assert!(cal.calibration.correct(&v[0].into()).is_ok());
//! # Ok::<(), imu_calibrate::CalibrateError>(())
//! ```
//!
//! Features: `sqlite` reads SQLite logs (OARS, mapped) through rusqlite and its bundled C
//! SQLite (text, GnssLogger and Sensor Logger files need nothing); `parallel` runs the fits
//! of one calibration on several threads with rayon (the results are the same, bit for
//! bit, whatever the thread count). Both are off by default; the CLI turns both on.
//!
//! A program that holds long recordings may choose [`alloc::HugePageAlloc`] as its global
//! allocator (the CLI and the Python package do): the system allocator, with blocks of 4 MiB
//! or more advised to the kernel as transparent huge pages, so that memory touched for the
//! first time costs several times fewer page faults (see `imu-alloc`).

pub use imu_alloc as alloc;

mod apply;
pub mod denoise;
pub mod device;
mod diagnostics;
mod error;
pub mod export;
pub mod feed;
#[cfg(feature = "plot")]
pub mod figures;
pub mod follow;
#[cfg(feature = "html")]
pub mod html;
pub mod imucal;
pub mod inspect;
mod jobs;
pub mod kalibr;
pub mod live;
mod noise;
pub mod options;
pub mod output;
mod pipeline;
pub mod plan;
mod poses;
mod recording;
mod report;
pub mod request;
pub mod rewrite;
mod rotations;
pub mod session;
mod settings;
pub mod still;
mod strict_json;
mod text;
mod turn_units;
pub mod units;

pub use apply::{
    MAX_CORRECTED_RATE_RADPS, MAX_CORRECTED_SPECIFIC_FORCE_MPS2, ReadingCorrector, SpecificForce,
};
pub use diagnostics::{ErrorCode, ErrorRecord, Hint, Setting, Warning, WarningCode, hint_of};
pub use error::CalibrateError;
pub use noise::NoiseSource;
pub use pipeline::{Calibrated, Calibrator, calibrate};
pub use poses::{PoseSpan, pose_spans_from_column, read_pose_file};
pub use recording::{GivenPoses, GivenSpan, ReadSettings, Recording, RosTopicNames};
pub use report::{
    CalibrationReport, Estimate, ExclusionRecord, FaceRecord, Fit, GSensitivityTestRecord,
    NamedMatrix, NamedValues, PoseRecord, PoseReliabilityRecord, REPORT_FORMAT_VERSION,
    SegmentationRecord, Tool, VarianceTestRecord, finding_text,
};
pub use settings::{
    DenoiseSettings, Gravity, GyroBiasSource, RobustWeights, Settings, inputs_named, methods_named,
};
pub use text::{Note, NoteSeverity};

// The types of the signatures, so that a user needs no version of these crates of their own.
pub use imu_io_oars::{AnalysisOptions, ColumnSpec, Format, Log, ReadOptions, SegmentOptions};
pub use imu_lsq::{CalibrationResult, GSensitivityTest, InputKind, Method, TurnNoise};
pub use imu_model::nalgebra;
pub use imu_model::{
    Calibration, ErrorModel, G_SENSITIVITY_NAMES, GyroModel, InputUnit, STANDARD_GRAVITY_MPS2,
    SensorCalibration, SensorKind, StaticPose, Units,
};

/// Reading and writing logs beyond [`Recording`]: a front end's file operations
/// (re-exported from `imu-io-oars`).
pub mod io {
    pub use imu_io_oars::{
        Analysis, DetectorLevels, Excluded, Finding, Growth, IoError, MAX_RATE_HZ, MIN_RATE_HZ,
        Stream, StreamKind, TextFollower, is_sqlite, merged_spans, read_log, read_log_text,
    };
    /// Writing SQLite logs (feature `sqlite`).
    #[cfg(feature = "sqlite")]
    pub use imu_io_oars::{Correction, map_rows, read_snapshot, update_rows, write_oars};
}

/// Wavelet denoising of samples and columns (re-exported from `imu-wavelet`).
pub mod wavelet {
    pub use imu_wavelet::{
        Decomposition, DenoiseOptions, DenoiseReport, Mode, ThresholdRule, Wavelet, WaveletError,
        denoise, denoise_xyz, dwt_max_level, wavedec, waverec,
    };
}

/// The Allan deviation of a series (re-exported from `imu-allan`).
pub mod allan {
    pub use imu_allan::{AllanDeviation, AllanError, NoiseFit, Taus, fit_noise, overlapping_adev};
}

/// The figures (re-exported from `imu-plot`; feature `plot`).
#[cfg(feature = "plot")]
pub use imu_plot as plot;

/// Simulated recordings for the examples in these docs (not part of the API).
#[doc(hidden)]
pub mod doc_support {
    use imu_model::nalgebra::{Matrix3, Vector3};
    use imu_model::{Calibration, ErrorModel};

    /// The accelerometer of a simulated phone (the study's 9-parameter truth) in 14
    /// attitudes (the six faces and the eight corners of a cube), 5 s each at 100 Hz with
    /// 2 s turns between them, uniform noise of 0.01 m/s^2.
    pub fn attitudes() -> (Vec<i64>, Vec<[f64; 3]>) {
        let (t, a, _) = imu(&Matrix3::zeros(), &Vector3::zeros());
        (t, a)
    }

    /// The same accelerometer and, at the same times, a gyroscope in rad/s with the bias
    /// `b`, the g-sensitivity `g` (rad/s per m/s^2) of the true specific force, no rate
    /// (Earth rate left out) and uniform noise of 1e-3 rad/s.
    pub fn imu(g: &Matrix3<f64>, b: &Vector3<f64>) -> (Vec<i64>, Vec<[f64; 3]>, Vec<[f64; 3]>) {
        let truth = Calibration::from_params(
            ErrorModel::NineParam,
            &[
                0.0695, 0.0338, 0.0078, 0.9816, 0.9793, 0.9917, 0.0014, 0.0150, -0.0239,
            ],
        )
        .unwrap_or_default();
        let faces = [
            [0.0, 0.0, 1.0],
            [0.0, 0.0, -1.0],
            [1.0, 0.0, 0.0],
            [-1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, -1.0, 0.0],
            [1.0, 1.0, 1.0],
            [1.0, -1.0, 1.0],
            [-1.0, 1.0, 1.0],
            [-1.0, -1.0, 1.0],
            [1.0, 1.0, -1.0],
            [1.0, -1.0, -1.0],
            [-1.0, 1.0, -1.0],
            [-1.0, -1.0, -1.0],
        ];
        // Uniform on +-0.01 (xorshift), one generator per sensor.
        let uniform = |mut state: u64| {
            move || {
                state ^= state << 13;
                state ^= state >> 7;
                state ^= state << 17;
                (state >> 11) as f64 / (1u64 << 53) as f64 * 0.02 - 0.01
            }
        };
        let mut noise = uniform(0x2545_f491_4f6c_dd1d);
        let mut gyro_noise = uniform(0x9e37_79b9_7f4a_7c15);
        let (mut t, mut v, mut w) = (Vec::new(), Vec::new(), Vec::new());
        let mut i = 0i64;
        for (k, f) in faces.iter().enumerate() {
            let d = Vector3::from(*f).normalize();
            let next = Vector3::from(faces[(k + 1) % faces.len()]).normalize();
            let n_move = if k + 1 < faces.len() { 200 } else { 0 };
            for j in 0..500 + n_move {
                let dir = if j < 500 {
                    d
                } else {
                    let u = f64::from(j - 500) / 200.0;
                    (d * (1.0 - u) + next * u + Vector3::new(0.3, 0.2, 0.1) * (u * (1.0 - u)))
                        .normalize()
                };
                let a = dir * 9.80665;
                let l = truth.forward(&a);
                t.push(i * 10_000_000);
                v.push([l.x + noise(), l.y + noise(), l.z + noise()]);
                let r = b + g * a;
                w.push([
                    r.x + gyro_noise() * 0.1,
                    r.y + gyro_noise() * 0.1,
                    r.z + gyro_noise() * 0.1,
                ]);
                i += 1;
            }
        }
        (t, v, w)
    }
}

/// The README's example, compiled and run as a doctest.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;

/// The repository README's library example, compiled and run as a doctest.
#[cfg(doctest)]
#[doc = include_str!("../../../README.md")]
struct RepositoryReadmeDoctests;
