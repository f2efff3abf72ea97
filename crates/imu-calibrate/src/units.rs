//! The units of a recording's readings: declared by the user or assumed from the logger's
//! convention, converted to SI on reading, and always checked against the data.
//!
//! A unit is never assumed silently: whatever [`DeclaredUnits::resolve`] settles on is
//! checked by [`check_unit`] against what the readings look like, and a contradiction is an
//! error that names the likely unit.
//!
//! ```
//! use imu_calibrate::units::{check_unit, DeclaredUnits};
//! use imu_calibrate::{InputUnit, SensorKind};
//! use imu_calibrate::nalgebra::Vector3;
//!
//! // An accelerometer at rest that reads 1.0: g, not m/s^2.
//! let still = vec![Vector3::new(0.0, 0.0, 1.0); 100];
//! let err = check_unit("board.csv", SensorKind::Accelerometer, InputUnit::MetersPerSecondSquared, &still)
//!     .unwrap_err();
//! assert!(err.to_string().contains("declare the accelerometer's units as g"));
//! let hint = err.hint().unwrap();
//! assert_eq!((hint.setting, hint.value.as_deref()), (imu_calibrate::Setting::AccelUnits, Some("g")));
//! assert!(check_unit("board.csv", SensorKind::Accelerometer, InputUnit::StandardGravity, &[Vector3::new(0.0, 0.0, 9.81)]).is_ok());
//! # let _ = DeclaredUnits::default();
//! ```

use imu_io_oars::{Log, StreamKind};
use imu_model::nalgebra::Vector3;
use imu_model::{InputUnit, SensorKind};
use serde::{Deserialize, Serialize};

use crate::CalibrateError;
use crate::diagnostics::{Hint, Setting};

/// The units the user declared for a recording; what is not declared follows the logger's
/// convention (Sensor Logger on iOS writes the accelerometer in g), else SI.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[non_exhaustive]
pub struct DeclaredUnits {
    /// The accelerometer's unit.
    pub accelerometer: Option<InputUnit>,
    /// The gyroscope's unit.
    pub gyroscope: Option<InputUnit>,
    /// Both sensors in raw counts unless declared otherwise (`Some(true)`); `Some(false)`
    /// (SI) turns off the logger's convention.
    pub all_counts: Option<bool>,
}

impl DeclaredUnits {
    /// Both sensors in SI units (m/s^2, rad/s), whatever the logger's convention.
    pub fn si() -> Self {
        Self {
            all_counts: Some(false),
            ..Self::default()
        }
    }

    /// Both sensors in raw counts.
    pub fn counts() -> Self {
        Self {
            all_counts: Some(true),
            ..Self::default()
        }
    }

    /// These units with one sensor's unit declared.
    ///
    /// ```
    /// use imu_calibrate::units::DeclaredUnits;
    /// use imu_calibrate::{InputUnit, SensorKind};
    /// let u = DeclaredUnits::default().with(SensorKind::Gyroscope, InputUnit::DegreesPerSecond);
    /// assert_eq!(u.gyroscope, Some(InputUnit::DegreesPerSecond));
    /// ```
    pub fn with(mut self, sensor: SensorKind, unit: InputUnit) -> Self {
        match sensor {
            SensorKind::Accelerometer => self.accelerometer = Some(unit),
            SensorKind::Gyroscope => self.gyroscope = Some(unit),
        }
        self
    }

    /// The unit a sensor's readings are in, as stored in `log`: the declared unit, else
    /// counts for `all_counts`, else the logger's convention, else SI.
    pub fn resolve(&self, sensor: SensorKind, log: &Log) -> InputUnit {
        let declared = match sensor {
            SensorKind::Accelerometer => self.accelerometer,
            SensorKind::Gyroscope => self.gyroscope,
        };
        if let Some(u) = declared {
            return u;
        }
        if self.all_counts == Some(true) {
            return InputUnit::Counts;
        }
        let ios = log
            .meta
            .get("platform")
            .is_some_and(|p| p.eq_ignore_ascii_case("ios"));
        if ios && sensor == SensorKind::Accelerometer && self.all_counts.is_none() {
            return InputUnit::StandardGravity;
        }
        InputUnit::si(sensor)
    }
}

/// A sensor's unit of a pair `[accelerometer, gyroscope]` (as [`convert_and_check`] returns
/// it).
pub fn of_sensor(units: [InputUnit; 2], sensor: SensorKind) -> InputUnit {
    match sensor {
        SensorKind::Accelerometer => units[0],
        SensorKind::Gyroscope => units[1],
    }
}

/// The stream kinds that hold a sensor's readings.
pub(crate) fn streams_of(sensor: SensorKind) -> &'static [StreamKind] {
    match sensor {
        SensorKind::Accelerometer => &[
            StreamKind::Accelerometer,
            StreamKind::AccelerometerUncalibrated,
        ],
        SensorKind::Gyroscope => &[StreamKind::Gyroscope, StreamKind::GyroscopeUncalibrated],
    }
}

