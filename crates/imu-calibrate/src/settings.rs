//! What a calibration is asked to do: the settings that, with the recording, determine the
//! report (and are written into it).

use imu_lsq::{InputKind, Method, Robust};
use imu_model::{ErrorModel, GyroModel, SensorKind};
use imu_wavelet::{DenoiseOptions, Mode, ThresholdRule, Wavelet};
use serde::{Deserialize, Serialize};

use crate::CalibrateError;

/// Local gravity for the accelerometer's reference magnitude.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
#[non_exhaustive]
pub enum Gravity {
    /// WGS84 normal gravity at the site of the recording's location fixes (with
    /// [`Settings::height_m`] where they carry none), else at [`Settings::latitude_deg`],
    /// else standard gravity with a warning.
    #[default]
    Auto,
    /// A value in m/s^2 (e.g. from a gravity survey).
    Given(f64),
}

/// Robust weights against taps and bursts within poses (and outlying poses, MP).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
#[non_exhaustive]
pub enum RobustWeights {
    /// Ordinary least squares.
    #[default]
    None,
    /// Huber's weights (k = 2.5): bounded influence.
    Huber,
    /// Tukey's biweight (c = 4.685): redescending, removes outlying samples.
    Tukey,
}

impl RobustWeights {
    /// The names the settings take: `none`, `huber`, `tukey`.
    pub const NAMES: [&'static str; 3] = ["none", "huber", "tukey"];

    /// The estimators' setting.
    pub fn robust(self) -> Robust {
        match self {
            Self::None => Robust::None,
            Self::Huber => Robust::HUBER,
            Self::Tukey => Robust::TUKEY,
        }
    }
}

impl std::str::FromStr for RobustWeights {
    type Err = CalibrateError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.trim().to_ascii_lowercase().as_str() {
            "none" => Ok(Self::None),
            "huber" => Ok(Self::Huber),
            "tukey" => Ok(Self::Tukey),
            o => Err(CalibrateError::InvalidInput(format!(
                "robust weights `{o}`: give none, huber or tukey"
            ))),
        }
    }
}

impl std::fmt::Display for RobustWeights {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Self::None => "none",
            Self::Huber => "huber",
            Self::Tukey => "tukey",
        })
    }
}

/// The methods a name selects, as both front ends take it: `sps`, `rls`, `mp`,
/// `rotations`, `turns`, or `all` (SPS, RLS and MP, the study's three).
///
/// ```
/// use imu_calibrate::{methods_named, Method};
/// assert_eq!(methods_named("all").unwrap(), Method::ALL);
/// assert_eq!(methods_named("MP").unwrap(), [Method::Mp]);
/// let e = methods_named("mpp").unwrap_err().to_string();
/// assert!(e.contains("turns or all"), "{e}");
/// ```
pub fn methods_named(name: &str) -> Result<Vec<Method>, CalibrateError> {
    if name.trim().eq_ignore_ascii_case("all") {
        return Ok(Method::ALL.to_vec());
    }
    name.parse::<Method>().map(|m| vec![m]).map_err(|_| {
        CalibrateError::InvalidInput(format!(
            "unknown method `{name}`; use sps, rls, mp, rotations, turns or all"
        ))
    })
}

/// The inputs a name selects: `rd`, `md`, `dd`, or `all` (RD, DD and MD).
///
/// ```
/// use imu_calibrate::{inputs_named, InputKind};
/// assert_eq!(inputs_named("all").unwrap(), InputKind::ALL);
/// let e = inputs_named("xx").unwrap_err().to_string();
/// assert!(e.contains("dd or all"), "{e}");
/// ```
pub fn inputs_named(name: &str) -> Result<Vec<InputKind>, CalibrateError> {
    if name.trim().eq_ignore_ascii_case("all") {
        return Ok(InputKind::ALL.to_vec());
    }
    name.parse::<InputKind>().map(|i| vec![i]).map_err(|_| {
        CalibrateError::InvalidInput(format!("unknown input `{name}`; use rd, md, dd or all"))
    })
}

