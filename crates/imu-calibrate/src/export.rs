//! A device calibration in the files other tools read: OpenVINS's `kalibr_imu_chain.yaml`,
//! Kalibr's `imu.yaml` and imucal's JSON, one call for every front end.
//!
//! ```
//! use imu_calibrate::device::DeviceCalibration;
//! use imu_calibrate::export::{export, ExportOptions, ExportTarget};
//! use imu_calibrate::{calibrate, NoiseSource, Recording, SensorKind, Settings};
//! # let (t, v) = imu_calibrate::doc_support::attitudes();
//! let rec = Recording::from_samples(SensorKind::Accelerometer, &t, &v, Default::default())?;
//! let report = calibrate(&rec, &Settings::new(SensorKind::Accelerometer))?;
//! let dev = DeviceCalibration::from_report(&report)?;
//! let imucal = export(&dev, ExportTarget::Imucal, &ExportOptions::new("from a doctest"))?;
//! assert!(imucal.text.contains("acc_unit"));
//! // The device file calibrates only the accelerometer: imucal's gyroscope is the identity,
//! // and the export says so.
//! assert_eq!(imucal.warnings[0].code, imu_calibrate::WarningCode::IdentityWritten);
//! // Kalibr's file needs both sensors' noise figures: this device file holds none.
//! assert!(export(&dev, ExportTarget::Kalibr, &ExportOptions::new("x")).is_err());
//! # Ok::<(), imu_calibrate::CalibrateError>(())
//! ```

use imu_model::SensorKind;

use crate::device::DeviceCalibration;
use crate::imucal::ImucalFerraris;
use crate::kalibr::{KalibrImu, OpenVinsChain, SensorNoise};
use crate::{CalibrateError, Hint, Setting, Warning, WarningCode};

/// The file to write.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum ExportTarget {
    /// OpenVINS's `kalibr_imu_chain.yaml` (intrinsics and noise).
    OpenVins,
    /// Kalibr's `imu.yaml` (noise figures).
    Kalibr,
    /// imucal's Ferraris JSON.
    Imucal,
}

impl std::str::FromStr for ExportTarget {
    type Err = CalibrateError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.trim().to_ascii_lowercase().as_str() {
            "openvins" => Ok(Self::OpenVins),
            "kalibr" => Ok(Self::Kalibr),
            "imucal" => Ok(Self::Imucal),
            o => Err(CalibrateError::InvalidInput(format!(
                "export to `{o}`: give openvins, kalibr or imucal"
            ))),
        }
    }
}

impl std::fmt::Display for ExportTarget {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Self::OpenVins => "OpenVINS",
            Self::Kalibr => "Kalibr",
            Self::Imucal => "imucal",
        })
    }
}

/// What an export draws on besides the device file.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct ExportOptions {
    /// Kalibr's noise figures (else the device file's, the worst axis of each sensor).
    pub noise: Option<KalibrImu>,
    /// The IMU's ROS topic (default: the noise file's, else `/imu0`).
    pub rostopic: Option<String>,
    /// Its message rate, Hz (default: the noise file's; needed without one).
    pub update_rate_hz: Option<f64>,
    /// Where the file came from, for its comment.
    pub source: String,
}

impl ExportOptions {
    /// Options with the device file's own noise figures and a comment naming `source`.
    pub fn new(source: impl Into<String>) -> Self {
        Self {
            noise: None,
            rostopic: None,
            update_rate_hz: None,
            source: source.into(),
        }
    }

    /// The noise figures from a file (a Kalibr `imu.yaml`, or a still log of both sensors
    /// whose raw counts `dev` corrects), instead of the device file's own.
    pub fn noise_from(
        mut self,
        path: impl AsRef<std::path::Path>,
        dev: &DeviceCalibration,
    ) -> Result<Self, CalibrateError> {
        self.noise = Some(KalibrImu::from_noise_file(
            path.as_ref(),
            &Default::default(),
            Some(dev),
        )?);
        Ok(self)
    }
}

