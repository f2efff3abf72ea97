//! Thresholding rules and wavelet denoising (method.md section 4).

use std::fmt;
use std::str::FromStr;

use imu_model::nalgebra::Vector3;

use crate::{Mode, Wavelet, WaveletError, dwt_max_level};

/// `median(|d|) / 0.6744897501960817` estimates the noise std from the finest details
/// (0.6744897501960817 is the 0.75 quantile of the standard normal).
pub const MAD_NORMAL: f64 = 0.674_489_750_196_081_7;

/// How coefficients below the threshold are treated (`pywt.threshold` modes).
///
/// ```
/// use imu_wavelet::ThresholdRule;
/// assert_eq!(ThresholdRule::Soft.apply(3.0, 1.0), 2.0);
/// assert_eq!(ThresholdRule::Hard.apply(1.0, 1.0), 1.0);   // |x| = t is kept
/// assert_eq!(ThresholdRule::Hard.apply(0.99, 1.0), 0.0);
/// assert_eq!(ThresholdRule::Garrote.apply(2.0, 1.0), 1.5); // x - t^2 / x
/// ```
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum ThresholdRule {
    /// `sign(x) max(|x| - t, 0)`.
    #[default]
    Soft,
    /// `x` where `|x| >= t`, else 0.
    Hard,
    /// Non-negative garrote: `x (1 - t^2 / x^2)` where `|x| > t`, else 0.
    Garrote,
}

impl ThresholdRule {
    /// The rule's name (`soft`, `hard`, `garrote`).
    pub const fn name(self) -> &'static str {
        match self {
            Self::Soft => "soft",
            Self::Hard => "hard",
            Self::Garrote => "garrote",
        }
    }

    /// Applies the rule with threshold `t` to one coefficient.
    #[inline]
    pub fn apply(self, x: f64, t: f64) -> f64 {
        let m = x.abs();
        match self {
            Self::Soft => {
                if m > t {
                    x * (1.0 - t / m)
                } else {
                    0.0
                }
            }
            Self::Hard => {
                if m >= t {
                    x
                } else {
                    0.0
                }
            }
            Self::Garrote => {
                if m > t {
                    x * (1.0 - (t * t) / (m * m))
                } else {
                    0.0
                }
            }
        }
    }
}

impl fmt::Display for ThresholdRule {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for ThresholdRule {
    type Err = WaveletError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.trim().to_ascii_lowercase().as_str() {
            "soft" => Ok(Self::Soft),
            "hard" => Ok(Self::Hard),
            "garrote" | "garotte" => Ok(Self::Garrote),
            _ => Err(WaveletError::UnknownThreshold(s.to_string())),
        }
    }
}

/// The names a command line takes: `soft`, `hard`, `garrote`.
#[cfg(feature = "clap")]
impl clap::ValueEnum for ThresholdRule {
    fn value_variants<'a>() -> &'a [Self] {
        &[Self::Soft, Self::Hard, Self::Garrote]
    }

    fn to_possible_value(&self) -> Option<clap::builder::PossibleValue> {
        use clap::builder::PossibleValue;
        Some(match self {
            Self::Soft => PossibleValue::new("soft").help("Soft thresholding"),
            Self::Hard => PossibleValue::new("hard").help("Hard thresholding"),
            Self::Garrote => PossibleValue::new("garrote").help("Non-negative garrote"),
        })
    }
}

/// The level `denoise` uses when none is given: the maximum for the length, capped here.
pub const DEFAULT_MAX_LEVEL: usize = 6;

