//! Applying a calibration: one sensor's entry of a device file as a corrector of readings,
//! with the readings' unit checked against the one the calibration was made in. Every
//! front end corrects through it (the CLI's `apply`, Python's `apply`, a stream).

use imu_model::nalgebra::Vector3;
use imu_model::{Corrector, ErrorModel, InputUnit, SensorKind, Units};

use crate::device::DeviceCalibration;
use crate::{CalibrateError, Hint, Setting};

/// Corrects one sensor's readings: `true = M^-1 (raw - B)`, after converting readings in g
/// or deg/s to SI.
///
/// ```
/// use imu_calibrate::device::DeviceCalibration;
/// use imu_calibrate::nalgebra::Vector3;
/// use imu_calibrate::{calibrate, InputUnit, Recording, SensorKind, Settings};
/// # let (t, v) = imu_calibrate::doc_support::attitudes();
/// let rec = Recording::from_samples(SensorKind::Accelerometer, &t, &v, Default::default())?;
/// let file = DeviceCalibration::from_report(&calibrate(&rec, &Settings::new(SensorKind::Accelerometer))?)?;
/// // Readings in m/s^2, as the calibration was made from.
/// let c = file.corrector(SensorKind::Accelerometer, None)?;
/// let a = c.correct(&Vector3::from(v[0]));
/// assert!((a.norm() - 9.80665).abs() < 0.03);
/// // The same readings in g: converted first, the same result.
/// let g = file.corrector(SensorKind::Accelerometer, Some(InputUnit::StandardGravity))?;
/// assert!((g.correct(&(Vector3::from(v[0]) / 9.80665)) - a).norm() < 1e-12);
/// // Raw counts do not suit a calibration made in m/s^2.
/// let err = file.corrector(SensorKind::Accelerometer, Some(InputUnit::Counts)).unwrap_err();
/// assert_eq!(err.hint().unwrap().setting, imu_calibrate::Setting::AccelUnits);
/// # Ok::<(), imu_calibrate::CalibrateError>(())
/// ```
#[derive(Clone, Copy, Debug)]
pub struct ReadingCorrector {
    sensor: SensorKind,
    model: ErrorModel,
    readings_unit: InputUnit,
    to_si: f64,
    units: Units,
    corrector: Corrector,
}

impl ReadingCorrector {
    /// A reading in [`ReadingCorrector::readings_unit`], corrected.
    pub fn correct(&self, reading: &Vector3<f64>) -> Vector3<f64> {
        self.corrector.correct(&(reading * self.to_si))
    }

    /// A reading already converted to SI (counts as they are), corrected.
    pub fn correct_converted(&self, reading: &Vector3<f64>) -> Vector3<f64> {
        self.corrector.correct(reading)
    }

    /// Readings `(x, y, z)` in the readings' unit, corrected.
    pub fn correct_rows(&self, rows: &[[f64; 3]]) -> Vec<[f64; 3]> {
        rows.iter()
            .map(|r| self.correct(&Vector3::from(*r)).into())
            .collect()
    }

    /// The sensor.
    pub fn sensor(&self) -> SensorKind {
        self.sensor
    }

    /// The calibration's error model.
    pub fn model(&self) -> ErrorModel {
        self.model
    }

    /// The unit of the readings it takes.
    pub fn readings_unit(&self) -> InputUnit {
        self.readings_unit
    }

    /// The units of the corrected values (those of the calibration's readings: SI, or
    /// counts).
    pub fn units(&self) -> Units {
        self.units
    }
}

impl DeviceCalibration {
    /// The corrector of a sensor's readings in `readings_unit` (`None`: the unit the
    /// calibration's readings came in, [`crate::device::SensorEntry::units_in`]). Readings
    /// whose unit does not convert to the calibration's units (raw counts for a
    /// calibration in SI, or the reverse) are refused, with the unit as the hint.
    pub fn corrector(
        &self,
        sensor: SensorKind,
        readings_unit: Option<InputUnit>,
    ) -> Result<ReadingCorrector, CalibrateError> {
        let cal = self.sensor_calibration(sensor)?;
        let units_in = self
            .sensor(sensor)
            .map_or(InputUnit::si(sensor), |e| e.units_in);
        let unit = readings_unit.unwrap_or(units_in);
        unit.check_sensor(sensor)?;
        if unit.calibration_units(sensor) != cal.units {
            let name = sensor.name();
            let setting = match sensor {
                SensorKind::Accelerometer => Setting::AccelUnits,
                SensorKind::Gyroscope => Setting::GyroUnits,
            };
            return Err(CalibrateError::NeedsSetting {
                detail: format!(
                    "the {name} calibration is in {} but the readings are in {unit}: declare the readings' unit, or use a calibration made from such readings",
                    cal.units
                ),
                hint: Hint::new(setting),
            });
        }
        Ok(ReadingCorrector {
            sensor,
            model: cal.model,
            readings_unit: unit,
            to_si: unit.to_si_factor().unwrap_or(1.0),
            units: cal.units,
            corrector: cal.calibration.corrector()?,
        })
    }
}
