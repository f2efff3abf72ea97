//! The device calibration file: both sensors of one device, versioned, self-describing.
//!
//! Format version 3 (this one): `{"format": "imu-calib device calibration",
//! "format_version": 3, "tool", "created", "device", "comment", "accelerometer",
//! "gyroscope"}`, each sensor with its units in and out, model, parameters with std and
//! covariance, how it was estimated, the reference (gravity and where it came from) and the
//! noise figures when known. A gyroscope's parameters may hold its g-sensitivity
//! `gxx .. gzz` (its units per m/s^2: `raw = M w + G a + B`), which version 3 added; a
//! version-2 file is the same without it. Version 1 is the one-sensor file that the
//! calibration wrote before (`{"sensor", "model", "units", "parameters", ...}`): it is read
//! as a device file with that one sensor.
//!
//! ```
//! use imu_calibrate::device::DeviceCalibration;
//! use imu_calibrate::SensorKind;
//! let v1 = r#"{"sensor":"gyro","model":"bias","units":"rad/s","parameters":{"bx":1e-3,"by":0,"bz":-2e-3}}"#;
//! let dev = DeviceCalibration::from_json(v1)?;
//! assert_eq!(dev.format_version, 3);
//! let g = dev.sensor_calibration(SensorKind::Gyroscope)?;
//! assert_eq!(g.calibration.b.z, -2e-3);
//! assert!(dev.sensor_calibration(SensorKind::Accelerometer).is_err());
//! let back = DeviceCalibration::from_json(&dev.to_json())?;
//! assert_eq!(back, dev);
//! # Ok::<(), imu_calibrate::CalibrateError>(())
//! ```

use imu_lsq::{InputKind, Method};
use imu_model::{ErrorModel, InputUnit, SensorCalibration, SensorKind, Units};
use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::report::{Fit, NamedMatrix, NamedValues, Tool};
use crate::{CalibrateError, CalibrationReport, Hint, Setting};

/// The version [`DeviceCalibration::to_json`] writes.
pub const DEVICE_FORMAT_VERSION: u32 = 3;

const FORMAT_NAME: &str = "imu-calib device calibration";

/// Noise figures of one sensor, per axis, in its units.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[non_exhaustive]
pub struct NoiseFigures {
    /// White-noise density `N`, units/sqrt(Hz).
    pub white_noise_density: [f64; 3],
    /// Rate random walk `K`, units sqrt(Hz), where measured.
    pub random_walk: Option<[f64; 3]>,
    /// Bias instability, units, where measured.
    pub bias_instability: Option<[f64; 3]>,
    /// Where they came from.
    pub source: String,
}

/// One sensor's calibration in a device file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[non_exhaustive]
pub struct SensorEntry {
    /// The unit the readings come in from the logger (`g`, `deg/s`, `counts`, ...); `apply`
    /// converts them to [`SensorEntry::units`] first.
    pub units_in: InputUnit,
    /// The units of the readings the parameters belong to (and of the biases).
    pub units: Units,
    /// The units of the corrected values (m/s^2 or rad/s).
    pub units_out: Units,
    /// The error model (`raw = M true + B`).
    pub model: ErrorModel,
    /// The parameters by name.
    pub parameters: NamedValues,
    /// Their standard deviations, where known.
    #[serde(default)]
    pub std: Option<NamedValues>,
    /// Their covariance, where known.
    #[serde(default)]
    pub covariance: Option<NamedMatrix>,
    /// The method that estimated them.
    #[serde(default)]
    pub method: Option<Method>,
    /// The input it used.
    #[serde(default)]
    pub input: Option<InputKind>,
    /// Its sigma0.
    #[serde(default)]
    pub sigma0: Option<f64>,
    /// Its RMS misfit on the calibration poses.
    #[serde(default)]
    pub rmse_fit: Option<f64>,
    /// Its RMS misfit on check poses.
    #[serde(default)]
    pub rmse_check: Option<f64>,
    /// The reference magnitude (gravity, Earth rate).
    #[serde(default)]
    pub reference_magnitude: Option<f64>,
    /// Where it came from (location fixes, given, ...).
    #[serde(default)]
    pub reference_source: Option<String>,
    /// The recording it was estimated from.
    #[serde(default)]
    pub recording: Option<String>,
    /// The sensor's noise, where known.
    #[serde(default)]
    pub noise: Option<NoiseFigures>,
}

