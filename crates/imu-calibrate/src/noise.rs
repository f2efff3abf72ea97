//! A sensor's noise, from a still recording's Allan deviation or from published figures
//! (a Kalibr `imu.yaml`), turned into the weights of a calibration.

use imu_allan::AllanDeviation;
use imu_io_oars::Log;
use imu_model::SensorKind;
use imu_model::nalgebra::Vector3;

use std::path::Path;

use crate::{CalibrateError, ReadSettings, Recording};

/// A sensor's noise, for the weights: RD gets the std of one sample, MD each pose mean's
/// variance at the pose's length (which holds the serial correlation, bias instability, that
/// the default, the sample covariance over `n`, ignores).
///
/// ```
/// use imu_calibrate::NoiseSource;
/// // Kalibr's figures: white noise density N and random walk K (the same on every axis).
/// let n = NoiseSource::from_figures("imu.yaml", [2e-3; 3], [3e-4; 3]);
/// // one sample at 100 Hz: N sqrt(100)
/// assert!((n.sample_std(100.0)[0] - 2e-2).abs() < 1e-15);
/// // the mean of a 10 s pose: N^2 / 10 + K^2 10 / 3
/// let v = n.mean_variance(10.0).0[0];
/// assert!((v - (4e-6 / 10.0 + 9e-8 * 10.0 / 3.0)).abs() < 1e-18);
/// ```
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum NoiseSource {
    /// Allan curves of a still recording, one per axis.
    Allan {
        /// Where they came from (for the report).
        name: String,
        /// x, y, z.
        curves: Vec<AllanDeviation>,
        /// The still recording's rate, Hz.
        rate_hz: f64,
    },
    /// Noise figures per axis: white noise density `N` (units/sqrt(Hz)) and random walk `K`
    /// (units sqrt(Hz)), as Kalibr's `imu.yaml` gives them.
    Figures {
        /// Where they came from (for the report).
        name: String,
        /// `N` per axis.
        white_noise_density: [f64; 3],
        /// `K` per axis.
        random_walk: [f64; 3],
    },
}

impl NoiseSource {
    /// A sensor's noise from a file: a Kalibr `imu.yaml` (named `.yaml` or `.yml`: its
    /// figures, the same on every axis), else a still recording read with `settings` (its
    /// Allan curves).
    ///
    /// ```
    /// use imu_calibrate::{NoiseSource, ReadSettings, SensorKind};
    /// let dir = tempfile::tempdir().unwrap();
    /// let yaml = dir.path().join("imu.yaml");
    /// std::fs::write(&yaml, "accelerometer_noise_density: 2.0e-3\naccelerometer_random_walk: 3.0e-4\ngyroscope_noise_density: 1.7e-4\ngyroscope_random_walk: 2.0e-5\nrostopic: /imu0\nupdate_rate: 200.0\n").unwrap();
    /// let n = NoiseSource::read(&yaml, &ReadSettings::default(), SensorKind::Gyroscope)?;
    /// assert_eq!(n.figures().white_noise_density, [1.7e-4; 3]);
    /// # Ok::<(), imu_calibrate::CalibrateError>(())
    /// ```
    pub fn read(
        path: impl AsRef<Path>,
        settings: &ReadSettings,
        sensor: SensorKind,
    ) -> Result<Self, CalibrateError> {
        let path = path.as_ref();
        match crate::kalibr::KalibrImu::read_if_yaml(path)? {
            Some(k) => Ok(k.noise_source(sensor, &path.display().to_string())),
            None => Self::from_still(&Recording::read(path, settings)?, sensor),
        }
    }

    /// The Allan curves of a still recording's sensor.
    pub fn from_still(still: &Recording, sensor: SensorKind) -> Result<Self, CalibrateError> {
        Self::from_still_log(&still.name, &still.log, sensor)
    }

    /// The Allan curves of a sensor of a still log (read, units converted), named `name`.
    /// A log whose accelerometer rests in more than one attitude is refused, as
    /// [`crate::still::StillNoise::of`] refuses it; its warning of a log that moves in part
    /// is not kept here.
    pub fn from_still_log(
        name: &str,
        log: &Log,
        sensor: SensorKind,
    ) -> Result<Self, CalibrateError> {
        let (fits, _, rate_hz, _) =
            crate::still::curves(log, name, sensor, imu_allan::Taus::Octave)?;
        let curves = fits.into_iter().map(|(a, _)| a).collect();
        Ok(Self::Allan {
            name: name.to_string(),
            curves,
            rate_hz,
        })
    }

    /// Noise figures given per axis.
    pub fn from_figures(
        name: impl Into<String>,
        white_noise_density: [f64; 3],
        random_walk: [f64; 3],
    ) -> Self {
        Self::Figures {
            name: name.into(),
            white_noise_density,
            random_walk,
        }
    }

    /// Where the figures came from.
    pub fn name(&self) -> &str {
        match self {
            Self::Allan { name, .. } | Self::Figures { name, .. } => name,
        }
    }

