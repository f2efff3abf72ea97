//! # imu-allan
//!
//! Noise characterisation of a still IMU stream: the overlapping Allan deviation (NIST
//! SP 1065 eq. 11) on octave-spaced (or denser) cluster times, and the figures read off it:
//! the white-noise density (velocity or angle random walk, the -1/2 slope line's value at
//! tau = 1 s), the bias instability (the flat minimum divided by 0.664) and the rate random
//! walk (the +1/2 slope line, `sigma = K sqrt(tau / 3)`), where visible.
//!
//! For rate samples `y` at `tau0 = 1 / rate`, the phase is `x_0 = 0`,
//! `x_k = tau0 sum_{i<k} (y_i - mean y)`, and for `tau = m tau0`:
//!
//! ```text
//! sigma^2(tau) = 1 / (2 tau^2 (N - 2m)) sum_{n=0}^{N-2m-1} (x_{n+2m} - 2 x_{n+m} + x_n)^2
//! ```
//!
//! with `N` phase points, as the Python `allantools.oadev` computes it (checked against it to
//! 1e-9 by a committed fixture).
//!
//! ```
//! use imu_allan::{overlapping_adev, fit_noise, Taus};
//! // White noise of std 0.01 at 100 Hz: density 0.01 / sqrt(100) = 0.001 per sqrt(Hz).
//! let mut s = 1u64;
//! let y: Vec<f64> = (0..200_000).map(|_| {
//!     // a sum of 12 uniforms is close to normal (std 1)
//!     (0..12).map(|_| { s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407); (s >> 11) as f64 / (1u64 << 53) as f64 }).sum::<f64>() - 6.0
//! }).map(|v| 0.01 * v).collect();
//! let a = overlapping_adev(&y, 100.0, Taus::Octave).unwrap();
//! let fit = fit_noise(&a);
//! assert!((fit.white_noise_density - 0.001).abs() < 5e-5);
//! ```

use serde::Serialize;

mod confidence;
mod stability;
pub use confidence::{PowerLawNoise, confidence_interval, edf_simple, upper_confidence_limit};
pub use stability::{Deviation, StabilityCurve, stability};

/// What can go wrong.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum AllanError {
    /// Too few samples for even one cluster time.
    #[error("{0} samples are too few for an Allan deviation: record at least a few minutes still")]
    TooShort(usize),
    /// A non-finite sample.
    #[error("sample {index} is {value}, not a finite number; clean the stream first")]
    NonFinite {
        /// Index.
        index: usize,
        /// Value.
        value: f64,
    },
    /// A sample rate that is not positive.
    #[error("sample rate {0} Hz: it must be positive and finite")]
    BadRate(f64),
}

/// Which cluster times `tau = m / rate_hz`, as allantools' `taus` chooses them; every `m`
/// with fewer than two terms is left out (as allantools drops `n <= 1`).
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum Taus {
    /// `m = 1, 2, 4, 8, ...` (allantools' `"octave"`).
    Octave,
    /// About this many points per octave, `m` rounded and deduplicated.
    PerOctave(usize),
    /// `m = 1, 2, 4, 10, 20, 40, 100, ...` (allantools' `"decade"`).
    Decade,
    /// Every `m = 1, 2, 3, ...` (allantools' `"all"`: costs `O(n^2)`).
    All,
    /// These cluster times, s: `m = round(tau * rate_hz)`, those outside `1..N` dropped,
    /// sorted and deduplicated (allantools' explicit `taus`).
    Given(Vec<f64>),
}

impl Taus {
    /// allantools' keywords: `octave`, `decade`, `all`.
    ///
    /// ```
    /// use imu_allan::Taus;
    /// assert_eq!(Taus::named("decade"), Ok(Taus::Decade));
    /// assert!(Taus::named("log10").is_err());
    /// ```
    pub fn named(name: &str) -> Result<Self, String> {
        Ok(match name.trim().to_ascii_lowercase().as_str() {
            "octave" => Self::Octave,
            "decade" => Self::Decade,
            "all" => Self::All,
            _ => {
                return Err(format!(
                    "taus `{name}`: use \"octave\", \"decade\", \"all\" or cluster times in s"
                ));
            }
        })
    }
}

