//! The dense factorisations of the estimators. The normal matrices are at most 12 wide, and
//! at that size the per-call cost is what counts: nalgebra's unblocked Cholesky (solve and
//! inverse) and symmetric eigenvalues take 1.7 us and 4 us for 9 x 9 where faer's blocked
//! ones take 2.8 us and 7 us (measured; `docs/benchmarks.md`). faer does the rank-revealing
//! work that runs only when a cheap test cannot decide: the SVD least squares of the
//! ellipsoid start and the eigenvectors of a possibly rank-deficient normal matrix.
//! Nothing here is the size of the number of samples squared.

use faer::Mat;
use nalgebra::{DMatrix, DVector, SMatrix, SVector};

fn to_faer(m: &DMatrix<f64>) -> Mat<f64> {
    Mat::from_fn(m.nrows(), m.ncols(), |i, j| m[(i, j)])
}

/// `N^-1 b` and `N^-1` of a symmetric positive-definite `N` (Cholesky); `None` when `N` is
/// not numerically positive definite.
pub(crate) fn spd_solve_inverse(
    n: &DMatrix<f64>,
    b: &DVector<f64>,
) -> Option<(DVector<f64>, DMatrix<f64>)> {
    if n.iter().chain(b.iter()).any(|v| !v.is_finite()) {
        return None;
    }
    let llt = n.clone().cholesky()?;
    let x = llt.solve(b);
    let inv = llt.inverse();
    let u = n.nrows();
    Some((
        x,
        DMatrix::from_fn(u, u, |i, j| 0.5 * (inv[(i, j)] + inv[(j, i)])),
    ))
}

/// `N^-1 b` of a symmetric positive-definite `N`.
pub(crate) fn spd_solve(n: &DMatrix<f64>, b: &DVector<f64>) -> Option<DVector<f64>> {
    if n.iter().chain(b.iter()).any(|v| !v.is_finite()) {
        return None;
    }
    Some(n.clone().cholesky()?.solve(b))
}

/// `ln det N` of a symmetric positive-definite `N` (twice the log of the Cholesky diagonal).
pub(crate) fn spd_log_det(n: &DMatrix<f64>) -> Option<f64> {
    if n.iter().any(|v| !v.is_finite()) {
        return None;
    }
    let l = n.clone().cholesky()?;
    Some(2.0 * l.l_dirty().diagonal().iter().map(|d| d.ln()).sum::<f64>())
}

/// The inverse of a symmetric positive-definite matrix.
pub(crate) fn spd_inverse(n: &DMatrix<f64>) -> Option<DMatrix<f64>> {
    if n.iter().any(|v| !v.is_finite()) {
        return None;
    }
    let inv = n.clone().cholesky()?.inverse();
    let u = n.nrows();
    Some(DMatrix::from_fn(u, u, |i, j| {
        0.5 * (inv[(i, j)] + inv[(j, i)])
    }))
}

/// The condition number of `D N D`, `D = diag(N)^-1/2` (the unit-diagonal scaling), from
/// its eigenvalues; infinite when `N` is singular or has a non-positive diagonal.
pub(crate) fn scaled_condition(n: &DMatrix<f64>) -> f64 {
    let u = n.nrows();
    if n.iter().any(|v| !v.is_finite()) || (0..u).any(|i| n[(i, i)] <= 0.0) {
        return f64::INFINITY;
    }
    let d: Vec<f64> = (0..u).map(|i| 1.0 / n[(i, i)].sqrt()).collect();
    unit_diagonal_condition(&DMatrix::from_fn(u, u, |i, j| d[i] * n[(i, j)] * d[j]))
}

/// The condition number `lambda_max / lambda_min` of a symmetric matrix already scaled to
/// unit diagonal; infinite when it is not positive definite.
pub(crate) fn unit_diagonal_condition(s: &DMatrix<f64>) -> f64 {
    if s.iter().any(|v| !v.is_finite()) {
        return f64::INFINITY;
    }
    let e = s.clone().symmetric_eigenvalues();
    let (lo, hi) = e.iter().fold((f64::INFINITY, 0.0_f64), |(lo, hi), v| {
        (lo.min(*v), hi.max(*v))
    });
    if lo > 0.0 { hi / lo } else { f64::INFINITY }
}

/// The least-squares solution of `A x = b` by the thin SVD, singular values below
/// `rcond * s_max` treated as zero; with the largest and smallest singular values.
pub(crate) struct Lstsq {
    /// The solution.
    pub x: DVector<f64>,
    /// Largest singular value.
    pub s_max: f64,
    /// Smallest singular value.
    pub s_min: f64,
    /// Singular values above `rcond * s_max`.
    pub rank: usize,
}

