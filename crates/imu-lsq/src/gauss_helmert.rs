//! The combined (Gauss-Helmert) adjustment of condition equations `f(x, l) = 0`
//! (method.md section 5.3, fig. 5).
//!
//! Each observation `l_i` (a `D`-vector with cofactor `Q_i`) enters one scalar condition
//! `f(x, l_i + v_i) = 0`. Linearised at the current `x` and the current adjusted observation
//! `l_i + v_i` (Pope's rigorous iteration):
//!
//! ```text
//! a_i = df/dx,  b_i = df/dl,  w_i = f(x, l_i + v_i) - b_i . v_i
//! m_i = b_i^T Q_i b_i                       (B Q B^T is diagonal: one m_i per condition)
//! N   = sum a_i a_i^T / m_i,   n = sum a_i w_i / m_i
//! dx  = -N^-1 n,   k_i = -(a_i . dx + w_i) / m_i,   v_i = Q_i b_i k_i
//! ```
//!
//! iterated until the correction `dx` is negligible against its standard error. Then
//! `sigma0^2 = v^T P v / (n - u)` with `v^T P v = sum k_i^2 m_i`, and `C_xx = sigma0^2 N^-1`.
//! Memory: the `u x u` normal matrix and one `D`-vector `v_i` per observation; no `n x n`
//! matrix is ever formed.
//!
//! Observations may come in blocks ([`Conditions::blocks`], e.g. the poses). The sums of
//! each pass are accumulated per block and added up in block order, so that the blocks can
//! be visited on several threads ([`GaussHelmertOptions::threads`]) and the result is the
//! same, to the last bit, for any number of threads.

use nalgebra::{DVector, SMatrix, SVector};

use crate::LsqError;
use crate::gauss_markov::{Adjustment, variance_factor};
use crate::normal::{NormalEquations, RankPolicy, solve_normal_with};

mod fixed;
pub(crate) use fixed::solve_fixed;

/// Condition equations `f(x, l) = 0`, one scalar condition per `D`-dimensional observation.
///
/// `Sync`, because the solver may visit blocks of observations on several threads.
pub trait Conditions<const D: usize>: Sync {
    /// What `x` is turned into once per iteration so that each evaluation is cheap (for the
    /// magnitude condition: `M^-1` and `B`).
    type Linearization: Sync;

    /// Number of unknowns `u`.
    fn unknowns(&self) -> usize;

    /// Prepares an evaluation at `x`.
    fn prepare(&self, x: &[f64]) -> Result<Self::Linearization, LsqError>;

    /// Visits every observation and its cofactor, always in the same order.
    fn for_each_observation(&self, f: &mut dyn FnMut(&SVector<f64, D>, &SMatrix<f64, D, D>));

    /// Number of blocks the observations fall into (1 unless overridden).
    fn blocks(&self) -> usize {
        1
    }

    /// Visits the observations of block `block`, in order; the blocks one after the other
    /// must visit exactly what [`Conditions::for_each_observation`] does. The default (one
    /// block) visits everything for block 0.
    fn for_each_observation_in(
        &self,
        block: usize,
        f: &mut dyn FnMut(&SVector<f64, D>, &SMatrix<f64, D, D>),
    ) {
        if block == 0 {
            self.for_each_observation(f);
        }
    }

    /// Evaluates `f(x, l)`, writes `df/dx` into `dfdx` (length `u`) and returns
    /// `(f, df/dl)`.
    fn evaluate(
        &self,
        lin: &Self::Linearization,
        l: &SVector<f64, D>,
        dfdx: &mut [f64],
    ) -> (f64, SVector<f64, D>);
}

/// Options of the Gauss-Helmert iteration.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GaussHelmertOptions {
    /// Stop after this many iterations with [`LsqError::NotConverged`].
    pub max_iterations: usize,
    /// Converged when every correction is below `tolerance` times its standard error (or
    /// below `1e-12 (1 + |x|)`). The default, 1e-5, moves no printed figure; below about
    /// 1e-6 the corrections of an adjustment of a million samples are rounding noise
    /// (measured: they stall there instead of falling quadratically), so a smaller
    /// tolerance costs iterations and buys nothing.
    pub tolerance: f64,
    /// What to do with unobservable directions.
    pub rank_policy: RankPolicy,
    /// Threads for the passes over the observations: 0 means the available cores. Only
    /// used with more than one block and at least [`PARALLEL_MIN_OBSERVATIONS`]
    /// observations; the result does not depend on it.
    pub threads: usize,
}

