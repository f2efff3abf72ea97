//! Files of the visual-inertial tools: Kalibr's `imu.yaml` (the noise figures of both
//! sensors) and the Kalibr/OpenVINS `kalibr_imu_chain.yaml` (noise figures and intrinsics).
//!
//! Kalibr's IMU reader requires `rostopic`, `update_rate` and the four figures
//! `accelerometer_noise_density` (m/s^2/sqrt(Hz)), `accelerometer_random_walk`
//! (m/s^3/sqrt(Hz)), `gyroscope_noise_density` (rad/s/sqrt(Hz)) and `gyroscope_random_walk`
//! (rad/s^2/sqrt(Hz)), one number per sensor: the worst of the three axes is written.
//! Where a recording shows no random walk (its Allan curve never rises again), the value
//! written is an upper bound at 95 % confidence ([`random_walk_bound`]), marked so in
//! [`SensorNoise::random_walk_is_bound`]: the `+1/2` line `K sqrt(tau/3)` under the curve's
//! upper confidence limits. (The curve's longest cluster time alone rests on about one
//! degree of freedom: its value lies below the true `K` more often than not.) Finite,
//! conservative, never NaN.
//!
//! ```
//! use imu_calibrate::kalibr::KalibrImu;
//! let mut imu = KalibrImu::new("/imu0", 200.0);
//! imu.accelerometer_noise_density = 2.0e-3;
//! imu.accelerometer_random_walk = 3.0e-3;
//! imu.gyroscope_noise_density = 1.7e-4;
//! imu.gyroscope_random_walk = 2.0e-5;
//! let text = imu.to_yaml("example");
//! let back = KalibrImu::from_yaml(&text)?;
//! assert_eq!(back, imu);
//! # Ok::<(), imu_calibrate::CalibrateError>(())
//! ```

use imu_allan::{AllanDeviation, NoiseFit, PowerLawNoise};
use imu_model::nalgebra::Matrix3;
use imu_model::{Calibration, ErrorModel, SensorKind, Units};
use serde::{Deserialize, Serialize};
use serde_saphyr::FlowSeq;

use crate::device::DeviceCalibration;
use crate::{CalibrateError, NoiseSource};

/// The confidence of the random walk written where a recording shows none: the true `K`
/// lies below it with this probability.
pub const RANDOM_WALK_BOUND_CONFIDENCE: f64 = 0.95;

/// An upper bound on the rate random walk `K` of a curve that shows none: true `K` lies
/// below it with probability [`RANDOM_WALK_BOUND_CONFIDENCE`].
///
/// Random walk adds `K^2 tau / 3` to the Allan variance at every cluster time, so each
/// point's upper confidence limit `U_i` bounds `K` by `U_i sqrt(3 / tau_i)`; the bound is the
/// least of these over the curve's `k` points, each limit at confidence
/// `1 - (1 - RANDOM_WALK_BOUND_CONFIDENCE) / k` (Bonferroni: all hold together at
/// [`RANDOM_WALK_BOUND_CONFIDENCE`]), with the fewest degrees of freedom of white, flicker
/// and random walk frequency noise at that point. The longest cluster times rest on one or
/// two degrees of freedom: their values alone bound nothing. `None` for a curve of fewer
/// than two points.
pub fn random_walk_bound(a: &AllanDeviation) -> Option<f64> {
    let k = a.tau_s.len().min(a.adev.len());
    let confidence = 1.0 - (1.0 - RANDOM_WALK_BOUND_CONFIDENCE) / k as f64;
    // A point's bound is at least the line through its own value, so the points are taken
    // in that order and the (costly) chi-square quantiles stop once no point can do better.
    let line = |i: usize| a.adev[i] * (3.0 / a.tau_s[i]).sqrt();
    let mut order: Vec<usize> = (0..k).filter(|&i| line(i).is_finite()).collect();
    order.sort_by(|&i, &j| line(i).total_cmp(&line(j)));
    let mut best: Option<f64> = None;
    for i in order {
        if best.is_some_and(|b| line(i) >= b) {
            break;
        }
        let edf = [
            PowerLawNoise::WhiteFrequency,
            PowerLawNoise::FlickerFrequency,
            PowerLawNoise::RandomWalkFrequency,
        ]
        .into_iter()
        .filter_map(|noise| a.edf(i, noise))
        .filter(|e| *e > 0.0)
        .fold(f64::INFINITY, f64::min);
        let bound = imu_allan::upper_confidence_limit(a.adev[i], edf, confidence)
            * (3.0 / a.tau_s[i]).sqrt();
        if bound.is_finite() && best.is_none_or(|b| bound < b) {
            best = Some(bound);
        }
    }
    best
}