/// An Allan deviation curve.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct AllanDeviation {
    /// Cluster times, s.
    pub tau_s: Vec<f64>,
    /// Overlapping Allan deviation at each, in the units of the samples.
    pub adev: Vec<f64>,
    /// Number of terms behind each value.
    pub terms: Vec<usize>,
}

/// The overlapping Allan deviation of `samples` (rates, accelerations) taken at `rate_hz`.
pub fn overlapping_adev(
    samples: &[f64],
    rate_hz: f64,
    taus: Taus,
) -> Result<AllanDeviation, AllanError> {
    let phase = phase_of(samples, rate_hz)?;
    let np = phase.len();
    let tau0 = 1.0 / rate_hz;
    let mut ms = cluster_factors(np, rate_hz, &taus);
    ms.retain(|m| np > 2 * m + 1); // at least two terms (allantools drops n <= 1)
    if ms.is_empty() {
        return Err(AllanError::TooShort(samples.len()));
    }
    let mut out = AllanDeviation {
        tau_s: Vec::new(),
        adev: Vec::new(),
        terms: Vec::new(),
    };
    for m in ms {
        let terms = np - 2 * m;
        // Blocked summation keeps the rounding error of 1e7 terms near 1e-13 relative.
        let mut total = 0.0;
        for start in (0..terms).step_by(4096) {
            let mut s = 0.0;
            for i in start..(start + 4096).min(terms) {
                let v = phase[i + 2 * m] - 2.0 * phase[i + m] + phase[i];
                s += v * v;
            }
            total += s;
        }
        let tau = m as f64 * tau0;
        out.tau_s.push(tau);
        out.adev.push((total / (2.0 * terms as f64)).sqrt() / tau);
        out.terms.push(terms);
    }
    Ok(out)
}

/// The phase of rate samples (allantools' `frequency2phase`): `x_0 = 0`,
/// `x_k = tau0 sum_{i<k} (y_i - mean y)`, after the checks every deviation makes.
pub(crate) fn phase_of(samples: &[f64], rate_hz: f64) -> Result<Vec<f64>, AllanError> {
    if !(rate_hz > 0.0 && rate_hz.is_finite()) {
        return Err(AllanError::BadRate(rate_hz));
    }
    if let Some((index, &value)) = samples.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(AllanError::NonFinite { index, value });
    }
    let n = samples.len();
    if n < 3 {
        return Err(AllanError::TooShort(n));
    }
    let tau0 = 1.0 / rate_hz;
    let mean = samples.iter().sum::<f64>() / n as f64;
    let mut phase = Vec::with_capacity(n + 1);
    phase.push(0.0);
    let mut acc = 0.0;
    for y in samples {
        acc += y - mean;
        phase.push(acc * tau0);
    }
    Ok(phase)
}

/// The averaging factors `m` (`tau = m tau0`) a choice names for `np` phase points, as
/// allantools' `tau_generator` picks them: sorted, distinct, `1 <= m < np`.
pub(crate) fn cluster_factors(np: usize, rate_hz: f64, taus: &Taus) -> Vec<usize> {
    match taus {
        Taus::Octave => (0..usize::BITS)
            .map(|k| 1usize << k)
            .take_while(|m| *m < np)
            .collect(),
        Taus::Decade => (0..20u32)
            .flat_map(|k| [1, 2, 4].map(|c| c * 10usize.saturating_pow(k)))
            .take_while(|m| *m < np)
            .collect(),
        Taus::All => (1..np).collect(),
        Taus::Given(t) => {
            let mut v: Vec<usize> = t
                .iter()
                .map(|tau| (tau * rate_hz).round())
                .filter(|m| *m >= 1.0 && *m < np as f64)
                .map(|m| m as usize)
                .collect();
            v.sort_unstable();
            v.dedup();
            v
        }
        Taus::PerOctave(k) => {
            let k = (*k).max(1) as f64;
            let mut v: Vec<usize> = (0..)
                .map(|i| (2f64.powf(i as f64 / k)).round() as usize)
                .take_while(|m| *m < np)
                .collect();
            v.dedup();
            v
        }
    }
}

