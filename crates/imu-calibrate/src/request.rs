//! A whole `calibrate` as one call: the log read, the check log, the noise source, the
//! accelerometer calibration the rotation method needs, the calibrator run, and the device
//! file made from its preferred fit (added to an earlier one where given). Both front ends
//! run this; each only words the settings and the results.
//!
//! ```
//! use imu_calibrate::request::CalibrationRequest;
//! use imu_calibrate::{SensorKind, Settings};
//! # let dir = tempfile::tempdir().unwrap();
//! # let (t, v) = imu_calibrate::doc_support::attitudes();
//! # let log = dir.path().join("log.csv");
//! # let mut text = String::from("t_ns,ax,ay,az\n");
//! # for (t, v) in t.iter().zip(&v) { text.push_str(&format!("{t},{},{},{}\n", v[0], v[1], v[2])); }
//! # std::fs::write(&log, text).unwrap();
//! let request = CalibrationRequest::new(Settings::new(SensorKind::Accelerometer));
//! let outcome = request.run(&log, None)?;
//! let best = outcome.calibrated.report.preferred()?;
//! assert_eq!(best.method.to_string(), "mp");
//! let device = outcome.device_file()?; // the calibration file `--out` writes
//! assert!(device.sensor(SensorKind::Accelerometer).is_some());
//! # Ok::<(), imu_calibrate::CalibrateError>(())
//! ```

use std::path::{Path, PathBuf};

use imu_model::{Calibration, SensorKind};

use crate::device::DeviceCalibration;
use crate::diagnostics::{Hint, Setting};
use crate::{
    CalibrateError, Calibrated, Calibrator, NoiseSource, ReadSettings, Recording, Settings,
};

/// Everything a calibration of one log needs besides the log.
#[derive(Clone, Debug)]
#[non_exhaustive]
pub struct CalibrationRequest {
    /// How the log is read (format, units, detection, given poses).
    pub read: ReadSettings,
    /// What is fitted and how.
    pub settings: Settings,
    /// A second recording of the same device whose poses check the fits (read as the log,
    /// its poses detected).
    pub check: Option<PathBuf>,
    /// The noise figures: a Kalibr `imu.yaml`, or a still log read as the log is.
    pub noise_from: Option<PathBuf>,
    /// A device file whose accelerometer calibration gives the rotation method its frame.
    pub accel_calibration: Option<PathBuf>,
    /// A device file the new sensor's calibration is added to.
    pub add_to: Option<PathBuf>,
    /// The device's name in the device file.
    pub device: Option<String>,
    /// A comment for the device file.
    pub comment: Option<String>,
}

/// What a [`CalibrationRequest`] made.
#[derive(Clone, Debug)]
#[non_exhaustive]
pub struct CalibrationOutcome {
    /// The recording as read and analysed.
    pub recording: Recording,
    /// The report, the estimators' results and the poses.
    pub calibrated: Calibrated,
    /// The noise source used, where one was given.
    pub noise: Option<NoiseSource>,
    earlier: Option<DeviceCalibration>,
    device: Option<String>,
    comment: Option<String>,
}

/// A progress callback: `(table, rows read, rows in all)`.
pub type Progress<'a> = &'a dyn Fn(&str, u64, u64);

impl CalibrationRequest {
    /// A request with these settings, the log read by the default settings.
    pub fn new(settings: Settings) -> Self {
        Self {
            read: ReadSettings::default(),
            settings,
            check: None,
            noise_from: None,
            accel_calibration: None,
            add_to: None,
            device: None,
            comment: None,
        }
    }

    /// Reads the log and every file the request names, and calibrates; fails when no fit
    /// could run (the report's reasons in the error) or a file cannot be used. The files
    /// are read before the log, so that a wrong one fails at once.
    pub fn run(
        &self,
        log: impl AsRef<Path>,
        progress: Option<Progress<'_>>,
    ) -> Result<CalibrationOutcome, CalibrateError> {
        let log = log.as_ref();
        self.settings.validate()?;
        let sensor = self.settings.sensor;
        let earlier = self
            .add_to
            .as_deref()
            .map(DeviceCalibration::read)
            .transpose()?;
        let accel_file = self
            .accel_calibration
            .as_deref()
            .map(|p| DeviceCalibration::read(p).map(|d| (p, d)))
            .transpose()?;
        // The threads the fits may take, the reading may too (unless told otherwise).
        let mut read = self.read.clone();
        read.threads = read.threads.or(self.settings.threads);
        let recording = Recording::read_with_progress(log, &read, progress)?;
        if recording.log.stream_for(sensor).is_none() {
            return Err(CalibrateError::NoStream {
                source_name: recording.name.clone(),
                sensor,
            });
        }
        let check = self
            .check
            .as_deref()
            .map(|p| {
                let mut s = read.clone();
                s.poses = None;
                s.poses_from_column = None;
                Recording::read_with_progress(p, &s, progress)
            })
            .transpose()?;
        let noise = self
            .noise_from
            .as_deref()
            .map(|p| {
                // Read as the log is (format, units), with its own segments.
                let mut still = read.clone();
                still.with = None;
                still.poses = None;
                still.poses_from_column = None;
                still.analysis = Default::default();
                NoiseSource::read(p, &still, sensor)
            })
            .transpose()?;
        let accel_calibration = accel_file
            .map(|(p, dev)| accelerometer_of(p, &dev, &recording))
            .transpose()?;
        let mut calibrator = Calibrator::new(&self.settings);
        if let Some(c) = &check {
            calibrator = calibrator.check(c);
        }
        if let Some(n) = &noise {
            calibrator = calibrator.noise(n);
        }
        if let Some(c) = &accel_calibration {
            calibrator = calibrator.accelerometer(c);
        }
        let calibrated = calibrator.run(&recording)?;
        Ok(CalibrationOutcome {
            recording,
            calibrated,
            noise,
            earlier,
            device: self.device.clone(),
            comment: self.comment.clone(),
        })
    }
}

/// The accelerometer calibration of a device file, checked to correct this recording's
/// accelerometer (in the unit its readings are in, as applying it would).
fn accelerometer_of(
    path: &Path,
    dev: &DeviceCalibration,
    rec: &Recording,
) -> Result<Calibration, CalibrateError> {
    let unusable = |e: CalibrateError| CalibrateError::NeedsSetting {
        detail: format!(
            "{}: the accelerometer calibration cannot correct this log's accelerometer ({e})",
            path.display()
        ),
        hint: Hint::new(Setting::AccelCalibration),
    };
    let c = dev
        .sensor_calibration(SensorKind::Accelerometer)
        .map_err(unusable)?;
    dev.corrector(
        SensorKind::Accelerometer,
        Some(rec.input_unit(SensorKind::Accelerometer)),
    )
    .map_err(unusable)?;
    Ok(c.calibration)
}

impl CalibrationOutcome {
    /// The device file: the earlier one (where given) with this sensor's preferred fit
    /// and noise figures, the device's name and the comment. Fails where no fit can be
    /// preferred.
    pub fn device_file(&self) -> Result<DeviceCalibration, CalibrateError> {
        let mut dev = self.earlier.clone().unwrap_or_default();
        if self.device.is_some() {
            dev.device = self.device.clone();
        }
        if self.comment.is_some() {
            dev.comment = self.comment.clone();
        }
        dev.with_report(&self.calibrated.report, self.noise.as_ref())
    }
}