/// One sensor's figures for Kalibr: the worst axis.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub struct SensorNoise {
    /// White-noise density, the largest of the three axes.
    pub white_noise_density: f64,
    /// Random walk, the largest axis that shows one; else the bound.
    pub random_walk: f64,
    /// Whether no axis showed a random walk, so that `random_walk` is an upper bound (at
    /// [`RANDOM_WALK_BOUND_CONFIDENCE`]).
    pub random_walk_is_bound: bool,
}

impl SensorNoise {
    /// Figures given directly (the random walk measured, not a bound).
    pub fn from_figures(white_noise_density: f64, random_walk: f64) -> Self {
        Self {
            white_noise_density,
            random_walk,
            random_walk_is_bound: false,
        }
    }

    /// The worst-axis figures of three axes' Allan curves and their fits.
    pub fn from_curves(curves: &[(AllanDeviation, NoiseFit)]) -> Result<Self, CalibrateError> {
        let worst = |g: &dyn Fn(&NoiseFit) -> Option<f64>| {
            curves
                .iter()
                .filter_map(|c| g(&c.1))
                .filter(|v| v.is_finite())
                .fold(None, |m: Option<f64>, v| Some(m.map_or(v, |m| m.max(v))))
        };
        let n = worst(&|f| Some(f.white_noise_density)).ok_or_else(|| {
            CalibrateError::InvalidInput("no finite white-noise density in the curves".into())
        })?;
        let (k, bound) = match worst(&|f| f.rate_random_walk) {
            Some(k) => (k, false),
            None => (
                curves
                    .iter()
                    .filter_map(|(a, _)| random_walk_bound(a))
                    .fold(0.0, f64::max),
                true,
            ),
        };
        if !(k.is_finite() && k > 0.0) {
            return Err(CalibrateError::InvalidInput(
                "no finite random walk or bound in the curves".into(),
            ));
        }
        Ok(Self {
            white_noise_density: n,
            random_walk: k,
            random_walk_is_bound: bound,
        })
    }
}

/// Kalibr's `imu.yaml`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[non_exhaustive]
pub struct KalibrImu {
    /// The IMU's ROS topic.
    pub rostopic: String,
    /// Its message rate, Hz.
    pub update_rate: f64,
    /// m/s^2/sqrt(Hz).
    pub accelerometer_noise_density: f64,
    /// m/s^3/sqrt(Hz).
    pub accelerometer_random_walk: f64,
    /// rad/s/sqrt(Hz).
    pub gyroscope_noise_density: f64,
    /// rad/s^2/sqrt(Hz).
    pub gyroscope_random_walk: f64,
}

impl KalibrImu {
    /// A file for this topic and rate, with the figures still to be set (zero).
    pub fn new(rostopic: impl Into<String>, update_rate: f64) -> Self {
        Self {
            rostopic: rostopic.into(),
            update_rate,
            accelerometer_noise_density: 0.0,
            accelerometer_random_walk: 0.0,
            gyroscope_noise_density: 0.0,
            gyroscope_random_walk: 0.0,
        }
    }

    /// Sets one sensor's figures.
    pub fn set(&mut self, sensor: SensorKind, noise: &SensorNoise) {
        match sensor {
            SensorKind::Accelerometer => {
                self.accelerometer_noise_density = noise.white_noise_density;
                self.accelerometer_random_walk = noise.random_walk;
            }
            SensorKind::Gyroscope => {
                self.gyroscope_noise_density = noise.white_noise_density;
                self.gyroscope_random_walk = noise.random_walk;
            }
        }
    }

    /// The YAML, with `comment` (one line per `\n`) as `#` lines above it.
    pub fn to_yaml(&self, comment: &str) -> String {
        let body = serde_saphyr::to_string(self)
            .unwrap_or_else(|e| unreachable!("plain numbers and a string serialise: {e}"));
        comment_lines(comment) + &body
    }

