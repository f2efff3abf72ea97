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
//! let noise = StillNoise::of(&rec.log, &rec.name, SensorKind::Accelerometer, imu_calibrate::still::Taus::Octave)?;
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

use crate::CalibrateError;
use crate::kalibr::{KalibrImu, SensorNoise};

pub use imu_allan::Taus;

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
}

impl StillNoise {
    /// The noise of a sensor of a still log (units converted), named `name` in messages.
    pub fn of(
        log: &Log,
        name: &str,
        sensor: SensorKind,
        taus: Taus,
    ) -> Result<Self, CalibrateError> {
        let (curves, samples, rate_hz) = curves(log, name, sensor, taus)?;
        let axis = |(a, f): &(AllanDeviation, NoiseFit)| AxisNoise {
            tau: a.tau_s.clone(),
            adev: a.adev.clone(),
            terms: a.terms.clone(),
            white_noise_density: f.white_noise_density,
            bias_instability: f.bias_instability,
            bias_instability_tau: f.bias_instability_tau_s,
            bias_instability_is_upper_bound: !f.minimum_reached,
            rate_random_walk: f.rate_random_walk,
        };
        let (kalibr, kalibr_error) = match SensorNoise::from_curves(&curves) {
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
            units: NoiseUnits::of(sensor),
            kalibr,
            kalibr_error,
            curves,
        })
    }

    /// The three axes, x, y, z.
    pub fn axes(&self) -> [&AxisNoise; 3] {
        [&self.x, &self.y, &self.z]
    }
}

/// Kalibr's `imu.yaml` of a still log: both sensors' worst-axis figures, and the comment
/// that says where they came from (and which random walk is only a bound). `update_rate`
/// defaults to the accelerometer's rate. `known`, one sensor's noise of this log already
/// computed with these `taus`, is used instead of a second pass over its samples.
pub fn kalibr_file(
    log: &Log,
    name: &str,
    taus: Taus,
    rostopic: &str,
    update_rate: Option<f64>,
    known: Option<&StillNoise>,
) -> Result<(KalibrImu, String), CalibrateError> {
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
    let mut imu = KalibrImu::new(rostopic, rate);
    let mut notes = vec![format!(
        "from the Allan deviation of {name}; each figure the worst of the three axes"
    )];
    for sensor in [SensorKind::Accelerometer, SensorKind::Gyroscope] {
        let (k, samples, rate_hz) = match known.filter(|n| n.sensor == sensor) {
            Some(n) => (SensorNoise::from_curves(&n.curves)?, n.samples, n.rate_hz),
            None => {
                let (c, samples, rate_hz) = curves(log, name, sensor, taus)?;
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

/// Each axis's Allan curve and its fit, x, y, z.
type Curves = Vec<(AllanDeviation, NoiseFit)>;

/// The Allan curves of a sensor's three axes, its samples and rate.
pub(crate) fn curves(
    log: &Log,
    name: &str,
    sensor: SensorKind,
    taus: Taus,
) -> Result<(Curves, usize, f64), CalibrateError> {
    let s = log
        .stream_for(sensor)
        .ok_or_else(|| CalibrateError::NoStream {
            source_name: name.to_string(),
            sensor,
        })?;
    let st = imu_io_oars::stream_stats(s).ok_or_else(|| {
        CalibrateError::InvalidInput(format!(
            "{name}: the {sensor} stream has fewer than two samples"
        ))
    })?;
    let mut out = Vec::with_capacity(3);
    for axis in 0..3 {
        let y: Vec<f64> = s.samples.iter().map(|v| v[axis]).collect();
        let a = imu_allan::overlapping_adev(&y, st.rate_hz, taus)?;
        let f = imu_allan::fit_noise(&a);
        out.push((a, f));
    }
    Ok((out, s.len(), st.rate_hz))
}