/// Converts the streams read in g or deg/s to SI in place, then checks each sensor's unit
/// against its data; returns the unit each sensor was read in (accelerometer, gyroscope).
pub fn convert_and_check(
    source_name: &str,
    log: &mut Log,
    units: &DeclaredUnits,
) -> Result<[InputUnit; 2], CalibrateError> {
    let mut out = [
        InputUnit::si(SensorKind::Accelerometer),
        InputUnit::si(SensorKind::Gyroscope),
    ];
    for (slot, sensor) in SENSORS.into_iter().enumerate() {
        let unit = units.resolve(sensor, log);
        unit.check_sensor(sensor)
            .map_err(|e| CalibrateError::NeedsSetting {
                detail: format!("{sensor} units: {e}"),
                hint: Hint::new(match sensor {
                    SensorKind::Accelerometer => Setting::AccelUnits,
                    SensorKind::Gyroscope => Setting::GyroUnits,
                }),
            })?;
        to_si(log, sensor, unit);
        check_sensor_unit(source_name, log, sensor, unit)?;
        out[slot] = unit;
    }
    Ok(out)
}

/// A sensor's streams read in `unit` converted to SI in place (g, deg/s; nothing for SI or
/// counts).
fn to_si(log: &mut Log, sensor: SensorKind, unit: InputUnit) {
    if let Some(k) = unit.to_si_factor().filter(|k| (k - 1.0).abs() > 0.0) {
        for kind in streams_of(sensor) {
            if let Some(s) = log.streams.get_mut(kind) {
                for v in &mut s.samples {
                    *v *= k;
                }
            }
        }
    }
}

/// A sensor's unit checked against its readings (already converted), where it has a stream.
fn check_sensor_unit(
    source_name: &str,
    log: &Log,
    sensor: SensorKind,
    unit: InputUnit,
) -> Result<(), CalibrateError> {
    match log.stream_for(sensor) {
        Some(s) => check_unit(source_name, sensor, unit, &s.samples),
        None => Ok(()),
    }
}

/// Converts a later piece of a log read in `units` (those [`convert_and_check`] decided
/// for its start) to SI in place, as the start was converted.
pub(crate) fn convert_piece(log: &mut Log, units: &[InputUnit; 2]) {
    for (unit, sensor) in units.iter().zip(SENSORS) {
        to_si(log, sensor, *unit);
    }
}

/// Checks each sensor's unit against a log's readings (already converted), as
/// [`convert_and_check`] checks them.
pub(crate) fn check_units(
    source_name: &str,
    log: &Log,
    units: &[InputUnit; 2],
) -> Result<(), CalibrateError> {
    for (unit, sensor) in units.iter().zip(SENSORS) {
        check_sensor_unit(source_name, log, sensor, *unit)?;
    }
    Ok(())
}

/// The sensors in the order of [`convert_and_check`]'s units.
const SENSORS: [SensorKind; 2] = [SensorKind::Accelerometer, SensorKind::Gyroscope];

/// The median of a slice (the element a sort would put at `len / 2`, found in place
/// without sorting); NaN when empty.
fn median(v: &mut [f64]) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    let mid = v.len() / 2;
    *v.select_nth_unstable_by(mid, f64::total_cmp).1
}

