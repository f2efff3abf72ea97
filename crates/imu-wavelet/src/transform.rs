//! One-level and multi-level discrete wavelet transforms (Mallat's algorithm), with the
//! coefficient lengths, extension modes and edge handling of PyWavelets.
//!
//! Analysis, per level, for filter `f` of length `L` and signal `x` of length `N`:
//!
//! ```text
//! c[o] = sum_j f[j] x~(2o + 1 - j),          o = 0 .. floor((N + L - 1) / 2)
//! ```
//!
//! with `x~` the extended signal ([`Mode`]). Periodization instead uses
//! `c[o] = sum_j f[j] x(L/2 + 2o - j mod N')`, `N' = N` rounded up to even (an odd signal
//! repeats its last sample), `ceil(N / 2)` coefficients. Synthesis is the transpose:
//!
//! ```text
//! y[2k + j - (L - 2)] += cA[k] rec_lo[j] + cD[k] rec_hi[j],   2M - L + 2 outputs
//! ```
//!
//! (periodization: `y[(2k + j - L/2 + 1) mod 2M]`, `2M` outputs).

use crate::{Mode, Wavelet, WaveletError};

/// Longest filter any wavelet here has (db20, sym20: 40; coif5: 30).
const MAX_FILTER: usize = 64;

/// The deepest useful level, `floor(log2(N / (L - 1)))` (0 when `N < L - 1`), as
/// `pywt.dwt_max_level`.
///
/// ```
/// use imu_wavelet::dwt_max_level;
/// assert_eq!(dwt_max_level(1000, 8), 7);
/// assert_eq!(dwt_max_level(5, 8), 0);
/// ```
pub fn dwt_max_level(len: usize, filter_len: usize) -> usize {
    if filter_len < 2 || len < filter_len - 1 {
        return 0;
    }
    let ratio = len / (filter_len - 1);
    (usize::BITS - 1 - ratio.leading_zeros()) as usize
}

/// The number of coefficients one level produces, as `pywt.dwt_coeff_len`.
///
/// ```
/// use imu_wavelet::{dwt_coeff_len, Mode};
/// assert_eq!(dwt_coeff_len(33, 8, Mode::Symmetric), 20);
/// assert_eq!(dwt_coeff_len(33, 8, Mode::Periodization), 17);
/// ```
pub fn dwt_coeff_len(len: usize, filter_len: usize, mode: Mode) -> usize {
    match mode {
        Mode::Periodization => len.div_ceil(2),
        _ => (len + filter_len - 1) / 2,
    }
}

pub(crate) fn check_signal(x: &[f64], mode: Mode) -> Result<(), WaveletError> {
    if x.is_empty() {
        return Err(WaveletError::Empty);
    }
    if x.len() < 2 && matches!(mode, Mode::Reflect | Mode::Antireflect) {
        return Err(WaveletError::TooShortForMode {
            mode: mode.name(),
            len: x.len(),
        });
    }
    if let Some((index, &value)) = x.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(WaveletError::NonFinite { index, value });
    }
    Ok(())
}

fn reversed(f: &[f64]) -> [f64; MAX_FILTER] {
    let mut r = [0.0; MAX_FILTER];
    for (k, v) in f.iter().rev().enumerate() {
        r[k] = *v;
    }
    r
}

/// Outputs computed side by side in the vector kernels.
const LANES: usize = 4;

/// A filter's taps as seen by `LANES` outputs side by side: row `m` holds, for each lane
/// `t`, the tap that multiplies the `m`-th value after the first lane's start when lane `t`
/// starts `stride * t` later (zero where lane `t`'s filter does not reach). Broadcasting
/// each value and adding row times value adds every lane's terms in its own tap order.
struct Shifted {
    rows: [[f64; LANES]; MAX_FILTER + 2 * (LANES - 1)],
}

impl Shifted {
    fn new(taps: &[f64], stride: usize) -> Self {
        let mut rows = [[0.0; LANES]; MAX_FILTER + 2 * (LANES - 1)];
        for (m, row) in rows.iter_mut().enumerate() {
            for (t, r) in row.iter_mut().enumerate() {
                if let Some(j) = m.checked_sub(stride * t) {
                    *r = taps.get(j).copied().unwrap_or(0.0);
                }
            }
        }
        Self { rows }
    }

