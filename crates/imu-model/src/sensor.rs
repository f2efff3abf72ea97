//! Which sensor a calibration is for, and the units of its numbers.

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

use crate::{ErrorModel, ModelError};

/// The largest magnitude a reading of any inertial sensor can have, in any unit: beyond
/// 2^30 raw counts and beyond 1e8 g or rad/s. A larger value is a glitch (or a corrupt
/// file), not a measurement: readers drop such rows and report them, and the estimators
/// refuse them, so that sums of readings can never overflow.
///
/// ```
/// assert!(imu_model::MAX_ABS_READING > 2f64.powi(30));
/// assert!(imu_model::MAX_ABS_READING * imu_model::MAX_ABS_READING * 1e12 < f64::MAX);
/// ```
pub const MAX_ABS_READING: f64 = 1.1e9;

/// The two inertial sensors of a strapdown IMU.
///
/// ```
/// use imu_model::{ErrorModel, SensorKind};
/// let s: SensorKind = "gyro".parse().unwrap();
/// assert_eq!(s, SensorKind::Gyroscope);
/// assert_eq!(s.si_unit(), "rad/s");
/// assert_eq!(s.default_model(), ErrorModel::BiasOnly);
/// assert_eq!(SensorKind::Accelerometer.to_string(), "accel");
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum SensorKind {
    /// Specific force, m/s^2 (gravity included).
    #[serde(rename = "accel")]
    Accelerometer,
    /// Angular rate, rad/s.
    #[serde(rename = "gyro")]
    Gyroscope,
}

impl SensorKind {
    /// The SI unit of the sensor's output.
    pub const fn si_unit(self) -> &'static str {
        match self {
            Self::Accelerometer => "m/s^2",
            Self::Gyroscope => "rad/s",
        }
    }

    /// The short stable name used in files and on the command line (`accel`, `gyro`).
    pub const fn short_name(self) -> &'static str {
        match self {
            Self::Accelerometer => "accel",
            Self::Gyroscope => "gyro",
        }
    }

    /// The model to use when the caller names none: nine parameters for the accelerometer;
    /// bias only for a MEMS gyroscope, whose scale and misalignment Earth rate cannot reveal
    /// (method.md section 5.3).
    pub const fn default_model(self) -> ErrorModel {
        match self {
            Self::Accelerometer => ErrorModel::NineParam,
            Self::Gyroscope => ErrorModel::BiasOnly,
        }
    }
}

impl fmt::Display for SensorKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.short_name())
    }
}

impl FromStr for SensorKind {
    type Err = ModelError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.trim().to_ascii_lowercase().as_str() {
            "accel" | "accelerometer" | "acc" => Ok(Self::Accelerometer),
            "gyro" | "gyroscope" => Ok(Self::Gyroscope),
            _ => Err(ModelError::UnknownSensor(s.to_string())),
        }
    }
}

/// The units of a calibration's numbers: those of the input it was estimated from.
///
/// Bias is in these units; scale factors are then output units per SI unit of the true
/// quantity (dimensionless for SI input, counts per m/s^2 for raw counts).
///
/// ```
/// use imu_model::{SensorKind, Units};
/// assert_eq!(Units::si(SensorKind::Gyroscope), Units::RadiansPerSecond);
/// assert_eq!(serde_json::to_string(&Units::Counts).unwrap(), "\"counts\"");
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Units {
    /// Metres per second squared.
    #[serde(rename = "m/s^2")]
    MetersPerSecondSquared,
    /// Radians per second.
    #[serde(rename = "rad/s")]
    RadiansPerSecond,
    /// Raw sensor counts (ADC units).
    #[serde(rename = "counts")]
    Counts,
}

impl Units {
    /// The SI units of a sensor.
    pub const fn si(sensor: SensorKind) -> Self {
        match sensor {
            SensorKind::Accelerometer => Self::MetersPerSecondSquared,
            SensorKind::Gyroscope => Self::RadiansPerSecond,
        }
    }

    /// The unit's symbol as written in tables and JSON.
    pub const fn symbol(self) -> &'static str {
        match self {
            Self::MetersPerSecondSquared => "m/s^2",
            Self::RadiansPerSecond => "rad/s",
            Self::Counts => "counts",
        }
    }
}

impl fmt::Display for Units {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.symbol())
    }
}
