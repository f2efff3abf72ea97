//! Accumulated normal equations `N x = n` and their solution with rank analysis.
//!
//! Every estimator in this crate reduces its observations to the `u x u` normal matrix one
//! observation at a time, so no matrix ever has a dimension of the number of samples.

use faer::{Mat, Side};
use nalgebra::{DMatrix, DVector, SMatrix, SVector};

use crate::LsqError;

/// What to do when the normal matrix is rank deficient.
///
/// ```
/// use imu_lsq::RankPolicy;
/// assert_eq!(RankPolicy::default(), RankPolicy::Error);
/// ```
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum RankPolicy {
    /// Return [`LsqError::RankDeficient`] naming the unobservable combinations.
    #[default]
    Error,
    /// Add a weak prior `c c^T / sigma^2` for each unobservable unit direction `c`
    /// (in parameter units): the solution does not move along those directions, and their
    /// variance, `sigma^2`, dominates the covariance, so the correlations show the deficiency.
    WeakPrior {
        /// Prior standard deviation along each unobservable direction.
        sigma: f64,
    },
}

/// Relative eigenvalue of the scaled normal matrix below which a direction is unobservable.
pub const RANK_TOLERANCE: f64 = 1e-10;

/// The normal equations of a weighted least-squares problem, `N = sum A^T P A`,
/// `n = sum A^T P l`, accumulated observation by observation.
///
/// ```
/// use imu_lsq::{NormalEquations, RankPolicy};
/// // Fit y = x0 + x1 t to three points.
/// let mut ne = NormalEquations::new(2);
/// for (t, y) in [(0.0, 1.0), (1.0, 3.0), (2.0, 5.0)] {
///     ne.add(&[1.0, t], y, 1.0);
/// }
/// let sol = ne.solve(RankPolicy::Error).unwrap();
/// assert!((sol.x[0] - 1.0).abs() < 1e-12 && (sol.x[1] - 2.0).abs() < 1e-12);
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct NormalEquations {
    u: usize,
    /// Upper triangle is accumulated; the lower is filled when solving.
    n: Vec<f64>,
    rhs: Vec<f64>,
    count: usize,
}

/// The solution of normal equations.
#[derive(Clone, Debug, PartialEq)]
pub struct NormalSolution {
    /// The unknowns.
    pub x: DVector<f64>,
    /// The cofactor matrix `Q_xx = N^-1` (with the weak prior where one was added).
    pub cofactor: DMatrix<f64>,
    /// Condition number of the normal matrix after scaling it to unit diagonal.
    pub condition_number: f64,
    /// Unit vectors (parameter space) along which the data say nothing.
    pub unobservable: Vec<DVector<f64>>,
}

impl NormalEquations {
    /// Empty normal equations for `u` unknowns.
    pub fn new(u: usize) -> Self {
        Self {
            u,
            n: vec![0.0; u * u],
            rhs: vec![0.0; u],
            count: 0,
        }
    }

    /// Number of unknowns.
    pub fn unknowns(&self) -> usize {
        self.u
    }

    /// Number of scalar observations added.
    pub fn observations(&self) -> usize {
        self.count
    }

    /// Normal equations from `count` observations' sums held in fixed-size matrices (the
    /// upper triangle of `n` is taken).
    pub(crate) fn from_upper<const U: usize>(
        n: &SMatrix<f64, U, U>,
        rhs: &SVector<f64, U>,
        count: usize,
    ) -> Self {
        Self {
            u: U,
            n: (0..U * U)
                .map(|k| {
                    let (i, j) = (k / U, k % U);
                    if i <= j { n[(i, j)] } else { 0.0 }
                })
                .collect(),
            rhs: rhs.iter().copied().collect(),
            count,
        }
    }

    /// Adds one scalar observation `l = a . x` with weight `p`.
    #[inline]
    pub fn add(&mut self, a: &[f64], l: f64, p: f64) {
        debug_assert_eq!(a.len(), self.u);
        let u = self.u;
        for i in 0..u {
            let pa = p * a[i];
            if pa == 0.0 {
                continue;
            }
            self.rhs[i] += pa * l;
            let row = &mut self.n[i * u..(i + 1) * u];
            for j in i..u {
                row[j] += pa * a[j];
            }
        }
        self.count += 1;
    }