/// An exported file: its text, and what its reader should know.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct Exported {
    /// The file's text.
    pub text: String,
    /// What the user should know (a sensor the device file does not calibrate, written as
    /// the identity).
    pub warnings: Vec<Warning>,
}

/// The file another tool reads, and its warnings.
pub fn export(
    dev: &DeviceCalibration,
    to: ExportTarget,
    o: &ExportOptions,
) -> Result<Exported, CalibrateError> {
    if dev.accelerometer.is_none() && dev.gyroscope.is_none() {
        return Err(CalibrateError::Format(
            "the device file holds no calibration".into(),
        ));
    }
    let mut warnings = Vec::new();
    if matches!(to, ExportTarget::Imucal | ExportTarget::OpenVins) {
        for sensor in [SensorKind::Accelerometer, SensorKind::Gyroscope] {
            if dev.sensor(sensor).is_none() {
                let sensor = sensor.name();
                warnings.push(Warning::new(
                    WarningCode::IdentityWritten,
                    format!(
                        "the device file holds no {sensor} calibration: {to}'s file gets the identity for it (no scale, misalignment or bias correction); calibrate the {sensor} into the device file first if it is to be corrected"
                    ),
                ));
            }
        }
    }
    let text = match to {
        ExportTarget::Imucal => ImucalFerraris::from_device(dev)?.to_json(),
        ExportTarget::Kalibr => kalibr_noise(dev, o)?.to_yaml(&o.source),
        ExportTarget::OpenVins => {
            let imu = kalibr_noise(dev, o)?;
            let chain = OpenVinsChain::from_device(dev, &imu)?;
            let mut comment = vec![o.source.clone()];
            for sensor in [SensorKind::Accelerometer, SensorKind::Gyroscope] {
                match dev.sensor_calibration(sensor) {
                    Ok(c) => {
                        let b = c.calibration.b;
                        comment.push(format!(
                            "{sensor} bias (not a key of this file; OpenVINS estimates it online): [{:e}, {:e}, {:e}] {}",
                            b.x, b.y, b.z, c.units
                        ));
                    }
                    Err(_) => comment.push(format!("no {sensor} calibration: identity written")),
                }
            }
            chain.to_yaml(&comment.join("\n"))
        }
    };
    Ok(Exported { text, warnings })
}

/// Kalibr's figures: the options' file, else the device file's worst axis of each sensor;
/// the topic and rate from the options where given.
fn kalibr_noise(dev: &DeviceCalibration, o: &ExportOptions) -> Result<KalibrImu, CalibrateError> {
    let mut imu = match &o.noise {
        Some(k) => k.clone(),
        None => {
            let rate = o.update_rate_hz.ok_or_else(|| CalibrateError::NeedsSetting {
                detail: "Kalibr's file needs the IMU's message rate (or a Kalibr imu.yaml, which has it)".into(),
                hint: Hint::new(Setting::UpdateRate),
            })?;
            let mut imu = KalibrImu::new("/imu0", rate);
            for sensor in [SensorKind::Accelerometer, SensorKind::Gyroscope] {
                let missing = || CalibrateError::NeedsSetting {
                    detail: format!(
                        "the device file holds no {sensor} noise figures (white noise and random walk): give Kalibr's imu.yaml of the sensors (from their Allan deviation), or calibrate with the sensor's noise"
                    ),
                    hint: Hint::new(Setting::KalibrNoise),
                };
                let f = dev
                    .sensor(sensor)
                    .and_then(|e| e.noise.as_ref())
                    .ok_or_else(missing)?;
                let rw = f.random_walk.ok_or_else(missing)?;
                let worst = |v: [f64; 3]| v.into_iter().fold(0.0, f64::max);
                imu.set(
                    sensor,
                    &SensorNoise::from_figures(worst(f.white_noise_density), worst(rw)),
                );
            }
            imu
        }
    };
    if let Some(t) = &o.rostopic {
        imu.rostopic = t.clone();
    }
    if let Some(r) = o.update_rate_hz {
        imu.update_rate = r;
    }
    Ok(imu)
}