/// Checks a sensor's declared (or assumed) unit against what its readings (already
/// converted to SI where the unit is g or deg/s) look like, and refuses to go on when they
/// contradict it, naming the likely unit (the error's [`CalibrateError::hint`]).
///
/// The accelerometer: the median magnitude over all samples (a calibration log is mostly
/// still) is about 9.8 in m/s^2, about 1 in g, and hundreds to tens of thousands in counts.
/// The gyroscope: in rad/s no gyroscope reads beyond 40 rad/s (the largest ranges are
/// 2000 deg/s = 35 rad/s), and a log whose median reading is above 2 rad/s (115 deg/s, all
/// the time) is not a recording in rad/s; deg/s data with any hand turn break the first,
/// counts usually both. (Deg/s data of a device that never turns fast can pass: declare
/// them.)
pub fn check_unit(
    source_name: &str,
    sensor: SensorKind,
    unit: InputUnit,
    samples: &[Vector3<f64>],
) -> Result<(), CalibrateError> {
    let mut mags: Vec<f64> = samples.iter().map(|v| v.norm()).collect();
    if mags.is_empty() {
        return Ok(());
    }
    let med = median(&mut mags);
    let p999 = mags[((mags.len() - 1) as f64 * 0.999) as usize];
    let fail = |detail: String, likely: Option<InputUnit>| {
        Err(CalibrateError::Unit {
            source_name: source_name.to_string(),
            sensor,
            detail,
            likely,
        })
    };
    match (sensor, unit) {
        (SensorKind::Accelerometer, InputUnit::Counts) => {
            if (7.0..13.0).contains(&med) || (0.7..1.3).contains(&med) {
                let like = if med > 5.0 {
                    InputUnit::MetersPerSecondSquared
                } else {
                    InputUnit::StandardGravity
                };
                return fail(
                    format!(
                        "the accelerometer was declared in counts but reads {med:.3} at rest, like {like}; declare the accelerometer's units as {like}"
                    ),
                    Some(like),
                );
            }
        }
        (SensorKind::Accelerometer, u) => {
            if !(7.0..13.0).contains(&med) {
                let declared = if u == InputUnit::StandardGravity {
                    "g (converted to m/s^2)"
                } else {
                    "m/s^2"
                };
                let k = u.to_si_factor().unwrap_or(1.0);
                // The readings as they are in the log (before any conversion): about 1 is
                // g, about 9.8 m/s^2 (a log in m/s^2 declared as g reads 96 once
                // converted, which is not counts), far above either counts.
                let raw = med / k;
                let likely = if (0.7..1.3).contains(&raw) {
                    Some(InputUnit::StandardGravity)
                } else if (7.0..13.0).contains(&raw) {
                    Some(InputUnit::MetersPerSecondSquared)
                } else if med > 50.0 {
                    Some(InputUnit::Counts)
                } else {
                    None
                };
                let like = match likely {
                    Some(InputUnit::Counts) => {
                        "raw counts: declare the accelerometer's units as counts".to_string()
                    }
                    Some(l) => format!("{l}: declare the accelerometer's units as {l}"),
                    None => "none of m/s^2, g or counts: check the log and its columns".to_string(),
                };
                return fail(
                    format!(
                        "the accelerometer reads {med:.4} at rest in {declared}, not about 9.8 m/s^2; the data look like {like}"
                    ),
                    likely,
                );
            }
        }
        (SensorKind::Gyroscope, InputUnit::Counts) => {}
        (SensorKind::Gyroscope, _) => {
            if med > 2.0 || p999 > 40.0 {
                let (likely, like) = if p999 > 40.0 * 57.3 || med > 2.0 * 57.3 {
                    (InputUnit::Counts, "raw counts")
                } else {
                    (InputUnit::DegreesPerSecond, "deg/s")
                };
                return fail(
                    format!(
                        "the gyroscope reads {med:.3} rad/s when still (median) and {p999:.1} rad/s at its fastest (99.9th percentile): no phone gyroscope does that in rad/s; the data look like {like}: declare the gyroscope's units as {likely}"
                    ),
                    Some(likely),
                );
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    /// The median is the element a full sort puts at `len / 2`, for odd and even lengths,
    /// repeated values and NaN (ordered last by `total_cmp`).
    #[test]
    fn median_is_the_sorted_middle() {
        let mut state = 11u64;
        for n in 1..40 {
            let v: Vec<f64> = (0..n)
                .map(|i| {
                    state = state
                        .wrapping_mul(6364136223846793005)
                        .wrapping_add(1442695040888963407);
                    if i % 13 == 12 {
                        f64::NAN
                    } else {
                        ((state >> 59) as f64) * 0.5
                    }
                })
                .collect();
            let mut sorted = v.clone();
            sorted.sort_by(f64::total_cmp);
            let mut work = v.clone();
            assert_eq!(
                super::median(&mut work).to_bits(),
                sorted[n / 2].to_bits(),
                "{n}"
            );
        }
        assert!(super::median(&mut []).is_nan());
    }

    /// A sensor declared in another sensor's unit is refused with the setting to change,
    /// and its readings are left as they were.
    #[test]
    fn a_unit_of_the_other_sensor_is_refused_with_its_setting() {
        use imu_io_oars::{Log, Stream, StreamKind};
        use imu_model::nalgebra::Vector3;
        use imu_model::{InputUnit, SensorKind};

        use crate::diagnostics::Setting;

        for (sensor, kind, wrong, setting) in [
            (
                SensorKind::Accelerometer,
                StreamKind::Accelerometer,
                "deg/s",
                Setting::AccelUnits,
            ),
            (
                SensorKind::Gyroscope,
                StreamKind::Gyroscope,
                "g",
                Setting::GyroUnits,
            ),
        ] {
            let mut log = Log::default();
            let samples = vec![Vector3::new(0.1, 0.2, 9.8); 4];
            log.streams.insert(
                kind,
                Stream::new(kind, vec![0, 10, 20, 30], samples.clone()),
            );
            let unit: InputUnit = wrong.parse().expect("a unit");
            let units = super::DeclaredUnits::si().with(sensor, unit);
            let err = super::convert_and_check("log", &mut log, &units).expect_err("refused");
            assert_eq!(err.hint().map(|h| h.setting), Some(setting), "{err}");
            let message = err.to_string();
            assert!(!message.contains("--"), "{message}");
            assert_eq!(log.streams[&kind].samples, samples);
        }
    }
}