/// The noise figures read off an Allan deviation curve.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct NoiseFit {
    /// White-noise density `N`: the -1/2 slope line `sigma = N / sqrt(tau)` at tau = 1 s
    /// (sample units per sqrt(Hz): velocity random walk for an accelerometer, angle random
    /// walk for a gyroscope).
    pub white_noise_density: f64,
    /// Bias instability: the minimum of the curve divided by 0.664, sample units.
    pub bias_instability: f64,
    /// Where the minimum is, s.
    pub bias_instability_tau_s: f64,
    /// False when the minimum is the longest cluster time: the curve still falls, so the
    /// bias instability is only an upper bound (record longer).
    pub minimum_reached: bool,
    /// Rate random walk `K` from the +1/2 slope line `sigma = K sqrt(tau / 3)`, sample units
    /// per sqrt(s), when the curve rises after its minimum.
    pub rate_random_walk: Option<f64>,
}

/// Reads the noise figures off a curve: `N` as the geometric mean of `sigma sqrt(tau)` over
/// the points before the minimum whose local log-log slope is within 0.25 of -1/2 (the
/// first point if none), `B = min / 0.664`, and `K` as the geometric mean of
/// `sigma sqrt(3 / tau)` over the points after the minimum with slope within 0.25 of +1/2.
pub fn fit_noise(a: &AllanDeviation) -> NoiseFit {
    let k = a.adev.len();
    let (imin, &smin) = a
        .adev
        .iter()
        .enumerate()
        .min_by(|x, y| x.1.total_cmp(y.1))
        .unwrap_or((0, &f64::NAN));
    let slope = |i: usize| -> f64 {
        let (j0, j1) = if i + 1 < k {
            (i, i + 1)
        } else {
            (i.saturating_sub(1), i)
        };
        if j0 == j1 {
            return f64::NAN;
        }
        (a.adev[j1] / a.adev[j0]).ln() / (a.tau_s[j1] / a.tau_s[j0]).ln()
    };
    let geo = |v: &[f64]| (v.iter().map(|x| x.ln()).sum::<f64>() / v.len() as f64).exp();
    let white: Vec<f64> = (0..imin.max(1).min(k))
        .filter(|&i| (slope(i) + 0.5).abs() <= 0.25)
        .map(|i| a.adev[i] * a.tau_s[i].sqrt())
        .collect();
    let white_noise_density = if white.is_empty() {
        a.adev
            .first()
            .map(|s| s * a.tau_s[0].sqrt())
            .unwrap_or(f64::NAN)
    } else {
        geo(&white)
    };
    let rrw: Vec<f64> = (imin + 1..k)
        .filter(|&i| (slope(i.saturating_sub(1)) - 0.5).abs() <= 0.25)
        .map(|i| a.adev[i] * (3.0 / a.tau_s[i]).sqrt())
        .collect();
    NoiseFit {
        white_noise_density,
        bias_instability: smin / 0.664,
        bias_instability_tau_s: a.tau_s.get(imin).copied().unwrap_or(f64::NAN),
        minimum_reached: imin + 1 < k,
        rate_random_walk: (!rrw.is_empty()).then(|| geo(&rrw)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The cluster times each choice names, on 1,000 samples (1,001 phase points; an `m`
    /// needs `2m + 1 < 1001`): as allantools' tau_generator picks them.
    #[test]
    fn cluster_times_are_allantools_choices() {
        let x: Vec<f64> = (0..1000).map(|i| ((i * 7919) % 101) as f64).collect();
        let ms = |taus: Taus| -> Vec<usize> {
            let a = overlapping_adev(&x, 10.0, taus).unwrap();
            a.tau_s
                .iter()
                .map(|t| (t * 10.0).round() as usize)
                .collect()
        };
        assert_eq!(ms(Taus::Decade), [1, 2, 4, 10, 20, 40, 100, 200, 400]);
        assert_eq!(ms(Taus::Octave), [1, 2, 4, 8, 16, 32, 64, 128, 256]);
        assert_eq!(ms(Taus::All), (1..=499).collect::<Vec<_>>());
        // Rounded to whole samples, sorted, repeats and out-of-range ones dropped.
        let given = Taus::Given(vec![5.0, 0.26, 0.3, 0.01, 0.1, 60.0, -1.0, 49.9]);
        assert_eq!(ms(given), [1, 3, 50, 499]);
    }

    /// A random walk of step std s per sample is rate random walk: K = s sqrt(rate).
    #[test]
    fn random_walk_gives_the_plus_half_slope() {
        let mut st = 3u64;
        let mut walk = 0.0;
        let rate = 100.0;
        let y: Vec<f64> = (0..400_000)
            .map(|_| {
                let u: f64 = (0..12)
                    .map(|_| {
                        st = st
                            .wrapping_mul(6364136223846793005)
                            .wrapping_add(1442695040888963407);
                        (st >> 11) as f64 / (1u64 << 53) as f64
                    })
                    .sum::<f64>()
                    - 6.0;
                walk += 1e-4 * u;
                walk
            })
            .collect();
        let a = overlapping_adev(&y, rate, Taus::Octave).unwrap();
        let f = fit_noise(&a);
        let k = f.rate_random_walk.expect("visible");
        let expected = 1e-4 * rate.sqrt();
        assert!((k / expected - 1.0).abs() < 0.1, "K {k} vs {expected}");
    }

    /// The figures of an analytic curve `sigma^2 = N^2 / tau + K^2 tau / 3`: its minimum is
    /// at `tau* = sqrt(3) N / K` with `sigma* = sqrt(2 N K / sqrt(3))`, so `B = sigma* /
    /// 0.664`; `N` and `K` come back from the two slopes.
    #[test]
    fn noise_fit_reads_an_analytic_curve() {
        let (n, k) = (2e-3, 4e-5);
        let tau: Vec<f64> = (0..241)
            .map(|i| 10f64.powf(-2.0 + i as f64 / 40.0))
            .collect();
        let a = AllanDeviation {
            adev: tau
                .iter()
                .map(|t| (n * n / t + k * k * t / 3.0).sqrt())
                .collect(),
            terms: vec![1000; tau.len()],
            tau_s: tau,
        };
        let f = fit_noise(&a);
        let t_star = 3f64.sqrt() * n / k;
        let s_star = (2.0 * n * k / 3f64.sqrt()).sqrt();
        assert!(f.minimum_reached);
        assert!(
            (f.bias_instability_tau_s / t_star - 1.0).abs() < 0.03,
            "{}",
            f.bias_instability_tau_s
        );
        assert!(
            (f.bias_instability / (s_star / 0.664) - 1.0).abs() < 1e-3,
            "{}",
            f.bias_instability
        );
        assert!(
            (f.white_noise_density / n - 1.0).abs() < 0.05,
            "N {}",
            f.white_noise_density
        );
        let kk = f.rate_random_walk.expect("the curve rises");
        assert!((kk / k - 1.0).abs() < 0.05, "K {kk}");
        // A curve that still falls at its longest tau: B is only an upper bound.
        let short = AllanDeviation {
            tau_s: a.tau_s[..60].to_vec(),
            adev: a.adev[..60].to_vec(),
            terms: a.terms[..60].to_vec(),
        };
        let f = fit_noise(&short);
        assert!(!f.minimum_reached && f.rate_random_walk.is_none());
    }

    #[test]
    fn errors() {
        assert_eq!(
            overlapping_adev(&[1.0, 2.0], 100.0, Taus::Octave),
            Err(AllanError::TooShort(2))
        );
        assert!(matches!(
            overlapping_adev(&[1.0, f64::NAN, 2.0, 3.0], 100.0, Taus::Octave),
            Err(AllanError::NonFinite { index: 1, .. })
        ));
        assert!(overlapping_adev(&[1.0; 10], 0.0, Taus::Octave).is_err());
    }
}

/// The README's example, compiled and run as a doctest.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;