impl SensorEntry {
    /// The entry for a fit of a report.
    pub fn from_fit(fit: &Fit, recording: &str) -> Result<Self, CalibrateError> {
        let e = fit.estimate.as_ref().ok_or_else(|| {
            CalibrateError::Format(format!(
                "{}/{} did not run: {}",
                fit.method,
                fit.input,
                fit.error
                    .as_ref()
                    .map_or("no estimate", |e| e.message.as_str())
            ))
        })?;
        Ok(Self {
            units_in: fit.input_units,
            units: fit.units,
            units_out: si_units(fit.sensor),
            model: fit.model,
            parameters: e.parameters.clone(),
            std: Some(e.std.clone()),
            covariance: Some(e.covariance.clone()),
            method: Some(fit.method),
            input: Some(fit.input),
            sigma0: Some(e.sigma0),
            rmse_fit: Some(e.rmse_fit),
            rmse_check: e.rmse_check,
            reference_magnitude: fit.reference_magnitude,
            reference_source: Some(fit.reference_source.clone()),
            recording: Some(recording.to_string()),
            noise: None,
        })
    }

    /// An entry holding only a calibration (no std, no provenance).
    pub fn from_calibration(c: &SensorCalibration, units_in: InputUnit) -> Self {
        Self {
            units_in,
            units: c.units,
            units_out: si_units(c.sensor),
            model: c.model,
            parameters: NamedValues(
                c.named_params()
                    .into_iter()
                    .map(|(n, v)| (n.to_string(), v))
                    .collect(),
            ),
            std: None,
            covariance: None,
            method: None,
            input: None,
            sigma0: None,
            rmse_fit: None,
            rmse_check: None,
            reference_magnitude: None,
            reference_source: None,
            recording: None,
            noise: None,
        }
    }
}

fn si_units(sensor: SensorKind) -> Units {
    Units::si(sensor)
}

/// A device's calibration: both sensors (either may be absent), with who made it and when.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[non_exhaustive]
pub struct DeviceCalibration {
    /// `imu-calib device calibration`.
    pub format: String,
    /// [`DEVICE_FORMAT_VERSION`] once read (an earlier file is converted).
    pub format_version: u32,
    /// The program that wrote it.
    pub tool: Tool,
    /// When, RFC 3339 (UTC).
    pub created: String,
    /// The device (model, serial), if given.
    #[serde(default)]
    pub device: Option<String>,
    /// A free comment.
    #[serde(default)]
    pub comment: Option<String>,
    /// The accelerometer.
    #[serde(default)]
    pub accelerometer: Option<SensorEntry>,
    /// The gyroscope.
    #[serde(default)]
    pub gyroscope: Option<SensorEntry>,
}

impl DeviceCalibration {
    /// An empty file made now by this build.
    pub fn new() -> Self {
        Self {
            format: FORMAT_NAME.into(),
            format_version: DEVICE_FORMAT_VERSION,
            tool: Tool::this(),
            created: humantime::format_rfc3339_seconds(std::time::SystemTime::now()).to_string(),
            device: None,
            comment: None,
            accelerometer: None,
            gyroscope: None,
        }
    }

    /// A file with the preferred fit of a report ([`CalibrationReport::preferred`]).
    pub fn from_report(report: &CalibrationReport) -> Result<Self, CalibrateError> {
        Self::new().with_report(report, None)
    }

    /// This file with the preferred fit of `report` as its sensor's entry, and that
    /// sensor's noise figures from `noise` where every axis has a finite white-noise
    /// density; the other sensor's entry, the device and the comment are kept, and the
    /// file becomes this build's (format version, tool, time).
    ///
    /// ```
    /// use imu_calibrate::device::DeviceCalibration;
    /// use imu_calibrate::{calibrate, NoiseSource, Recording, SensorKind, Settings};
    /// # let (t, v) = imu_calibrate::doc_support::attitudes();
    /// let rec = Recording::from_samples(SensorKind::Accelerometer, &t, &v, Default::default())?;
    /// let report = calibrate(&rec, &Settings::new(SensorKind::Accelerometer))?;
    /// let noise = NoiseSource::from_figures("imu.yaml", [2e-3; 3], [3e-4; 3]);
    /// let mut file = DeviceCalibration::new();
    /// file.device = Some("phone".into());
    /// let file = file.with_report(&report, Some(&noise))?;
    /// let entry = file.sensor(SensorKind::Accelerometer).unwrap();
    /// assert_eq!(entry.noise.as_ref().unwrap().white_noise_density, [2e-3; 3]);
    /// assert_eq!(file.device.as_deref(), Some("phone"));
    /// # Ok::<(), imu_calibrate::CalibrateError>(())
    /// ```
    pub fn with_report(
        mut self,
        report: &CalibrationReport,
        noise: Option<&crate::NoiseSource>,
    ) -> Result<Self, CalibrateError> {
        let mut entry = SensorEntry::from_fit(report.preferred()?, &report.recording)?;
        entry.noise = noise
            .map(crate::NoiseSource::figures)
            .filter(|f| f.white_noise_density.iter().all(|v| v.is_finite()));
        let now = Self::new();
        self.format = now.format;
        self.format_version = now.format_version;
        self.tool = now.tool;
        self.created = now.created;
        self.set(report.sensor, entry);
        // A fit no sensor could have (a negative scale from mislabelled faces) is never
        // written.
        self.sensor_calibration(report.sensor)?;
        Ok(self)
    }