    /// Reads an `imu.yaml`; every figure must be positive and finite.
    pub fn from_yaml(text: &str) -> Result<Self, CalibrateError> {
        let k: Self = serde_saphyr::from_str(strip_directive(text))
            .map_err(|e| CalibrateError::Format(format!("not a Kalibr imu.yaml ({e})")))?;
        // What a sensor can have (a navigation-grade unit's density is about 1e-6, a toy's
        // 1e-1; rates from 1e-3 Hz to 1 MHz): beyond it the figures weigh a fit absurdly.
        for (name, v, lo, hi) in [
            ("update_rate", k.update_rate, 1e-3, 1e6),
            (
                "accelerometer_noise_density",
                k.accelerometer_noise_density,
                1e-9,
                10.0,
            ),
            (
                "accelerometer_random_walk",
                k.accelerometer_random_walk,
                1e-12,
                10.0,
            ),
            (
                "gyroscope_noise_density",
                k.gyroscope_noise_density,
                1e-10,
                10.0,
            ),
            (
                "gyroscope_random_walk",
                k.gyroscope_random_walk,
                1e-13,
                10.0,
            ),
        ] {
            if !(v > 0.0 && v.is_finite()) {
                return Err(CalibrateError::Format(format!(
                    "`{name}` is {v}: Kalibr's figures must be positive and finite"
                )));
            }
            if !(lo..=hi).contains(&v) {
                return Err(CalibrateError::Format(format!(
                    "`{name}` is {v:e}: no sensor has such a figure ({lo:e} to {hi:e} in SI units)"
                )));
            }
        }
        Ok(k)
    }

    /// The figures of a noise file, as `NoiseSource::read` takes it: a Kalibr `imu.yaml`
    /// (named `.yaml` or `.yml`), else a still recording of both sensors read with
    /// `settings` (each sensor's worst axis of its Allan deviation, [`crate::still::kalibr_file`]),
    /// its readings in raw counts corrected by `calibration` (Kalibr's figures are SI).
    pub fn from_noise_file(
        path: impl AsRef<std::path::Path>,
        settings: &crate::ReadSettings,
        calibration: Option<&DeviceCalibration>,
    ) -> Result<Self, CalibrateError> {
        let path = path.as_ref();
        if let Some(imu) = Self::read_if_yaml(path)? {
            return Ok(imu);
        }
        let still = crate::still::StillRecording::read(path, settings, calibration, None)?;
        let (imu, _) = still.kalibr_file(crate::still::Taus::Octave, None, None, None)?;
        Ok(imu)
    }

    /// The file read as Kalibr's `imu.yaml` when it is named `.yaml` or `.yml`; `None` for
    /// any other name (a still recording).
    pub(crate) fn read_if_yaml(path: &std::path::Path) -> Result<Option<Self>, CalibrateError> {
        let yaml = path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("yaml") || e.eq_ignore_ascii_case("yml"));
        if !yaml {
            return Ok(None);
        }
        let text = std::fs::read_to_string(path)
            .map_err(|e| CalibrateError::file(path, format!("cannot read it ({e})")))?;
        Self::from_yaml(&text)
            .map(Some)
            .map_err(|e| CalibrateError::file(path, e.to_string()))
    }

    /// A sensor's figures as the weights of a calibration (the same on every axis).
    pub fn noise_source(&self, sensor: SensorKind, name: &str) -> NoiseSource {
        let (n, k) = match sensor {
            SensorKind::Accelerometer => (
                self.accelerometer_noise_density,
                self.accelerometer_random_walk,
            ),
            SensorKind::Gyroscope => (self.gyroscope_noise_density, self.gyroscope_random_walk),
        };
        NoiseSource::from_figures(name, [n; 3], [k; 3])
    }
}

/// `#` lines for a comment.
fn comment_lines(comment: &str) -> String {
    comment
        .lines()
        .map(|l| format!("# {l}\n"))
        .collect::<String>()
}

