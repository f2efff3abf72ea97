//! A still recording's noise: each axis's overlapping Allan deviation with its fitted
//! terms (white noise, bias instability, rate random walk), and the figures Kalibr reads,
//! serialisable as one object (the CLI's `allan --json`), and Kalibr's `imu.yaml` of both
//! sensors.
//!
//! ```
//! use imu_calibrate::still::StillNoise;
//! use imu_calibrate::{Recording, SensorKind};
//! // A still accelerometer: white noise of 0.01 m/s^2 per sample at 100 Hz, 200 s.
//! let mut state = 1u64;
//! let mut u = move || { state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407); (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5 };
//! let t: Vec<i64> = (0..20_000).map(|i| i * 10_000_000).collect();
//! let v: Vec<[f64; 3]> = t.iter().map(|_| [u() * 0.0346, u() * 0.0346, 9.81 + u() * 0.0346]).collect();
//! let rec = Recording::from_samples(SensorKind::Accelerometer, &t, &v, Default::default())?;
//! let noise = StillNoise::of(&rec.log, &rec.name, SensorKind::Accelerometer, rec.input_unit(SensorKind::Accelerometer), imu_calibrate::still::Taus::Octave)?;
//! // N = sigma / sqrt(rate) = 0.01 / 10 = 1e-3.
//! assert!((noise.x.white_noise_density / 1e-3 - 1.0).abs() < 0.1);
//! let json = serde_json::to_value(&noise).unwrap();
//! assert!(json["kalibr"]["accelerometer_noise_density"].is_number());
//! # Ok::<(), imu_calibrate::CalibrateError>(())
//! ```

use imu_allan::{AllanDeviation, NoiseFit};
use imu_io_oars::Log;
use imu_model::SensorKind;
use serde::ser::SerializeMap;
use serde::{Serialize, Serializer};

use imu_model::InputUnit;

use crate::device::DeviceCalibration;
use crate::kalibr::{KalibrImu, SensorNoise};
use crate::{CalibrateError, Hint, Setting};

pub use imu_allan::{
    Deviation, PowerLawNoise, StabilityCurve, Taus, confidence_interval, edf_simple, stability,
};

/// One axis: its Allan curve and the terms read off it.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[non_exhaustive]
pub struct AxisNoise {
    /// Cluster times, s.
    pub tau: Vec<f64>,
    /// Overlapping Allan deviation at each, in the sample's units.
    pub adev: Vec<f64>,
    /// Terms averaged at each.
    pub terms: Vec<usize>,
    /// White-noise density `N`, units/sqrt(Hz).
    pub white_noise_density: f64,
    /// Bias instability (the curve's minimum / 0.664).
    pub bias_instability: f64,
    /// Where the minimum is, s.
    pub bias_instability_tau: f64,
    /// The curve still falls at its longest cluster time: the bias instability is an upper
    /// bound.
    pub bias_instability_is_upper_bound: bool,
    /// Rate random walk `K`, where the curve rises after its minimum.
    pub rate_random_walk: Option<f64>,
}

impl AxisNoise {
    /// The overlapping Allan deviation of one axis's still samples at `rate_hz`, and the
    /// terms read off it.
    ///
    /// ```
    /// use imu_calibrate::still::{AxisNoise, Taus};
    /// let x: Vec<f64> = (0..4096).map(|i| if i % 2 == 0 { 1.0 } else { -1.0 }).collect();
    /// let a = AxisNoise::of_samples(&x, 100.0, Taus::Octave)?;
    /// assert_eq!(a.tau[0], 0.01);
    /// assert_eq!(a.adev_error().len(), a.adev.len());
    /// # Ok::<(), imu_calibrate::CalibrateError>(())
    /// ```
    pub fn of_samples(x: &[f64], rate_hz: f64, taus: Taus) -> Result<Self, CalibrateError> {
        let a = imu_allan::overlapping_adev(x, rate_hz, taus)?;
        let f = imu_allan::fit_noise(&a);
        Ok(Self::of(&a, &f))
    }

