//! Robust adjustment: M-estimator weights within each pose, and (MP) between poses.
//!
//! Two kinds of trouble pull a calibration, and they need different cures:
//!
//! * **Samples within a pose** (an undetected screen tap, a burst of a few hundred
//!   milliseconds): the pose's mean is pulled. [`SampleWeights`] is an M-estimate of the
//!   pose's location, computed before any method runs: with the per-axis robust scale
//!   `s_a = 1.4826 MAD_a` about the median and the sample's size `d_i = max_a |x_ia - c_a| / s_a`,
//!   its weight is `w(d_i)` (Huber or Tukey, see [`Robust`]), and the centre
//!   `c = sum w_i x_i / sum w_i` is iterated to its fixed point. RD and DD samples then enter
//!   every method with their weight (cofactor divided by `w_i`; a zero weight drops the
//!   sample); MD uses the robust centre with its sandwich covariance
//!   `A^-1 (n/(n-1) sum w_i^2 r_i r_i^T) A^-T`, `r_i = x_i - c`, where `A = -d psi / d c` is
//!   the exact Jacobian of the estimating equation `psi(c) = sum w(d_i(c)) r_i = 0`. With every
//!   weight 1 it is the ordinary covariance of the mean.
//!
//! Huber's weights bound a tap's pull (each outlying sample pulls with `k s` at most, so a
//! tap over a fraction `e` of a pose still moves its mean by about `e k s`); Tukey's
//! biweight redescends to zero and removes it. Tukey's fit starts from Huber's, since its
//! estimating equation has more than one root. On MD a tap also inflates the pose's
//! covariance, which already down-weights the pose in a plain fit; Huber's mean keeps its
//! `e k s` bias but restores the small covariance, so on MD it can do worse than no robust
//! weights at all (measured in `robust_methods_resist_a_tap_inside_a_pose`). Hence the
//! CLI's `--robust` means Tukey.
//! * **A whole pose** (bumped onto a crumb, tilted): only MP, with many more poses than
//!   unknowns, can tell such a pose from the rest; it down-weights it by Huber's weights on
//!   the poses' standardised misclosures (see [`super::mp`]). SPS and RLS need every one of
//!   the six faces, and a face shifted by a bump is indistinguishable from its opposite face
//!   shifted the other way, so they cannot down-weight a pose: the chi-square test of sigma0
//!   ([`super::Warning::ModelMisfit`]) flags it instead.

use imu_model::{PoseStatistics, StaticPose};
use nalgebra::{Matrix3, Vector3};

use super::Warning;
use crate::LsqError;

/// Robust adjustment: iteratively reweighted least squares with M-estimator weights.
///
/// For a standardised residual `d >= 0`:
///
/// ```text
/// Huber { k }:  w(d) = 1 for d <= k,  k / d beyond              (bounded influence)
/// Tukey { c }:  w(d) = (1 - (d/c)^2)^2 for d < c,  0 beyond     (redescending)
/// ```
///
/// Every method down-weights outlying samples within a pose ([`SampleWeights`]). MP also
/// down-weights outlying poses: after each adjustment every pose gets a residual size `r_p`
/// (for a mean, `|f| / sqrt(m)`, its condition's misclosure over its standard error; for
/// samples, `|sum w_i f_i / sigma_i| / sqrt(sum w_i^2)`, the pose's mean misclosure
/// standardised by its scatter: a bump is systematic over a pose, so its pull grows with
/// the number of samples); with the robust scale `s = 1.4826 median(r)`, the pose's weight
/// is Huber's `w(r_p / s)` (with `Tukey`, Huber's at `k = 2.5`: with a few dozen poses a
/// redescending weight cost too much efficiency, measured: 1.3 std on a clean 23-pose fit),
/// its cofactor is divided by it, and the adjustment is repeated until the weights settle.
/// Poses down-weighted below one half, and poses whose samples' weights moved their mean by
/// more than three standard errors, are named in the warnings.
///
/// ```
/// use imu_lsq::Robust;
/// let h = Robust::Huber { k: 2.5 };
/// assert_eq!(h.weight(2.0), 1.0);
/// assert_eq!(h.weight(5.0), 0.5);
/// let t = Robust::TUKEY;
/// assert!(t.weight(1.0) > 0.9 && t.weight(4.7) == 0.0);
/// assert!(Robust::Huber { k: -1.0 }.validate().is_err());
/// ```
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[non_exhaustive]
pub enum Robust {
    /// Ordinary least squares.
    #[default]
    None,
    /// Huber's weights with threshold `k` (in robust standard deviations; 2.5 is usual).
    Huber {
        /// The threshold.
        k: f64,
    },
    /// Tukey's biweight with cut-off `c` (4.685 gives 95 % efficiency on Gaussian data)
    /// within poses, iterated from the Huber (`k = 2.5`) solution; Huber's weights between
    /// poses.
    Tukey {
        /// The cut-off.
        c: f64,
    },
}

