//! Wavelet filter banks and signal-extension modes.

use std::fmt;
use std::str::FromStr;

use crate::WaveletError;
use crate::filters::FILTERS;

/// An orthogonal wavelet's four filters, as PyWavelets defines them.
///
/// ```
/// use imu_wavelet::Wavelet;
/// let w = Wavelet::from_name("db4").unwrap();
/// assert_eq!(w.filter_len(), 8);
/// let sum: f64 = w.dec_lo().iter().sum();
/// assert!((sum - 2f64.sqrt()).abs() < 1e-12);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Wavelet {
    name: &'static str,
    filters: [&'static [f64]; 4],
}

impl Wavelet {
    /// Looks a wavelet up by its PyWavelets name (`haar`, `db1`-`db20`, `sym2`-`sym20`,
    /// `coif1`-`coif5`, `bior1.1`-`bior6.8`, `rbio1.1`-`rbio6.8`).
    pub fn from_name(name: &str) -> Result<Self, WaveletError> {
        let key = name.trim().to_ascii_lowercase();
        FILTERS
            .iter()
            .find(|(n, _)| *n == key)
            .map(|(n, f)| Self {
                name: n,
                filters: *f,
            })
            .ok_or_else(|| WaveletError::UnknownWavelet(name.to_string()))
    }

    /// Every wavelet name this crate knows.
    pub fn names() -> impl Iterator<Item = &'static str> {
        FILTERS.iter().map(|(n, _)| *n)
    }

    /// The name.
    pub fn name(&self) -> &'static str {
        self.name
    }

    /// Filter length `L`.
    pub fn filter_len(&self) -> usize {
        self.filters[0].len()
    }

    /// Decomposition low-pass filter.
    pub fn dec_lo(&self) -> &'static [f64] {
        self.filters[0]
    }

    /// Decomposition high-pass filter.
    pub fn dec_hi(&self) -> &'static [f64] {
        self.filters[1]
    }

    /// Reconstruction low-pass filter.
    pub fn rec_lo(&self) -> &'static [f64] {
        self.filters[2]
    }

    /// Reconstruction high-pass filter.
    pub fn rec_hi(&self) -> &'static [f64] {
        self.filters[3]
    }
}

impl fmt::Display for Wavelet {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name)
    }
}

impl FromStr for Wavelet {
    type Err = WaveletError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Self::from_name(s)
    }
}

/// How the signal is extended beyond its ends (PyWavelets' modes, same names and meaning).
///
/// For a signal `x0 .. x(N-1)`, to the left:
///
/// | mode | extension |
/// |---|---|
/// | `Zero` | `0 0 | x0 x1` |
/// | `Constant` | `x0 x0 | x0 x1` |
/// | `Symmetric` (default) | `x1 x0 | x0 x1` (half-sample symmetric) |
/// | `Reflect` | `x2 x1 | x0 x1` (whole-sample symmetric) |
/// | `Periodic` | `x(N-2) x(N-1) | x0 x1` |
/// | `Smooth` | linear extrapolation of the first two samples |
/// | `Antisymmetric` | `-x1 -x0 | x0 x1` |
/// | `Antireflect` | `2x0-x2 2x0-x1 | x0 x1` |
/// | `Periodization` | periodic, with `ceil(N/2)` coefficients per level (odd `N` repeats the last sample) |
///
/// ```
/// use imu_wavelet::Mode;
/// assert_eq!(Mode::default(), Mode::Symmetric);
/// assert_eq!("periodization".parse::<Mode>().unwrap(), Mode::Periodization);
/// ```
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Mode {
    /// Zero padding.
    Zero,
    /// Edge values repeated.
    Constant,
    /// Half-sample symmetric (PyWavelets' default).
    #[default]
    Symmetric,
    /// Whole-sample symmetric.
    Reflect,
    /// Periodic.
    Periodic,
    /// Periodic with no redundant coefficients.
    Periodization,
    /// Linear extrapolation.
    Smooth,
    /// Half-sample antisymmetric.
    Antisymmetric,
    /// Whole-sample antisymmetric.
    Antireflect,
}

impl Mode {
    /// Every mode.
    pub const ALL: [Mode; 9] = [
        Self::Zero,
        Self::Constant,
        Self::Symmetric,
        Self::Reflect,
        Self::Periodic,
        Self::Periodization,
        Self::Smooth,
        Self::Antisymmetric,
        Self::Antireflect,
    ];

