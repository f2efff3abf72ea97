//! The other deviations of frequency-stability analysis that allantools gives, on the same
//! phase and cluster times as [`crate::overlapping_adev`] (NIST SP 1065): the modified Allan
//! deviation (eq. 14), which tells white from flicker phase noise; the time deviation
//! (eq. 15); and the Hadamard deviation (eq. 18, 20), blind to a linear drift of the rate,
//! which suits a drifting bias. With phase `x` of `N` points and `tau = m tau0`:
//!
//! ```text
//! Mod sigma^2(tau) = 1 / (2 m^2 tau^2 (N - 3m + 1)) sum_j (sum_{i=j}^{j+m-1} x_{i+2m} - 2 x_{i+m} + x_i)^2
//! TDEV(tau)        = tau / sqrt(3) * Mod sigma(tau)
//! H sigma^2(tau)   = 1 / (6 tau^2 n) sum_i (x_{i+3m} - 3 x_{i+2m} + 3 x_{i+m} - x_i)^2
//! ```
//!
//! the Hadamard sum over every `i` (overlapping, `n = N - 3m`) or every `m`-th (`hdev`).
//! Each value's error bar is `dev / sqrt(n)` and points with `n <= 1` are dropped, as
//! allantools does (checked against it by the Python package's tests).

use serde::Serialize;

use crate::{AllanError, Taus, cluster_factors, phase_of};

/// Which deviation.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
#[non_exhaustive]
pub enum Deviation {
    /// Overlapping Allan deviation (allantools' `oadev`).
    OverlappingAllan,
    /// Modified Allan deviation (`mdev`).
    ModifiedAllan,
    /// Time deviation, s (`tdev`).
    Time,
    /// Hadamard deviation, non-overlapping (`hdev`).
    Hadamard,
    /// Overlapping Hadamard deviation (`ohdev`).
    OverlappingHadamard,
}

impl std::str::FromStr for Deviation {
    type Err = String;
    /// allantools' names: `oadev`, `mdev`, `tdev`, `hdev`, `ohdev`.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Ok(match s.trim().to_ascii_lowercase().as_str() {
            "oadev" => Self::OverlappingAllan,
            "mdev" => Self::ModifiedAllan,
            "tdev" => Self::Time,
            "hdev" => Self::Hadamard,
            "ohdev" => Self::OverlappingHadamard,
            _ => {
                return Err(format!(
                    "deviation `{s}`: use oadev, mdev, tdev, hdev or ohdev"
                ));
            }
        })
    }
}

/// A deviation curve: at each cluster time the deviation, its error bar and its `n`.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[non_exhaustive]
pub struct StabilityCurve {
    /// Which deviation.
    pub kind: Deviation,
    /// Cluster times, s.
    pub tau_s: Vec<f64>,
    /// The deviation at each (in the samples' units; TDEV in the samples' units times s).
    pub dev: Vec<f64>,
    /// Its error bar, `dev / sqrt(n)`.
    pub error: Vec<f64>,
    /// The number of terms behind each value (allantools' `n`).
    pub terms: Vec<usize>,
}

/// The deviation `kind` of rate `samples` taken at `rate_hz`, at the cluster times `taus`.
///
/// ```
/// use imu_allan::{stability, Deviation, Taus};
/// // White rate noise: the modified Allan deviation falls as tau^-1/2 too, below the
/// // overlapping one (by sqrt(1/2) at large m for white frequency noise).
/// let y: Vec<f64> = (0..20_000u64).map(|i| ((i * 2654435761) % 1000) as f64 / 1000.0 - 0.5).collect();
/// let o = stability(&y, 10.0, Taus::Octave, Deviation::OverlappingAllan)?;
/// let m = stability(&y, 10.0, Taus::Octave, Deviation::ModifiedAllan)?;
/// assert!(m.dev[4] < o.dev[4]);
/// let t = stability(&y, 10.0, Taus::Octave, Deviation::Time)?;
/// assert!((t.dev[4] - t.tau_s[4] * m.dev[4] / 3f64.sqrt()).abs() < 1e-15);
/// # Ok::<(), imu_allan::AllanError>(())
/// ```
pub fn stability(
    samples: &[f64],
    rate_hz: f64,
    taus: Taus,
    kind: Deviation,
) -> Result<StabilityCurve, AllanError> {
    if kind == Deviation::OverlappingAllan {
        // The one implementation of it (blocked summation for long signals).
        let a = crate::overlapping_adev(samples, rate_hz, taus)?;
        let error = a
            .adev
            .iter()
            .zip(&a.terms)
            .map(|(d, n)| d / (*n as f64).sqrt())
            .collect();
        return Ok(StabilityCurve {
            kind,
            tau_s: a.tau_s,
            dev: a.adev,
            error,
            terms: a.terms,
        });
    }
    let x = phase_of(samples, rate_hz)?;
    let np = x.len();
    let tau0 = 1.0 / rate_hz;
    let mut out = StabilityCurve {
        kind,
        tau_s: Vec::new(),
        dev: Vec::new(),
        error: Vec::new(),
        terms: Vec::new(),
    };
    for m in cluster_factors(np, rate_hz, &taus) {
        let tau = m as f64 * tau0;
        let (dev, n) = match kind {
            Deviation::ModifiedAllan | Deviation::Time => {
                let (md, n) = modified(&x, m, tau);
                match kind {
                    Deviation::Time => (tau * md / 3f64.sqrt(), n),
                    _ => (md, n),
                }
            }
            _ => {
                let stride = if kind == Deviation::Hadamard { m } else { 1 };
                let (mut s, mut n) = (0.0, 0usize);
                let mut i = 0;
                while i + 3 * m < np {
                    s += (x[i + 3 * m] - 3.0 * x[i + 2 * m] + 3.0 * x[i + m] - x[i]).powi(2);
                    n += 1;
                    i += stride;
                }
                ((s / 6.0 / n.max(1) as f64).sqrt() / tau, n)
            }
        };
        if n > 1 {
            out.tau_s.push(tau);
            out.dev.push(dev);
            out.error.push(dev / (n as f64).sqrt());
            out.terms.push(n);
        }
    }
    if out.tau_s.is_empty() {
        return Err(AllanError::TooShort(samples.len()));
    }
    Ok(out)
}

/// The modified Allan deviation at `m` and its `n`: the inner sums of eq. 14 advanced by one
/// phase point at a time (as adev_lib.c and allantools do), `O(N)` per `m`.
fn modified(x: &[f64], m: usize, tau: f64) -> (f64, usize) {
    let np = x.len();
    if np < 3 * m {
        return (f64::NAN, 1);
    }
    let mut v: f64 = (0..m).map(|i| x[i + 2 * m] - 2.0 * x[i + m] + x[i]).sum();
    let mut s = v * v;
    let e = np - 3 * m;
    for i in 0..e {
        v += x[i + 3 * m] - 3.0 * x[i + 2 * m] + 3.0 * x[i + m] - x[i];
        s += v * v;
    }
    let n = e + 1;
    (
        (s / (2.0 * (m * m) as f64 * tau * tau * n as f64)).sqrt(),
        n,
    )
}