    /// A new device file of one calibration: the report's preferred fit, with the sensor's
    /// noise figures from `noise_from` (a Kalibr `imu.yaml`, or a still log read in the
    /// units the report's log was read in) where one is given.
    pub fn of_report(
        report: &CalibrationReport,
        noise_from: Option<&std::path::Path>,
    ) -> Result<Self, CalibrateError> {
        let read = crate::ReadSettings {
            units: crate::units::DeclaredUnits::default().with(report.sensor, report.input_units),
            ..Default::default()
        };
        let noise = noise_from
            .map(|p| crate::NoiseSource::read(p, &read, report.sensor))
            .transpose()?;
        Self::new().with_report(report, noise.as_ref())
    }

    /// Sets a sensor's entry (replacing the one there).
    pub fn set(&mut self, sensor: SensorKind, entry: SensorEntry) {
        match sensor {
            SensorKind::Accelerometer => self.accelerometer = Some(entry),
            SensorKind::Gyroscope => self.gyroscope = Some(entry),
        }
    }

    /// A sensor's entry.
    pub fn sensor(&self, sensor: SensorKind) -> Option<&SensorEntry> {
        match sensor {
            SensorKind::Accelerometer => self.accelerometer.as_ref(),
            SensorKind::Gyroscope => self.gyroscope.as_ref(),
        }
    }

    /// A sensor's calibration, ready to correct readings: refused where its readings' unit
    /// is not one of the sensor's, or where no sensor could have it: non-finite parameters;
    /// an `M` whose scale (|det M|^(1/3), for SI calibrations) is off by more than a factor
    /// of 2, or whose shape (`M` over that scale) has a diagonal outside 0.5-2 or an
    /// off-diagonal beyond 0.5; a bias beyond 100 m/s^2 or 35 rad/s in SI, or beyond 2^31
    /// counts; a g-sensitivity beyond 1 rad/s per m/s^2 in SI. Every read of a device file
    /// ([`DeviceCalibration::from_json`]) and every write ([`DeviceCalibration::with_report`])
    /// checks each entry so.
    pub fn sensor_calibration(
        &self,
        sensor: SensorKind,
    ) -> Result<SensorCalibration, CalibrateError> {
        let e = self.sensor(sensor).ok_or_else(|| {
            CalibrateError::Format(format!(
                "the file holds no {sensor} calibration{}",
                match (self.accelerometer.is_some(), self.gyroscope.is_some()) {
                    (true, false) => " (only the accelerometer's)",
                    (false, true) => " (only the gyroscope's)",
                    _ => "",
                }
            ))
        })?;
        let mut params = e.parameters.to_map();
        let g = imu_model::g_sensitivity_from_named(&params)?;
        params.retain(|k, _| !imu_model::G_SENSITIVITY_NAMES.contains(&k.as_str()));
        let cal = imu_model::calibration_from_named(e.model, &params)?;
        let c = SensorCalibration::new(sensor, e.model, e.units, cal)?;
        let c = match g {
            Some(g) => c.with_g_sensitivity(g)?,
            None => c,
        };
        e.units_in.check_sensor(sensor)?;
        crate::apply::check_physical(&c)?;
        Ok(c)
    }

    /// The file's JSON (pretty, with a final newline).
    pub fn to_json(&self) -> String {
        let mut s = serde_json::to_string_pretty(self)
            .unwrap_or_else(|e| unreachable!("a device file always serialises: {e}"));
        s.push('\n');
        s
    }