impl std::fmt::Display for Robust {
    /// `none`, `huber (k = 2.5)`, `tukey (c = 4.685)`.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::None => f.write_str("none"),
            Self::Huber { k } => write!(f, "huber (k = {k})"),
            Self::Tukey { c } => write!(f, "tukey (c = {c})"),
        }
    }
}

impl Robust {
    /// Huber's weights with the usual `k = 2.5`.
    pub const HUBER: Self = Self::Huber { k: 2.5 };
    /// Tukey's biweight with the usual `c = 4.685`.
    pub const TUKEY: Self = Self::Tukey { c: 4.685 };

    /// Checks the threshold: positive and finite.
    pub fn validate(self) -> Result<(), LsqError> {
        match self {
            Self::None => Ok(()),
            Self::Huber { k: t } | Self::Tukey { c: t } if t > 0.0 && t.is_finite() => Ok(()),
            Self::Huber { k: t } | Self::Tukey { c: t } => Err(LsqError::InvalidOption(format!(
                "robust threshold must be positive and finite, got {t}"
            ))),
        }
    }

    /// The weight `w(d)` of a standardised residual `d >= 0` (1 without robust weights).
    #[inline]
    pub fn weight(self, d: f64) -> f64 {
        self.weight_and_slope(d).0
    }

    /// `(w(d), w'(d))`.
    #[inline]
    fn weight_and_slope(self, d: f64) -> (f64, f64) {
        match self {
            Self::None => (1.0, 0.0),
            Self::Huber { k } => {
                if d > k {
                    (k / d, -k / (d * d))
                } else {
                    (1.0, 0.0)
                }
            }
            Self::Tukey { c } => {
                if d < c {
                    let u = d / c;
                    let a = 1.0 - u * u;
                    (a * a, -4.0 * u * a / c)
                } else {
                    (0.0, 0.0)
                }
            }
        }
    }

    /// The Huber weights that start a Tukey iteration (and weigh MP's poses): itself for
    /// Huber, `HUBER` for Tukey.
    pub(crate) fn start(self) -> Self {
        match self {
            Self::Tukey { .. } => Self::HUBER,
            other => other,
        }
    }
}

/// An M-estimate of one pose's location, and the weight it gives every sample.
///
/// ```
/// use imu_lsq::{Robust, SampleWeights};
/// use nalgebra::Vector3;
/// // 100 samples at +-0.01 around (0, 0, 9.8), then a tap: 10 samples 2 m/s^2 off.
/// let e = |i: usize| if i % 2 == 0 { 0.01 } else { -0.01 };
/// let mut s: Vec<Vector3<f64>> =
///     (0..100).map(|i| Vector3::new(e(i), e(i / 2), 9.8 + e(i / 4))).collect();
/// s.extend(std::iter::repeat(Vector3::new(2.0, 0.0, 9.8)).take(10));
/// let w = SampleWeights::fit(&s, Robust::TUKEY).unwrap();
/// assert!(w.center().x.abs() < 1e-3);          // the plain mean's x is 0.18
/// assert_eq!(w.weight(&s[105]), 0.0);
/// assert!(w.weight(&s[0]) > 0.9);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SampleWeights {
    center: Vector3<f64>,
    scale: Vector3<f64>,
    kind: Robust,
}