    fn of(a: &AllanDeviation, f: &NoiseFit) -> Self {
        Self {
            tau: a.tau_s.clone(),
            adev: a.adev.clone(),
            terms: a.terms.clone(),
            white_noise_density: f.white_noise_density,
            bias_instability: f.bias_instability,
            bias_instability_tau: f.bias_instability_tau_s,
            bias_instability_is_upper_bound: !f.minimum_reached,
            rate_random_walk: f.rate_random_walk,
        }
    }

    /// Each deviation's error bar as allantools gives it: `adev / sqrt(terms)`.
    pub fn adev_error(&self) -> Vec<f64> {
        self.adev
            .iter()
            .zip(&self.terms)
            .map(|(d, n)| d / (*n as f64).sqrt())
            .collect()
    }
}

/// The units of a sensor's noise figures, in words.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
#[non_exhaustive]
pub struct NoiseUnits {
    /// Of the Allan deviation (the samples').
    pub adev: &'static str,
    /// Of the white-noise density.
    pub white_noise_density: &'static str,
    /// Of the bias instability.
    pub bias_instability: &'static str,
    /// Of the rate random walk.
    pub rate_random_walk: &'static str,
}

impl NoiseUnits {
    /// A sensor's, for readings in `unit` as they are analysed (SI once converted, or raw
    /// counts).
    pub fn of_readings(sensor: SensorKind, unit: InputUnit) -> Self {
        if unit == InputUnit::Counts {
            return Self {
                adev: "counts",
                white_noise_density: "counts/sqrt(Hz)",
                bias_instability: "counts",
                rate_random_walk: "counts*sqrt(Hz)",
            };
        }
        Self::of(sensor)
    }

    /// A sensor's (SI readings).
    pub fn of(sensor: SensorKind) -> Self {
        match sensor {
            SensorKind::Accelerometer => Self {
                adev: "m/s^2",
                white_noise_density: "m/s^2/sqrt(Hz) (= m/s/sqrt(s), velocity random walk)",
                bias_instability: "m/s^2",
                rate_random_walk: "m/s^3/sqrt(Hz)",
            },
            SensorKind::Gyroscope => Self {
                adev: "rad/s",
                white_noise_density: "rad/s/sqrt(Hz) (= rad/sqrt(s), angle random walk)",
                bias_instability: "rad/s",
                rate_random_walk: "rad/s^2/sqrt(Hz)",
            },
        }
    }
}

/// A sensor's figures as Kalibr names them (`gyroscope_noise_density`, ...).
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub struct KalibrFigures {
    /// The sensor.
    pub sensor: SensorKind,
    /// The worst axis's figures.
    pub noise: SensorNoise,
    /// The recording's rate, Hz.
    pub update_rate: f64,
}

impl KalibrFigures {
    /// Kalibr's names of the sensor's white-noise density and random walk.
    pub fn keys(sensor: SensorKind) -> (&'static str, &'static str) {
        match sensor {
            SensorKind::Accelerometer => {
                ("accelerometer_noise_density", "accelerometer_random_walk")
            }
            SensorKind::Gyroscope => ("gyroscope_noise_density", "gyroscope_random_walk"),
        }
    }
}

impl Serialize for KalibrFigures {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let (n, k) = Self::keys(self.sensor);
        let mut m = s.serialize_map(Some(4))?;
        m.serialize_entry(n, &self.noise.white_noise_density)?;
        m.serialize_entry(k, &self.noise.random_walk)?;
        m.serialize_entry(
            "random_walk_is_upper_bound",
            &self.noise.random_walk_is_bound,
        )?;
        m.serialize_entry("update_rate", &self.update_rate)?;
        m.end()
    }
}

/// A still recording's noise of one sensor.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[non_exhaustive]
pub struct StillNoise {
    /// The x axis.
    pub x: AxisNoise,
    /// The y axis.
    pub y: AxisNoise,
    /// The z axis.
    pub z: AxisNoise,
    /// The sensor.
    pub sensor: SensorKind,
    /// Its samples.
    pub samples: usize,
    /// Its rate, Hz.
    pub rate_hz: f64,
    /// The figures' units.
    pub units: NoiseUnits,
    /// Kalibr's figures (the worst axis), where the curves give them.
    pub kalibr: Option<KalibrFigures>,
    /// Why there are no Kalibr figures.
    #[serde(skip)]
    pub kalibr_error: Option<String>,
    /// The curves and their fits, x, y, z (for plots and the Kalibr file).
    #[serde(skip)]
    pub curves: Vec<(AllanDeviation, NoiseFit)>,
    /// What the user should know: gaps in the samples, across which the curves are wrong.
    pub warnings: Vec<crate::Warning>,
}