/// Options of [`denoise`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DenoiseOptions {
    /// The wavelet (default db4).
    pub wavelet: Wavelet,
    /// Extension mode (default symmetric).
    pub mode: Mode,
    /// Decomposition level; `None`: `min(dwt_max_level, DEFAULT_MAX_LEVEL)`.
    pub level: Option<usize>,
    /// Threshold rule (default soft).
    pub rule: ThresholdRule,
    /// Estimate sigma on every detail level from that level's own coefficients, instead of
    /// once from the finest.
    pub per_level_sigma: bool,
    /// Threads for the long transform steps (from [`crate::PARALLEL_MIN_LEN`] outputs on):
    /// 0 means the available cores. The output does not depend on it, to the last bit.
    pub threads: usize,
}

impl Default for DenoiseOptions {
    fn default() -> Self {
        Self {
            wavelet: Wavelet::from_name("db4").unwrap_or_else(|_| unreachable!("db4 is generated")),
            mode: Mode::Symmetric,
            level: None,
            rule: ThresholdRule::Soft,
            per_level_sigma: false,
            threads: 0,
        }
    }
}

/// What a denoising did.
#[derive(Clone, Debug, PartialEq)]
pub struct DenoiseReport {
    /// Levels decomposed.
    pub level: usize,
    /// Noise std estimate per detail level, finest (level 1) first.
    pub sigma: Vec<f64>,
    /// Threshold applied per detail level, finest first.
    pub thresholds: Vec<f64>,
}

/// Median of `|v|` (the mean of the two middle values for an even count, as numpy).
#[cfg(test)]
fn median_abs(v: &[f64]) -> f64 {
    median_abs_in(v, &mut Vec::new())
}

/// [`median_abs`] with `scratch` as the working copy (a buffer already in memory costs no
/// page faults).
fn median_abs_in(v: &[f64], scratch: &mut Vec<f64>) -> f64 {
    scratch.clear();
    scratch.extend(v.iter().map(|x| x.abs()));
    let a = scratch;
    let n = a.len();
    if n == 0 {
        return 0.0;
    }
    let k = n / 2;
    let (lower, mid, _) = a.select_nth_unstable_by(k, f64::total_cmp);
    let mid = *mid;
    if n % 2 == 1 {
        mid
    } else {
        let below = lower.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        0.5 * (below + mid)
    }
}

/// Wavelet denoising with the universal threshold:
/// decompose, estimate `sigma = median(|d1|) / 0.6744897501960817` from the finest details, threshold
/// every detail level with `t = sigma sqrt(2 ln N)`, keep the approximation, reconstruct to
/// the input length.
///
/// ```
/// use imu_wavelet::{denoise, DenoiseOptions};
/// // A slow sine with alternating +-0.1 "noise".
/// let x: Vec<f64> = (0..512).map(|i| (i as f64 / 80.0).sin() + if i % 2 == 0 { 0.1 } else { -0.1 }).collect();
/// let (y, report) = denoise(&x, &DenoiseOptions::default()).unwrap();
/// assert_eq!(y.len(), 512);
/// assert_eq!(report.level, 6);
/// let err: f64 = y.iter().enumerate().map(|(i, v)| (v - (i as f64 / 80.0).sin()).powi(2)).sum::<f64>() / 512.0;
/// assert!(err.sqrt() < 0.05);
/// ```
pub fn denoise(
    x: &[f64],
    opts: &DenoiseOptions,
) -> Result<(Vec<f64>, DenoiseReport), WaveletError> {
    let mut y = Vec::new();
    let report = Denoiser::new().denoise_into(x, opts, &mut y)?;
    Ok((y, report))
}