    /// Reads any version of the file (and refuses other JSON with what it is).
    pub fn from_json(text: &str) -> Result<Self, CalibrateError> {
        // A byte-order mark (as some Windows editors save) is not part of the JSON.
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        let v: serde_json::Value = serde_json::from_str(text)
            .map_err(|e| CalibrateError::Format(format!("not JSON ({e})")))?;
        crate::strict_json::check_unique_keys(text)
            .map_err(|e| CalibrateError::Format(format!("not a calibration file: {e}")))?;
        let report_given = |detail: &str| CalibrateError::NeedsSetting {
            detail: format!(
                "{detail}, not a calibration file: use the calibration file a calibration writes (the device file made from its report)"
            ),
            hint: Hint::new(Setting::CalibrationFile),
        };
        let Some(obj) = v.as_object() else {
            return Err(if v.is_array() {
                report_given("a JSON array (a list of fits or reports?)")
            } else {
                CalibrateError::Format("not a calibration file (a JSON object is expected)".into())
            });
        };
        match obj.get("format").and_then(|f| f.as_str()) {
            Some("imu-calib report") => {
                return Err(report_given("a calibration report"));
            }
            Some(FORMAT_NAME) => {}
            Some(other) => {
                return Err(CalibrateError::Format(format!(
                    "a `{other}` file, not an imu-calib calibration"
                )));
            }
            None => return Self::from_v1(v),
        }
        let version = match obj.get("format_version") {
            None => return Err(CalibrateError::Format("no `format_version`".into())),
            Some(n) => n.as_u64().filter(|v| *v >= 1).ok_or_else(|| {
                CalibrateError::Format(format!(
                    "`format_version` is {n}: a version is a whole number from 1"
                ))
            })?,
        };
        if version > u64::from(DEVICE_FORMAT_VERSION) {
            return Err(CalibrateError::Format(format!(
                "format version {version}, written by a newer imu-calib than this one (reads up to {DEVICE_FORMAT_VERSION}): upgrade imu-calib"
            )));
        }
        // From the text, not the value: the parameters keep the file's order.
        let d: Self = serde_json::from_str(text)
            .map_err(|e| CalibrateError::Format(format!("not a valid device calibration ({e})")))?;
        for s in [SensorKind::Accelerometer, SensorKind::Gyroscope] {
            if d.sensor(s).is_some() {
                d.sensor_calibration(s)?;
            }
        }
        Ok(d)
    }

    /// Reads a calibration file ([`DeviceCalibration::from_any_json`]); `-` is standard
    /// input.
    pub fn read(path: &Path) -> Result<Self, CalibrateError> {
        let bytes = if path.as_os_str() == "-" {
            let mut b = Vec::new();
            std::io::Read::read_to_end(&mut std::io::stdin().lock(), &mut b)
                .map_err(|e| CalibrateError::file(path, format!("cannot be read ({e})")))?;
            b
        } else {
            std::fs::read(path)
                .map_err(|e| CalibrateError::file(path, format!("cannot be read ({e})")))?
        };
        let text = String::from_utf8(bytes)
            .map_err(|e| CalibrateError::file(path, format!("not UTF-8 text ({e})")))?;
        Self::from_any_json(&text).map_err(|e| match e {
            CalibrateError::NeedsSetting { detail, hint } => CalibrateError::NeedsSetting {
                detail: format!("{}: {detail}", path.display()),
                hint,
            },
            e => CalibrateError::file(path, e.to_string()),
        })
    }

    /// Reads a calibration in any format the project reads: a device file of any version
    /// ([`DeviceCalibration::from_json`]) or imucal's Ferraris JSON (by its `cal_type`).
    pub fn from_any_json(text: &str) -> Result<Self, CalibrateError> {
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        let is_imucal = serde_json::from_str::<serde_json::Value>(text)
            .ok()
            .is_some_and(|v| v.get("cal_type").is_some());
        if is_imucal {
            crate::imucal::ImucalFerraris::from_json(text)?.to_device()
        } else {
            Self::from_json(text)
        }
    }

    /// Version 1: one sensor's `{"sensor", "model", "units", "parameters"}` (with `std`,
    /// `input_units`, `method`, ... where the calibration wrote them).
    fn from_v1(v: serde_json::Value) -> Result<Self, CalibrateError> {
        let c: SensorCalibration = serde_json::from_value(v.clone())
            .map_err(|e| CalibrateError::Format(format!("not a calibration file ({e})")))?;
        let units_in = v
            .get("input_units")
            .and_then(|u| serde_json::from_value::<InputUnit>(u.clone()).ok())
            .unwrap_or(match c.units {
                Units::Counts => InputUnit::Counts,
                _ => InputUnit::si(c.sensor),
            });
        let mut e = SensorEntry::from_calibration(&c, units_in);
        e.std = v
            .get("std")
            .and_then(|s| serde_json::from_value(s.clone()).ok());
        e.method = v
            .get("method")
            .and_then(|s| serde_json::from_value(s.clone()).ok());
        e.input = v
            .get("input")
            .and_then(|s| serde_json::from_value(s.clone()).ok());
        e.sigma0 = v.get("sigma0").and_then(|s| s.as_f64());
        e.rmse_fit = v.get("rmse_fit").and_then(|s| s.as_f64());
        e.rmse_check = v.get("rmse_check").and_then(|s| s.as_f64());
        e.reference_magnitude = v.get("reference_magnitude").and_then(|s| s.as_f64());
        e.reference_source = v
            .get("reference_source")
            .and_then(|s| s.as_str())
            .map(str::to_string);
        let mut d = Self::new();
        d.created = String::new();
        d.comment = Some("read from a format-1 (one sensor) calibration file".into());
        d.set(c.sensor, e);
        Ok(d)
    }
}

impl Default for DeviceCalibration {
    fn default() -> Self {
        Self::new()
    }
}