impl StillNoise {
    /// The noise of a sensor of a still log, named `name` in messages, whose readings are in
    /// `unit` as analysed (SI once converted, or raw counts: the figures are then in counts,
    /// labelled so, and there are no Kalibr figures, which are SI; correct the readings with
    /// a calibration first, [`StillRecording`]).
    pub fn of(
        log: &Log,
        name: &str,
        sensor: SensorKind,
        unit: InputUnit,
        taus: Taus,
    ) -> Result<Self, CalibrateError> {
        let (curves, samples, rate_hz, moving) = curves(log, name, sensor, taus)?;
        let axis = |(a, f): &(AllanDeviation, NoiseFit)| AxisNoise::of(a, f);
        let (kalibr, kalibr_error) = match SensorNoise::from_curves(&curves) {
            Ok(_) if unit == InputUnit::Counts => (None, Some(counts_refused(sensor).to_string())),
            Ok(noise) => (
                Some(KalibrFigures {
                    sensor,
                    noise,
                    update_rate: rate_hz,
                }),
                None,
            ),
            Err(e) => (None, Some(e.to_string())),
        };
        Ok(Self {
            x: axis(&curves[0]),
            y: axis(&curves[1]),
            z: axis(&curves[2]),
            sensor,
            samples,
            rate_hz,
            units: NoiseUnits::of_readings(sensor, unit),
            kalibr,
            kalibr_error,
            curves,
            warnings: gap_warning(log, sensor).into_iter().chain(moving).collect(),
        })
    }

    /// The three axes, x, y, z.
    pub fn axes(&self) -> [&AxisNoise; 3] {
        [&self.x, &self.y, &self.z]
    }
}

/// Kalibr's `imu.yaml` of a still log: both sensors' worst-axis figures, and the comment
/// that says where they came from (and which random walk is only a bound). `units` are the
/// readings' as analysed, accelerometer and gyroscope: Kalibr's figures are SI, so readings
/// in raw counts are refused (correct them with a calibration first, [`StillRecording`]).
/// `update_rate` defaults to the accelerometer's rate, `rostopic` to the ROS bag's Imu topic
/// (else `/imu0`). `known`, one sensor's noise of this
/// log already computed with these `taus`, is used instead of a second pass over its
/// samples.
pub fn kalibr_file(
    log: &Log,
    name: &str,
    units: [InputUnit; 2],
    taus: Taus,
    rostopic: Option<&str>,
    update_rate: Option<f64>,
    known: Option<&StillNoise>,
) -> Result<(KalibrImu, String), CalibrateError> {
    let rostopic = rostopic
        .or(log.meta.get("rostopic").map(String::as_str))
        .unwrap_or("/imu0");
    let accel_rate = log
        .stream_for(SensorKind::Accelerometer)
        .and_then(imu_io_oars::stream_stats)
        .map(|s| s.rate_hz);
    let rate = update_rate
        .or(accel_rate)
        .ok_or_else(|| CalibrateError::NoStream {
            source_name: name.to_string(),
            sensor: SensorKind::Accelerometer,
        })?;
    for (sensor, unit) in [SensorKind::Accelerometer, SensorKind::Gyroscope]
        .into_iter()
        .zip(units)
    {
        if unit == InputUnit::Counts {
            return Err(counts_refused(sensor));
        }
    }
    let mut imu = KalibrImu::new(rostopic, rate);
    let mut notes = vec![format!(
        "from the Allan deviation of {name}; each figure the worst of the three axes"
    )];
    for sensor in [SensorKind::Accelerometer, SensorKind::Gyroscope] {
        let (k, samples, rate_hz) = match known.filter(|n| n.sensor == sensor) {
            Some(n) => (SensorNoise::from_curves(&n.curves)?, n.samples, n.rate_hz),
            None => {
                let (c, samples, rate_hz, moving) = curves(log, name, sensor, taus.clone())?;
                notes.extend(moving.map(|w| w.message));
                (SensorNoise::from_curves(&c)?, samples, rate_hz)
            }
        };
        let sensor_name = sensor.name();
        notes.push(format!(
            "the {sensor_name}'s: {samples} samples at {rate_hz:.3} Hz"
        ));
        if k.random_walk_is_bound {
            notes.push(format!(
                "the {sensor_name}'s random walk is an upper bound (95 % confidence): no axis shows one in this recording; record longer to measure it"
            ));
        }
        imu.set(sensor, &k);
    }
    notes.push(
        "units: noise densities m/s^2/sqrt(Hz) and rad/s/sqrt(Hz); random walks m/s^3/sqrt(Hz) and rad/s^2/sqrt(Hz)".into(),
    );
    Ok((imu, notes.join("\n")))
}