/// [`denoise`] that keeps its working memory from one call to the next: the details and
/// the two approximation buffers of one signal serve the next, and the output goes into a
/// buffer the caller keeps. Denoising many signals (the axes of a stream, one long
/// recording after another) then asks the system for fresh memory once, where each call
/// of [`denoise`] has its pages mapped and zeroed anew (on a virtual machine that can cost
/// more than the transform). The output is bitwise that of [`denoise`].
///
/// ```
/// use imu_wavelet::{denoise, DenoiseOptions, Denoiser};
/// let opts = DenoiseOptions::default();
/// let mut denoiser = Denoiser::new();
/// let mut y = Vec::new();
/// for axis in 0..3 {
///     let x: Vec<f64> = (0..4096).map(|i| axis as f64 + ((i * 7919 % 31) as f64 / 15.0 - 1.0) * 0.01).collect();
///     let report = denoiser.denoise_into(&x, &opts, &mut y)?;
///     let (fresh, fresh_report) = denoise(&x, &opts)?;
///     assert_eq!(y, fresh);
///     assert_eq!(report, fresh_report);
/// }
/// # Ok::<(), imu_wavelet::WaveletError>(())
/// ```
#[derive(Clone, Debug, Default)]
pub struct Denoiser {
    details: Vec<Vec<f64>>,
    a: Vec<f64>,
    spare: Vec<f64>,
}

impl Denoiser {
    /// A denoiser with no memory yet.
    pub fn new() -> Self {
        Self::default()
    }

    /// Denoises `x` as [`denoise`] does, writing the output into `y` (cleared first).
    pub fn denoise_into(
        &mut self,
        x: &[f64],
        opts: &DenoiseOptions,
        y: &mut Vec<f64>,
    ) -> Result<DenoiseReport, WaveletError> {
        let Self { details, a, spare } = self;
        let level = decompose(x, opts, details, a, spare)?;
        reconstruct(x.len(), level, opts, details, a, spare, y)
    }

    /// Denoises `x` as [`denoise`] does, the output in `x`'s own memory (the signal is
    /// not needed once decomposed): one buffer of the signal's length fewer than
    /// [`Denoiser::denoise_into`] with a buffer of its own. On an error `x` is as it was.
    ///
    /// ```
    /// use imu_wavelet::{denoise, DenoiseOptions, Denoiser};
    /// let x: Vec<f64> = (0..512).map(|i| (i as f64 * 0.05).sin() + if i % 2 == 0 { 0.02 } else { -0.02 }).collect();
    /// let (y, _) = denoise(&x, &DenoiseOptions::default())?;
    /// let mut z = x.clone();
    /// Denoiser::new().denoise_in_place(&mut z, &DenoiseOptions::default())?;
    /// assert_eq!(z, y);
    /// # Ok::<(), imu_wavelet::WaveletError>(())
    /// ```
    pub fn denoise_in_place(
        &mut self,
        x: &mut Vec<f64>,
        opts: &DenoiseOptions,
    ) -> Result<DenoiseReport, WaveletError> {
        let Self { details, a, spare } = self;
        let level = decompose(x, opts, details, a, spare)?;
        reconstruct(x.len(), level, opts, details, a, spare, x)
    }
}

/// The decomposition of [`Denoiser::denoise_into`] on its buffers: the checks, then the
/// details finest first in `details` and the last approximation in `a`. Returns the level.
fn decompose(
    x: &[f64],
    opts: &DenoiseOptions,
    details: &mut Vec<Vec<f64>>,
    a: &mut Vec<f64>,
    spare: &mut Vec<f64>,
) -> Result<usize, WaveletError> {
    if x.is_empty() {
        return Err(WaveletError::Empty);
    }
    let max = dwt_max_level(x.len(), opts.wavelet.filter_len());
    let level = match opts.level {
        Some(0) => return Err(WaveletError::ZeroLevel),
        Some(l) => l,
        None => max.min(DEFAULT_MAX_LEVEL),
    };
    if max == 0 {
        return Err(WaveletError::TooShortToDenoise {
            len: x.len(),
            wavelet: opts.wavelet.name(),
            filter_len: opts.wavelet.filter_len(),
            min_len: 2 * opts.wavelet.filter_len().saturating_sub(1).max(1),
        });
    }
    crate::transform::check_signal(x, opts.mode)?;
    if level > max {
        return Err(WaveletError::LevelTooHigh {
            level,
            max,
            len: x.len(),
            wavelet: opts.wavelet.name(),
            filter_len: opts.wavelet.filter_len(),
        });
    }
    let (w, mode, threads) = (&opts.wavelet, opts.mode, opts.threads);
    // Decomposition (as `wavedec`), details finest first; two approximation buffers
    // ping-pong, and are reused below for the median and the reconstruction, so that the
    // only fresh memory is the details and the output.
    details.resize_with(level, Vec::new);
    for (lvl, d) in details.iter_mut().enumerate() {
        let src: &[f64] = if lvl == 0 { x } else { a };
        crate::transform::dwt_into(src, w, mode, spare, d, threads);
        std::mem::swap(a, spare);
    }
    Ok(level)
}