    /// Row `q` holds, for lane `t`, the tap `q + t - (LANES - 1)` (zero where there is
    /// none): the taps a coefficient at offset `q - (LANES - 1)` before the first lane
    /// gives `LANES` consecutive outputs.
    fn rising(taps: &[f64]) -> Self {
        let mut rows = [[0.0; LANES]; MAX_FILTER + 2 * (LANES - 1)];
        for (q, row) in rows.iter_mut().enumerate() {
            for (t, r) in row.iter_mut().enumerate() {
                if let Some(j) = (q + t).checked_sub(LANES - 1) {
                    *r = taps.get(j).copied().unwrap_or(0.0);
                }
            }
        }
        Self { rows }
    }
}

/// Analysis outputs whose windows lie inside the signal: output `k` is
/// `(sum_j lo_r[j] x[s0 + 2k + j], sum_j hi_r[j] x[s0 + 2k + j])`, each sum taken in
/// increasing `j`. Four outputs at a time share the loads (a value broadcast against a row
/// of [`Shifted`] taps, so the four sums vectorise without shuffles); the rest one by one
/// in the same order, so that every output is the same to the last bit however the outputs
/// are grouped. Compiled a second time for AVX2 (chosen at run time).
#[multiversion::multiversion(targets("x86_64+avx2+fma"))]
fn dwt_interior(
    x: &[f64],
    (lo_r, hi_r): (&[f64], &[f64]),
    (lo4, hi4): (&Shifted, &Shifted),
    s0: usize,
    ca: &mut [f64],
    cd: &mut [f64],
) {
    let f = lo_r.len();
    let span = f + 2 * (LANES - 1);
    let mut ca_groups = ca.chunks_exact_mut(LANES);
    let mut cd_groups = cd.chunks_exact_mut(LANES);
    let mut s = s0;
    for (ga, gd) in (&mut ca_groups).zip(&mut cd_groups) {
        let (mut a, mut d) = ([0.0; LANES], [0.0; LANES]);
        for ((v, rl), rh) in x[s..s + span].iter().zip(&lo4.rows).zip(&hi4.rows) {
            for t in 0..LANES {
                a[t] += rl[t] * v;
                d[t] += rh[t] * v;
            }
        }
        ga.copy_from_slice(&a);
        gd.copy_from_slice(&d);
        s += 2 * LANES;
    }
    for (ca, cd) in ca_groups
        .into_remainder()
        .iter_mut()
        .zip(cd_groups.into_remainder())
    {
        let (mut a, mut d) = (0.0, 0.0);
        for ((v, l), h) in x[s..s + f].iter().zip(lo_r).zip(hi_r) {
            a += l * v;
            d += h * v;
        }
        *ca = a;
        *cd = d;
        s += 2;
    }
}

/// Below this many outputs a transform step runs on the calling thread.
pub const PARALLEL_MIN_LEN: usize = 1 << 18;

/// The number of threads for `threads` (0: the available cores) and a step of `len`
/// outputs.
fn step_threads(threads: usize, len: usize) -> usize {
    if threads == 1 || len < PARALLEL_MIN_LEN {
        return 1;
    }
    let t = match threads {
        0 => std::thread::available_parallelism().map_or(1, |n| n.get()),
        t => t,
    };
    t.clamp(1, len / (PARALLEL_MIN_LEN / 2))
}

/// A step's work on one chunk: `(first output, chunk of cA, chunk of cD)`.
type ChunkWork<'a> = dyn Fn(usize, &mut [f64], &mut [f64]) + Sync + 'a;

/// Runs `work(start, chunk_a, chunk_b)` over `threads` contiguous chunks of two equally
/// long output slices. Every output element is computed the same way whatever the chunks,
/// so the result does not depend on the threads, to the last bit.
fn in_chunks(a: &mut [f64], b: &mut [f64], threads: usize, work: &ChunkWork<'_>) {
    if threads <= 1 {
        work(0, a, b);
        return;
    }
    let size = a.len().div_ceil(threads);
    let chunks = a.chunks_mut(size).zip(b.chunks_mut(size)).enumerate();
    imu_threads::map(chunks.collect(), |(k, (ca, cb))| work(k * size, ca, cb));
}