    /// The figures per axis, for a device file: the white-noise density, and the random
    /// walk and bias instability where every axis shows them.
    pub fn figures(&self) -> crate::device::NoiseFigures {
        match self {
            Self::Allan { name, curves, .. } => {
                let fits: Vec<imu_allan::NoiseFit> =
                    curves.iter().map(imu_allan::fit_noise).collect();
                let per_axis =
                    |f: &dyn Fn(&imu_allan::NoiseFit) -> Option<f64>| -> Option<[f64; 3]> {
                        let v: Vec<f64> = fits.iter().filter_map(f).collect();
                        <[f64; 3]>::try_from(v).ok()
                    };
                crate::device::NoiseFigures {
                    white_noise_density: per_axis(&|f| Some(f.white_noise_density))
                        .unwrap_or([f64::NAN; 3]),
                    random_walk: per_axis(&|f| f.rate_random_walk),
                    bias_instability: per_axis(&|f| {
                        f.minimum_reached.then_some(f.bias_instability)
                    }),
                    source: format!("Allan deviation of {name}"),
                }
            }
            Self::Figures {
                name,
                white_noise_density,
                random_walk,
            } => crate::device::NoiseFigures {
                white_noise_density: *white_noise_density,
                random_walk: Some(*random_walk),
                bias_instability: None,
                source: name.clone(),
            },
        }
    }

    /// What a pose mean's variance is taken from, in words.
    pub fn describe(&self) -> String {
        match self {
            Self::Allan { name, .. } => format!("the Allan variance of {name}"),
            Self::Figures { name, .. } => {
                format!("N^2/tau + K^2 tau/3 from the noise figures of {name}")
            }
        }
    }

    /// The std of one sample taken at `rate_hz` (the calibration recording's rate): the
    /// white noise density `N` times `sqrt(rate_hz)`. `N` is the sensor's, whatever rate
    /// the still recording had; only the per-sample std depends on the rate.
    pub fn sample_std(&self, rate_hz: f64) -> Vector3<f64> {
        match self {
            Self::Allan { curves, .. } => Vector3::from_fn(|a, _| {
                curves
                    .get(a)
                    .map_or(f64::NAN, |c| imu_allan::fit_noise(c).white_noise_density)
                    * rate_hz.sqrt()
            }),
            Self::Figures {
                white_noise_density,
                ..
            } => Vector3::from(*white_noise_density) * rate_hz.sqrt(),
        }
    }

    /// The variance of a pose mean over `tau_s` seconds per axis, and whether `tau_s` lay
    /// beyond the figures' reach (the Allan curve's longest cluster time: its last point
    /// is used).
    pub fn mean_variance(&self, tau_s: f64) -> (Vector3<f64>, bool) {
        match self {
            Self::Allan { curves, .. } => {
                let mut beyond = false;
                let v = Vector3::from_fn(|a, _| {
                    let (d, clamped) = curves
                        .get(a)
                        .map_or((f64::NAN, true), |c| adev_at(c, tau_s));
                    beyond |= clamped;
                    d * d
                });
                (v, beyond)
            }
            Self::Figures {
                white_noise_density: n,
                random_walk: k,
                ..
            } => (
                Vector3::from_fn(|a, _| n[a] * n[a] / tau_s + k[a] * k[a] * tau_s / 3.0),
                false,
            ),
        }
    }
}

/// The Allan deviation of a curve at `tau`, interpolated log-log between its points; the
/// nearest end (and `true`) outside them.
pub(crate) fn adev_at(a: &AllanDeviation, tau: f64) -> (f64, bool) {
    let (t, d) = (&a.tau_s, &a.adev);
    if t.is_empty() {
        return (f64::NAN, true);
    }
    if tau <= t[0] {
        return (d[0], tau < t[0]);
    }
    for i in 1..t.len() {
        if tau <= t[i] {
            let u = (tau.ln() - t[i - 1].ln()) / (t[i].ln() - t[i - 1].ln());
            return ((d[i - 1].ln() * (1.0 - u) + d[i].ln() * u).exp(), false);
        }
    }
    (d[d.len() - 1], true)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// White noise of density `N` recorded still at 100 Hz: one sample at 400 Hz has the
    /// std `N sqrt(400)`, twice a 100 Hz sample's.
    #[test]
    fn sample_std_is_the_density_at_the_calibration_rate() {
        let (density, still_rate) = (2e-3, 100.0);
        let sigma = density * f64::sqrt(still_rate);
        use rand::SeedableRng;
        use rand_distr::{Distribution, Normal};
        let mut rng = rand_chacha::ChaCha12Rng::seed_from_u64(11);
        let draw = Normal::new(0.0, sigma).unwrap();
        let mut normal = move || draw.sample(&mut rng);
        let n = 200_000i64;
        let t: Vec<i64> = (0..n).map(|i| i * 10_000_000).collect();
        let v: Vec<Vector3<f64>> = (0..n)
            .map(|_| Vector3::new(normal(), normal(), 9.8 + normal()))
            .collect();
        let mut log = Log::default();
        log.streams.insert(
            imu_io_oars::StreamKind::Accelerometer,
            imu_io_oars::Stream::new(imu_io_oars::StreamKind::Accelerometer, t, v),
        );
        let noise = NoiseSource::from_still_log("still", &log, SensorKind::Accelerometer).unwrap();
        for rate in [100.0, 400.0] {
            let got = noise.sample_std(rate);
            let want = density * f64::sqrt(rate);
            for a in 0..3 {
                // The white-noise fit of 200,000 samples: a few percent.
                assert!(
                    (got[a] / want - 1.0).abs() < 0.05,
                    "axis {a} at {rate} Hz: {} per sample, want {want}",
                    got[a]
                );
            }
        }
    }

    #[test]
    fn adev_interpolates_log_log() {
        // sigma = 1 / sqrt(tau): at tau = 4 between 1 and 16 the line gives 1/2.
        let a = AllanDeviation {
            tau_s: vec![1.0, 16.0],
            adev: vec![1.0, 0.25],
            terms: vec![10, 1],
        };
        let (d, clamped) = adev_at(&a, 4.0);
        assert!((d - 0.5).abs() < 1e-12 && !clamped);
        assert_eq!(adev_at(&a, 100.0), (0.25, true));
    }
}