/// Drops OpenCV's `%YAML:1.0` first line, which YAML 1.1/1.2 readers refuse.
fn strip_directive(text: &str) -> &str {
    let t = text.trim_start_matches('\u{feff}');
    match t.strip_prefix("%YAML") {
        Some(rest) => rest.split_once('\n').map_or("", |(_, r)| r),
        None => t,
    }
}

/// The intrinsic model OpenVINS reads from `kalibr_imu_chain.yaml`.
///
/// OpenVINS models a reading as `a_m = T_a R_IMUtoACC a + b_a` and
/// `w_m = T_w R_IMUtoGYRO w + T_g a + b_g` (and corrects with `D = T^-1`); with our
/// `raw = M true + B` that is `T R = M`. Its `kalibr` model takes `T` lower-triangular,
/// the gauge of our 9-parameter model, where `R = I` and `T = M` exactly. A 12-parameter
/// `M` is split as `M = T R` with `T` lower-triangular (positive diagonal) and `R` a
/// rotation (an LQ factorisation). Biases are not part of the file (OpenVINS estimates them
/// online from zero); they are written as comments. `a` in `T_g a` is the true specific
/// force in the IMU frame, `R^T T_a^-1 (a_m - b_a) = M_a^-1 (a_m - b_a)`, the corrected
/// accelerometer's reading here: `T_g` is the gyroscope's g-sensitivity `G` as it is.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[non_exhaustive]
pub struct OpenVinsImu {
    /// The body-to-IMU transform (identity).
    #[serde(rename = "T_i_b")]
    pub t_i_b: FlowSeq<[[f64; 4]; 4]>,
    /// m/s^2/sqrt(Hz).
    pub accelerometer_noise_density: f64,
    /// m/s^3/sqrt(Hz).
    pub accelerometer_random_walk: f64,
    /// rad/s/sqrt(Hz).
    pub gyroscope_noise_density: f64,
    /// rad/s^2/sqrt(Hz).
    pub gyroscope_random_walk: f64,
    /// The topic.
    pub rostopic: String,
    /// Time offset, s.
    pub time_offset: f64,
    /// Rate, Hz.
    pub update_rate: f64,
    /// `kalibr` (lower-triangular `T`).
    pub model: String,
    /// `T_w`.
    #[serde(rename = "Tw")]
    pub tw: FlowSeq<[[f64; 3]; 3]>,
    /// `R_IMUtoGYRO`.
    #[serde(rename = "R_IMUtoGYRO")]
    pub r_imu_to_gyro: FlowSeq<[[f64; 3]; 3]>,
    /// `T_a`.
    #[serde(rename = "Ta")]
    pub ta: FlowSeq<[[f64; 3]; 3]>,
    /// `R_IMUtoACC`.
    #[serde(rename = "R_IMUtoACC")]
    pub r_imu_to_acc: FlowSeq<[[f64; 3]; 3]>,
    /// `T_g`, the g-sensitivity (zero where not estimated).
    #[serde(rename = "Tg")]
    pub tg: FlowSeq<[[f64; 3]; 3]>,
}

/// The `kalibr_imu_chain.yaml` file: `imu0`. Its matrices are written in flow style
/// (`Ta: [[...], [...], [...]]`): OpenCV's YAML reader, which OpenVINS uses, refuses a
/// block sequence at its key's indentation.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[non_exhaustive]
pub struct OpenVinsChain {
    /// The one IMU.
    pub imu0: OpenVinsImu,
}

fn rows(m: &Matrix3<f64>) -> [[f64; 3]; 3] {
    [0, 1, 2].map(|r| [0, 1, 2].map(|c| m[(r, c)]))
}

fn matrix(r: &[[f64; 3]; 3]) -> Matrix3<f64> {
    Matrix3::from_fn(|i, j| r[i][j])
}

/// `M = T R`, `T` lower-triangular with a positive diagonal, `R` a rotation: from the QR
/// factorisation `M^T = Q U`, `T = U^T`, `R = Q^T` (signs moved so that `diag(T) > 0`).
pub fn lower_times_rotation(
    m: &Matrix3<f64>,
) -> Result<(Matrix3<f64>, Matrix3<f64>), CalibrateError> {
    let det = m.determinant();
    if det.is_nan() || det <= 0.0 {
        return Err(CalibrateError::Format(format!(
            "M has determinant {:.3e}: not a scale times a rotation (axes mirrored?)",
            m.determinant()
        )));
    }
    let qr = m.transpose().qr();
    let (q, u) = (qr.q(), qr.r());
    let s = Matrix3::from_diagonal(&u.diagonal().map(|d| if d < 0.0 { -1.0 } else { 1.0 }));
    // M^T = (Q S)(S U), S^2 = I.
    let t = (s * u).transpose();
    let r = (q * s).transpose();
    Ok((t, r))
}