/// One analysis step into reused buffers (cleared and filled), on up to `threads` threads.
pub(crate) fn dwt_into(
    x: &[f64],
    w: &Wavelet,
    mode: Mode,
    ca: &mut Vec<f64>,
    cd: &mut Vec<f64>,
    threads: usize,
) {
    let f = w.dec_lo().len();
    let n = x.len();
    let out = dwt_coeff_len(n, f, mode);
    ca.clear();
    cd.clear();
    ca.resize(out, 0.0);
    cd.resize(out, 0.0);
    let threads = step_threads(threads, out);
    in_chunks(ca, cd, threads, &|start, a, d| {
        dwt_range(x, w, mode, start, a, d);
    });
}

/// Outputs `start .. start + ca.len()` of one analysis step.
fn dwt_range(x: &[f64], w: &Wavelet, mode: Mode, start: usize, ca: &mut [f64], cd: &mut [f64]) {
    let (lo, hi) = (w.dec_lo(), w.dec_hi());
    let f = lo.len();
    let (lo_r, hi_r) = (reversed(lo), reversed(hi));
    let (lo_r, hi_r) = (&lo_r[..f], &hi_r[..f]);
    let n = x.len();
    // Output o reads x at indices first(o) - (f - 1) ..= first(o).
    let (first0, period) = match mode {
        Mode::Periodization => (f / 2, n + n % 2),
        _ => (1, 0),
    };
    let at = |idx: isize| -> f64 {
        if mode == Mode::Periodization {
            let r = idx.rem_euclid(period as isize) as usize;
            if r < n { x[r] } else { x[n - 1] }
        } else {
            mode.extend(x, idx)
        }
    };
    // Output o reads its window x[i + 1 - f ..= i], i = first0 + 2 o: inside the signal
    // for the outputs `inner`; the others extend the signal by the mode.
    let len = ca.len();
    let inner_first = (f.saturating_sub(1 + first0)).div_ceil(2);
    let inner_end = if n > first0 {
        (n - first0).div_ceil(2)
    } else {
        0
    };
    let lo_k = inner_first.saturating_sub(start).min(len);
    let hi_k = inner_end.saturating_sub(start).clamp(lo_k, len);
    if hi_k > lo_k {
        let (lo4, hi4) = (Shifted::new(lo_r, 2), Shifted::new(hi_r, 2));
        let s0 = first0 + 2 * (start + lo_k) + 1 - f;
        dwt_interior(
            x,
            (lo_r, hi_r),
            (&lo4, &hi4),
            s0,
            &mut ca[lo_k..hi_k],
            &mut cd[lo_k..hi_k],
        );
    }
    for k in (0..lo_k).chain(hi_k..len) {
        let i = first0 + 2 * (start + k);
        let (mut a, mut d) = (0.0, 0.0);
        for j in 0..f {
            let v = at(i as isize - j as isize);
            a += lo[j] * v;
            d += hi[j] * v;
        }
        ca[k] = a;
        cd[k] = d;
    }
}

/// One level of analysis: `(cA, cD)`, as `pywt.dwt`.
///
/// ```
/// use imu_wavelet::{dwt, Mode, Wavelet};
/// let haar = Wavelet::from_name("haar").unwrap();
/// let (a, d) = dwt(&[1.0, 3.0, 5.0, 7.0], &haar, Mode::Symmetric).unwrap();
/// let s = 2f64.sqrt();
/// assert!((a[0] - 4.0 / s).abs() < 1e-12 && (d[0] + 2.0 / s).abs() < 1e-12);
/// ```
pub fn dwt(x: &[f64], w: &Wavelet, mode: Mode) -> Result<(Vec<f64>, Vec<f64>), WaveletError> {
    check_signal(x, mode)?;
    let (mut a, mut d) = (Vec::new(), Vec::new());
    dwt_into(x, w, mode, &mut a, &mut d, 1);
    Ok((a, d))
}

/// The synthesis output length for `m` coefficients, or an error when they are too few.
fn idwt_len(m: usize, f: usize, mode: Mode) -> Result<usize, WaveletError> {
    let len = match mode {
        Mode::Periodization => 2 * m,
        _ => (2 * m + 2).saturating_sub(f),
    };
    if len == 0 {
        return Err(WaveletError::CoefficientShape(format!(
            "{m} coefficients are too few for a filter of length {f}"
        )));
    }
    Ok(len)
}

