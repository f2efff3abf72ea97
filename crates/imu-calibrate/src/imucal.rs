//! imucal's calibration-info JSON (its Ferraris calibration), read and written, so that a
//! user of that Python package can move over and back.
//!
//! imucal corrects `acc = R_a^-1 K_a^-1 (acc_raw - b_a)` and
//! `gyr = R_g^-1 K_g^-1 (gyr_raw - K_ga acc - b_g)`, from `from_*_unit` to `*_unit`; with
//! our `raw = M true + B` that is `M = K R` (scaled by the units' factors to SI). Writing
//! splits `M` into `K = diag(|row_i(M)|)` and `R = K^-1 M` (rows of unit length), exactly.
//! imucal's `K_ga` (the gyroscope's sensitivity to the calibrated acceleration, raw rate
//! units per `acc_unit`) is the g-sensitivity `G` here, scaled to the calibration's units per
//! m/s^2: `G = K_ga c_gyr_in / c_acc_out`.
//!
//! ```
//! use imu_calibrate::imucal::ImucalFerraris;
//! use imu_calibrate::device::{DeviceCalibration, SensorEntry};
//! use imu_calibrate::{Calibration, ErrorModel, InputUnit, SensorCalibration, SensorKind, Units};
//! let cal = Calibration::from_params(ErrorModel::NineParam,
//!     &[0.07, 0.03, 0.008, 0.98, 0.979, 0.992, 0.0014, 0.015, -0.024])?;
//! let sc = SensorCalibration::new(SensorKind::Accelerometer, ErrorModel::NineParam, Units::MetersPerSecondSquared, cal)?;
//! let mut dev = DeviceCalibration::new();
//! dev.set(SensorKind::Accelerometer, SensorEntry::from_calibration(&sc, InputUnit::MetersPerSecondSquared));
//! let file = ImucalFerraris::from_device(&dev)?;
//! let back = file.to_device()?.sensor_calibration(SensorKind::Accelerometer)?;
//! assert!((back.calibration.m - cal.m).norm() < 1e-15);
//! # Ok::<(), imu_calibrate::CalibrateError>(())
//! ```

use imu_model::nalgebra::{Matrix3, Vector3};
use imu_model::{Calibration, ErrorModel, InputUnit, SensorCalibration, SensorKind};
use serde::{Deserialize, Serialize};

use crate::CalibrateError;
use crate::device::{DeviceCalibration, SensorEntry};

/// One sensor in imucal's terms: `K`, `R`, `b`, the raw unit and the corrected unit.
type Part = (Matrix3<f64>, Matrix3<f64>, [f64; 3], String, String);

/// imucal's `FerrarisCalibrationInfo` as JSON.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[allow(non_snake_case, reason = "imucal's field names")]
#[non_exhaustive]
pub struct ImucalFerraris {
    /// The unit of the corrected acceleration (`m/s^2`).
    pub acc_unit: String,
    /// The unit of the corrected rate (`deg/s` in imucal by default, or `rad/s`).
    pub gyr_unit: String,
    /// The unit of the raw acceleration (`a.u.` for counts).
    pub from_acc_unit: String,
    /// The unit of the raw rate.
    pub from_gyr_unit: String,
    /// A comment.
    #[serde(default)]
    pub comment: Option<String>,
    /// Accelerometer scale (diagonal).
    pub K_a: [[f64; 3]; 3],
    /// Accelerometer misalignment.
    pub R_a: [[f64; 3]; 3],
    /// Accelerometer bias, raw units.
    pub b_a: [f64; 3],
    /// Gyroscope scale (diagonal).
    pub K_g: [[f64; 3]; 3],
    /// Gyroscope misalignment.
    pub R_g: [[f64; 3]; 3],
    /// Gyroscope sensitivity to acceleration.
    pub K_ga: [[f64; 3]; 3],
    /// Gyroscope bias, raw units.
    pub b_g: [f64; 3],
    /// `Ferraris`.
    pub cal_type: String,
    /// imucal's format version (`2.0.0`).
    #[serde(rename = "_format_version", default)]
    pub format_version: Option<String>,
}

/// `(unit as read, factor to SI)` of an imucal unit string.
fn from_unit(s: &str, sensor: SensorKind) -> Result<(InputUnit, f64), CalibrateError> {
    let u = match s.trim() {
        "a.u." | "au" | "counts" => InputUnit::Counts,
        other => other
            .parse::<InputUnit>()
            .map_err(|e| CalibrateError::Format(format!("imucal unit `{s}`: {e}")))?,
    };
    u.check_sensor(sensor)
        .map_err(|e| CalibrateError::Format(format!("imucal unit `{s}`: {e}")))?;
    Ok((u, u.to_si_factor().unwrap_or(1.0)))
}

fn to_si(s: &str, sensor: SensorKind) -> Result<f64, CalibrateError> {
    match from_unit(s, sensor)? {
        (InputUnit::Counts, _) => Err(CalibrateError::Format(format!(
            "imucal's corrected unit `{s}` is raw: a calibration must correct to a physical unit"
        ))),
        (_, k) => Ok(k),
    }
}

fn mat(r: &[[f64; 3]; 3]) -> Matrix3<f64> {
    Matrix3::from_fn(|i, j| r[i][j])
}

fn rows(m: &Matrix3<f64>) -> [[f64; 3]; 3] {
    [0, 1, 2].map(|r| [0, 1, 2].map(|c| m[(r, c)]))
}