/// The thresholding and the reconstruction of [`Denoiser::denoise_into`], from what
/// [`decompose`] left in the buffers, for a signal of `len` samples; the output in `y`.
fn reconstruct(
    len: usize,
    level: usize,
    opts: &DenoiseOptions,
    details: &mut [Vec<f64>],
    a: &mut Vec<f64>,
    spare: &mut Vec<f64>,
    y: &mut Vec<f64>,
) -> Result<DenoiseReport, WaveletError> {
    let (w, mode, threads) = (&opts.wavelet, opts.mode, opts.threads);
    // The larger buffer (the first level's approximation, as long as the finest details)
    // serves as the median's scratch and holds the last approximation of the
    // reconstruction; the approximation itself (x.len() / 2^level) moves where needed.
    let move_approximation = |a: &mut Vec<f64>, spare: &mut Vec<f64>| {
        spare.clear();
        spare.extend_from_slice(a);
        std::mem::swap(a, spare);
    };
    if spare.capacity() < a.capacity() {
        move_approximation(a, spare);
    }
    let n = len as f64;
    let factor = (2.0 * n.ln()).sqrt();
    let finest = details
        .first()
        .map(|d| median_abs_in(d, spare) / MAD_NORMAL)
        .unwrap_or(0.0);
    let mut sigma = Vec::with_capacity(level);
    let mut thresholds = Vec::with_capacity(level);
    for d in details.iter_mut() {
        let s = if opts.per_level_sigma {
            median_abs_in(d, spare) / MAD_NORMAL
        } else {
            finest
        };
        let t = s * factor;
        for c in d.iter_mut() {
            *c = opts.rule.apply(*c, t);
        }
        sigma.push(s);
        thresholds.push(t);
    }
    // Reconstruction (as `waverec`), deepest first; the last step writes the output. The
    // intermediate steps alternate between the two buffers starting with `spare`; the last
    // of them (level - 1 steps) must land in the larger one.
    if level.is_multiple_of(2) != (spare.capacity() >= a.capacity()) {
        move_approximation(a, spare);
    }
    for (i, d) in details.iter().enumerate().rev() {
        // pywt.waverec: an approximation one longer than the next detail is trimmed.
        if a.len() == d.len() + 1 {
            a.pop();
        } else if a.len() != d.len() {
            return Err(WaveletError::CoefficientShape(format!(
                "approximation of {} coefficients does not fit detail of {}",
                a.len(),
                d.len()
            )));
        }
        if i == 0 {
            crate::transform::idwt_into(a, d, w, mode, y, threads)?;
        } else {
            crate::transform::idwt_into(a, d, w, mode, spare, threads)?;
            std::mem::swap(a, spare);
        }
    }
    y.truncate(len);
    Ok(DenoiseReport {
        level,
        sigma,
        thresholds,
    })
}