/// One synthesis step into a reused buffer, on up to `threads` threads.
pub(crate) fn idwt_into(
    ca: &[f64],
    cd: &[f64],
    w: &Wavelet,
    mode: Mode,
    y: &mut Vec<f64>,
    threads: usize,
) -> Result<(), WaveletError> {
    if ca.len() != cd.len() {
        return Err(WaveletError::CoefficientShape(format!(
            "approximation has {} coefficients, detail {}",
            ca.len(),
            cd.len()
        )));
    }
    let f = w.rec_lo().len();
    let len = idwt_len(ca.len(), f, mode)?;
    y.clear();
    y.resize(len, 0.0);
    let threads = step_threads(threads, len);
    if threads <= 1 {
        idwt_range(ca, cd, w, mode, len, 0, y);
        return Ok(());
    }
    let size = len.div_ceil(threads);
    imu_threads::map(y.chunks_mut(size).enumerate().collect(), |(k, chunk)| {
        idwt_range(ca, cd, w, mode, len, k * size, chunk)
    });
    Ok(())
}

/// The offset of a synthesis step: coefficient `k` reaches outputs `2k - shift ..` for `f`
/// outputs (before any wrapping).
fn synthesis_shift(mode: Mode, f: usize) -> isize {
    match mode {
        Mode::Periodization => f as isize / 2 - 1,
        _ => f as isize - 2,
    }
}

/// Outputs `t0 .. t0 + y.len()` of a synthesis step of `len` outputs (`y` zeroed).
///
/// Each output is the sum of the contributions of the coefficients `k` that reach it, added
/// in increasing `k`, whichever way it is computed: the outputs that only coefficients wholly
/// inside the signal reach are gathered four at a time ([`idwt_interior`]), the few at the
/// ends scattered from their coefficients ([`idwt_scatter`]). A chunk's outputs are bitwise
/// those of the whole.
fn idwt_range(
    ca: &[f64],
    cd: &[f64],
    w: &Wavelet,
    mode: Mode,
    len: usize,
    t0: usize,
    y: &mut [f64],
) {
    let f = w.rec_lo().len();
    let m = ca.len();
    let t1 = t0 + y.len();
    let shift = synthesis_shift(mode, f);
    // Coefficients whose footprint lies inside the outputs: k_first ..= k_last; the outputs
    // that only they reach: t_first ..= t_last.
    let k_first = (shift.max(0) as usize).div_ceil(2);
    let k_last = ((len as isize - f as isize + shift).max(-1) / 2).min(m as isize - 1);
    let (lo_t, hi_t) = if k_last >= k_first as isize {
        let t_first = (2 * k_first as isize + f as isize - 2 - shift).max(0) as usize;
        let t_last = 2 * k_last + 1 - shift;
        (
            t_first.clamp(t0, t1),
            ((t_last + 1).max(0) as usize).clamp(t0, t1),
        )
    } else {
        (t1, t1)
    };
    if hi_t > lo_t {
        let (lo, hi) = (w.rec_lo(), w.rec_hi());
        let (lo4, hi4) = (Shifted::rising(lo), Shifted::rising(hi));
        idwt_interior(
            (ca, cd),
            (lo, hi),
            (&lo4, &hi4),
            shift,
            lo_t,
            &mut y[lo_t - t0..hi_t - t0],
        );
        idwt_scatter(ca, cd, w, mode, len, t0, &mut y[..lo_t - t0]);
        idwt_scatter(ca, cd, w, mode, len, hi_t, &mut y[hi_t - t0..]);
    } else {
        idwt_scatter(ca, cd, w, mode, len, t0, y);
    }
}