/// Kalibr's figures of readings in raw counts: refused, with the calibration as the hint.
fn counts_refused(sensor: SensorKind) -> CalibrateError {
    CalibrateError::NeedsSetting {
        detail: format!(
            "the {}'s readings are raw counts and Kalibr's figures are SI: give the sensor's calibration, whose scale converts them",
            sensor.name()
        ),
        hint: Hint::new(Setting::StillCalibration),
    }
}

/// A still recording ready for its noise: the log's readings in SI (converted, or corrected
/// by a calibration where they are raw counts), or raw counts where no calibration is given,
/// with each sensor's unit as analysed.
///
/// ```
/// use imu_calibrate::still::{StillRecording, Taus};
/// use imu_calibrate::{InputUnit, SensorKind};
/// // A still accelerometer in raw counts: 400 counts per m/s^2, white noise of 4 counts.
/// let mut state = 7u64;
/// let mut u = move || { state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407); (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5 };
/// let t: Vec<i64> = (0..20_000).map(|i| i * 10_000_000).collect();
/// let v: Vec<[f64; 3]> = t.iter().map(|_| [u() * 13.86, u() * 13.86, 3924.0 + u() * 13.86]).collect();
/// let mut log = imu_calibrate::Log::default();
/// log.streams.insert(imu_calibrate::io::StreamKind::Accelerometer, imu_calibrate::io::Stream::new(
///     imu_calibrate::io::StreamKind::Accelerometer, t, v.iter().map(|r| (*r).into()).collect()));
/// let counts = [InputUnit::Counts, InputUnit::si(SensorKind::Gyroscope)];
/// let raw = StillRecording::new("still", log.clone(), counts, None)?;
/// let n = raw.noise(SensorKind::Accelerometer, Taus::Octave)?;
/// assert_eq!(n.units.adev, "counts");
/// assert!(n.kalibr.is_none()); // Kalibr's figures are SI
/// // With a calibration of these counts (scale 400 counts per m/s^2): SI figures.
/// let mut cal = imu_calibrate::Calibration::identity();
/// cal.m *= 400.0;
/// let cal = imu_calibrate::SensorCalibration::new(SensorKind::Accelerometer,
///     imu_calibrate::ErrorModel::NineParam, imu_calibrate::Units::Counts, cal).unwrap();
/// let mut dev = imu_calibrate::device::DeviceCalibration::new();
/// dev.set(SensorKind::Accelerometer,
///     imu_calibrate::device::SensorEntry::from_calibration(&cal, InputUnit::Counts));
/// let si = StillRecording::new("still", log, counts, Some(&dev))?;
/// let n = si.noise(SensorKind::Accelerometer, Taus::Octave)?;
/// assert_eq!(n.units.adev, "m/s^2");
/// // N = (4 / 400) / sqrt(100) = 1e-3 m/s^2/sqrt(Hz).
/// assert!((n.x.white_noise_density / 1e-3 - 1.0).abs() < 0.1);
/// # Ok::<(), imu_calibrate::CalibrateError>(())
/// ```
#[derive(Clone, Debug)]
#[non_exhaustive]
pub struct StillRecording {
    /// A name for messages (the file's path).
    pub name: String,
    /// The readings.
    pub log: Log,
    /// Each sensor's unit as analysed, accelerometer and gyroscope.
    pub units: [InputUnit; 2],
}