    /// Adds `k` correlated observations `l = A x` (`A` row-major `k x u`) with a full
    /// `k x k` weight matrix `P` (row-major, symmetric).
    pub fn add_correlated(&mut self, a: &[f64], l: &[f64], p: &[f64]) {
        let k = l.len();
        let u = self.u;
        debug_assert_eq!(a.len(), k * u);
        debug_assert_eq!(p.len(), k * k);
        // PA = P A (k x u), then N += A^T (P A), n += (P A)^T l.
        let mut pa = vec![0.0; k * u];
        for r in 0..k {
            for s in 0..k {
                let w = p[r * k + s];
                if w != 0.0 {
                    for j in 0..u {
                        pa[r * u + j] += w * a[s * u + j];
                    }
                }
            }
        }
        for i in 0..u {
            for r in 0..k {
                let ari = a[r * u + i];
                if ari == 0.0 {
                    continue;
                }
                for j in i..u {
                    self.n[i * u + j] += ari * pa[r * u + j];
                }
            }
            for r in 0..k {
                self.rhs[i] += pa[r * u + i] * l[r];
            }
        }
        self.count += k;
    }

    /// Adds another accumulator's sums (for accumulating chunks in parallel).
    pub fn merge(&mut self, other: &NormalEquations) {
        debug_assert_eq!(self.u, other.u);
        for (a, b) in self.n.iter_mut().zip(&other.n) {
            *a += b;
        }
        for (a, b) in self.rhs.iter_mut().zip(&other.rhs) {
            *a += b;
        }
        self.count += other.count;
    }

    /// The normal matrix, both triangles filled.
    pub fn matrix(&self) -> DMatrix<f64> {
        let u = self.u;
        DMatrix::from_fn(u, u, |i, j| {
            if i <= j {
                self.n[i * u + j]
            } else {
                self.n[j * u + i]
            }
        })
    }

    /// The right-hand side `A^T P l`.
    pub fn rhs(&self) -> DVector<f64> {
        DVector::from_column_slice(&self.rhs)
    }

    /// Solves `N x = n`, finding unobservable directions first.
    pub fn solve(&self, policy: RankPolicy) -> Result<NormalSolution, LsqError> {
        solve_normal(&self.matrix(), &self.rhs(), policy, &[])
    }
}

/// Describes unobservable directions with parameter names, e.g. `0.707 mxy - 0.707 myx`.
///
/// ```
/// use imu_lsq::describe_combination;
/// use nalgebra::DVector;
/// let c = DVector::from_vec(vec![0.0, 0.7071, -0.7071]);
/// assert_eq!(describe_combination(&c, &["a", "b", "c"]), "0.707 b - 0.707 c");
/// ```
pub fn describe_combination(c: &DVector<f64>, names: &[&str]) -> String {
    let mut terms: Vec<(usize, f64)> = c
        .iter()
        .copied()
        .enumerate()
        .filter(|(_, v)| v.abs() >= 0.05)
        .collect();
    terms.sort_by(|a, b| b.1.abs().total_cmp(&a.1.abs()).then(a.0.cmp(&b.0)));
    // Present the largest coefficient as positive.
    let flip = terms.first().is_some_and(|t| t.1 < 0.0);
    terms.sort_by_key(|t| t.0);
    let mut s = String::new();
    for (k, (i, v)) in terms.iter().enumerate() {
        let v = if flip { -v } else { *v };
        let name = names.get(*i).copied().unwrap_or("?");
        if k == 0 {
            s += &format!("{}{:.3} {name}", if v < 0.0 { "-" } else { "" }, v.abs());
        } else {
            s += &format!(" {} {:.3} {name}", if v < 0.0 { "-" } else { "+" }, v.abs());
        }
    }
    s
}

/// The solution when the Cholesky factor of the scaled matrix proves full rank (see
/// [`solve_normal_with`]); `None` to go the way of the rank analysis.
fn full_rank_solution(
    n: &DMatrix<f64>,
    rhs: &DVector<f64>,
    condition: bool,
) -> Option<NormalSolution> {
    let u = n.nrows();
    if (0..u).any(|i| n[(i, i)].is_nan() || n[(i, i)] <= 0.0) {
        return None;
    }
    let d = DVector::from_fn(u, |i, _| 1.0 / n[(i, i)].sqrt());
    let s = DMatrix::from_fn(u, u, |i, j| d[i] * n[(i, j)] * d[j]);
    let s_inv = crate::dense::spd_inverse(&s)?;
    let trace = s_inv.trace();
    if !(trace.is_finite() && u as f64 * trace * RANK_TOLERANCE < 1.0) {
        return None;
    }
    // N^-1 = D S^-1 D.
    let cofactor = DMatrix::from_fn(u, u, |i, j| {
        0.5 * d[i] * (s_inv[(i, j)] + s_inv[(j, i)]) * d[j]
    });
    let x = &cofactor * rhs;
    if x.iter().chain(cofactor.iter()).any(|v| !v.is_finite()) {
        return None;
    }
    let condition_number = if condition {
        crate::dense::unit_diagonal_condition(&s)
    } else {
        f64::NAN
    };
    Some(NormalSolution {
        x,
        cofactor,
        condition_number,
        unobservable: Vec::new(),
    })
}