/// Synthesis outputs `t .. t + y.len()` that only coefficients inside the signal reach:
/// output `t` is `sum_k (ca[k] lo[j] + cd[k] hi[j])`, `j = t - 2k + shift`, in increasing
/// `k`. Four outputs at a time share each coefficient (broadcast against a row of
/// [`Shifted::rising`] taps); the rest one by one in the same order. Compiled a second time
/// for AVX2 (chosen at run time).
#[multiversion::multiversion(targets("x86_64+avx2+fma"))]
fn idwt_interior(
    (ca, cd): (&[f64], &[f64]),
    (lo, hi): (&[f64], &[f64]),
    (lo4, hi4): (&Shifted, &Shifted),
    shift: isize,
    t_start: usize,
    y: &mut [f64],
) {
    let f = lo.len() as isize;
    // The coefficients that reach output t: k_min(t) ..= k_max(t).
    let k_min = |t: usize| ((t as isize + shift - f + 1).max(0) as usize).div_ceil(2);
    let k_max = |t: usize| ((t as isize + shift) / 2) as usize;
    let mut groups = y.chunks_exact_mut(LANES);
    let mut t = t_start;
    for g in &mut groups {
        let mut acc = [0.0; LANES];
        for k in k_min(t)..=k_max(t + LANES - 1) {
            // The first lane's offset from the coefficient's first output, plus LANES - 1.
            let q = (t as isize - 2 * k as isize + shift + LANES as isize - 1) as usize;
            let (a, d) = (ca[k], cd[k]);
            let (rl, rh) = (&lo4.rows[q], &hi4.rows[q]);
            for l in 0..LANES {
                acc[l] += a * rl[l] + d * rh[l];
            }
        }
        g.copy_from_slice(&acc);
        t += LANES;
    }
    for out in groups.into_remainder() {
        let mut acc = 0.0;
        for k in k_min(t)..=k_max(t) {
            let j = (t as isize - 2 * k as isize + shift) as usize;
            acc += ca[k] * lo[j] + cd[k] * hi[j];
        }
        *out = acc;
        t += 1;
    }
}

/// Outputs `t0 .. t0 + y.len()` of a synthesis step (`y` zeroed), scattered from every
/// coefficient that reaches them, in increasing `k`.
fn idwt_scatter(
    ca: &[f64],
    cd: &[f64],
    w: &Wavelet,
    mode: Mode,
    len: usize,
    t0: usize,
    y: &mut [f64],
) {
    if y.is_empty() {
        return;
    }
    let (lo, hi) = (w.rec_lo(), w.rec_hi());
    let f = lo.len();
    let m = ca.len();
    let t1 = t0 + y.len();
    let shift = synthesis_shift(mode, f);
    // Coefficients whose unwrapped footprint `base .. base + f` meets `t0 .. t1`, and (for
    // periodization) those that wrap around an end, in increasing k.
    let base = |k: usize| 2 * k as isize - shift;
    let k_first = ((t0 as isize + shift - f as isize + 1).max(0) as usize)
        .div_ceil(2)
        .min(m);
    let k_end = (((t1 as isize + shift - 1).max(-1) + 2) as usize / 2).min(m);
    let wraps = |k: usize| base(k) < 0 || base(k) as usize + f > len;
    let mut ks: Vec<std::ops::Range<usize>> = Vec::with_capacity(3);
    if mode == Mode::Periodization {
        let lead = (0..m).take_while(|&k| wraps(k)).count();
        let tail = (0..m).rev().take_while(|&k| wraps(k)).count();
        ks.push(0..lead.min(k_first));
        ks.push(k_first..k_end);
        ks.push((m - tail).max(k_end)..m);
    } else {
        ks.push(k_first..k_end);
    }
    for k in ks.into_iter().flatten() {
        let (a, d) = (ca[k], cd[k]);
        let b = base(k);
        if b >= t0 as isize && b as usize + f <= t1 {
            let dst = &mut y[b as usize - t0..b as usize - t0 + f];
            for j in 0..f {
                dst[j] += a * lo[j] + d * hi[j];
            }
        } else {
            for j in 0..f {
                let t = b + j as isize;
                let t = match mode {
                    Mode::Periodization => t.rem_euclid(len as isize),
                    _ if (0..len as isize).contains(&t) => t,
                    _ => continue,
                };
                if (t0 as isize..t1 as isize).contains(&t) {
                    y[t as usize - t0] += a * lo[j] + d * hi[j];
                }
            }
        }
    }
}

/// One level of synthesis, as `pywt.idwt`.
///
/// ```
/// use imu_wavelet::{dwt, idwt, Mode, Wavelet};
/// let w = Wavelet::from_name("db2").unwrap();
/// let x = [1.0, -2.0, 0.5, 4.0, 3.0, 3.5];
/// let (a, d) = dwt(&x, &w, Mode::Symmetric).unwrap();
/// let y = idwt(&a, &d, &w, Mode::Symmetric).unwrap();
/// assert!(x.iter().zip(&y).all(|(p, q)| (p - q).abs() < 1e-12));
/// ```
pub fn idwt(ca: &[f64], cd: &[f64], w: &Wavelet, mode: Mode) -> Result<Vec<f64>, WaveletError> {
    let mut y = Vec::new();
    idwt_into(ca, cd, w, mode, &mut y, 1)?;
    Ok(y)
}