impl SampleWeights {
    /// Fits the centre and per-axis scale of `samples` with the weights of `kind`.
    ///
    /// The scale is `1.4826 MAD` per axis. Where the MAD is zero (a quantised axis whose
    /// noise is below one step: more than half the samples read the same value) it is
    /// `1.2533` times the mean absolute deviation from the median, but at least the step to
    /// the nearest other value, so that one quantisation step is never an outlier; an axis
    /// that is constant does not count in a sample's size.
    pub fn fit(samples: &[Vector3<f64>], kind: Robust) -> Result<Self, LsqError> {
        kind.validate()?;
        if samples.is_empty() {
            return Err(LsqError::InvalidOption(
                "robust weights of an empty pose".into(),
            ));
        }
        let n = samples.len();
        let mut median = Vector3::zeros();
        let mut scale = Vector3::zeros();
        let mut axis = vec![0.0; n];
        for a in 0..3 {
            for (v, s) in axis.iter_mut().zip(samples) {
                *v = s[a];
            }
            let med = median_in_place(&mut axis);
            for v in axis.iter_mut() {
                *v = (*v - med).abs();
            }
            let mean_ad = axis.iter().sum::<f64>() / n as f64;
            let step = axis
                .iter()
                .copied()
                .filter(|d| *d > 0.0)
                .fold(f64::INFINITY, f64::min);
            let mad = median_in_place(&mut axis);
            median[a] = med;
            scale[a] = if mad > 0.0 {
                1.4826 * mad
            } else if step.is_finite() {
                (1.2533 * mean_ad).max(step)
            } else {
                0.0
            };
        }
        let mut w = Self {
            center: median,
            scale,
            kind: kind.start(),
        };
        w.iterate(samples);
        if w.kind != kind {
            w.kind = kind;
            w.iterate(samples);
        }
        Ok(w)
    }

    /// Fixed-point iteration of the weighted mean from the current centre.
    ///
    /// The update is accumulated about the current centre (`c += sum w_i r_i / sum w_i`),
    /// so that its rounding is that of the residuals, not of the readings; it stops when a
    /// step is below a millionth of the centre's standard error (`s / sqrt(n)` per axis).
    fn iterate(&mut self, samples: &[Vector3<f64>]) {
        let tol = 1e-6 / (samples.len() as f64).sqrt();
        for _ in 0..500 {
            let (mut sum, mut wsum) = (Vector3::zeros(), 0.0);
            for s in samples {
                let wi = self.weight(s);
                sum += (s - self.center) * wi;
                wsum += wi;
            }
            if wsum <= 0.0 {
                return;
            }
            let step = sum / wsum;
            self.center += step;
            let size = step
                .zip_map(
                    &self.scale,
                    |d, s| if s > 0.0 { (d / s).abs() } else { 0.0 },
                )
                .max();
            if size < tol {
                return;
            }
        }
    }

    /// The robust centre of the pose.
    pub fn center(&self) -> Vector3<f64> {
        self.center
    }

    /// The robust per-axis scale (`1.4826 MAD`).
    pub fn scale(&self) -> Vector3<f64> {
        self.scale
    }

    /// `(d, axis, sign)`: the sample's largest standardised per-axis distance from the
    /// centre, the axis where it is attained and the sign of that residual.
    #[inline]
    fn size(&self, s: &Vector3<f64>) -> (f64, usize, f64) {
        let (mut d, mut axis, mut sign) = (0.0, 0, 1.0);
        for a in 0..3 {
            if self.scale[a] > 0.0 {
                let r = (s[a] - self.center[a]) / self.scale[a];
                if r.abs() > d {
                    (d, axis, sign) = (r.abs(), a, r.signum());
                }
            }
        }
        (d, axis, sign)
    }

    /// The weight of one sample: `w(d)` with `d` its largest standardised per-axis distance
    /// from the centre.
    #[inline]
    pub fn weight(&self, s: &Vector3<f64>) -> f64 {
        self.kind.weight(self.size(s).0)
    }

