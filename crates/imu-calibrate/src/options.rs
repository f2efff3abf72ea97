//! The settings of each operation in the words users type, as JSON: what the Python
//! package's keywords become, parsed with the library's vocabulary into the library's
//! types ([`ReadSettings`], [`Settings`], [`CalibrationRequest`]). An unknown key is
//! refused at this layer too (`deny_unknown_fields`).

use std::path::PathBuf;

use imu_model::{InputUnit, SensorKind};
use serde::Deserialize;

use crate::request::CalibrationRequest;
use crate::units::DeclaredUnits;
use crate::{CalibrateError, Format, Gravity, PoseSpan, ReadSettings, Recording, Settings};

/// How to read a log, in the words a user types: the format (`auto`, `oars`,
/// `sensor-logger`, `gnsslogger`, `mapping`), a text log's column layout and rate, and the
/// units.
///
/// ```
/// use imu_calibrate::options::LogOptions;
/// let o: LogOptions = serde_json::from_str(r#"{"columns": "t,ax,ay,az", "accel_units": "g"}"#).unwrap();
/// let s = o.read_settings()?;
/// assert!(matches!(s.format, imu_calibrate::Format::Text { .. }));
/// assert!(serde_json::from_str::<LogOptions>(r#"{"colums": "t,ax,ay,az"}"#).is_err());
/// # Ok::<(), imu_calibrate::CalibrateError>(())
/// ```
#[derive(Clone, Debug, Default, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
#[non_exhaustive]
pub struct LogOptions {
    /// The reader: `auto` (default), `oars`, `sensor-logger`, `gnsslogger` or `mapping`.
    pub format: Option<String>,
    /// A text log's column layout (`t,ax,ay,az,gx,gy,gz`); implies the text reader.
    pub columns: Option<String>,
    /// A text log's sample rate, Hz, where no column is a time.
    pub rate: Option<f64>,
    /// The mapping file (TOML) of the `mapping` reader.
    pub mapping: Option<PathBuf>,
    /// The accelerometer's unit (`m/s^2`, `g`, `counts`).
    pub accel_units: Option<String>,
    /// The gyroscope's unit (`rad/s`, `deg/s`, `counts`).
    pub gyro_units: Option<String>,
    /// Both sensors' units at once: `si` or `counts`.
    pub units: Option<String>,
    /// A ROS bag's `sensor_msgs/Imu` topic (default: the bag's only one).
    pub topic: Option<String>,
}

impl LogOptions {
    /// The units declared.
    pub fn units(&self) -> Result<DeclaredUnits, CalibrateError> {
        let mut u = match self.units.as_deref() {
            None => DeclaredUnits::default(),
            Some("si") => DeclaredUnits::si(),
            Some("counts") => DeclaredUnits::counts(),
            Some(o) => {
                return Err(CalibrateError::InvalidInput(format!(
                    "units `{o}`: give \"si\" or \"counts\" (or each sensor's unit)"
                )));
            }
        };
        for (sensor, unit) in [
            (SensorKind::Accelerometer, &self.accel_units),
            (SensorKind::Gyroscope, &self.gyro_units),
        ] {
            if let Some(name) = unit {
                let parsed: InputUnit = name.parse()?;
                parsed.check_sensor(sensor).map_err(|e| {
                    CalibrateError::InvalidInput(format!("{sensor} units `{name}`: {e}"))
                })?;
                u = u.with(sensor, parsed);
            }
        }
        Ok(u)
    }

    /// The reader and the units, as [`ReadSettings`] (detection by default).
    pub fn read_settings(&self) -> Result<ReadSettings, CalibrateError> {
        let format = match (&self.columns, self.format.as_deref()) {
            (Some(c), None | Some("auto") | Some("text")) => Format::Text {
                spec: c.parse().map_err(CalibrateError::Io)?,
                rate_hz: self.rate,
            },
            (Some(_), Some(f)) => {
                return Err(CalibrateError::InvalidInput(format!(
                    "a column layout is for text logs, not the `{f}` format: give one of them"
                )));
            }
            (None, Some("mapping")) => match &self.mapping {
                Some(m) => Format::Mapping(m.clone()),
                None => {
                    return Err(CalibrateError::InvalidInput(
                        "the mapping format needs its mapping file (TOML)".into(),
                    ));
                }
            },
            (None, f) => Format::named(f.unwrap_or("auto"))?,
        };
        let mut s = ReadSettings::with_format(format);
        s.units = self.units()?;
        s.text_rate_hz = self.rate;
        s.ros_topics.imu = self.topic.clone();
        Ok(s)
    }
}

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
    /// timestamps' clock for samples given as arrays, from the time origin for a recording
    /// read ([`CalibrationOptions::run_on_recording`]); labels such as `x_p` or `z up` name
    /// the six faces.
    pub poses: Option<Vec<(String, f64, f64)>>,
    /// A log's reader: see [`LogOptions::format`].
    pub format: Option<String>,
    /// A text log's column layout.
    pub columns: Option<String>,
    /// A text log's sample rate, Hz.
    pub rate: Option<f64>,
    /// Both sensors' units at once: `si` or `counts`.
    pub units: Option<String>,
    /// A ROS bag's `sensor_msgs/Imu` topic.
    pub topic: Option<String>,
    /// A log's poses from a file (a pose list, imucal's section list), instead of detected.
    pub pose_file: Option<PathBuf>,
    /// A log's poses from one of its columns: each run of one label is a pose.
    pub poses_from_column: Option<String>,
    /// A second recording whose poses check the fits.
    pub check: Option<PathBuf>,
    /// The noise figures: a Kalibr `imu.yaml` or a still log.
    pub noise_from: Option<PathBuf>,
    /// A device file whose accelerometer calibration gives the rotation method its frame.
    pub accel_calibration: Option<PathBuf>,
    /// A device file the new calibration is added to.
    pub add_to: Option<PathBuf>,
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
            format: None,
            columns: None,
            rate: None,
            units: None,
            topic: None,
            pose_file: None,
            poses_from_column: None,
            check: None,
            noise_from: None,
            accel_calibration: None,
            add_to: None,
        }
    }
}