/// Below this many observations the passes run on the calling thread.
pub const PARALLEL_MIN_OBSERVATIONS: usize = 20_000;

impl Default for GaussHelmertOptions {
    fn default() -> Self {
        Self {
            max_iterations: 50,
            tolerance: 1e-5,
            rank_policy: RankPolicy::Error,
            threads: 0,
        }
    }
}

/// Runs `work(block, v_block)` for every block, on `ranges.len()` threads (each a
/// contiguous range of blocks), and returns the results in block order.
fn per_block<const D: usize, T: Send>(
    ranges: &[std::ops::Range<usize>],
    v_blocks: &mut [&mut [SVector<f64, D>]],
    work: &(dyn Fn(usize, &mut [SVector<f64, D>]) -> T + Sync),
) -> Vec<T> {
    if ranges.len() <= 1 {
        return v_blocks
            .iter_mut()
            .enumerate()
            .map(|(k, vb)| work(k, vb))
            .collect();
    }
    let mut rest: &mut [&mut [SVector<f64, D>]] = v_blocks;
    let mut groups = Vec::with_capacity(ranges.len());
    for r in ranges {
        let (g, tail) = rest.split_at_mut(r.len());
        groups.push((r.start, g));
        rest = tail;
    }
    imu_threads::map(groups, |(start, g)| {
        g.iter_mut()
            .enumerate()
            .map(|(j, vb)| work(start + j, vb))
            .collect::<Vec<T>>()
    })
    .into_iter()
    .flatten()
    .collect()
}

/// Observation `l` linearised at its corrected value `l + v`: `(w, m, b)`, the misclosure
/// `w = f(x, l + v) - b . v`, `m = b^T Q b` and `b = df/dl`, with `df/dx` written into `a`.
#[inline]
fn linearise<const D: usize, C: Conditions<D>>(
    conditions: &C,
    lin: &C::Linearization,
    l: &SVector<f64, D>,
    q: &SMatrix<f64, D, D>,
    v: &SVector<f64, D>,
    a: &mut [f64],
) -> (f64, f64, SVector<f64, D>) {
    let (f, b) = conditions.evaluate(lin, &(l + v), a);
    let w = f - b.dot(v);
    let m = (b.transpose() * q * b)[(0, 0)];
    (w, m, b)
}

/// A linearised observation's new correction `v = Q b k`, `k = -(a . dx + w) / m`, and its
/// share of `v^T P v`, `k^2 m`.
#[inline]
fn correction<const D: usize>(
    a: &[f64],
    dx: &[f64],
    w: f64,
    m: f64,
    q: &SMatrix<f64, D, D>,
    b: &SVector<f64, D>,
) -> (SVector<f64, D>, f64) {
    let adx: f64 = a.iter().zip(dx).map(|(a, d)| a * d).sum();
    let k = -(adx + w) / m;
    (q * b * k, k * k * m)
}

/// Pass 1 of [`GaussHelmert::solve_named_reusing`] over block `k` for `U` unknowns known at
/// compile time: the normal equations accumulate on the stack by the whole rank-one update
/// `p a a^T`, which vectorises, where [`NormalEquations::add`] updates the upper triangle
/// in a loop. Each upper element is the same sum of the same products in the same order, so
/// the result is that of `add`, bit for bit (but for the sign of an exact zero: `add` skips
/// a row whose `p a_i` is zero). `None` where a condition's weight is zero or not finite.
fn normal_block<const D: usize, const U: usize, C: Conditions<D>>(
    conditions: &C,
    lin: &C::Linearization,
    k: usize,
    vb: &[SVector<f64, D>],
) -> Option<NormalEquations> {
    let mut n = SMatrix::<f64, U, U>::zeros();
    let mut rhs = SVector::<f64, U>::zeros();
    let mut a = SVector::<f64, U>::zeros();
    let (mut i, mut bad) = (0, false);
    conditions.for_each_observation_in(k, &mut |l, q| {
        let (w, m, _) = linearise(conditions, lin, l, q, &vb[i], a.as_mut_slice());
        if m > 0.0 && m.is_finite() && w.is_finite() {
            let pa = a * (1.0 / m);
            rhs += pa * -w;
            n += pa * a.transpose();
        } else {
            bad = true;
        }
        i += 1;
    });
    (!bad).then(|| NormalEquations::from_upper(&n, &rhs, i))
}