impl OpenVinsChain {
    /// The chain file for a device's calibration and noise figures.
    pub fn from_device(
        device: &DeviceCalibration,
        imu: &KalibrImu,
    ) -> Result<Self, CalibrateError> {
        let part = |sensor: SensorKind| -> Result<(Matrix3<f64>, Matrix3<f64>), CalibrateError> {
            match device.sensor(sensor) {
                None => Ok((Matrix3::identity(), Matrix3::identity())),
                Some(_) => {
                    let c = device.sensor_calibration(sensor)?;
                    if c.units == Units::Counts {
                        return Err(CalibrateError::Format(format!(
                            "the {sensor} calibration is in raw counts; OpenVINS needs a calibration of SI readings"
                        )));
                    }
                    if c.model == ErrorModel::TwelveParam {
                        lower_times_rotation(&c.calibration.m)
                    } else {
                        Ok((c.calibration.m, Matrix3::identity()))
                    }
                }
            }
        };
        let (ta, ra) = part(SensorKind::Accelerometer)?;
        let (tw, rw) = part(SensorKind::Gyroscope)?;
        let tg = match device.sensor(SensorKind::Gyroscope) {
            Some(_) => device
                .sensor_calibration(SensorKind::Gyroscope)?
                .g_sensitivity
                .unwrap_or_else(Matrix3::zeros),
            None => Matrix3::zeros(),
        };
        let mut t_i_b = [[0.0; 4]; 4];
        for (i, row) in t_i_b.iter_mut().enumerate() {
            row[i] = 1.0;
        }
        Ok(Self {
            imu0: OpenVinsImu {
                t_i_b: FlowSeq(t_i_b),
                accelerometer_noise_density: imu.accelerometer_noise_density,
                accelerometer_random_walk: imu.accelerometer_random_walk,
                gyroscope_noise_density: imu.gyroscope_noise_density,
                gyroscope_random_walk: imu.gyroscope_random_walk,
                rostopic: imu.rostopic.clone(),
                time_offset: 0.0,
                update_rate: imu.update_rate,
                model: "kalibr".into(),
                tw: FlowSeq(rows(&tw)),
                r_imu_to_gyro: FlowSeq(rows(&rw)),
                ta: FlowSeq(rows(&ta)),
                r_imu_to_acc: FlowSeq(rows(&ra)),
                tg: FlowSeq(rows(&tg)),
            },
        })
    }

    /// The file as OpenVINS reads it (OpenCV's `%YAML:1.0` first), with `comment` lines.
    pub fn to_yaml(&self, comment: &str) -> String {
        let body = serde_saphyr::to_string(self)
            .unwrap_or_else(|e| unreachable!("numbers and strings serialise: {e}"));
        let mut s = format!("%YAML:1.0\n{}{body}", comment_lines(comment));
        if !s.ends_with('\n') {
            s.push('\n');
        }
        s
    }

    /// Reads the file.
    pub fn from_yaml(text: &str) -> Result<Self, CalibrateError> {
        serde_saphyr::from_str(strip_directive(text))
            .map_err(|e| CalibrateError::Format(format!("not a kalibr_imu_chain.yaml ({e})")))
    }

    /// The calibration of a sensor the file describes, with the given biases (the file
    /// has none): `M = T R`.
    pub fn calibration(&self, sensor: SensorKind, bias: [f64; 3]) -> Calibration {
        let (t, r) = match sensor {
            SensorKind::Accelerometer => (&self.imu0.ta.0, &self.imu0.r_imu_to_acc.0),
            SensorKind::Gyroscope => (&self.imu0.tw.0, &self.imu0.r_imu_to_gyro.0),
        };
        Calibration {
            m: matrix(t) * matrix(r),
            b: bias.into(),
        }
    }
}