/// A multi-level decomposition, as `pywt.wavedec`, with the original length kept so that
/// the reconstruction can be trimmed to it.
#[derive(Clone, Debug, PartialEq)]
pub struct Decomposition {
    /// The wavelet.
    pub wavelet: Wavelet,
    /// The extension mode.
    pub mode: Mode,
    /// Length of the decomposed signal.
    pub signal_len: usize,
    /// Approximation coefficients of the deepest level.
    pub approximation: Vec<f64>,
    /// Detail coefficients, deepest level first (`cD_n, ..., cD_1`), as PyWavelets orders them.
    pub details: Vec<Vec<f64>>,
}

impl Decomposition {
    /// Number of levels.
    pub fn level(&self) -> usize {
        self.details.len()
    }

    /// The coefficients in PyWavelets' list order, `[cA_n, cD_n, ..., cD_1]`.
    pub fn to_list(&self) -> Vec<Vec<f64>> {
        std::iter::once(self.approximation.clone())
            .chain(self.details.iter().cloned())
            .collect()
    }

    /// Reconstructs the signal (`pywt.waverec`), trimmed to the decomposed length.
    pub fn reconstruct(&self) -> Result<Vec<f64>, WaveletError> {
        let mut y = reconstruct(&self.approximation, &self.details, &self.wavelet, self.mode)?;
        y.truncate(self.signal_len);
        Ok(y)
    }
}

/// Multi-level decomposition, as `pywt.wavedec(x, wavelet, mode, level)`; `level: None`
/// goes to [`dwt_max_level`]. A level above the maximum is an error (PyWavelets only warns:
/// every coefficient would then be dominated by the edges).
///
/// ```
/// use imu_wavelet::{wavedec, Mode, Wavelet};
/// let x: Vec<f64> = (0..100).map(|i| (i as f64 * 0.3).sin()).collect();
/// let dec = wavedec(&x, &Wavelet::from_name("db4").unwrap(), Mode::Symmetric, None).unwrap();
/// assert_eq!(dec.level(), 3);
/// let lens: Vec<usize> = dec.to_list().iter().map(Vec::len).collect();
/// assert_eq!(lens, vec![18, 18, 30, 53]); // floor((N + 7) / 2) per level
/// let y = dec.reconstruct().unwrap();
/// assert!(x.iter().zip(&y).all(|(a, b)| (a - b).abs() < 1e-10));
/// ```
pub fn wavedec(
    x: &[f64],
    w: &Wavelet,
    mode: Mode,
    level: Option<usize>,
) -> Result<Decomposition, WaveletError> {
    check_signal(x, mode)?;
    let max = dwt_max_level(x.len(), w.filter_len());
    let level = match level {
        None => max,
        Some(l) if l > max => {
            return Err(WaveletError::LevelTooHigh {
                level: l,
                max,
                len: x.len(),
                wavelet: w.name(),
                filter_len: w.filter_len(),
            });
        }
        Some(l) => l,
    };
    let mut details = Vec::with_capacity(level);
    // The first level reads the input in place; later ones ping-pong two buffers.
    let mut a = Vec::new();
    let mut next = Vec::new();
    for lvl in 0..level {
        let mut d = Vec::new();
        let src: &[f64] = if lvl == 0 { x } else { &a };
        dwt_into(src, w, mode, &mut next, &mut d, 1);
        details.push(d);
        std::mem::swap(&mut a, &mut next);
    }
    if level == 0 {
        a = x.to_vec();
    }
    details.reverse();
    Ok(Decomposition {
        wavelet: *w,
        mode,
        signal_len: x.len(),
        approximation: a,
        details,
    })
}

fn reconstruct(
    approximation: &[f64],
    details: &[Vec<f64>],
    w: &Wavelet,
    mode: Mode,
) -> Result<Vec<f64>, WaveletError> {
    let mut a = approximation.to_vec();
    let mut next = Vec::new();
    for d in details {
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
        idwt_into(&a, d, w, mode, &mut next, 1)?;
        std::mem::swap(&mut a, &mut next);
    }
    Ok(a)
}