impl CalibrationOptions {
    /// How a log is read.
    pub fn log_options(&self) -> LogOptions {
        LogOptions {
            format: self.format.clone(),
            columns: self.columns.clone(),
            rate: self.rate,
            mapping: None,
            accel_units: self.accel_units.clone(),
            gyro_units: self.gyro_units.clone(),
            units: self.units.clone(),
            topic: self.topic.clone(),
        }
    }

    /// The units declared.
    pub fn units(&self) -> Result<DeclaredUnits, CalibrateError> {
        self.log_options().units()
    }

    /// The whole calibration of a log file: read settings (with the given poses), the
    /// settings, and the files it names.
    pub fn request(&self) -> Result<CalibrationRequest, CalibrateError> {
        if self.poses.is_some() {
            return Err(CalibrateError::InvalidInput(
                "poses as (label, start_s, end_s) are for samples given as arrays; for a log file give a pose file or a column of poses".into(),
            ));
        }
        let mut r = CalibrationRequest::new(self.settings()?);
        r.read = self.log_options().read_settings()?;
        r.read.poses = self.pose_file.clone();
        r.read.poses_from_column = self.poses_from_column.clone();
        r.check = self.check.clone();
        r.noise_from = self.noise_from.clone();
        r.accel_calibration = self.accel_calibration.clone();
        r.add_to = self.add_to.clone();
        Ok(r)
    }

    /// The whole calibration of samples given as arrays (timestamps ns and x, y, z):
    /// `primary` is the sensor's, or the accelerometer's where the gyroscope's are given
    /// too (each on its own clock), the given poses where there are any, every fit of the settings; fails
    /// where no fit could run.
    ///
    /// ```
    /// use imu_calibrate::options::CalibrationOptions;
    /// let (t, v) = imu_calibrate::doc_support::attitudes();
    /// let run = CalibrationOptions::default().run_on_samples((&t, &v), None)?;
    /// assert!(run.report.preferred().is_ok());
    /// # Ok::<(), imu_calibrate::CalibrateError>(())
    /// ```
    pub fn run_on_samples(
        &self,
        primary: (&[i64], &[[f64; 3]]),
        gyroscope: Option<(&[i64], &[[f64; 3]])>,
    ) -> Result<crate::Calibrated, CalibrateError> {
        let units = self.units()?;
        let settings = self.settings()?;
        let mut rec = match gyroscope {
            Some(g) => Recording::from_imu(primary, g, units)?,
            None => Recording::from_samples(settings.sensor, primary.0, primary.1, units)?,
        };
        if let Some(spans) = self.pose_spans()? {
            rec.set_poses(&spans, "poses")?;
        }
        let run = crate::Calibrator::new(&settings).run(&rec)?;
        run.report.preferred()?;
        Ok(run)
    }