/// [`Lstsq`] of `A x = b`; `None` if the SVD fails (non-finite input).
pub(crate) fn lstsq(a: &DMatrix<f64>, b: &DVector<f64>, rcond: f64) -> Option<Lstsq> {
    if a.iter().chain(b.iter()).any(|v| !v.is_finite()) {
        return None;
    }
    let (m, n) = (a.nrows(), a.ncols());
    let svd = to_faer(a).thin_svd().ok()?;
    let k = m.min(n);
    let s: Vec<f64> = (0..k).map(|i| svd.S()[i]).collect();
    let s_max = s.iter().copied().fold(0.0_f64, f64::max);
    let s_min = s.iter().copied().fold(f64::INFINITY, f64::min);
    let (u, v) = (svd.U(), svd.V());
    let mut x = DVector::zeros(n);
    let mut rank = 0;
    for (i, &si) in s.iter().enumerate() {
        if si <= rcond * s_max || si == 0.0 {
            continue;
        }
        rank += 1;
        let c = (0..m).map(|r| u[(r, i)] * b[r]).sum::<f64>() / si;
        for j in 0..n {
            x[j] += v[(j, i)] * c;
        }
    }
    Some(Lstsq {
        x,
        s_max,
        s_min,
        rank,
    })
}

/// The least-squares solution of `A x = b` for `N` columns given row by row, by the normal
/// equations scaled to unit diagonal (`S = D A^T A D`, `D = diag(A^T A)^-1/2`) and solved by
/// Cholesky, when the factor `S = L L^T` shows `kappa_2(S) < max_condition` (by
/// `kappa_2(S) <= ||S||_F tr(S^-1)`, `tr(S^-1) = ||L^-1||_F^2`); `None` when it cannot, or
/// for fewer rows than columns. For start values: the solution's relative error is of the
/// order of `kappa_2(S)` times the rounding unit, and the normal matrix costs a fraction of
/// a QR factorisation of the rows.
pub(crate) fn normal_lstsq<const N: usize>(
    rows: impl Iterator<Item = ([f64; N], f64)>,
    max_condition: f64,
) -> Option<SVector<f64, N>> {
    let mut n = SMatrix::<f64, N, N>::zeros();
    let mut rhs = SVector::<f64, N>::zeros();
    let mut count = 0usize;
    for (a, b) in rows {
        let a = SVector::<f64, N>::from(a);
        n += a * a.transpose();
        rhs += a * b;
        count += 1;
    }
    if count < N {
        return None;
    }
    let f = scaled_cholesky_solve(&n, &rhs)?;
    let bound = f.s.norm() * f.l_inv.norm_squared();
    if bound.is_nan() || bound >= max_condition {
        return None;
    }
    f.x.iter().all(|v| v.is_finite()).then_some(f.x)
}

/// `N x = n` solved by the Cholesky factor of the unit-diagonal scaling of `N`, on the stack
/// ([`scaled_cholesky_solve`]), with what the caller's test of the factor needs.
pub(crate) struct ScaledSolve<const N: usize> {
    /// `x = D L^-T L^-1 D n` (not checked for finiteness).
    pub x: SVector<f64, N>,
    /// `L^-1`, the inverse of the factor of `S`.
    pub l_inv: SMatrix<f64, N, N>,
    /// `D = diag(N)^-1/2`.
    pub d: SVector<f64, N>,
    /// `S = D N D`.
    pub s: SMatrix<f64, N, N>,
}

/// `N x = n` by the Cholesky factor `S = L L^T` of `S = D N D`, `D = diag(N)^-1/2`:
/// `x = D L^-T L^-1 D n`. `None` where `N` or `n` is not finite, a diagonal entry of `N` is
/// not positive, or `S` has no Cholesky factor; whether the factor proves what the caller
/// needs (full rank, a condition) is the caller's test on [`ScaledSolve`].
pub(crate) fn scaled_cholesky_solve<const N: usize>(
    n: &SMatrix<f64, N, N>,
    rhs: &SVector<f64, N>,
) -> Option<ScaledSolve<N>> {
    if n.iter().chain(rhs.iter()).any(|v| !v.is_finite()) || (0..N).any(|i| n[(i, i)] <= 0.0) {
        return None;
    }
    let d = SVector::<f64, N>::from_fn(|i, _| 1.0 / n[(i, i)].sqrt());
    let s = SMatrix::<f64, N, N>::from_fn(|i, j| d[i] * n[(i, j)] * d[j]);
    let l_inv = s
        .cholesky()?
        .l()
        .solve_lower_triangular(&SMatrix::<f64, N, N>::identity())?;
    let x = d.component_mul(&l_inv.tr_mul(&(l_inv * d.component_mul(rhs))));
    Some(ScaledSolve { x, l_inv, d, s })
}