/// Pass 2 of [`GaussHelmert::solve_named_reusing`] over block `k` for `U` unknowns known at
/// compile time: each observation's correction `v = Q b k`, `k = -(a . dx + w) / m`, written
/// into `vb`, and the block's `v^T P v`; the same operations in the same order as the
/// general pass.
fn correction_block<const D: usize, const U: usize, C: Conditions<D>>(
    conditions: &C,
    lin: &C::Linearization,
    k: usize,
    vb: &mut [SVector<f64, D>],
    dx: &DVector<f64>,
) -> f64 {
    let dx = SVector::<f64, U>::from_iterator(dx.iter().copied());
    let mut a = SVector::<f64, U>::zeros();
    let (mut i, mut vtpv) = (0, 0.0);
    conditions.for_each_observation_in(k, &mut |l, q| {
        let (w, m, b) = linearise(conditions, lin, l, q, &vb[i], a.as_mut_slice());
        let (v, p) = correction(a.as_slice(), dx.as_slice(), w, m, q, &b);
        vb[i] = v;
        vtpv += p;
        i += 1;
    });
    vtpv
}

/// The convergence measure: the largest correction over its standard error
/// `sqrt(q_jj sigma0^2)`, a correction below `1e-12 (1 + |x_j|)` counting as none and one
/// without a finite standard error as infinite.
fn largest_scaled_correction(
    dx: &[f64],
    x: &[f64],
    cofactor_diagonal: impl Fn(usize) -> f64,
    s0sq: f64,
) -> f64 {
    dx.iter()
        .zip(x)
        .enumerate()
        .map(|(j, (d, xj))| {
            let se = (cofactor_diagonal(j) * s0sq).sqrt();
            if d.abs() <= 1e-12 * (1.0 + xj.abs()) {
                0.0
            } else if se > 0.0 && se.is_finite() {
                d.abs() / se
            } else {
                f64::INFINITY
            }
        })
        .fold(0.0_f64, f64::max)
}

/// Contiguous ranges of blocks, one per thread, with about equal observation counts.
fn partition(counts: &[usize], threads: usize) -> Vec<std::ops::Range<usize>> {
    let total: usize = counts.iter().sum();
    let threads = threads.clamp(1, counts.len().max(1));
    let mut ranges = Vec::with_capacity(threads);
    let (mut start, mut acc) = (0, 0);
    for (k, c) in counts.iter().enumerate() {
        acc += c;
        let t = ranges.len() + 1;
        if t < threads && acc * threads >= total * t {
            ranges.push(start..k + 1);
            start = k + 1;
        }
    }
    if start < counts.len() || ranges.is_empty() {
        ranges.push(start..counts.len());
    }
    ranges
}

/// The outcome of a Gauss-Helmert adjustment.
#[derive(Clone, Debug, PartialEq)]
pub struct GaussHelmertSolution {
    /// Unknowns, covariance and variance factor, as for a linear adjustment.
    pub adjustment: Adjustment,
    /// Iterations run.
    pub iterations: usize,
    /// Largest scaled correction of each iteration.
    pub corrections: Vec<f64>,
}