/// Where the rotation method takes the gyroscope's bias from.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
#[non_exhaustive]
pub enum GyroBiasSource {
    /// The bias-only multi-position fit on pose means (Earth rate removed).
    #[default]
    Mp,
    /// The first static segment's mean (as imu_tk does; it holds that pose's Earth rate).
    First,
}

/// The wavelet denoising of the DD input, by PyWavelets' names.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[non_exhaustive]
pub struct DenoiseSettings {
    /// Wavelet (haar, db1-db20, sym2-sym20, coif1-coif5, bior1.1-bior6.8, rbio1.1-rbio6.8).
    pub wavelet: String,
    /// Signal-extension mode (`symmetric`, `periodization`, ...).
    pub mode: String,
    /// Decomposition level (default: the maximum for the length, at most 6).
    pub level: Option<usize>,
    /// `soft`, `hard` or `garrote`.
    pub threshold: String,
}

impl Default for DenoiseSettings {
    fn default() -> Self {
        Self {
            wavelet: "db4".into(),
            mode: "symmetric".into(),
            level: None,
            threshold: "soft".into(),
        }
    }
}

impl DenoiseSettings {
    /// The wavelet crate's options; an unknown name is an error that lists the known ones.
    ///
    /// ```
    /// let mut d = imu_calibrate::DenoiseSettings::default();
    /// assert!(d.options().is_ok());
    /// d.threshold = "medium".into();
    /// assert!(d.options().is_err());
    /// ```
    pub fn options(&self) -> Result<DenoiseOptions, CalibrateError> {
        let rule = match self.threshold.as_str() {
            "soft" => ThresholdRule::Soft,
            "hard" => ThresholdRule::Hard,
            "garrote" => ThresholdRule::Garrote,
            other => {
                return Err(CalibrateError::InvalidInput(format!(
                    "threshold `{other}`: give soft, hard or garrote"
                )));
            }
        };
        if let Some(l) = self.level
            && !(1..=32).contains(&l)
        {
            return Err(CalibrateError::InvalidInput(format!(
                "denoising level {l}: give 1 to 32"
            )));
        }
        Ok(DenoiseOptions {
            wavelet: Wavelet::from_name(&self.wavelet)?,
            mode: self.mode.parse::<Mode>()?,
            level: self.level,
            rule,
            per_level_sigma: false,
            threads: 0,
        })
    }
}

/// What to calibrate and how: everything besides the recording that determines the report.
///
/// ```
/// use imu_calibrate::{InputKind, Method, SensorKind, Settings};
/// let mut s = Settings::new(SensorKind::Accelerometer);
/// s.methods = vec![Method::Sps, Method::Mp];
/// s.inputs = vec![InputKind::Mean];
/// assert_eq!(s.model(), imu_calibrate::ErrorModel::NineParam);
/// assert!(s.validate().is_ok());
/// s.height_m = Some(20_000.0);
/// assert!(s.validate().is_err());
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[non_exhaustive]
pub struct Settings {
    /// The sensor to calibrate.
    pub sensor: SensorKind,
    /// The methods, each run on every input (in this order in the report).
    pub methods: Vec<Method>,
    /// The inputs: RD (every sample), MD (pose means), DD (denoised samples).
    pub inputs: Vec<InputKind>,
    /// The error model; `None`: the sensor's default (9 parameters for the accelerometer,
    /// bias only for the gyroscope; 12 for the rotation method).
    pub error_model: Option<ErrorModel>,
    /// Local gravity (the accelerometer's reference).
    pub gravity: Gravity,
    /// Height of the site above the WGS84 ellipsoid, m, where the location fixes carry none.
    pub height_m: Option<f64>,
    /// Latitude of the site, degrees, where the recording has no location fixes.
    pub latitude_deg: Option<f64>,
    /// RD: the std of one sample per axis in the readings' units; the weights become
    /// absolute (sigma0 near 1 when the model fits).
    pub sample_noise: Option<[f64; 3]>,
    /// Robust weights.
    pub robust: RobustWeights,
    /// The wavelet denoising of DD.
    pub denoise: DenoiseSettings,
    /// The rotation method: start value of the gyroscope scale (1 for rad/s; the nominal
    /// counts per rad/s for raw counts).
    pub gyro_scale_guess: f64,
    /// The rotation method: where the gyroscope bias comes from.
    pub gyro_bias: GyroBiasSource,
    /// The gyroscope's still model: the bias alone, or with its g-sensitivity `G`
    /// (`l = M w + G a + B`). Either way the report carries the F-test of `G` where five or
    /// more poses allow it.
    #[serde(default)]
    pub gyro_model: GyroModel,
    /// Threads for the fits and within one MP fit, and for reading a long text log where
    /// [`crate::ReadSettings::threads`] does not say (default: the available cores). The
    /// results do not depend on it; not written into the report.
    #[serde(skip)]
    pub threads: Option<usize>,
}