/// Denoises each axis of a 3-axis stream on its own.
///
/// ```
/// use imu_wavelet::{denoise_xyz, DenoiseOptions};
/// use imu_model::nalgebra::Vector3;
/// let s: Vec<Vector3<f64>> = (0..256).map(|i| Vector3::new(0.0, 1.0, 9.8 + if i % 2 == 0 { 0.01 } else { -0.01 })).collect();
/// let (y, reports) = denoise_xyz(&s, &DenoiseOptions::default()).unwrap();
/// assert!((y[100].z - 9.8).abs() < 1e-3);
/// assert_eq!(reports.len(), 3);
/// ```
pub fn denoise_xyz(
    samples: &[Vector3<f64>],
    opts: &DenoiseOptions,
) -> Result<(Vec<Vector3<f64>>, [DenoiseReport; 3]), WaveletError> {
    let mut out = samples.to_vec();
    let reports = denoise_xyz_in_place(&mut out, opts)?;
    Ok((out, reports))
}

/// Denoises each axis of a 3-axis stream on its own, writing the result over the samples
/// (the same values as [`denoise_xyz`], without a second copy of the stream). On an error
/// the samples are left as they were.
///
/// ```
/// use imu_wavelet::{denoise_xyz_in_place, DenoiseOptions};
/// use imu_model::nalgebra::Vector3;
/// let mut s: Vec<Vector3<f64>> = (0..256).map(|i| Vector3::new(0.0, 1.0, 9.8 + if i % 2 == 0 { 0.01 } else { -0.01 })).collect();
/// let reports = denoise_xyz_in_place(&mut s, &DenoiseOptions::default()).unwrap();
/// assert!((s[100].z - 9.8).abs() < 1e-3);
/// assert_eq!(reports.len(), 3);
/// ```
pub fn denoise_xyz_in_place(
    samples: &mut [Vector3<f64>],
    opts: &DenoiseOptions,
) -> Result<[DenoiseReport; 3], WaveletError> {
    let input: &[Vector3<f64>] = samples;
    let axis = |k: usize, opts: &DenoiseOptions, denoiser: &mut Denoiser| {
        let mut x: Vec<f64> = input.iter().map(|s| s[k]).collect();
        denoiser.denoise_in_place(&mut x, opts).map(|r| (x, r))
    };
    // The axes are independent: each on a thread of its own when the stream is long (the
    // first on the calling thread), each axis then on one (the output is the same either
    // way); one after the other they share a denoiser's memory.
    let results: Vec<Result<(Vec<f64>, DenoiseReport), WaveletError>> =
        if opts.threads != 1 && input.len() >= crate::PARALLEL_MIN_LEN {
            let one = DenoiseOptions {
                threads: 1,
                ..*opts
            };
            imu_threads::map(vec![0, 1, 2], |k| axis(k, &one, &mut Denoiser::new()))
        } else {
            let mut denoiser = Denoiser::new();
            (0..3).map(|k| axis(k, opts, &mut denoiser)).collect()
        };
    let results = results.into_iter().collect::<Result<Vec<_>, _>>()?;
    let mut reports = Vec::with_capacity(3);
    for (k, (y, r)) in results.into_iter().enumerate() {
        for (o, v) in samples.iter_mut().zip(y) {
            o[k] = v;
        }
        reports.push(r);
    }
    Ok(three(reports))
}

/// As [`denoise_xyz_in_place`], the axes one after the other, each written back as it is
/// done and each on `opts.threads` for its own long steps: one axis's working memory
/// (about 24 bytes a sample) where [`denoise_xyz_in_place`] holds three at once on a long
/// stream, for streams whose memory counts more than the last factor of speed (a whole
/// log). The same values, to the last bit. On an error the axes before the failing one are
/// denoised, the others as they were.
///
/// ```
/// use imu_wavelet::{denoise_xyz, denoise_xyz_in_place_by_axis, DenoiseOptions};
/// use imu_model::nalgebra::Vector3;
/// let s: Vec<Vector3<f64>> = (0..256).map(|i| Vector3::new(0.0, 1.0, 9.8 + if i % 2 == 0 { 0.01 } else { -0.01 })).collect();
/// let (want, _) = denoise_xyz(&s, &DenoiseOptions::default())?;
/// let mut got = s.clone();
/// denoise_xyz_in_place_by_axis(&mut got, &DenoiseOptions::default())?;
/// assert_eq!(got, want);
/// # Ok::<(), imu_wavelet::WaveletError>(())
/// ```
pub fn denoise_xyz_in_place_by_axis(
    samples: &mut [Vector3<f64>],
    opts: &DenoiseOptions,
) -> Result<[DenoiseReport; 3], WaveletError> {
    let mut denoiser = Denoiser::new();
    let mut x = Vec::with_capacity(samples.len());
    let mut reports = Vec::with_capacity(3);
    for k in 0..3 {
        x.clear();
        x.extend(samples.iter().map(|s| s[k]));
        reports.push(denoiser.denoise_in_place(&mut x, opts)?);
        for (o, v) in samples.iter_mut().zip(&x) {
            o[k] = *v;
        }
    }
    Ok(three(reports))
}