fn to_faer(m: &DMatrix<f64>) -> Mat<f64> {
    Mat::from_fn(m.nrows(), m.ncols(), |i, j| m[(i, j)])
}

/// Solves symmetric normal equations with rank analysis; `names` (if given) label the
/// unobservable combinations in the error.
pub(crate) fn solve_normal(
    n: &DMatrix<f64>,
    rhs: &DVector<f64>,
    policy: RankPolicy,
    names: &[&str],
) -> Result<NormalSolution, LsqError> {
    solve_normal_with(n, rhs, policy, names, true)
}

/// [`solve_normal`]; without `condition` the condition number is left NaN where the
/// factorisation alone shows full rank (an iteration that only needs the step).
///
/// The rank analysis (an eigen-decomposition) runs only where the Cholesky factorisation
/// of the scaled matrix `S = D N D` cannot rule a deficiency out: with unit diagonal,
/// `lambda_max <= u` and `lambda_min >= 1 / trace(S^-1)`, so
/// `u trace(S^-1) < 1 / RANK_TOLERANCE` proves every eigenvalue above the tolerance.
pub(crate) fn solve_normal_with(
    n: &DMatrix<f64>,
    rhs: &DVector<f64>,
    policy: RankPolicy,
    names: &[&str],
    condition: bool,
) -> Result<NormalSolution, LsqError> {
    let u = n.nrows();
    if n.iter().chain(rhs.iter()).any(|v| !v.is_finite()) {
        return Err(LsqError::NonFinite("normal equations"));
    }
    if let Some(sol) = full_rank_solution(n, rhs, condition) {
        return Ok(sol);
    }
    // Scale to unit diagonal: S = D N D, D = diag(N)^-1/2. A zero diagonal is a parameter
    // no observation touches.
    let d: Vec<f64> = (0..u)
        .map(|i| {
            if n[(i, i)] > 0.0 {
                1.0 / n[(i, i)].sqrt()
            } else {
                0.0
            }
        })
        .collect();
    let s = DMatrix::from_fn(u, u, |i, j| {
        if d[i] == 0.0 || d[j] == 0.0 {
            0.0
        } else {
            d[i] * n[(i, j)] * d[j]
        }
    });
    let evd = to_faer(&s)
        .self_adjoint_eigen(Side::Lower)
        .map_err(|_| LsqError::NonFinite("eigen-decomposition of the normal matrix"))?;
    let values: Vec<f64> = (0..u).map(|i| evd.S()[i]).collect();
    let lmax = values.iter().copied().fold(0.0_f64, f64::max);
    let lmin = values.iter().copied().fold(f64::INFINITY, f64::min);
    let mut unobservable = Vec::new();
    for (k, &lam) in values.iter().enumerate() {
        if lam.is_nan() || lam <= RANK_TOLERANCE * lmax {
            // Null vector of N is D v (normalised); a zero-diagonal parameter is itself one.
            let v = DVector::from_fn(u, |i, _| {
                let vi = evd.U()[(i, k)];
                if d[i] == 0.0 { vi } else { d[i] * vi }
            });
            let norm = v.norm();
            if norm > 0.0 {
                unobservable.push(v / norm);
            }
        }
    }
    let mut n_eff = n.clone();
    if !unobservable.is_empty() {
        match policy {
            RankPolicy::Error => {
                let combinations = unobservable
                    .iter()
                    .map(|c| {
                        if names.is_empty() {
                            format!("{:?}", c.as_slice())
                        } else {
                            describe_combination(c, names)
                        }
                    })
                    .collect();
                return Err(LsqError::RankDeficient {
                    rank: u - unobservable.len(),
                    unknowns: u,
                    combinations,
                });
            }
            RankPolicy::WeakPrior { sigma } => {
                if !(sigma > 0.0 && sigma.is_finite()) {
                    return Err(LsqError::InvalidOption(format!(
                        "weak prior sigma must be positive and finite, got {sigma}"
                    )));
                }
                for c in &unobservable {
                    n_eff += c * c.transpose() / (sigma * sigma);
                }
            }
        }
    }
    let llt = to_faer(&n_eff)
        .llt(Side::Lower)
        .map_err(|_| LsqError::RankDeficient {
            rank: u.saturating_sub(1),
            unknowns: u,
            combinations: vec!["(Cholesky failed: numerically indefinite normal matrix)".into()],
        })?;
    use faer::linalg::solvers::{DenseSolveCore, Solve};
    let rhs_f = Mat::from_fn(u, 1, |i, _| rhs[i]);
    let x_f = llt.solve(&rhs_f);
    let inv = llt.inverse();
    let x = DVector::from_fn(u, |i, _| x_f[(i, 0)]);
    let cofactor = DMatrix::from_fn(u, u, |i, j| 0.5 * (inv[(i, j)] + inv[(j, i)]));
    if x.iter().chain(cofactor.iter()).any(|v| !v.is_finite()) {
        return Err(LsqError::NonFinite("solution of the normal equations"));
    }
    let condition_number = if lmin > 0.0 {
        lmax / lmin
    } else {
        f64::INFINITY
    };
    Ok(NormalSolution {
        x,
        cofactor,
        condition_number,
        unobservable,
    })
}

