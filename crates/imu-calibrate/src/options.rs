//! A calibration's settings in the words users type, as JSON: what the Python package's
//! keywords become, parsed with the library's vocabulary into [`Settings`].

use imu_model::{InputUnit, SensorKind};
use serde::Deserialize;

use crate::units::DeclaredUnits;
use crate::{CalibrateError, Gravity, PoseSpan, Settings};

/// A calibration's settings in the words a user types (`sensor: "accel"`, `method:
/// "all"`, `model: 9`, `robust: "huber"`), as JSON: the Python package's keywords. An
/// unknown key is refused (`deny_unknown_fields`), a name the vocabulary lacks too.
///
/// ```
/// use imu_calibrate::options::CalibrationOptions;
/// let o: CalibrationOptions = serde_json::from_str(r#"{"method": "all", "input": "md", "model": 12}"#).unwrap();
/// let s = o.settings()?;
/// assert_eq!(s.methods.len(), 3);
/// assert_eq!(s.model(), imu_calibrate::ErrorModel::TwelveParam);
/// assert!(serde_json::from_str::<CalibrationOptions>(r#"{"gravty": 9.8}"#).is_err());
/// # Ok::<(), imu_calibrate::CalibrateError>(())
/// ```
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
#[non_exhaustive]
pub struct CalibrationOptions {
    /// `accel` or `gyro`.
    pub sensor: String,
    /// `sps`, `rls`, `mp`, `all` or `rotations`.
    pub method: String,
    /// `rd`, `md`, `dd` or `all`.
    pub input: String,
    /// `bias`, `9`, `12` (a string or a number) or `None` (the sensor's default).
    #[serde(deserialize_with = "text_or_number")]
    pub model: Option<String>,
    /// The gyroscope's still model: `bias` (default) or `bias+g`.
    pub gyro_model: Option<String>,
    /// Local gravity in m/s^2; `None`: from the log's location fixes, else standard.
    pub gravity: Option<f64>,
    /// Site latitude, degrees.
    pub latitude: Option<f64>,
    /// Site height, m.
    pub height: Option<f64>,
    /// The accelerometer's unit (`m/s^2`, `g`, `counts`).
    pub accel_units: Option<String>,
    /// The gyroscope's unit (`rad/s`, `deg/s`, `counts`).
    pub gyro_units: Option<String>,
    /// RD: the std of one sample per axis.
    pub sample_noise: Option<[f64; 3]>,
    /// `None`, `huber` or `tukey`.
    pub robust: Option<String>,
    /// Wavelet of DD.
    pub wavelet: String,
    /// Threads (default: the cores).
    pub threads: Option<usize>,
    /// The still poses, given instead of detected: `(label, start_s, end_s)` on the
    /// timestamps' clock (labels such as `x_p` or `z up` name the six faces).
    pub poses: Option<Vec<(String, f64, f64)>>,
}

/// `"12"` or `12`: a model's name as text.
fn text_or_number<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Option<String>, D::Error> {
    #[derive(Deserialize)]
    #[serde(untagged)]
    enum Name {
        Text(String),
        Number(u32),
    }
    Ok(Option::<Name>::deserialize(d)?.map(|n| match n {
        Name::Text(s) => s,
        Name::Number(n) => n.to_string(),
    }))
}

impl Default for CalibrationOptions {
    fn default() -> Self {
        Self {
            sensor: "accel".into(),
            method: "mp".into(),
            input: "md".into(),
            model: None,
            gyro_model: None,
            gravity: None,
            latitude: None,
            height: None,
            accel_units: None,
            gyro_units: None,
            sample_noise: None,
            robust: None,
            wavelet: "db4".into(),
            threads: None,
            poses: None,
        }
    }
}

impl CalibrationOptions {
    /// The units declared.
    pub fn units(&self) -> Result<DeclaredUnits, CalibrateError> {
        let mut u = DeclaredUnits::default();
        for (sensor, unit) in [
            (SensorKind::Accelerometer, &self.accel_units),
            (SensorKind::Gyroscope, &self.gyro_units),
        ] {
            if let Some(name) = unit {
                let parsed: InputUnit = name.parse()?;
                u = u.with(sensor, parsed);
            }
        }
        Ok(u)
    }

    /// The settings (validated).
    pub fn settings(&self) -> Result<Settings, CalibrateError> {
        let sensor = self.sensor.parse::<SensorKind>().map_err(|_| {
            CalibrateError::InvalidInput(format!(
                "sensor `{}`: give \"accel\" or \"gyro\"",
                self.sensor
            ))
        })?;
        let mut s = Settings::new(sensor);
        s.select(&self.method, &self.input)?;
        s.error_model = self.model.as_deref().map(str::parse).transpose()?;
        if let Some(m) = &self.gyro_model {
            s.gyro_model = m.parse()?;
        }
        if let Some(g) = self.gravity {
            s.gravity = Gravity::Given(g);
        }
        s.latitude_deg = self.latitude;
        s.height_m = self.height;
        s.sample_noise = self.sample_noise;
        s.robust = self.robust.as_deref().unwrap_or("none").parse()?;
        s.denoise.wavelet = self.wavelet.clone();
        s.threads = self.threads;
        s.validate()?;
        Ok(s)
    }

    /// The given poses on the timestamps' clock, ns (`None`: detect them); a span that is
    /// not finite or ends before it starts is refused.
    pub fn pose_spans(&self) -> Result<Option<Vec<PoseSpan>>, CalibrateError> {
        let Some(poses) = &self.poses else {
            return Ok(None);
        };
        let mut spans = Vec::with_capacity(poses.len());
        for (label, a, b) in poses {
            if !(a.is_finite() && b.is_finite() && a < b && a.abs() < 1e10 && b.abs() < 1e10) {
                return Err(CalibrateError::InvalidInput(format!(
                    "pose `{label}`: start {a} s and end {b} s must be finite, start before end"
                )));
            }
            spans.push((
                label.clone(),
                (a * 1e9).round() as i64,
                (b * 1e9).round() as i64,
            ));
        }
        Ok(Some(spans))
    }
}
