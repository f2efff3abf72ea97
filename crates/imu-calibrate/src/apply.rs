//! Applying a calibration: one sensor's entry of a device file as a corrector of readings,
//! with the readings' unit checked against the one the calibration was made in. Every
//! front end corrects through it (the CLI's `apply`, Python's `apply`, a stream).
//!
//! A gyroscope calibration with a g-sensitivity `G` corrects `w = M^-1 (raw - B - G a)`,
//! so each reading needs the specific force `a` (m/s^2) of its moment:
//! [`ReadingCorrector::correct_with_specific_force`], with `a` from the log's accelerometer
//! ([`SpecificForce`]).
//!
//! A calibration no sensor could have is refused wherever a device file is read or
//! written (the bounds: [`DeviceCalibration::sensor_calibration`]); a corrected value that
//! is not finite, or beyond [`MAX_CORRECTED_SPECIFIC_FORCE_MPS2`] or
//! [`MAX_CORRECTED_RATE_RADPS`], is refused, never returned or written.

use imu_io_oars::Log;
use imu_model::nalgebra::{Matrix3, Vector3};
use imu_model::{Corrector, ErrorModel, InputUnit, SensorKind, Units};

use crate::device::DeviceCalibration;
use crate::{CalibrateError, Hint, Setting};

/// The largest corrected specific force written or returned, m/s^2 per axis (about 1,000 g,
/// beyond the range of any MEMS accelerometer): a larger value comes from a calibration
/// that cannot be right, not from the sensor.
pub const MAX_CORRECTED_SPECIFIC_FORCE_MPS2: f64 = 1e4;

/// The largest corrected rate written or returned, rad/s per axis (about 57,000 deg/s,
/// beyond the range of any MEMS gyroscope).
pub const MAX_CORRECTED_RATE_RADPS: f64 = 1e3;

/// Refuses a calibration no sensor could have, by the bounds
/// [`DeviceCalibration::sensor_calibration`] states (35 rad/s is 2,000 deg/s).
pub(crate) fn check_physical(cal: &imu_model::SensorCalibration) -> Result<(), CalibrateError> {
    let sensor = cal.sensor;
    let (m, b) = (&cal.calibration.m, &cal.calibration.b);
    let refuse = |what: String| {
        Err(CalibrateError::InvalidInput(format!(
            "the {} calibration {what}: no sensor has such a calibration, so it is not applied",
            sensor.name()
        )))
    };
    let finite = m.iter().chain(b.iter()).all(|v| v.is_finite())
        && cal
            .g_sensitivity
            .is_none_or(|g| g.iter().all(|v| v.is_finite()));
    if !finite {
        return refuse("holds a parameter that is not a finite number".into());
    }
    let k = m.determinant().abs().cbrt();
    if !(k.is_finite() && k > 0.0) {
        return refuse("has a singular M".into());
    }
    let counts = cal.units == Units::Counts;
    if !counts && !(0.5..=2.0).contains(&k) {
        return refuse(format!("scales the readings by {k:.3e}"));
    }
    let shape = m / k;
    for i in 0..3 {
        for j in 0..3 {
            let v = shape[(i, j)];
            let ok = if i == j {
                (0.5..=2.0).contains(&v)
            } else {
                v.abs() <= 0.5
            };
            if !ok {
                return refuse(format!(
                    "has M[{i}][{j}] = {:.3e} against a scale of {k:.3e}",
                    m[(i, j)]
                ));
            }
        }
    }
    let max_b = match (counts, sensor) {
        (true, _) => 2f64.powi(31),
        (false, SensorKind::Accelerometer) => 100.0,
        (false, SensorKind::Gyroscope) => 35.0,
    };
    if let Some(v) = b.iter().find(|v| v.abs() > max_b) {
        return refuse(format!("has a bias of {v:.3e} {}", cal.units));
    }
    if !counts
        && let Some(g) = cal.g_sensitivity
        && let Some(v) = g.iter().find(|v| v.abs() > 1.0)
    {
        return refuse(format!("has a g-sensitivity of {v:.3e} rad/s per m/s^2"));
    }
    Ok(())
}

/// Corrects one sensor's readings: `true = M^-1 (raw - B)` (a gyroscope with a
/// g-sensitivity: `M^-1 (raw - B - G a)`), after converting readings in g or deg/s to SI.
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
    g_sensitivity: Option<Matrix3<f64>>,
}

impl ReadingCorrector {
    /// A reading in [`ReadingCorrector::readings_unit`], corrected. With a g-sensitivity
    /// this leaves `G a` in: use [`ReadingCorrector::correct_with_specific_force`].
    pub fn correct(&self, reading: &Vector3<f64>) -> Vector3<f64> {
        self.corrector.correct(&(reading * self.to_si))
    }