impl Settings {
    /// The methods and inputs of a selection by name ([`methods_named`], [`inputs_named`]);
    /// the rotation method runs on the raw samples whatever the input.
    pub fn select(&mut self, methods: &str, inputs: &str) -> Result<(), CalibrateError> {
        self.methods = methods_named(methods)?;
        self.inputs = if let [m] = self.methods[..]
            && m.from_motions()
        {
            vec![InputKind::Raw]
        } else {
            inputs_named(inputs)?
        };
        Ok(())
    }

    /// MP on pose means with the sensor's default model, gravity from the recording.
    pub fn new(sensor: SensorKind) -> Self {
        Self {
            sensor,
            methods: vec![Method::Mp],
            inputs: vec![InputKind::Mean],
            error_model: None,
            gravity: Gravity::Auto,
            height_m: None,
            latitude_deg: None,
            sample_noise: None,
            robust: RobustWeights::None,
            denoise: DenoiseSettings::default(),
            gyro_scale_guess: 1.0,
            gyro_bias: GyroBiasSource::Mp,
            gyro_model: GyroModel::Bias,
            threads: None,
        }
    }

    /// Every method (SPS, RLS, MP) on every input (RD, DD, MD), as the study's tables.
    pub fn all(sensor: SensorKind) -> Self {
        Self {
            methods: Method::ALL.to_vec(),
            inputs: InputKind::ALL.to_vec(),
            ..Self::new(sensor)
        }
    }

    /// The error model that will be estimated.
    pub fn model(&self) -> ErrorModel {
        match self.error_model {
            Some(m) => m,
            None if matches!(self.methods[..], [m] if m.from_motions()) => ErrorModel::TwelveParam,
            None => self.sensor.default_model(),
        }
    }

    /// Checks every value's range; the message names the setting and its range.
    pub fn validate(&self) -> Result<(), CalibrateError> {
        let bad = |s: String| Err(CalibrateError::InvalidInput(s));
        if self.methods.is_empty() || self.inputs.is_empty() {
            return bad("give at least one method and one input".into());
        }
        if self.methods.iter().any(|m| m.from_motions()) && self.methods.len() > 1 {
            return bad("the rotation and turn methods run on their own: give one alone".into());
        }
        if let Gravity::Given(g) = self.gravity
            && !(g > 0.0 && g <= 100.0)
        {
            return bad(format!(
                "gravity {g} m/s^2 is out of range: give a value above 0 and at most 100"
            ));
        }
        if let Some(h) = self.height_m
            && !(-500.0..=9000.0).contains(&h)
        {
            return bad(format!(
                "height {h} m is out of range: give a value from -500 to 9000"
            ));
        }
        if let Some(l) = self.latitude_deg
            && !(-90.0..=90.0).contains(&l)
        {
            return bad(format!(
                "latitude {l} deg is out of range: give a value from -90 to 90"
            ));
        }
        if let Some(s) = self.sample_noise
            && !s.iter().all(|v| *v > 0.0 && *v <= 1e9)
        {
            return bad(format!(
                "sample noise {s:?}: every axis must be above 0 and at most 1e9"
            ));
        }
        let g = self.gyro_scale_guess;
        if !(g.abs() >= 1e-6 && g.abs() <= 1e9) {
            return bad(format!(
                "gyroscope scale guess {g}: its magnitude must be 1e-6 to 1e9"
            ));
        }
        self.denoise.options()?;
        Ok(())
    }
}