/// The reports of the three axes.
fn three(reports: Vec<DenoiseReport>) -> [DenoiseReport; 3] {
    reports
        .try_into()
        .unwrap_or_else(|_| unreachable!("three axes"))
}

#[cfg(test)]
#[allow(clippy::float_cmp, reason = "exact medians of small integers")]
mod tests {
    use super::*;
    use imu_model::nalgebra::Vector3;

    #[test]
    fn median_like_numpy() {
        assert_eq!(median_abs(&[3.0, -1.0, 2.0]), 2.0);
        assert_eq!(median_abs(&[4.0, -1.0, 2.0, -3.0]), 2.5);
        assert_eq!(median_abs(&[-7.0]), 7.0);
    }

    /// A denoiser's memory carries nothing from one signal to the next: long after short,
    /// short after long, other wavelets, levels and rules give bitwise what a fresh
    /// denoising gives.
    #[test]
    fn a_reused_denoiser_gives_what_a_fresh_one_gives() {
        let mut denoiser = Denoiser::new();
        let mut y = vec![f64::NAN; 7];
        let cases = [
            (5000, "db4", None, false),
            (300, "sym8", Some(3), true),
            (70_001, "db4", Some(6), false),
            (64, "haar", None, false),
            (9000, "coif3", Some(2), true),
        ];
        for (n, name, level, per_level_sigma) in cases {
            let x: Vec<f64> = (0..n)
                .map(|i| (i as f64 / 300.0).sin() + ((i * 7919) % 23) as f64 / 100.0)
                .collect();
            let opts = DenoiseOptions {
                wavelet: Wavelet::from_name(name).unwrap(),
                level,
                per_level_sigma,
                ..DenoiseOptions::default()
            };
            let report = denoiser.denoise_into(&x, &opts, &mut y).unwrap();
            let (fresh, fresh_report) = denoise(&x, &opts).unwrap();
            assert_eq!(report, fresh_report, "{n} {name}");
            assert_eq!(y.len(), fresh.len(), "{n} {name}");
            assert!(
                y.iter()
                    .zip(&fresh)
                    .all(|(a, b)| a.to_bits() == b.to_bits()),
                "{n} {name}"
            );
        }
    }

    /// An empty signal is said to be empty, whatever the level (not "level 1 is above the
    /// maximum 0").
    #[test]
    fn an_empty_signal_is_refused_as_empty() {
        for level in [None, Some(1), Some(3)] {
            let opts = DenoiseOptions {
                level,
                ..DenoiseOptions::default()
            };
            assert!(
                matches!(denoise(&[], &opts), Err(WaveletError::Empty)),
                "{level:?}"
            );
        }
    }

