//! How far an Allan deviation can be trusted: its equivalent degrees of freedom (NIST
//! SP 1065 table 5, Stein's simple formulas, as allantools' `edf_simple`) and chi-square
//! confidence limits (SP 1065 eq. 45: `edf s^2 / chi^2_p(edf)`).
//!
//! At long cluster times an overlapping Allan variance rests on few independent terms:
//! the last octave of a recording has about two degrees of freedom, so its value alone is
//! no bound on anything. An upper limit at a stated confidence is.
//!
//! ```
//! use imu_allan::{PowerLawNoise, edf_simple, upper_confidence_limit};
//! // 66,001 phase points (11 minutes at 100 Hz), tau = 16,384 samples: random walk noise.
//! let edf = edf_simple(66_001.0, 16_384.0, PowerLawNoise::RandomWalkFrequency);
//! assert!(edf > 1.0 && edf < 3.0);
//! // The deviation that one-sided 95 % of such estimates lie above is far larger.
//! assert!(upper_confidence_limit(1.0, edf, 0.95) > 2.0);
//! ```

use statrs::distribution::{ChiSquared, ContinuousCDF};

use crate::AllanDeviation;

/// The power-law noise types, by the exponent `alpha` of the frequency's power spectral
/// density `S_y(f) ~ f^alpha`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum PowerLawNoise {
    /// White phase noise, `alpha = 2`.
    WhitePhase,
    /// Flicker phase noise, `alpha = 1`.
    FlickerPhase,
    /// White frequency noise, `alpha = 0` (a rate sensor's white noise: angle or velocity
    /// random walk).
    WhiteFrequency,
    /// Flicker frequency noise, `alpha = -1` (bias instability).
    FlickerFrequency,
    /// Random walk frequency noise, `alpha = -2` (rate random walk): the fewest degrees of
    /// freedom at long cluster times.
    RandomWalkFrequency,
}

/// Equivalent degrees of freedom of the overlapping Allan variance at averaging factor `m`
/// from `phase_points` phase points (frequency samples + 1), by Stein's formulas (NIST
/// SP 1065 table 5), as allantools' `edf_simple`. For random walk frequency noise:
///
/// ```text
/// edf = (N - 2) / (m (N - 3)^2) ((N - 1)^2 - 3 m (N - 1) + 4 m^2)
/// ```
pub fn edf_simple(phase_points: f64, m: f64, noise: PowerLawNoise) -> f64 {
    let (n, m) = (phase_points, m);
    match noise {
        PowerLawNoise::WhitePhase => (n + 1.0) * (n - 2.0 * m) / (2.0 * (n - m)),
        PowerLawNoise::FlickerPhase => {
            let a = (n - 1.0) / (2.0 * m);
            let b = (2.0 * m + 1.0) * (n - 1.0) / 4.0;
            (a.ln() * b.ln()).sqrt().exp()
        }
        PowerLawNoise::WhiteFrequency => {
            (3.0 * (n - 1.0) / (2.0 * m) - 2.0 * (n - 2.0) / n) * (4.0 * m * m)
                / (4.0 * m * m + 5.0)
        }
        PowerLawNoise::FlickerFrequency => {
            if m < 2.0 {
                2.0 * (n - 2.0) / (2.3 * n - 4.9)
            } else {
                5.0 * n * n / (4.0 * m * (n + 3.0 * m))
            }
        }
        PowerLawNoise::RandomWalkFrequency => {
            (n - 2.0) / (m * (n - 3.0).powi(2))
                * ((n - 1.0).powi(2) - 3.0 * m * (n - 1.0) + 4.0 * m * m)
        }
    }
}

/// The one-sided upper confidence limit of a deviation `dev` estimated with `edf`
/// degrees of freedom: the true deviation lies below it with probability `confidence`,
/// `sqrt(edf dev^2 / chi^2_{1 - confidence}(edf))`. NaN for an `edf` or `confidence` out of
/// range.
pub fn upper_confidence_limit(dev: f64, edf: f64, confidence: f64) -> f64 {
    if !(edf > 0.0 && edf.is_finite() && confidence > 0.0 && confidence < 1.0) {
        return f64::NAN;
    }
    match ChiSquared::new(edf) {
        Ok(chi2) => (edf * dev * dev / chi2.inverse_cdf(1.0 - confidence)).sqrt(),
        Err(_) => f64::NAN,
    }
}

