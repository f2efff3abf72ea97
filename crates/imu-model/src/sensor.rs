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

    /// The sensor's name in a sentence (`accelerometer`, `gyroscope`).
    pub const fn name(self) -> &'static str {
        match self {
            Self::Accelerometer => "accelerometer",
            Self::Gyroscope => "gyroscope",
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

/// The names a command line takes (`accel`, `gyro`, with the long names as aliases).
#[cfg(feature = "clap")]
impl clap::ValueEnum for SensorKind {
    fn value_variants<'a>() -> &'a [Self] {
        &[Self::Accelerometer, Self::Gyroscope]
    }

    fn to_possible_value(&self) -> Option<clap::builder::PossibleValue> {
        use clap::builder::PossibleValue;
        Some(match self {
            Self::Accelerometer => PossibleValue::new("accel")
                .alias("accelerometer")
                .help("The accelerometer (reference: local gravity)"),
            Self::Gyroscope => PossibleValue::new("gyro")
                .alias("gyroscope")
                .help("The gyroscope (reference: Earth rate)"),
        })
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

/// The unit a log's readings are in, as a user declares it (`--accel-units`,
/// `--gyro-units`): SI, or a unit converted to SI on reading (g, deg/s), or raw counts
/// (kept as they are; a calibration from counts is in counts).
///
/// ```
/// use imu_model::{InputUnit, SensorKind, Units};
/// let g: InputUnit = "g".parse().unwrap();
/// assert_eq!(g.to_si_factor(), Some(9.80665));
/// assert_eq!(g.calibration_units(SensorKind::Accelerometer), Units::MetersPerSecondSquared);
/// assert!(g.check_sensor(SensorKind::Gyroscope).is_err());
/// let d: InputUnit = "deg/s".parse().unwrap();
/// assert!((d.to_si_factor().unwrap() - std::f64::consts::PI / 180.0).abs() < 1e-18);
/// assert_eq!("counts".parse::<InputUnit>().unwrap().to_si_factor(), None);
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum InputUnit {
    /// m/s^2 (accelerometer).
    #[serde(rename = "m/s^2")]
    MetersPerSecondSquared,
    /// Standard gravities, 9.80665 m/s^2 each (accelerometer; iOS, many IMU boards).
    #[serde(rename = "g")]
    StandardGravity,
    /// rad/s (gyroscope).
    #[serde(rename = "rad/s")]
    RadiansPerSecond,
    /// deg/s (gyroscope).
    #[serde(rename = "deg/s")]
    DegreesPerSecond,
    /// Raw ADC counts (either sensor).
    #[serde(rename = "counts")]
    Counts,
}

impl InputUnit {
    /// The SI unit of a sensor.
    pub const fn si(sensor: SensorKind) -> Self {
        match sensor {
            SensorKind::Accelerometer => Self::MetersPerSecondSquared,
            SensorKind::Gyroscope => Self::RadiansPerSecond,
        }
    }

    /// The factor that turns a reading into SI units, or `None` for raw counts.
    pub fn to_si_factor(self) -> Option<f64> {
        match self {
            Self::MetersPerSecondSquared | Self::RadiansPerSecond => Some(1.0),
            Self::StandardGravity => Some(crate::STANDARD_GRAVITY_MPS2),
            Self::DegreesPerSecond => Some(std::f64::consts::PI / 180.0),
            Self::Counts => None,
        }
    }

    /// The units of a calibration estimated from readings in this unit (after conversion).
    pub const fn calibration_units(self, sensor: SensorKind) -> Units {
        match self {
            Self::Counts => Units::Counts,
            _ => Units::si(sensor),
        }
    }

    /// Refuses a unit of the other sensor (g for a gyroscope).
    pub fn check_sensor(self, sensor: SensorKind) -> Result<(), ModelError> {
        let ok = matches!(
            (self, sensor),
            (Self::Counts, _)
                | (
                    Self::MetersPerSecondSquared | Self::StandardGravity,
                    SensorKind::Accelerometer
                )
                | (
                    Self::RadiansPerSecond | Self::DegreesPerSecond,
                    SensorKind::Gyroscope
                )
        );
        if ok {
            Ok(())
        } else {
            Err(ModelError::UnknownUnit(format!(
                "{self} is not a unit of the {sensor}"
            )))
        }
    }

    /// The spelling used on the command line and in files.
    pub const fn symbol(self) -> &'static str {
        match self {
            Self::MetersPerSecondSquared => "m/s^2",
            Self::StandardGravity => "g",
            Self::RadiansPerSecond => "rad/s",
            Self::DegreesPerSecond => "deg/s",
            Self::Counts => "counts",
        }
    }
}

impl fmt::Display for InputUnit {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.symbol())
    }
}

impl FromStr for InputUnit {
    type Err = ModelError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.trim().to_ascii_lowercase().as_str() {
            "m/s^2" | "m/s2" | "mps2" | "m/s/s" => Ok(Self::MetersPerSecondSquared),
            "g" => Ok(Self::StandardGravity),
            "rad/s" | "radps" | "rad" => Ok(Self::RadiansPerSecond),
            "deg/s" | "degps" | "dps" | "deg" => Ok(Self::DegreesPerSecond),
            "counts" | "raw" | "lsb" => Ok(Self::Counts),
            _ => Err(ModelError::UnknownUnit(format!(
                "`{s}`: use m/s^2, g or counts for the accelerometer, rad/s, deg/s or counts for the gyroscope"
            ))),
        }
    }
}