    /// The pose's statistics with the robust centre as its mean and the sandwich covariance
    /// of that mean (`covariance` is `n` times it, so that `covariance / n` holds as for
    /// [`StaticPose::statistics`]).
    pub fn statistics(&self, samples: &[Vector3<f64>]) -> Result<PoseStatistics, LsqError> {
        let n = samples.len();
        let (mut b, mut a) = (Matrix3::zeros(), Matrix3::zeros());
        for x in samples {
            let (d, axis, sign) = self.size(x);
            let (w, slope) = self.kind.weight_and_slope(d);
            let r = x - self.center;
            b += r * r.transpose() * (w * w);
            // A = -d psi / d c = sum w I + w' r (d d / d c)^T with d d / d c_axis = -sign / s.
            a += Matrix3::identity() * w;
            if slope != 0.0 {
                let mut col = a.column_mut(axis);
                col += r * (slope * sign / self.scale[axis]);
            }
        }
        let a_inv = a.try_inverse().ok_or(LsqError::NonFinite(
            "robust pose statistics: every sample was weighted out",
        ))?;
        let factor = if n > 1 {
            n as f64 / (n - 1) as f64
        } else {
            0.0
        };
        let c = a_inv * b * a_inv.transpose() * factor;
        let covariance_of_mean = (c + c.transpose()) * 0.5;
        Ok(PoseStatistics {
            count: n,
            mean: self.center,
            covariance: covariance_of_mean * n as f64,
            covariance_of_mean,
        })
    }
}

/// Lag-1 autocorrelation of `x_i - c` per axis, each pair weighted by the product of its
/// robust weights (so that the outliers, a tap being a correlated step, do not raise it),
/// clamped to `[0, 0.999]` (a negative one would narrow the standard error, which the test
/// should not do).
fn lag1_correlation(samples: &[Vector3<f64>], w: &SampleWeights) -> Vector3<f64> {
    let c = w.center();
    let (mut num, mut den) = (Vector3::zeros(), Vector3::zeros());
    let mut prev: Option<(Vector3<f64>, f64)> = None;
    for s in samples {
        let (b, wb) = (s - c, w.weight(s));
        if let Some((a, wa)) = prev {
            let ww = wa * wb;
            num += a.component_mul(&b) * ww;
            den += (a.component_mul(&a) + b.component_mul(&b)) * (0.5 * ww);
        }
        prev = Some((b, wb));
    }
    num.zip_map(&den, |n, d| {
        if d > 0.0 {
            (n / d).clamp(0.0, 0.999)
        } else {
            0.0
        }
    })
}

/// The median of `v` (reordered); the mean of the two middle values for an even length.
fn median_in_place(v: &mut [f64]) -> f64 {
    let n = v.len();
    let mid = n / 2;
    let (lo, m, _) = v.select_nth_unstable_by(mid, f64::total_cmp);
    let m = *m;
    if n % 2 == 1 {
        m
    } else {
        let below = lo.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        0.5 * (below + m)
    }
}

/// The robust view of the poses a method uses: per-pose sample weights (or none), and the
/// statistics every method starts from.
pub(crate) struct PoseWeighting {
    /// `Some` per pose when the adjustment is robust.
    pub weights: Vec<Option<SampleWeights>>,
    /// Robust statistics when robust, the plain ones otherwise.
    pub stats: Vec<PoseStatistics>,
}

impl PoseWeighting {
    /// Checks the readings of every pose (as [`super::validate_poses`]) and computes their
    /// statistics; with robust weights, robustly, and names in
    /// `warnings` the poses whose robust mean is more than three standard errors (widened for
    /// correlated samples) from the plain one: the samples the weights took out would have
    /// pulled the pose.
    pub fn new(
        poses: &[&StaticPose],
        robust: Robust,
        warnings: &mut Vec<Warning>,
    ) -> Result<Self, LsqError> {
        robust.validate()?;
        let mut weights = Vec::with_capacity(poses.len());
        let mut stats = Vec::with_capacity(poses.len());
        // One pass: the readings' check (that of [`super::validate_poses`]) and the moments
        // together.
        for p in poses {
            let m = imu_model::moments(&p.samples);
            if !m.in_range {
                super::check_readings(&p.label, &p.samples)?;
            }
            let plain = p.statistics_from(&m)?;
            match robust {
                Robust::None => {
                    weights.push(None);
                    stats.push(plain);
                }
                kind => {
                    let w = SampleWeights::fit(&p.samples, kind)?;
                    let st = w.statistics(&p.samples)?;
                    // The standard errors assume independent samples; denoised (DD) or
                    // drifting samples are not, so each is widened by the AR(1) factor
                    // sqrt((1 + rho) / (1 - rho)) of the residuals' lag-1 correlation.
                    let rho = lag1_correlation(&p.samples, &w);
                    let shift = (0..3)
                        .map(|a| {
                            let v = st.covariance_of_mean[(a, a)];
                            let widen = ((1.0 + rho[a]) / (1.0 - rho[a])).sqrt();
                            if v > 0.0 {
                                ((plain.mean[a] - st.mean[a]) / (v.sqrt() * widen)).abs()
                            } else {
                                0.0
                            }
                        })
                        .fold(0.0, f64::max);
                    if shift > 3.0 {
                        let downweighted = p.samples.iter().filter(|s| w.weight(s) < 0.5).count();
                        warnings.push(Warning::OutlyingSamples {
                            label: p.label.clone(),
                            downweighted,
                            shift_sigma: shift,
                        });
                    }
                    weights.push(Some(w));
                    stats.push(st);
                }
            }
        }
        Ok(Self { weights, stats })
    }