/// `M` to `(K, R)`: `K = diag(|row_i|)`, `R = K^-1 M`.
fn split(m: &Matrix3<f64>) -> (Matrix3<f64>, Matrix3<f64>) {
    let k = Vector3::from_fn(|i, _| m.row(i).norm());
    let r = Matrix3::from_fn(|i, j| m[(i, j)] / k[i]);
    (Matrix3::from_diagonal(&k), r)
}

impl ImucalFerraris {
    /// The device calibration this file describes (both sensors, 12-parameter models).
    pub fn to_device(&self) -> Result<DeviceCalibration, CalibrateError> {
        if self.cal_type != "Ferraris" {
            return Err(CalibrateError::Format(format!(
                "imucal calibration type `{}`: only `Ferraris` is read",
                self.cal_type
            )));
        }
        let acc_out = to_si(&self.acc_unit, SensorKind::Accelerometer)?;
        let mut dev = DeviceCalibration::new();
        dev.comment = self.comment.clone().or(Some("read from imucal".into()));
        for (sensor, k, r, b, from, to) in [
            (
                SensorKind::Accelerometer,
                &self.K_a,
                &self.R_a,
                &self.b_a,
                &self.from_acc_unit,
                &self.acc_unit,
            ),
            (
                SensorKind::Gyroscope,
                &self.K_g,
                &self.R_g,
                &self.b_g,
                &self.from_gyr_unit,
                &self.gyr_unit,
            ),
        ] {
            let (units_in, c_in) = from_unit(from, sensor)?;
            let c_out = to_si(to, sensor)?;
            let m = mat(k) * mat(r) * (c_in / c_out);
            let cal = Calibration {
                m,
                b: Vector3::from(*b) * c_in,
            };
            let mut sc = SensorCalibration::new(
                sensor,
                ErrorModel::TwelveParam,
                units_in.calibration_units(sensor),
                cal,
            )?;
            if sensor == SensorKind::Gyroscope && self.K_ga.iter().flatten().any(|v| *v != 0.0) {
                sc = sc.with_g_sensitivity(mat(&self.K_ga) * (c_in / acc_out))?;
            }
            cal.corrector()?;
            dev.set(sensor, SensorEntry::from_calibration(&sc, units_in));
        }
        Ok(dev)
    }

    /// The file for a device calibration; a sensor the device file lacks is written as
    /// the identity (and said so in the comment).
    pub fn from_device(dev: &DeviceCalibration) -> Result<Self, CalibrateError> {
        let mut missing = Vec::new();
        let mut k_ga = Matrix3::zeros();
        let mut part = |sensor: SensorKind| -> Result<Part, CalibrateError> {
            let si = match sensor {
                SensorKind::Accelerometer => "m/s^2",
                SensorKind::Gyroscope => "rad/s",
            };
            let Some(e) = dev.sensor(sensor) else {
                missing.push(sensor.to_string());
                return Ok((
                    Matrix3::identity(),
                    Matrix3::identity(),
                    [0.0; 3],
                    si.into(),
                    si.into(),
                ));
            };
            let c = dev.sensor_calibration(sensor)?;
            let c_in = match e.units_in {
                InputUnit::Counts => 1.0,
                u => u.to_si_factor().unwrap_or(1.0),
            };
            let from = match e.units_in {
                InputUnit::Counts => "a.u.".to_string(),
                u => u.to_string(),
            };
            let (k, r) = split(&(c.calibration.m / c_in));
            let b = c.calibration.b / c_in;
            // Written with acc_unit m/s^2.
            if let Some(g) = c.g_sensitivity {
                k_ga = g / c_in;
            }
            Ok((k, r, [b.x, b.y, b.z], from, si.into()))
        };
        let (ka, ra, ba, from_a, to_a) = part(SensorKind::Accelerometer)?;
        let (kg, rg, bg, from_g, to_g) = part(SensorKind::Gyroscope)?;
        let mut comment = dev.comment.clone().unwrap_or_default();
        if !missing.is_empty() {
            if !comment.is_empty() {
                comment += "; ";
            }
            comment += &format!("no {} calibration: identity written", missing.join(", "));
        }
        Ok(Self {
            acc_unit: to_a,
            gyr_unit: to_g,
            from_acc_unit: from_a,
            from_gyr_unit: from_g,
            comment: Some(comment),
            K_a: rows(&ka),
            R_a: rows(&ra),
            b_a: ba,
            K_g: rows(&kg),
            R_g: rows(&rg),
            K_ga: rows(&k_ga),
            b_g: bg,
            cal_type: "Ferraris".into(),
            format_version: Some("2.0.0".into()),
        })
    }

    /// Reads imucal's JSON.
    pub fn from_json(text: &str) -> Result<Self, CalibrateError> {
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        crate::strict_json::check_unique_keys(text).map_err(|e| {
            CalibrateError::Format(format!("not an imucal Ferraris calibration ({e})"))
        })?;
        serde_json::from_str(text).map_err(|e| {
            CalibrateError::Format(format!("not an imucal Ferraris calibration ({e})"))
        })
    }

    /// The JSON imucal reads (`FerrarisCalibrationInfo.from_json`).
    pub fn to_json(&self) -> String {
        let mut s = serde_json::to_string_pretty(self)
            .unwrap_or_else(|e| unreachable!("numbers and strings serialise: {e}"));
        s.push('\n');
        s
    }
}