/// The combined adjustment (fig. 5): linearise, solve, iterate.
///
/// ```
/// use imu_lsq::{GaussHelmert, GaussHelmertOptions, Conditions, LsqError};
/// use nalgebra::{SMatrix, SVector};
/// // Fit a circle's radius r to points that should satisfy |p| - r = 0.
/// struct Circle(Vec<SVector<f64, 2>>);
/// impl Conditions<2> for Circle {
///     type Linearization = f64;
///     fn unknowns(&self) -> usize { 1 }
///     fn prepare(&self, x: &[f64]) -> Result<f64, LsqError> { Ok(x[0]) }
///     fn for_each_observation(&self, f: &mut dyn FnMut(&SVector<f64, 2>, &SMatrix<f64, 2, 2>)) {
///         for p in &self.0 { f(p, &SMatrix::identity()) }
///     }
///     fn evaluate(&self, r: &f64, l: &SVector<f64, 2>, dfdx: &mut [f64]) -> (f64, SVector<f64, 2>) {
///         dfdx[0] = -1.0;
///         (l.norm() - r, l / l.norm())
///     }
/// }
/// let pts = Circle(vec![SVector::from([2.1, 0.0]), SVector::from([0.0, -1.9]), SVector::from([-2.0, 0.05])]);
/// let sol = GaussHelmert::new(GaussHelmertOptions::default()).solve(&pts, &[1.0]).unwrap();
/// assert!((sol.adjustment.x[0] - 2.0).abs() < 0.05);
/// ```
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct GaussHelmert {
    options: GaussHelmertOptions,
}

impl GaussHelmert {
    /// A solver with these options.
    pub fn new(options: GaussHelmertOptions) -> Self {
        Self { options }
    }

    /// Runs the iteration from `x0`; `names` label unobservable combinations in errors.
    pub fn solve<const D: usize, C: Conditions<D>>(
        &self,
        conditions: &C,
        x0: &[f64],
    ) -> Result<GaussHelmertSolution, LsqError> {
        self.solve_named(conditions, x0, &[])
    }

    /// As [`GaussHelmert::solve`], naming the parameters for error messages.
    pub fn solve_named<const D: usize, C: Conditions<D>>(
        &self,
        conditions: &C,
        x0: &[f64],
        names: &[&str],
    ) -> Result<GaussHelmertSolution, LsqError> {
        self.solve_named_reusing(conditions, x0, names, &mut Vec::new())
    }