    /// In place, the output of `denoise_into` to the last bit, for every mode, even and
    /// odd lengths, any level, a denoiser reused across them; and on an error the signal
    /// as it was.
    #[test]
    fn in_place_is_denoise_into() {
        let mut denoiser = Denoiser::new();
        let mut reused = Denoiser::new();
        for mode in Mode::ALL {
            for len in [2usize, 3, 7, 16, 17, 100, 101, 1023] {
                for level in [None, Some(1), Some(3)] {
                    let opts = DenoiseOptions {
                        mode,
                        level,
                        ..DenoiseOptions::default()
                    };
                    let x: Vec<f64> = (0..len)
                        .map(|i| (i as f64 * 0.37).sin() + ((i * 7919) % 13) as f64 * 0.01)
                        .collect();
                    let mut y = Vec::new();
                    let want = denoiser.denoise_into(&x, &opts, &mut y);
                    let mut z = x.clone();
                    let got = reused.denoise_in_place(&mut z, &opts);
                    match (want, got) {
                        (Ok(a), Ok(b)) => {
                            assert_eq!(a, b);
                            let bits =
                                |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                            assert_eq!(bits(&z), bits(&y), "{mode:?} {len} {level:?}");
                        }
                        (Err(a), Err(b)) => {
                            assert_eq!(a.to_string(), b.to_string());
                            assert_eq!(z, x, "{mode:?} {len} {level:?}: changed on an error");
                        }
                        (a, b) => panic!("{mode:?} {len} {level:?}: {a:?} against {b:?}"),
                    }
                }
            }
        }
    }

    /// Axis by axis, on one thread or on the cores: `denoise_xyz`'s values to the last bit
    /// and its reports, on a stream long enough for its axes to run on threads.
    #[test]
    fn by_axis_is_denoise_xyz() {
        let s = long_stream(1001, |i| {
            (i as f64 * 0.013).sin() + ((i * 7919) % 17) as f64 * 0.003
        });
        let (want, want_reports) = denoise_xyz(&s, &DenoiseOptions::default()).unwrap();
        for threads in [0, 1] {
            let mut got = s.clone();
            let reports = denoise_xyz_in_place_by_axis(&mut got, &on_threads(threads)).unwrap();
            assert_eq!(reports, want_reports);
            let bits = |v: &[Vector3<f64>]| {
                v.iter()
                    .flat_map(|x| x.iter().map(|c| c.to_bits()))
                    .collect::<Vec<_>>()
            };
            assert_eq!(bits(&got), bits(&want), "threads {threads}");
        }
    }

    /// A stream `extra` samples longer than the axes need to run on threads: `v(i)`,
    /// `9.8 - v(i) / 2`, `-v(i)`.
    fn long_stream(extra: usize, v: impl Fn(usize) -> f64) -> Vec<Vector3<f64>> {
        (0..crate::PARALLEL_MIN_LEN + extra)
            .map(|i| Vector3::new(v(i), 9.8 - 0.5 * v(i), -v(i)))
            .collect()
    }

    /// The default options on `threads` threads.
    fn on_threads(threads: usize) -> DenoiseOptions {
        DenoiseOptions {
            threads,
            ..DenoiseOptions::default()
        }
    }

    /// A stream one axis of which cannot be denoised (a non-finite value): the error that
    /// axis gives, and the samples as they were, the other axes too, on one thread or
    /// three.
    #[test]
    fn in_place_leaves_the_samples_as_they_were_on_an_error() {
        let mut s = long_stream(10, |i| (i as f64 * 0.37).sin());
        let n = s.len();
        s[n / 2].y = f64::NAN;
        for threads in [1, 0] {
            let mut t = s.clone();
            let e = denoise_xyz_in_place(&mut t, &on_threads(threads)).unwrap_err();
            assert!(
                matches!(e, WaveletError::NonFinite { index, .. } if index == n / 2),
                "{e:?}"
            );
            let same = |a: &Vector3<f64>, b: &Vector3<f64>| {
                (0..3).all(|k| a[k].to_bits() == b[k].to_bits())
            };
            assert!(
                t.iter().zip(&s).all(|(a, b)| same(a, b)),
                "threads {threads}"
            );
        }
    }
}