    /// The whole calibration of a recording already read, as [`CalibrationOptions::request`]
    /// would make of its log: the given poses (seconds from [`Recording::time_origin_ns`],
    /// as `inspect` prints them) replace the detector's; every fit of the settings; fails
    /// where no fit could run.
    ///
    /// ```
    /// use imu_calibrate::options::CalibrationOptions;
    /// use imu_calibrate::{Recording, units::DeclaredUnits};
    /// let (t, v) = imu_calibrate::doc_support::attitudes();
    /// let rec = Recording::from_samples(
    ///     imu_calibrate::SensorKind::Accelerometer, &t, &v, DeclaredUnits::default())?;
    /// let mut opts = CalibrationOptions::default();
    /// assert_eq!(opts.run_on_recording(&rec)?.report.poses.len(), 14);
    /// // The first ten attitudes given (each 5 s still, then a 2 s turn).
    /// let given = (0..10).map(|k| (format!("p{k}"), 7.0 * k as f64 + 0.5, 7.0 * k as f64 + 4.5));
    /// opts.poses = Some(given.collect());
    /// assert_eq!(opts.run_on_recording(&rec)?.report.poses.len(), 10);
    /// # Ok::<(), imu_calibrate::CalibrateError>(())
    /// ```
    pub fn run_on_recording(&self, rec: &Recording) -> Result<crate::Calibrated, CalibrateError> {
        let settings = self.settings()?;
        let given;
        let rec = match self.pose_spans()? {
            Some(spans) => {
                let t0 = rec.time_origin_ns();
                let spans: Vec<_> = spans
                    .into_iter()
                    .map(|(l, a, b)| (l, a + t0, b + t0))
                    .collect();
                let mut r = rec.clone();
                r.set_poses(&spans, "poses")?;
                given = r;
                &given
            }
            None => rec,
        };
        let run = crate::Calibrator::new(&settings).run(rec)?;
        run.report.preferred()?;
        Ok(run)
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

/// A still log's noise, in the words a user types: the sensor, the cluster times, Kalibr's
/// file (with `kalibr`) and how the log is read (`log`).
///
/// ```
/// use imu_calibrate::options::StillNoiseOptions;
/// let o: StillNoiseOptions = serde_json::from_str(r#"{"sensor": "accel", "per_octave": 4, "log": {"units": "si"}}"#).unwrap();
/// assert_eq!(o.sensor()?, imu_calibrate::SensorKind::Accelerometer);
/// assert!(serde_json::from_str::<StillNoiseOptions>(r#"{"per_octav": 4}"#).is_err());
/// # Ok::<(), imu_calibrate::CalibrateError>(())
/// ```
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
#[non_exhaustive]
pub struct StillNoiseOptions {
    /// `accel` or `gyro` (default).
    pub sensor: String,
    /// Cluster times per octave (1: octaves, at most 64).
    pub per_octave: usize,
    /// Make Kalibr's `imu.yaml` of both sensors too.
    pub kalibr: bool,
    /// Kalibr's topic (default: the ROS bag's Imu topic, else `/imu0`).
    pub rostopic: Option<String>,
    /// Kalibr's message rate, Hz (default: the accelerometer's measured rate).
    pub update_rate: Option<f64>,
    /// How the log is read.
    pub log: LogOptions,
}

impl Default for StillNoiseOptions {
    fn default() -> Self {
        Self {
            sensor: "gyro".into(),
            per_octave: 1,
            kalibr: false,
            rostopic: None,
            update_rate: None,
            log: LogOptions::default(),
        }
    }
}

/// What [`StillNoiseOptions::run`] found: the sensor's noise, and Kalibr's file (with its
/// comment) where asked for.
#[derive(Clone, Debug)]
#[non_exhaustive]
pub struct StillNoiseOutcome {
    /// The sensor's per-axis Allan curves and figures.
    pub noise: crate::still::StillNoise,
    /// Kalibr's `imu.yaml` of both sensors and its comment.
    pub kalibr: Option<(crate::kalibr::KalibrImu, String)>,
}

impl StillNoiseOptions {
    /// The sensor.
    pub fn sensor(&self) -> Result<SensorKind, CalibrateError> {
        self.sensor.parse::<SensorKind>().map_err(|_| {
            CalibrateError::InvalidInput(format!(
                "sensor `{}`: give \"accel\" or \"gyro\"",
                self.sensor
            ))
        })
    }

    /// The cluster times.
    pub fn taus(&self) -> crate::still::Taus {
        match self.per_octave {
            0 | 1 => crate::still::Taus::Octave,
            n => crate::still::Taus::PerOctave(n.min(64)),
        }
    }

    /// Reads the still log (raw counts corrected by `calibration` where it calibrates
    /// them) and gives the sensor's noise and, with `kalibr`, Kalibr's file.
    pub fn run(
        &self,
        path: &std::path::Path,
        calibration: Option<&crate::device::DeviceCalibration>,
        progress: Option<imu_io_oars::Progress<'_>>,
    ) -> Result<StillNoiseOutcome, CalibrateError> {
        let sensor = self.sensor()?;
        let read = self.log.read_settings()?;
        let still = crate::still::StillRecording::read(path, &read, calibration, progress)?;
        let taus = self.taus();
        let noise = still.noise(sensor, taus.clone())?;
        let kalibr = self
            .kalibr
            .then(|| {
                still.kalibr_file(
                    taus,
                    self.rostopic.as_deref(),
                    self.update_rate,
                    Some(&noise),
                )
            })
            .transpose()?;
        Ok(StillNoiseOutcome { noise, kalibr })
    }
}