/// Multi-level reconstruction from PyWavelets' list `[cA_n, cD_n, ..., cD_1]`, as
/// `pywt.waverec` (not trimmed: an odd-length signal comes back one sample longer in some
/// modes; [`Decomposition::reconstruct`] trims).
///
/// ```
/// use imu_wavelet::{waverec, wavedec, Mode, Wavelet};
/// let w = Wavelet::from_name("sym4").unwrap();
/// let x: Vec<f64> = (0..31).map(|i| i as f64).collect();
/// let dec = wavedec(&x, &w, Mode::Periodization, Some(2)).unwrap();
/// let y = waverec(&dec.to_list(), &w, Mode::Periodization).unwrap();
/// assert_eq!(y.len(), 32);
/// ```
pub fn waverec(coeffs: &[Vec<f64>], w: &Wavelet, mode: Mode) -> Result<Vec<f64>, WaveletError> {
    let (first, rest) = coeffs
        .split_first()
        .ok_or_else(|| WaveletError::CoefficientShape("no coefficient arrays".into()))?;
    reconstruct(first, rest, w, mode)
}

#[cfg(test)]
mod chunk_tests {
    use super::*;

    /// Any split of a step's outputs into chunks gives the whole step's outputs to the last
    /// bit, in every mode, for short and long filters and odd and even lengths (so outputs
    /// computed four at a time equal those computed one by one); and the synthesis equals
    /// the scatter from every coefficient, to the last bit.
    #[test]
    fn chunks_are_bitwise_the_whole() {
        let modes = [
            Mode::Zero,
            Mode::Constant,
            Mode::Symmetric,
            Mode::Reflect,
            Mode::Periodic,
            Mode::Smooth,
            Mode::Antisymmetric,
            Mode::Antireflect,
            Mode::Periodization,
        ];
        for name in ["haar", "db4", "sym8", "coif3"] {
            let w = Wavelet::from_name(name).unwrap();
            for mode in modes {
                for n in [w.filter_len() + 3, 57, 64, 203] {
                    let x: Vec<f64> = (0..n)
                        .map(|i| ((i * 7919) % 101) as f64 / 7.0 - 3.0)
                        .collect();
                    let (mut a, mut d) = (Vec::new(), Vec::new());
                    dwt_into(&x, &w, mode, &mut a, &mut d, 1);
                    let mut y = Vec::new();
                    idwt_into(&a, &d, &w, mode, &mut y, 1).unwrap();
                    for split in [1, 2, 5, a.len() / 2, a.len().saturating_sub(1)] {
                        let split = split.clamp(1, a.len());
                        let (mut ca, mut cd) = (vec![0.0; a.len()], vec![0.0; a.len()]);
                        let (a1, a2) = ca.split_at_mut(split);
                        let (d1, d2) = cd.split_at_mut(split);
                        dwt_range(&x, &w, mode, 0, a1, d1);
                        dwt_range(&x, &w, mode, split, a2, d2);
                        assert!(
                            ca.iter().zip(&a).all(|(p, q)| p.to_bits() == q.to_bits())
                                && cd.iter().zip(&d).all(|(p, q)| p.to_bits() == q.to_bits()),
                            "{name} {mode:?} n {n} dwt split {split}"
                        );
                    }
                    // The gathered interior against the scatter from every coefficient.
                    let mut z = vec![0.0; y.len()];
                    idwt_scatter(&a, &d, &w, mode, y.len(), 0, &mut z);
                    assert!(
                        z.iter().zip(&y).all(|(p, q)| p.to_bits() == q.to_bits()),
                        "{name} {mode:?} n {n} gather vs scatter"
                    );
                    for split in [1, 3, y.len() / 2, y.len() - 1] {
                        let split = split.clamp(1, y.len());
                        let mut z = vec![0.0; y.len()];
                        let (z1, z2) = z.split_at_mut(split);
                        idwt_range(&a, &d, &w, mode, y.len(), 0, z1);
                        idwt_range(&a, &d, &w, mode, y.len(), split, z2);
                        assert!(
                            z.iter().zip(&y).all(|(p, q)| p.to_bits() == q.to_bits()),
                            "{name} {mode:?} n {n} idwt split {split}"
                        );
                    }
                }
            }
        }
    }
}