/// The two-sided confidence interval `(low, high)` of a deviation `dev` estimated with `edf`
/// degrees of freedom, holding the true deviation with probability `confidence` (SP 1065
/// eq. 45, as allantools' `confidence_interval`; a `confidence` above 0.5 or below it names
/// the same interval, as there). NaNs for an `edf` or `confidence` out of range.
///
/// ```
/// use imu_allan::confidence_interval;
/// let one_sigma = 0.682_689_492_137_086;
/// let (lo, hi) = confidence_interval(1.0, 10.0, one_sigma);
/// assert!(lo < 1.0 && 1.0 < hi);
/// // More degrees of freedom, a narrower interval.
/// let (lo2, hi2) = confidence_interval(1.0, 1000.0, one_sigma);
/// assert!(hi2 - lo2 < (hi - lo) / 5.0);
/// ```
pub fn confidence_interval(dev: f64, edf: f64, confidence: f64) -> (f64, f64) {
    let tail = confidence.abs().min((confidence - 1.0).abs()) / 2.0;
    if !(edf > 0.0 && edf.is_finite() && tail > 0.0 && tail < 0.5) {
        return (f64::NAN, f64::NAN);
    }
    match ChiSquared::new(edf) {
        Ok(chi2) => {
            let variance = dev * dev;
            (
                (edf * variance / chi2.inverse_cdf(1.0 - tail)).sqrt(),
                (edf * variance / chi2.inverse_cdf(tail)).sqrt(),
            )
        }
        Err(_) => (f64::NAN, f64::NAN),
    }
}

/// The power-law noise of an exponent `alpha` of the frequency's spectral density
/// (allantools' `alpha`: 2, 1, 0, -1, -2).
impl TryFrom<i32> for PowerLawNoise {
    type Error = String;
    fn try_from(alpha: i32) -> Result<Self, Self::Error> {
        Ok(match alpha {
            2 => Self::WhitePhase,
            1 => Self::FlickerPhase,
            0 => Self::WhiteFrequency,
            -1 => Self::FlickerFrequency,
            -2 => Self::RandomWalkFrequency,
            a => return Err(format!("alpha {a}: give 2, 1, 0, -1 or -2")),
        })
    }
}

impl AllanDeviation {
    /// The averaging factor `m` of point `i` (`tau = m tau0`), from the numbers of terms
    /// of it and a neighbour (`N - 2m` terms from `N` phase points); `None` for a curve of
    /// one point.
    pub fn averaging_factor(&self, i: usize) -> Option<f64> {
        let j = if i > 0 { i - 1 } else { i + 1 };
        let (ti, tj) = (*self.tau_s.get(i)?, *self.tau_s.get(j)?);
        let (ni, nj) = (*self.terms.get(i)? as f64, *self.terms.get(j)? as f64);
        let m = (nj - ni) / (2.0 * (1.0 - tj / ti));
        (m.is_finite() && m >= 1.0).then(|| m.round())
    }

    /// The equivalent degrees of freedom of point `i` for the noise type `noise`
    /// ([`edf_simple`]).
    pub fn edf(&self, i: usize, noise: PowerLawNoise) -> Option<f64> {
        let m = self.averaging_factor(i)?;
        let phase_points = *self.terms.get(i)? as f64 + 2.0 * m;
        Some(edf_simple(phase_points, m, noise))
    }

    /// The one-sided upper confidence limit of point `i`'s deviation
    /// ([`upper_confidence_limit`]), its degrees of freedom those of `noise`.
    pub fn upper_limit(&self, i: usize, confidence: f64, noise: PowerLawNoise) -> Option<f64> {
        let dev = *self.adev.get(i)?;
        let limit = upper_confidence_limit(dev, self.edf(i, noise)?, confidence);
        limit.is_finite().then_some(limit)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// With many degrees of freedom the limit approaches the estimate; with one it is far
    /// above (chi^2_0.05(1) = 0.00393).
    #[test]
    fn the_limit_closes_in_as_the_degrees_of_freedom_grow() {
        let one = upper_confidence_limit(1.0, 1.0, 0.95);
        assert!(
            (one - (1.0f64 / 0.003_932_140).sqrt()).abs() < 1e-4,
            "{one}"
        );
        let many = upper_confidence_limit(1.0, 1e6, 0.95);
        assert!(many > 1.0 && many < 1.002, "{many}");
        assert!(upper_confidence_limit(1.0, 0.0, 0.95).is_nan());
        assert!(upper_confidence_limit(1.0, 3.0, 1.0).is_nan());
    }
}