    /// As [`GaussHelmert::solve_named`], holding the observations' corrections (one per
    /// observation, `D` values each) in `corrections`, whose memory is reused: a loop of
    /// adjustments over the same observations (reweighting rounds) then holds one set of
    /// corrections, not a fresh one a round. Each call starts from zero corrections, so the
    /// result is that of [`GaussHelmert::solve_named`]; on success `corrections` holds the
    /// last iteration's.
    pub fn solve_named_reusing<const D: usize, C: Conditions<D>>(
        &self,
        conditions: &C,
        x0: &[f64],
        names: &[&str],
        corrections: &mut Vec<SVector<f64, D>>,
    ) -> Result<GaussHelmertSolution, LsqError> {
        let u = conditions.unknowns();
        if x0.len() != u {
            return Err(LsqError::InvalidOption(format!(
                "{} start values for {u} unknowns",
                x0.len()
            )));
        }
        let opts = self.options;
        let mut x = DVector::from_column_slice(x0);
        let nb = conditions.blocks().max(1);
        let mut counts = vec![0usize; nb];
        for (k, c) in counts.iter_mut().enumerate() {
            conditions.for_each_observation_in(k, &mut |_, _| *c += 1);
        }
        let n_obs: usize = counts.iter().sum();
        if n_obs < u {
            return Err(LsqError::TooFewObservations {
                observations: n_obs,
                unknowns: u,
            });
        }
        let threads = if nb > 1 && n_obs >= PARALLEL_MIN_OBSERVATIONS {
            match opts.threads {
                0 => std::thread::available_parallelism().map_or(1, |n| n.get()),
                t => t,
            }
        } else {
            1
        };
        let ranges = partition(&counts, threads);
        corrections.clear();
        corrections.resize(n_obs, SVector::zeros());
        let v = corrections;
        let mut scaled_corrections = Vec::new();
        for iteration in 1..=opts.max_iterations {
            let lin = conditions.prepare(x.as_slice())?;
            let mut v_blocks: Vec<&mut [SVector<f64, D>]> = Vec::with_capacity(nb);
            let mut rest: &mut [SVector<f64, D>] = v;
            for c in &counts {
                let (head, tail) = rest.split_at_mut(*c);
                v_blocks.push(head);
                rest = tail;
            }
            // Pass 1: normal equations at the current point, per block; on the stack for the
            // calibration models' sizes.
            let pass1 = |k: usize, vb: &mut [SVector<f64, D>]| -> Option<NormalEquations> {
                match u {
                    3 => return normal_block::<D, 3, C>(conditions, &lin, k, vb),
                    9 => return normal_block::<D, 9, C>(conditions, &lin, k, vb),
                    12 => return normal_block::<D, 12, C>(conditions, &lin, k, vb),
                    _ => {}
                }
                let mut ne = NormalEquations::new(u);
                let mut a = vec![0.0; u];
                let (mut i, mut bad) = (0, false);
                conditions.for_each_observation_in(k, &mut |l, q| {
                    let (w, m, _) = linearise(conditions, &lin, l, q, &vb[i], &mut a);
                    if m > 0.0 && m.is_finite() && w.is_finite() {
                        ne.add(&a, -w, 1.0 / m);
                    } else {
                        bad = true;
                    }
                    i += 1;
                });
                (!bad).then_some(ne)
            };
            let mut ne = NormalEquations::new(u);
            for block in per_block(&ranges, &mut v_blocks, &pass1) {
                let Some(block) = block else {
                    return Err(LsqError::NonFinite(
                        "condition weight b^T Q b (zero or non-finite)",
                    ));
                };
                ne.merge(&block);
            }
            let n_matrix = ne.matrix();
            let sol = solve_normal_with(&n_matrix, &ne.rhs(), opts.rank_policy, names, false)?;
            let dx = sol.x;
            // Pass 2: corrections to the observations, and v^T P v, per block.
            let pass2 = |k: usize, vb: &mut [SVector<f64, D>]| -> f64 {
                match u {
                    3 => return correction_block::<D, 3, C>(conditions, &lin, k, vb, &dx),
                    9 => return correction_block::<D, 9, C>(conditions, &lin, k, vb, &dx),
                    12 => return correction_block::<D, 12, C>(conditions, &lin, k, vb, &dx),
                    _ => {}
                }
                let mut a = vec![0.0; u];
                let (mut i, mut vtpv) = (0, 0.0);
                conditions.for_each_observation_in(k, &mut |l, q| {
                    let (w, m, b) = linearise(conditions, &lin, l, q, &vb[i], &mut a);
                    let (v, p) = correction(&a, dx.as_slice(), w, m, q, &b);
                    vb[i] = v;
                    vtpv += p;
                    i += 1;
                });
                vtpv
            };
            let vtpv: f64 = per_block(&ranges, &mut v_blocks, &pass2).iter().sum();
            if !vtpv.is_finite() || dx.iter().any(|d| !d.is_finite()) {
                return Err(LsqError::NonFinite("Gauss-Helmert correction"));
            }
            let rank = u - sol.unobservable.len();
            let redundancy = n_obs.saturating_sub(rank);
            let s0sq = variance_factor(vtpv, redundancy);
            let scaled = largest_scaled_correction(
                dx.as_slice(),
                x.as_slice(),
                |j| sol.cofactor[(j, j)],
                s0sq,
            );
            x += &dx;
            scaled_corrections.push(scaled);
            if scaled <= opts.tolerance {
                // The condition number is reported once, of the last normal matrix.
                let condition_number = if sol.condition_number.is_nan() {
                    crate::dense::scaled_condition(&n_matrix)
                } else {
                    sol.condition_number
                };
                return Ok(GaussHelmertSolution {
                    adjustment: Adjustment {
                        x,
                        cofactor: sol.cofactor,
                        sigma0_squared: s0sq,
                        vtpv,
                        redundancy,
                        observations: n_obs,
                        condition_number,
                        unobservable: sol.unobservable,
                    },
                    iterations: iteration,
                    corrections: scaled_corrections,
                });
            }
        }
        Err(LsqError::NotConverged {
            iterations: opts.max_iterations,
            last_correction: scaled_corrections.last().copied().unwrap_or(f64::NAN),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::partition;
    use super::*;
    use nalgebra::{DMatrix, SMatrix};

    /// Points that should lie on a circle about the origin: `|p| - r = 0`.
    struct Circle(Vec<SVector<f64, 2>>);

    impl Conditions<2> for Circle {
        type Linearization = f64;
        fn unknowns(&self) -> usize {
            1
        }
        fn prepare(&self, x: &[f64]) -> Result<f64, LsqError> {
            Ok(x[0])
        }
        fn for_each_observation(&self, f: &mut dyn FnMut(&SVector<f64, 2>, &SMatrix<f64, 2, 2>)) {
            for p in &self.0 {
                f(p, &SMatrix::identity());
            }
        }
        fn evaluate(
            &self,
            r: &f64,
            l: &SVector<f64, 2>,
            dfdx: &mut [f64],
        ) -> (f64, SVector<f64, 2>) {
            dfdx[0] = -1.0;
            (l.norm() - r, l / l.norm())
        }
    }

    /// Quadric-like conditions `f = sum_j x_j phi_j(l) - 1` with the first `u` of twelve
    /// features of `l` (squares, products, components, cubes), and correlated cofactors.
    struct Features {
        u: usize,
        points: Vec<SVector<f64, 3>>,
    }

    fn features(l: &SVector<f64, 3>) -> [(f64, SVector<f64, 3>); 12] {
        let (x, y, z) = (l[0], l[1], l[2]);
        let v = SVector::<f64, 3>::new;
        [
            (x * x, v(2.0 * x, 0.0, 0.0)),
            (y * y, v(0.0, 2.0 * y, 0.0)),
            (z * z, v(0.0, 0.0, 2.0 * z)),
            (x * y, v(y, x, 0.0)),
            (x * z, v(z, 0.0, x)),
            (y * z, v(0.0, z, y)),
            (x, v(1.0, 0.0, 0.0)),
            (y, v(0.0, 1.0, 0.0)),
            (z, v(0.0, 0.0, 1.0)),
            (x * x * x, v(3.0 * x * x, 0.0, 0.0)),
            (y * y * y, v(0.0, 3.0 * y * y, 0.0)),
            (z * z * z, v(0.0, 0.0, 3.0 * z * z)),
        ]
    }

    impl Conditions<3> for Features {
        type Linearization = Vec<f64>;
        fn unknowns(&self) -> usize {
            self.u
        }
        fn prepare(&self, x: &[f64]) -> Result<Vec<f64>, LsqError> {
            Ok(x.to_vec())
        }
        fn for_each_observation(&self, f: &mut dyn FnMut(&SVector<f64, 3>, &SMatrix<f64, 3, 3>)) {
            let q = SMatrix::<f64, 3, 3>::new(4.0, 1.0, 0.5, 1.0, 3.0, 0.2, 0.5, 0.2, 2.0) * 1e-4;
            for p in &self.points {
                f(p, &q);
            }
        }
        fn evaluate(
            &self,
            x: &Vec<f64>,
            l: &SVector<f64, 3>,
            dfdx: &mut [f64],
        ) -> (f64, SVector<f64, 3>) {
            let (mut f, mut b) = (-1.0, SVector::zeros());
            for ((d, (phi, grad)), xj) in dfdx.iter_mut().zip(features(l)).zip(x) {
                *d = phi;
                f += xj * phi;
                b += grad * *xj;
            }
            (f, b)
        }
    }

    /// The passes on the stack for 3, 9 and 12 unknowns against the general ones (the
    /// triangular `NormalEquations::add`, the corrections by slices), bit for bit: the
    /// normal matrix's upper triangle, its right-hand side, every correction and `v^T P v`.
    #[test]
    fn fixed_size_passes_are_the_general_ones() {
        let mut state = 17u64;
        let mut next = move || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let points: Vec<SVector<f64, 3>> = (0..57)
            .map(|_| SVector::<f64, 3>::new(next(), next(), next()) * 2.0)
            .collect();
        let v0: Vec<SVector<f64, 3>> = points
            .iter()
            .map(|_| SVector::<f64, 3>::new(next(), next(), next()) * 1e-3)
            .collect();
        for u in [3, 9, 12] {
            let c = Features {
                u,
                points: points.clone(),
            };
            let x: Vec<f64> = (0..u).map(|j| 0.3 + 0.1 * j as f64).collect();
            let dx = DVector::from_fn(u, |j, _| 1e-3 * (j as f64 - 4.0));
            // The general passes, as `solve_named_reusing` runs them for other sizes.
            let mut ne = NormalEquations::new(u);
            let (mut v_general, mut vtpv_general) = (v0.clone(), 0.0);
            let mut a = vec![0.0; u];
            let mut i = 0;
            c.for_each_observation(&mut |l, q| {
                let vi = v0[i];
                let (f, b) = c.evaluate(&x, &(l + vi), &mut a);
                let w = f - b.dot(&vi);
                let m = (b.transpose() * q * b)[(0, 0)];
                ne.add(&a, -w, 1.0 / m);
                let adx: f64 = a.iter().zip(dx.iter()).map(|(a, d)| a * d).sum();
                let k = -(adx + w) / m;
                v_general[i] = q * b * k;
                vtpv_general += k * k * m;
                i += 1;
            });
            let mut v_fixed = v0.clone();
            let (fixed, vtpv_fixed) = match u {
                3 => (
                    normal_block::<3, 3, _>(&c, &x, 0, &v0),
                    correction_block::<3, 3, _>(&c, &x, 0, &mut v_fixed, &dx),
                ),
                9 => (
                    normal_block::<3, 9, _>(&c, &x, 0, &v0),
                    correction_block::<3, 9, _>(&c, &x, 0, &mut v_fixed, &dx),
                ),
                _ => (
                    normal_block::<3, 12, _>(&c, &x, 0, &v0),
                    correction_block::<3, 12, _>(&c, &x, 0, &mut v_fixed, &dx),
                ),
            };
            let fixed = fixed.expect("finite weights");
            let bits = |m: &DMatrix<f64>| m.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&fixed.matrix()), bits(&ne.matrix()), "{u}: N");
            assert_eq!(
                bits(&DMatrix::from_column_slice(u, 1, fixed.rhs().as_slice())),
                bits(&DMatrix::from_column_slice(u, 1, ne.rhs().as_slice())),
                "{u}: n"
            );
            assert_eq!(vtpv_fixed.to_bits(), vtpv_general.to_bits(), "{u}");
            assert_eq!(v_fixed, v_general, "{u}: corrections");
        }
    }

    /// A corrections buffer with another adjustment's values in it, longer than this one
    /// needs: the same solution, bit for bit, as with none, and the buffer then holds the
    /// corrections that put every point on the fitted circle.
    #[test]
    fn a_reused_corrections_buffer_gives_the_fresh_solution() {
        let pts: Vec<SVector<f64, 2>> = (0..40)
            .map(|i| {
                let t = i as f64 * 0.3;
                let r = 2.0 + 0.05 * (i as f64 * 1.7).sin();
                SVector::from([r * t.cos() + 0.3, r * t.sin()])
            })
            .collect();
        let c = Circle(pts.clone());
        let gh = GaussHelmert::new(GaussHelmertOptions::default());
        let fresh = gh.solve_named(&c, &[1.0], &["r"]).unwrap();
        let mut buffer = vec![SVector::from([7.0, -3.0]); 100];
        let reused = gh
            .solve_named_reusing(&c, &[1.0], &["r"], &mut buffer)
            .unwrap();
        assert_eq!(reused, fresh);
        assert_eq!(buffer.len(), pts.len());
        let r = fresh.adjustment.x[0];
        for (p, v) in pts.iter().zip(&buffer) {
            assert!(((p + v).norm() - r).abs() < 1e-9, "{}", (p + v).norm() - r);
        }
    }

    #[test]
    fn partition_balances_contiguous_blocks() {
        assert_eq!(partition(&[10, 10, 10, 10], 2), vec![0..2, 2..4]);
        assert_eq!(partition(&[100, 1, 1, 1], 2), vec![0..1, 1..4]);
        assert_eq!(partition(&[5, 5, 5], 1), vec![0..3]);
        assert_eq!(partition(&[5, 5], 8), vec![0..1, 1..2]);
        assert_eq!(partition(&[7], 3), vec![0..1]);
        // Every block is covered once, in order.
        let r = partition(&[3, 0, 9, 4, 4, 0, 1], 3);
        assert_eq!(r.first().unwrap().start, 0);
        assert_eq!(r.last().unwrap().end, 7);
        assert!(r.windows(2).all(|w| w[0].end == w[1].start));
    }
}