    /// A reading already converted to SI (counts as they are), corrected (without `G a`,
    /// as [`ReadingCorrector::correct`]).
    pub fn correct_converted(&self, reading: &Vector3<f64>) -> Vector3<f64> {
        self.corrector.correct(reading)
    }

    /// A reading in [`ReadingCorrector::readings_unit`], corrected with the specific force
    /// of its moment, m/s^2: `M^-1 (raw - B - G a)`; the same as
    /// [`ReadingCorrector::correct`] without a g-sensitivity.
    pub fn correct_with_specific_force(
        &self,
        reading: &Vector3<f64>,
        specific_force_mps2: &Vector3<f64>,
    ) -> Vector3<f64> {
        self.correct_converted_with_specific_force(&(reading * self.to_si), specific_force_mps2)
    }

    /// [`ReadingCorrector::correct_with_specific_force`] of a reading already converted to
    /// SI (counts as they are).
    pub fn correct_converted_with_specific_force(
        &self,
        reading: &Vector3<f64>,
        specific_force_mps2: &Vector3<f64>,
    ) -> Vector3<f64> {
        match &self.g_sensitivity {
            Some(g) => self.corrector.correct(&(reading - g * specific_force_mps2)),
            None => self.corrector.correct(reading),
        }
    }

    /// Whether a corrected value is one a sensor can give: finite and within
    /// [`MAX_CORRECTED_SPECIFIC_FORCE_MPS2`] or [`MAX_CORRECTED_RATE_RADPS`] on every axis.
    pub fn plausible(&self, corrected: &Vector3<f64>) -> bool {
        let max = match self.sensor {
            SensorKind::Accelerometer => MAX_CORRECTED_SPECIFIC_FORCE_MPS2,
            SensorKind::Gyroscope => MAX_CORRECTED_RATE_RADPS,
        };
        corrected.iter().all(|v| v.is_finite() && v.abs() <= max)
    }

    /// The error for a corrected value that is not [`ReadingCorrector::plausible`]: where
    /// (`at`, e.g. `reading 12` or a time) and what, so that nothing is written.
    pub fn implausible(&self, at: &str, corrected: &Vector3<f64>) -> CalibrateError {
        CalibrateError::InvalidInput(format!(
            "{at}: the {} calibration gives ({:.3e}, {:.3e}, {:.3e}) {}, which no sensor reads; the calibration or the readings' unit is wrong, and nothing is written",
            self.sensor.name(),
            corrected.x,
            corrected.y,
            corrected.z,
            Units::si(self.sensor)
        ))
    }

    /// The g-sensitivity `G` (the calibration's units per m/s^2), where the calibration has
    /// one: then every reading needs its specific force.
    pub fn g_sensitivity(&self) -> Option<&Matrix3<f64>> {
        self.g_sensitivity.as_ref()
    }

    /// Readings `(x, y, z)` in the readings' unit, corrected; refused at the first reading
    /// whose correction is not [`ReadingCorrector::plausible`].
    pub fn correct_rows(&self, rows: &[[f64; 3]]) -> Result<Vec<[f64; 3]>, CalibrateError> {
        self.checked(rows.iter().map(|r| self.correct(&Vector3::from(*r))))
    }

    /// Collects corrected values, refused at the first implausible one.
    fn checked(
        &self,
        values: impl Iterator<Item = Vector3<f64>>,
    ) -> Result<Vec<[f64; 3]>, CalibrateError> {
        values
            .enumerate()
            .map(|(i, v)| {
                if self.plausible(&v) {
                    Ok(v.into())
                } else {
                    Err(self.implausible(&format!("reading {i}"), &v))
                }
            })
            .collect()
    }