impl StillRecording {
    /// Reads a still log with `settings` (format, joined file, units), its readings in raw
    /// counts corrected by `calibration` where it calibrates that sensor
    /// ([`StillRecording::new`]).
    pub fn read(
        path: &std::path::Path,
        settings: &crate::ReadSettings,
        calibration: Option<&DeviceCalibration>,
        progress: Option<imu_io_oars::Progress<'_>>,
    ) -> Result<Self, CalibrateError> {
        let (log, units) = settings.read_log(path, progress)?;
        Self::new(path.display().to_string(), log, units, calibration)
    }

    /// A still log already read (readings in `units`, SI once converted or raw counts), each
    /// sensor read in raw counts that `calibration` calibrates corrected by it into SI
    /// (readings in SI are kept as read). The calibration must be one of raw counts; a
    /// gyroscope's g-sensitivity is left out (on a still log `G a` is a constant, which no
    /// noise figure sees).
    pub fn new(
        name: impl Into<String>,
        mut log: Log,
        mut units: [InputUnit; 2],
        calibration: Option<&DeviceCalibration>,
    ) -> Result<Self, CalibrateError> {
        if let Some(dev) = calibration {
            for (k, sensor) in [SensorKind::Accelerometer, SensorKind::Gyroscope]
                .into_iter()
                .enumerate()
            {
                if dev.sensor(sensor).is_none() || units[k] != InputUnit::Counts {
                    continue;
                }
                let Some(kind) = log.stream_for(sensor).map(|s| s.kind) else {
                    continue;
                };
                let c = dev.corrector(sensor, Some(units[k]))?;
                if let Some(s) = log.streams.get_mut(&kind) {
                    for v in &mut s.samples {
                        *v = c.correct_converted(v);
                    }
                }
                units[k] = InputUnit::si(sensor);
            }
        }
        Ok(Self {
            name: name.into(),
            log,
            units,
        })
    }

    /// The unit of a sensor's readings as analysed.
    pub fn unit(&self, sensor: SensorKind) -> InputUnit {
        crate::units::of_sensor(self.units, sensor)
    }

    /// A sensor's noise ([`StillNoise::of`]).
    pub fn noise(&self, sensor: SensorKind, taus: Taus) -> Result<StillNoise, CalibrateError> {
        StillNoise::of(&self.log, &self.name, sensor, self.unit(sensor), taus)
    }

    /// Kalibr's `imu.yaml` of both sensors ([`kalibr_file`]).
    pub fn kalibr_file(
        &self,
        taus: Taus,
        rostopic: Option<&str>,
        update_rate: Option<f64>,
        known: Option<&StillNoise>,
    ) -> Result<(KalibrImu, String), CalibrateError> {
        kalibr_file(
            &self.log,
            &self.name,
            self.units,
            taus,
            rostopic,
            update_rate,
            known,
        )
    }
}

/// The share of a still log its still detector must find still (both sensors, where both
/// are in it): below it, the log moved for a tenth of its length or more.
const STILL_SHARE: f64 = 0.9;