/// Correlation matrix `rho_ij = C_ij / (sigma_i sigma_j)` (method.md eq. 19) of a covariance.
///
/// ```
/// use imu_lsq::correlation;
/// use nalgebra::DMatrix;
/// let c = DMatrix::from_row_slice(2, 2, &[4.0, 1.0, 1.0, 1.0]);
/// let r = correlation(&c);
/// assert!((r[(0, 1)] - 0.5).abs() < 1e-15 && (r[(1, 1)] - 1.0).abs() < 1e-15);
/// ```
pub fn correlation(cov: &DMatrix<f64>) -> DMatrix<f64> {
    let s: Vec<f64> = (0..cov.nrows())
        .map(|i| cov[(i, i)].max(0.0).sqrt())
        .collect();
    DMatrix::from_fn(cov.nrows(), cov.ncols(), |i, j| {
        if s[i] > 0.0 && s[j] > 0.0 {
            cov[(i, j)] / (s[i] * s[j])
        } else if i == j {
            1.0
        } else {
            0.0
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn correlated_block_equals_whitened_rows() {
        // Two correlated observations with weight P equal two uncorrelated rows of the
        // whitened system W A, W l with W^T W = P (W = chol(P)^T).
        let a = [1.0, 2.0, 0.5, -1.0, 3.0, 1.0];
        let l = [1.5, -0.5];
        let p = [2.0, 0.6, 0.6, 1.0];
        let mut ne = NormalEquations::new(3);
        ne.add_correlated(&a, &l, &p);
        // Cholesky of P = L L^T; whitening W = L^T.
        let l11 = 2.0_f64.sqrt();
        let l21 = 0.6 / l11;
        let l22 = (1.0 - l21 * l21).sqrt();
        let mut ne2 = NormalEquations::new(3);
        let w = [[l11, l21], [0.0, l22]];
        for row in w {
            let ar: Vec<f64> = (0..3).map(|j| row[0] * a[j] + row[1] * a[3 + j]).collect();
            ne2.add(&ar, row[0] * l[0] + row[1] * l[1], 1.0);
        }
        assert!((ne.matrix() - ne2.matrix()).norm() < 1e-12);
        assert!((ne.rhs() - ne2.rhs()).norm() < 1e-12);
    }

    #[test]
    fn rank_deficiency_is_found_and_named() {
        // x0 and x1 only appear as x0 + x1.
        let mut ne = NormalEquations::new(3);
        for t in 0..5 {
            let t = t as f64;
            ne.add(&[1.0, 1.0, t], 2.0 + 3.0 * t, 1.0);
        }
        let err = solve_normal(
            &ne.matrix(),
            &ne.rhs(),
            RankPolicy::Error,
            &["x0", "x1", "x2"],
        )
        .unwrap_err();
        match err {
            LsqError::RankDeficient {
                rank,
                unknowns,
                combinations,
            } => {
                assert_eq!((rank, unknowns), (2, 3));
                assert_eq!(combinations, vec!["0.707 x0 - 0.707 x1".to_string()]);
            }
            e => panic!("unexpected {e}"),
        }
        let sol = ne.solve(RankPolicy::WeakPrior { sigma: 10.0 }).unwrap();
        // The prior picks the minimum-norm split of x0 + x1 = 2 and keeps x2 = 3.
        assert!((sol.x[0] - 1.0).abs() < 1e-9 && (sol.x[1] - 1.0).abs() < 1e-9);
        assert!((sol.x[2] - 3.0).abs() < 1e-9);
        assert_eq!(sol.unobservable.len(), 1);
        let r = correlation(&sol.cofactor);
        assert!(r[(0, 1)] < -0.99, "{}", r[(0, 1)]);
    }

    #[test]
    fn untouched_parameter_is_unobservable() {
        let mut ne = NormalEquations::new(2);
        ne.add(&[1.0, 0.0], 1.0, 1.0);
        ne.add(&[2.0, 0.0], 2.0, 1.0);
        let err = ne.solve(RankPolicy::Error).unwrap_err();
        assert!(
            matches!(err, LsqError::RankDeficient { rank: 1, .. }),
            "{err}"
        );
    }
}