/// The least-squares solution of `A x = b` by Householder QR, when its factor `R` shows
/// `kappa_2(A) < max_condition` (by `kappa_2 <= ||R||_F ||R^-1||_F`); `None` when it cannot
/// (then the SVD, [`lstsq`], must decide the rank) or for fewer rows than columns.
pub(crate) fn well_conditioned_lstsq(
    a: &DMatrix<f64>,
    b: &DVector<f64>,
    max_condition: f64,
) -> Option<DVector<f64>> {
    let (m, n) = (a.nrows(), a.ncols());
    if m < n || a.iter().chain(b.iter()).any(|v| !v.is_finite()) {
        return None;
    }
    let qr = a.clone().qr();
    let r = qr.r();
    // R is upper triangular: its inverse by back substitution (no pivoting needed).
    let r_inv = r.solve_upper_triangular(&DMatrix::identity(n, n))?;
    let kappa = r.norm() * r_inv.norm();
    if kappa.is_nan() || kappa >= max_condition {
        return None;
    }
    let mut qtb = b.clone();
    qr.q_tr_mul(&mut qtb);
    let x = r_inv * qtb.rows(0, n);
    x.iter().all(|v| v.is_finite()).then_some(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lstsq_solves_an_overdetermined_system_exactly_when_consistent() {
        // x = (1, -2): rows of A and b = A x.
        let a = DMatrix::from_row_slice(4, 2, &[1.0, 0.0, 0.0, 1.0, 1.0, 1.0, 2.0, -1.0]);
        let b = DVector::from_row_slice(&[1.0, -2.0, -1.0, 4.0]);
        let s = lstsq(&a, &b, 1e-12).unwrap();
        assert!((s.x[0] - 1.0).abs() < 1e-14 && (s.x[1] + 2.0).abs() < 1e-14);
        assert_eq!(s.rank, 2);
    }

    #[test]
    fn qr_least_squares_matches_the_svd_and_refuses_near_singular_designs() {
        // A full-rank 5 x 3 design: both give the same solution of an inconsistent system.
        let a = DMatrix::from_row_slice(
            5,
            3,
            &[
                1.0, 0.0, 2.0, 0.0, 1.0, 1.0, 1.0, 1.0, 0.0, 2.0, -1.0, 1.0, 0.5, 0.5, 0.5,
            ],
        );
        let b = DVector::from_row_slice(&[1.0, 2.0, 0.5, -1.0, 3.0]);
        let qr = well_conditioned_lstsq(&a, &b, 1e9).unwrap();
        let svd = lstsq(&a, &b, 1e-12).unwrap().x;
        assert!((qr - svd).norm() < 1e-13);
        // A third column equal to the sum of the others, to 1e-12: the QR test declines.
        let mut c = a.clone();
        for i in 0..5 {
            c[(i, 2)] = c[(i, 0)] + c[(i, 1)] + 1e-12 * i as f64;
        }
        assert!(well_conditioned_lstsq(&c, &b, 1e9).is_none());
        assert!(
            well_conditioned_lstsq(&a.rows(0, 2).into_owned(), &b.rows(0, 2).into_owned(), 1e9)
                .is_none()
        );
    }

    #[test]
    fn normal_equations_match_the_svd_and_refuse_near_singular_designs() {
        // The design of the QR test above: the same solution as the SVD's.
        let rows = [
            [1.0, 0.0, 2.0],
            [0.0, 1.0, 1.0],
            [1.0, 1.0, 0.0],
            [2.0, -1.0, 1.0],
            [0.5, 0.5, 0.5],
        ];
        let b = [1.0, 2.0, 0.5, -1.0, 3.0];
        let x = normal_lstsq(rows.iter().copied().zip(b), 1e8).unwrap();
        let svd = lstsq(
            &DMatrix::from_fn(5, 3, |i, j| rows[i][j]),
            &DVector::from_row_slice(&b),
            1e-12,
        )
        .unwrap()
        .x;
        assert!((x - &svd).norm() < 1e-13, "{x} {svd}");
        // A third column within 1e-6 of the sum of the others: kappa(S) ~ 1e12, refused.
        let near: Vec<[f64; 3]> = rows
            .iter()
            .enumerate()
            .map(|(i, r)| [r[0], r[1], r[0] + r[1] + 1e-6 * i as f64])
            .collect();
        assert!(normal_lstsq(near.iter().copied().zip(b), 1e8).is_none());
        // Fewer rows than columns, and a zero column.
        assert!(normal_lstsq(rows[..2].iter().copied().zip(b), 1e8).is_none());
        let zero: Vec<[f64; 3]> = rows.iter().map(|r| [r[0], r[1], 0.0]).collect();
        assert!(normal_lstsq(zero.iter().copied().zip(b), 1e8).is_none());
    }

    #[test]
    fn spd_inverse_and_condition_match_closed_forms() {
        // [[4, 2], [2, 3]]: inverse [[3, -2], [-2, 4]] / 8; scaled [[1, 1/sqrt(3)], ...]
        // has eigenvalues 1 +- 1/sqrt(3).
        let n = DMatrix::from_row_slice(2, 2, &[4.0, 2.0, 2.0, 3.0]);
        let inv = spd_inverse(&n).unwrap();
        let want = DMatrix::from_row_slice(2, 2, &[3.0, -2.0, -2.0, 4.0]) / 8.0;
        assert!((inv - want).norm() < 1e-15);
        let r = 1.0 / 3f64.sqrt();
        assert!((scaled_condition(&n) - (1.0 + r) / (1.0 - r)).abs() < 1e-12);
        let singular = DMatrix::from_row_slice(2, 2, &[1.0, 1.0, 1.0, 1.0]);
        assert!(spd_inverse(&singular).is_none());
        assert!(scaled_condition(&singular) > 1e12);
    }
}