/// Whether a still log is still: an error where its accelerometer rests in more than one
/// attitude (a calibration session, not a still log: the Allan deviation of its turns and
/// poses is no noise figure), a warning where the still detector finds the sensor still for
/// less than [`STILL_SHARE`] of its span (motion, or bursts, that the curves take as noise;
/// each still stretch counted with the detector's trim at its ends), or where the log is
/// too short for the detector to tell.
fn stillness(
    log: &Log,
    name: &str,
    sensor: SensorKind,
) -> Result<Option<crate::Warning>, CalibrateError> {
    let Some((start, end)) = log.stream_for(sensor).and_then(|s| s.span_ns()) else {
        return Ok(None);
    };
    let opts = imu_io_oars::AnalysisOptions::default();
    let secs = |ns: i64| ns as f64 * 1e-9;
    // A still stretch is cut by the detector's trim at each end; it takes the shortest pose
    // with both trims to find one at all.
    let (trim, shortest) = (opts.segment.trim_s, opts.segment.min_duration_s);
    if secs(end - start) < shortest + 2.0 * trim {
        return Ok(Some(crate::Warning::new(
            crate::WarningCode::StillLogMoving,
            format!(
                "the log is {:.2} s long, too short for the still detector ({:.1} s at least) to tell whether the {} lay still; an Allan deviation wants minutes to hours of a still recording",
                secs(end - start),
                shortest + 2.0 * trim,
                sensor.name()
            ),
        )));
    }
    let seg = imu_io_oars::analyse(log, &opts).segmentation;
    let attitudes = imu_io_oars::distinct_attitudes(&seg.accel_segments, 5.0)
        .into_iter()
        .max()
        .map_or(0, |m| m + 1);
    if attitudes > 1 {
        let first = &seg.accel_segments[0];
        return Err(CalibrateError::InvalidInput(format!(
            "{name}: the device rests in {attitudes} attitudes in this log ({} still stretches, the first {:.3}-{:.3} s): the Allan deviation of a log that turns is not the sensor's noise; record the device lying still in one attitude throughout",
            seg.accel_segments.len(),
            secs(first.start_ns - start),
            secs(first.end_ns - start),
        )));
    }
    let trim_ns = (trim * 1e9) as i64;
    let still: i64 = seg
        .for_sensor(sensor)
        .iter()
        .map(|s| (s.end_ns + trim_ns).min(end) - (s.start_ns - trim_ns).max(start))
        .filter(|d| *d > 0)
        .sum();
    let share = still as f64 / (end - start).max(1) as f64;
    Ok((share < STILL_SHARE).then(|| {
        crate::Warning::new(
            crate::WarningCode::StillLogMoving,
            format!(
                "the still detector finds the {} still for {:.0} % of the log ({:.1} of {:.1} s): the Allan deviation takes the rest, motion or bursts, as noise, so its figures are too large; record the device lying still throughout, or use a still stretch",
                sensor.name(),
                100.0 * share,
                secs(still),
                secs(end - start)
            ),
        )
    }))
}

/// A warning where the sensor's samples have gaps: the Allan deviation takes the samples
/// as evenly spaced at the median rate, so its curves are wrong across a gap.
fn gap_warning(log: &Log, sensor: SensorKind) -> Option<crate::Warning> {
    let s = log.stream_for(sensor)?;
    let (findings, _) = imu_io_oars::find_gaps(s, &imu_io_oars::CleanOptions::default());
    let gaps: Vec<(i64, i64)> = findings
        .iter()
        .filter_map(|f| match f {
            imu_io_oars::Finding::Gap {
                start_ns, end_ns, ..
            } => Some((*start_ns, *end_ns)),
            _ => None,
        })
        .collect();
    let longest = gaps.iter().max_by_key(|(a, b)| b - a)?;
    let t0 = s.timestamps_ns.first().copied().unwrap_or(0);
    Some(crate::Warning::new(
        crate::WarningCode::StillLogGaps,
        format!(
            "the {} samples have {} gap{}, the longest {:.3} s at {:.3} s: the Allan deviation takes the samples as evenly spaced, so its curves are wrong across them; record without gaps, or use a stretch without one",
            sensor.name(),
            gaps.len(),
            if gaps.len() == 1 { "" } else { "s" },
            (longest.1 - longest.0) as f64 * 1e-9,
            (longest.0 - t0) as f64 * 1e-9
        ),
    ))
}

/// Each axis's Allan curve and its fit, x, y, z.
type Curves = Vec<(AllanDeviation, NoiseFit)>;

/// The Allan curves of a sensor's three axes, its samples and rate, after the log's
/// [`stillness`] check (its warning, where it gives one).
pub(crate) fn curves(
    log: &Log,
    name: &str,
    sensor: SensorKind,
    taus: Taus,
) -> Result<(Curves, usize, f64, Option<crate::Warning>), CalibrateError> {
    let s = log
        .stream_for(sensor)
        .ok_or_else(|| CalibrateError::NoStream {
            source_name: name.to_string(),
            sensor,
        })?;
    let moving = stillness(log, name, sensor)?;
    let st = imu_io_oars::stream_stats(s).ok_or_else(|| {
        CalibrateError::InvalidInput(format!(
            "{name}: the {sensor} stream has fewer than two samples"
        ))
    })?;
    let mut out = Vec::with_capacity(3);
    for axis in 0..3 {
        let y: Vec<f64> = s.samples.iter().map(|v| v[axis]).collect();
        let a = imu_allan::overlapping_adev(&y, st.rate_hz, taus.clone())?;
        let f = imu_allan::fit_noise(&a);
        out.push((a, f));
    }
    Ok((out, s.len(), st.rate_hz, moving))
}