    /// Readings `(x, y, z)` in the readings' unit, corrected with the specific force
    /// (m/s^2) of each reading's moment where the calibration has a g-sensitivity: it is
    /// required then (and its rows must match the readings'), and unused otherwise.
    pub fn correct_rows_with_specific_force(
        &self,
        rows: &[[f64; 3]],
        specific_force_mps2: Option<&[[f64; 3]]>,
    ) -> Result<Vec<[f64; 3]>, CalibrateError> {
        match (self.g_sensitivity, specific_force_mps2) {
            (None, _) => self.correct_rows(rows),
            (Some(_), Some(f)) if f.len() == rows.len() => {
                self.checked(rows.iter().zip(f).map(|(r, a)| {
                    self.correct_with_specific_force(&Vector3::from(*r), &Vector3::from(*a))
                }))
            }
            (Some(_), Some(f)) => Err(CalibrateError::InvalidInput(format!(
                "{} readings but {} specific forces: give one per reading",
                rows.len(),
                f.len()
            ))),
            (Some(_), None) => Err(CalibrateError::InvalidInput(
                "the gyroscope calibration has a g-sensitivity, which corrects each reading by the specific force of its moment: give the accelerometer's corrected readings (m/s^2) of the same moments".into(),
            )),
        }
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
            g_sensitivity: cal.g_sensitivity,
        })
    }

    /// The specific force over a log's time, for a gyroscope calibration with a
    /// g-sensitivity: the log's accelerometer, corrected by this file's accelerometer
    /// calibration where it has one (else as read, which must then be in m/s^2 or g).
    /// `accel_unit` is the unit of the log's accelerometer readings (converted to SI, or
    /// counts) as the front end declared them.
    pub fn specific_force(
        &self,
        log: &Log,
        accel_unit: InputUnit,
    ) -> Result<SpecificForce, CalibrateError> {
        let stream = log
            .stream_for(SensorKind::Accelerometer)
            .filter(|s| !s.is_empty())
            .ok_or_else(|| {
                CalibrateError::InvalidInput(
                    "the gyroscope calibration has a g-sensitivity, which corrects each reading by the specific force of its moment, and the log has no accelerometer stream".into(),
                )
            })?;
        let force: Vec<Vector3<f64>> = if self.accelerometer.is_some() {
            let c = self.corrector(SensorKind::Accelerometer, Some(accel_unit))?;
            stream
                .samples
                .iter()
                .map(|s| c.correct_converted(s))
                .collect()
        } else if accel_unit == InputUnit::Counts {
            return Err(CalibrateError::NeedsSetting {
                detail: "the gyroscope calibration has a g-sensitivity, which needs the specific force in m/s^2, and the log's accelerometer is in raw counts with no accelerometer calibration in the file: calibrate the accelerometer into the same file".into(),
                hint: Hint::new(Setting::CalibrationFile),
            });
        } else {
            stream.samples.clone()
        };
        Ok(SpecificForce {
            timestamps_ns: stream.timestamps_ns.clone(),
            force_mps2: force,
        })
    }
}

/// The specific force (m/s^2) at any moment of a log, linearly interpolated between the
/// accelerometer's readings (the nearest reading before its first or after its last).
///
/// ```
/// use imu_calibrate::SpecificForce;
/// use imu_calibrate::nalgebra::Vector3;
/// let a = SpecificForce::new(vec![0, 10], vec![Vector3::zeros(), Vector3::new(0.0, 0.0, 10.0)]).unwrap();
/// assert_eq!(a.at(5), Vector3::new(0.0, 0.0, 5.0));
/// assert_eq!(a.at(-3), Vector3::zeros());
/// assert_eq!(a.gap_ns(20), 10);
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct SpecificForce {
    timestamps_ns: Vec<i64>,
    force_mps2: Vec<Vector3<f64>>,
}

impl SpecificForce {
    /// From increasing timestamps and the corrected accelerometer readings, m/s^2.
    pub fn new(
        timestamps_ns: Vec<i64>,
        force_mps2: Vec<Vector3<f64>>,
    ) -> Result<Self, CalibrateError> {
        if timestamps_ns.is_empty()
            || timestamps_ns.len() != force_mps2.len()
            || timestamps_ns.windows(2).any(|w| w[1] < w[0])
        {
            return Err(CalibrateError::InvalidInput(
                "the specific force needs one reading per timestamp, at increasing times".into(),
            ));
        }
        Ok(Self {
            timestamps_ns,
            force_mps2,
        })
    }

    /// The specific force at `t_ns`.
    pub fn at(&self, t_ns: i64) -> Vector3<f64> {
        let t = &self.timestamps_ns;
        let k = t.partition_point(|&x| x <= t_ns);
        if k == 0 {
            return self.force_mps2[0];
        }
        if k == t.len() {
            return self.force_mps2[k - 1];
        }
        let (t0, t1) = (t[k - 1], t[k]);
        let f = (t_ns - t0) as f64 / (t1 - t0) as f64;
        self.force_mps2[k - 1] * (1.0 - f) + self.force_mps2[k] * f
    }

    /// How far `t_ns` is from the nearest accelerometer reading, ns (0 within the
    /// readings' span, where it is interpolated).
    pub fn gap_ns(&self, t_ns: i64) -> i64 {
        let (first, last) = (
            self.timestamps_ns[0],
            self.timestamps_ns[self.timestamps_ns.len() - 1],
        );
        (first - t_ns).max(t_ns - last).max(0)
    }
}