    /// The weight of sample `s` of pose `pose` (1 without robust weights).
    #[inline]
    pub fn weight(&self, pose: usize, s: &Vector3<f64>) -> f64 {
        self.weights[pose].as_ref().map_or(1.0, |w| w.weight(s))
    }
}

#[cfg(test)]
#[allow(
    clippy::float_cmp,
    reason = "exact medians of small integers and weights that are exactly 0"
)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha12Rng;
    use rand_distr::{Distribution, Normal};

    fn gaussian(n: usize, sigma: f64, seed: u64) -> Vec<Vector3<f64>> {
        let mut rng = ChaCha12Rng::seed_from_u64(seed);
        let d = Normal::new(0.0, sigma).unwrap();
        (0..n)
            .map(|_| {
                Vector3::new(
                    d.sample(&mut rng),
                    d.sample(&mut rng),
                    9.8 + d.sample(&mut rng),
                )
            })
            .collect()
    }

    #[test]
    fn median_of_odd_and_even() {
        assert_eq!(median_in_place(&mut [3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median_in_place(&mut [4.0, 1.0, 3.0, 2.0]), 2.5);
        assert_eq!(median_in_place(&mut [7.0]), 7.0);
    }

    /// On Gaussian samples the robust scale estimates sigma and the centre stays within a
    /// fraction of the mean's standard error of the mean, for both weight functions.
    #[test]
    fn gaussian_samples_are_left_alone() {
        let s = gaussian(20_000, 0.01, 1);
        let plain = StaticPose::new("p", s.clone()).statistics().unwrap();
        for kind in [Robust::HUBER, Robust::TUKEY] {
            let w = SampleWeights::fit(&s, kind).unwrap();
            let st = w.statistics(&s).unwrap();
            for a in 0..3 {
                assert!(
                    (w.scale()[a] / 0.01 - 1.0).abs() < 0.03,
                    "scale {}",
                    w.scale()[a]
                );
                let se = plain.covariance_of_mean[(a, a)].sqrt();
                assert!((st.mean[a] - plain.mean[a]).abs() < 0.2 * se, "{kind:?}");
            }
        }
    }

    /// The sandwich covariance is the estimator's real scatter: over 400 independent poses
    /// of 300 Gaussian samples each, the scatter of the robust centre matches the mean
    /// reported standard error (the ratio's own std is ~3.5 %, so 15 % is > 4 sigma), and
    /// Tukey's is larger than the plain mean's by its efficiency loss (a few percent).
    #[test]
    fn sandwich_matches_monte_carlo_scatter() {
        for kind in [Robust::HUBER, Robust::TUKEY] {
            let (mut centres, mut reported) = (Vec::new(), 0.0);
            for seed in 0..400 {
                let s = gaussian(300, 0.01, 1000 + seed);
                let st = SampleWeights::fit(&s, kind)
                    .unwrap()
                    .statistics(&s)
                    .unwrap();
                centres.push(st.mean);
                reported += st.covariance_of_mean[(0, 0)] / 400.0;
            }
            let m = centres.iter().map(|c| c.x).sum::<f64>() / 400.0;
            let var = centres.iter().map(|c| (c.x - m).powi(2)).sum::<f64>() / 399.0;
            let ratio = (var / reported).sqrt();
            assert!(
                (0.85..1.15).contains(&ratio),
                "{kind:?}: scatter/reported {ratio}"
            );
            let plain_se = 0.01 / 300f64.sqrt();
            let rel = reported.sqrt() / plain_se;
            assert!((0.98..1.12).contains(&rel), "{kind:?}: se / plain se {rel}");
        }
    }

    /// A tap (5 % of the samples 100 sigma off on two axes) moves the plain mean by ~50
    /// standard errors; Huber's bounded influence leaves about e k = 0.125 sigma of it
    /// (~5.6 standard errors at n = 2000), Tukey's biweight removes it.
    #[test]
    fn a_tap_is_weighted_out() {
        let mut s = gaussian(2_000, 0.01, 2);
        for x in s.iter_mut().skip(1000).take(100) {
            x.x += 1.0;
            x.z -= 0.5;
        }
        let plain = StaticPose::new("p", s.clone()).statistics().unwrap();
        let se = 0.01 / (s.len() as f64).sqrt();
        assert!(plain.mean.x / se > 40.0);
        let huber = SampleWeights::fit(&s, Robust::HUBER).unwrap();
        let hx = huber.statistics(&s).unwrap().mean.x / se;
        assert!((3.0..8.0).contains(&hx), "Huber x {hx} se");
        let w = SampleWeights::fit(&s, Robust::TUKEY).unwrap();
        let st = w.statistics(&s).unwrap();
        assert!(st.mean.x.abs() < 3.0 * se, "Tukey x {}", st.mean.x / se);
        assert!((st.mean.z - 9.8).abs() < 3.0 * se);
        assert_eq!(w.weight(&s[1050]), 0.0);
        // The sandwich standard error stays honest (within 10 % of sigma / sqrt(n)).
        let ratio = st.covariance_of_mean[(0, 0)].sqrt() / se;
        assert!((0.95..1.15).contains(&ratio), "se ratio {ratio}");
    }

    /// A quantised axis whose noise is below one step has a zero MAD: one step is never an
    /// outlier (the mean of such an axis stays unbiased), a far sample still is, and a
    /// constant axis does not count.
    #[test]
    fn zero_mad_falls_back() {
        let mut s: Vec<Vector3<f64>> = (0..1000)
            .map(|i| Vector3::new(0.0, if i % 10 == 0 { 0.0024 } else { 0.0 }, 9.8))
            .collect();
        let w = SampleWeights::fit(&s, Robust::TUKEY).unwrap();
        assert!(w.scale().y >= 0.0024 && w.scale().x == 0.0);
        assert!(s.iter().all(|x| w.weight(x) > 0.9));
        assert!(
            (w.center().y - 0.00024).abs() < 2e-5,
            "centre {}",
            w.center().y
        );
        s[3].y = 1.0;
        let w = SampleWeights::fit(&s, Robust::TUKEY).unwrap();
        assert_eq!(w.weight(&s[3]), 0.0);
        assert!(SampleWeights::fit(&[], Robust::HUBER).is_err());
        assert!(SampleWeights::fit(&s, Robust::Huber { k: f64::NAN }).is_err());
    }

    /// Correlated samples (denoised, or a slow drift) are not outliers: the shift test
    /// widens the standard error by the AR(1) factor, so a smooth pose is not named (without
    /// the widening, this one would be), while a tap inside such a pose still is.
    #[test]
    fn correlated_samples_are_not_named_but_a_tap_is() {
        let named = |samples: &[Vector3<f64>]| {
            let pose = StaticPose::new("p", samples.to_vec());
            let mut warnings = Vec::new();
            PoseWeighting::new(&[&pose], Robust::TUKEY, &mut warnings).unwrap();
            warnings.len()
        };
        let d = Normal::new(0.0, 0.01).unwrap();
        let rho: f64 = 0.998;
        let (mut smooth_named, mut tapped_named) = (0, 0);
        for seed in 0..20 {
            let mut rng = ChaCha12Rng::seed_from_u64(seed);
            let mut e = Vector3::zeros();
            let smooth: Vec<Vector3<f64>> = (0..20_000)
                .map(|_| {
                    let w =
                        Vector3::new(d.sample(&mut rng), d.sample(&mut rng), d.sample(&mut rng));
                    e = e * rho + w * (1.0 - rho * rho).sqrt();
                    Vector3::new(0.0, 0.0, 9.8) + e
                })
                .collect();
            smooth_named += named(&smooth);
            let mut tapped = smooth;
            for x in tapped.iter_mut().skip(8000).take(1000) {
                x.x += 1.0;
            }
            tapped_named += named(&tapped);
        }
        assert!(smooth_named <= 1, "{smooth_named} of 20 smooth poses named");
        assert_eq!(tapped_named, 20);
    }
}