    /// The PyWavelets name.
    pub const fn name(self) -> &'static str {
        match self {
            Self::Zero => "zero",
            Self::Constant => "constant",
            Self::Symmetric => "symmetric",
            Self::Reflect => "reflect",
            Self::Periodic => "periodic",
            Self::Periodization => "periodization",
            Self::Smooth => "smooth",
            Self::Antisymmetric => "antisymmetric",
            Self::Antireflect => "antireflect",
        }
    }

    /// The value of the extended signal at index `n` (any integer), for modes other than
    /// periodization. `x` is not empty.
    #[inline]
    pub(crate) fn extend(self, x: &[f64], n: isize) -> f64 {
        let len = x.len() as isize;
        if (0..len).contains(&n) {
            return x[n as usize];
        }
        let last = x[x.len() - 1];
        match self {
            Self::Zero => 0.0,
            Self::Constant => {
                if n < 0 {
                    x[0]
                } else {
                    last
                }
            }
            Self::Periodic | Self::Periodization => x[n.rem_euclid(len) as usize],
            Self::Symmetric | Self::Antisymmetric => {
                let r = n.rem_euclid(2 * len);
                if r < len {
                    x[r as usize]
                } else {
                    let v = x[(2 * len - 1 - r) as usize];
                    if self == Self::Symmetric { v } else { -v }
                }
            }
            Self::Reflect | Self::Antireflect => {
                if len == 1 {
                    return x[0];
                }
                let p = 2 * len - 2;
                let (q, r) = (n.div_euclid(p), n.rem_euclid(p));
                if self == Self::Reflect {
                    if r < len {
                        x[r as usize]
                    } else {
                        x[(p - r) as usize]
                    }
                } else {
                    // x(n + P) = x(n) + 2 (x(N-1) - x(0)): point symmetry about both ends.
                    let v = if r < len {
                        x[r as usize]
                    } else {
                        2.0 * last - x[(p - r) as usize]
                    };
                    v + q as f64 * 2.0 * (last - x[0])
                }
            }
            Self::Smooth => {
                if len == 1 {
                    x[0]
                } else if n < 0 {
                    x[0] + n as f64 * (x[1] - x[0])
                } else {
                    last + (n - len + 1) as f64 * (last - x[x.len() - 2])
                }
            }
        }
    }
}

impl fmt::Display for Mode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Mode {
    type Err = WaveletError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let key = s.trim().to_ascii_lowercase();
        Self::ALL
            .into_iter()
            .find(|m| m.name() == key)
            .ok_or_else(|| WaveletError::UnknownMode(s.to_string()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Orthonormality of every filter bank: sum of squares 1, low-pass sum sqrt(2), high-pass
    /// sum 0, and the low-pass orthogonal to its even shifts. PyWavelets' published
    /// coefficients meet these to 1.4e-11 (sum of squares, worst: the Symlets) and 4.7e-12
    /// (shifts), measured over all 45 banks; the bounds sit just above.
    #[test]
    fn every_orthogonal_filter_bank_is_orthonormal() {
        let names: Vec<&str> = Wavelet::names()
            .filter(|n| !n.starts_with("bior") && !n.starts_with("rbio"))
            .collect();
        assert_eq!(names.len(), 1 + 20 + 19 + 5);
        for name in names {
            let w = Wavelet::from_name(name).unwrap();
            let lo = w.dec_lo();
            let l = lo.len();
            assert!(l.is_multiple_of(2), "{name}");
            let ss: f64 = lo.iter().map(|v| v * v).sum();
            assert!((ss - 1.0).abs() < 2e-11, "{name}: sum of squares {ss}");
            let s: f64 = lo.iter().sum();
            assert!((s - 2f64.sqrt()).abs() < 1e-14, "{name}: sum {s}");
            let sh: f64 = w.dec_hi().iter().sum();
            assert!(sh.abs() < 5e-12, "{name}: high-pass sum {sh}");
            for k in (2..l).step_by(2) {
                let dot: f64 = (0..l - k).map(|i| lo[i] * lo[i + k]).sum();
                assert!(dot.abs() < 1e-11, "{name}: shift {k} product {dot}");
            }
            // Reconstruction filters are the time-reversed decomposition filters.
            for i in 0..l {
                assert!((w.rec_lo()[i] - lo[l - 1 - i]).abs() < 1e-15, "{name}");
                assert!(
                    (w.rec_hi()[i] - w.dec_hi()[l - 1 - i]).abs() < 1e-15,
                    "{name}"
                );
            }
        }
    }

    /// The biorthogonal banks (15 bior, 15 rbio): each low-pass sums to sqrt(2) and each
    /// high-pass to 0 (decomposition and reconstruction), and rbio is bior with the two
    /// pairs exchanged and time-reversed, as PyWavelets defines it. PyWavelets' published
    /// coefficients meet the sums to 1.4e-12 (worst: bior4.4's high-pass); the bound sits
    /// just above. Perfect reconstruction is the property test's.
    #[test]
    fn the_biorthogonal_banks_are_pywavelets_pairs() {
        let bior: Vec<&str> = Wavelet::names().filter(|n| n.starts_with("bior")).collect();
        assert_eq!(bior.len(), 15);
        assert_eq!(
            Wavelet::names().filter(|n| n.starts_with("rbio")).count(),
            15
        );
        for name in bior {
            let w = Wavelet::from_name(name).unwrap();
            let r = Wavelet::from_name(&name.replace("bior", "rbio")).unwrap();
            for (f, want) in [
                (w.dec_lo(), 2f64.sqrt()),
                (w.rec_lo(), 2f64.sqrt()),
                (w.dec_hi(), 0.0),
                (w.rec_hi(), 0.0),
            ] {
                let sum: f64 = f.iter().sum();
                assert!((sum - want).abs() < 2e-12, "{name}: {sum}");
            }
            let l = w.dec_lo().len();
            for i in 0..l {
                assert!(
                    (r.dec_lo()[i] - w.rec_lo()[l - 1 - i]).abs() < 1e-15,
                    "{name}"
                );
                assert!(
                    (r.rec_lo()[i] - w.dec_lo()[l - 1 - i]).abs() < 1e-15,
                    "{name}"
                );
            }
        }
    }
}
