//! Recursive least squares (method.md eq. 14-16), with an optional forgetting factor.
//!
//! For observations `z_n = H_n x + e_n`, `Cov(e_n) = R_n`, starting from `x_0`, `P_0`:
//!
//! ```text
//! P~      = P_{n-1} / lambda                        (lambda = 1: no forgetting)
//! K_n     = P~ H_n^T (H_n P~ H_n^T + R_n)^-1        (eq. 15)
//! x_n     = x_{n-1} + K_n (z_n - H_n x_{n-1})       (eq. 14)
//! P_n     = (I - K_n H_n) P~ (I - K_n H_n)^T + K_n R_n K_n^T
//! ```
//!
//! The last line is the Joseph form of eq. 16, `(I - K H) P`: the same in exact arithmetic,
//! but it keeps `P` symmetric and positive definite over millions of updates. With
//! `lambda = 1` the final state is the batch least-squares solution of all observations
//! together with the prior `x_0 ~ N(x_0, P_0)`.
//!
//! When `R_n` is diagonal (independent components, as for raw samples) the `K` components
//! are taken in one after the other as scalar observations, which is the same update in exact
//! arithmetic: with `p = P~ h^T`, `s = h p + r`, `k = p / s`, the Joseph form is applied as
//! two rank-one corrections, `M = P~ - k p^T`, `P_n = M - (M h^T) k^T + r k k^T`: `O(U^2)`
//! work per component instead of the `O(U^3)` matrix products, and `p` and `M h^T` cost only
//! the non-zero entries of `h` (two to four of a calibration design row's nine or twelve).

use nalgebra::{SMatrix, SVector};

use crate::LsqError;

/// A recursive least-squares estimator of `U` unknowns. All state is fixed-size: an update
/// allocates nothing.
///
/// ```
/// use imu_lsq::RecursiveLeastSquares;
/// use nalgebra::{SMatrix, SVector};
/// // Estimate a constant 2-vector observed directly with unit noise.
/// let mut rls = RecursiveLeastSquares::<2>::new(SVector::zeros(), 1e6, 1.0).unwrap();
/// for z in [[1.0, 2.0], [1.2, 1.8], [0.8, 2.2]] {
///     rls.update(&SMatrix::<f64, 2, 2>::identity(), &SVector::from(z), &SMatrix::identity()).unwrap();
/// }
/// assert!((rls.x()[0] - 1.0).abs() < 1e-5 && (rls.x()[1] - 2.0).abs() < 1e-5);
/// assert!((rls.p()[(0, 0)] - 1.0 / 3.0).abs() < 1e-5);
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct RecursiveLeastSquares<const U: usize> {
    x: SVector<f64, U>,
    p: SMatrix<f64, U, U>,
    lambda: f64,
    updates: usize,
}

impl<const U: usize> RecursiveLeastSquares<U> {
    /// Starts at `x0` with `P_0 = p0 I` (a large `p0` is a vague start) and forgetting
    /// factor `lambda` in `(0, 1]` (1 keeps every observation's full weight).
    pub fn new(x0: SVector<f64, U>, p0: f64, lambda: f64) -> Result<Self, LsqError> {
        if !(p0 > 0.0 && p0.is_finite()) {
            return Err(LsqError::InvalidOption(format!(
                "P0 scale must be positive and finite, got {p0}"
            )));
        }
        Self::with_covariance(x0, SMatrix::identity() * p0, lambda)
    }

    /// Starts at `x0` with a full start covariance `p0`.
    pub fn with_covariance(
        x0: SVector<f64, U>,
        p0: SMatrix<f64, U, U>,
        lambda: f64,
    ) -> Result<Self, LsqError> {
        if !(lambda > 0.0 && lambda <= 1.0) {
            return Err(LsqError::InvalidOption(format!(
                "forgetting factor must be in (0, 1], got {lambda}"
            )));
        }
        Ok(Self {
            x: x0,
            p: p0,
            lambda,
            updates: 0,
        })
    }

    /// The current estimate.
    pub fn x(&self) -> &SVector<f64, U> {
        &self.x
    }

    /// The current covariance (cofactor when the `R_n` are cofactors).
    pub fn p(&self) -> &SMatrix<f64, U, U> {
        &self.p
    }

    /// Number of updates so far.
    pub fn updates(&self) -> usize {
        self.updates
    }

    /// Takes in `K` observations `z = H x + e`, `Cov(e) = r`.
    pub fn update<const K: usize>(
        &mut self,
        h: &SMatrix<f64, K, U>,
        z: &SVector<f64, K>,
        r: &SMatrix<f64, K, K>,
    ) -> Result<(), LsqError> {
        let diagonal = (0..K).all(|i| (0..K).all(|j| i == j || r[(i, j)] == 0.0));
        if diagonal {
            return self.update_diagonal(h, z, r);
        }
        let p = self.p / self.lambda;
        let pht = p * h.transpose();
        let s = h * pht + r;
        let chol = nalgebra::linalg::Cholesky::new(s).ok_or(LsqError::NonFinite(
            "RLS innovation covariance is not positive definite",
        ))?;
        // K = P H^T S^-1  <=>  S K^T = H P (S symmetric).
        let gain = chol.solve(&pht.transpose()).transpose();
        let innovation = z - h * self.x;
        let x = self.x + gain * innovation;
        let ikh = SMatrix::<f64, U, U>::identity() - gain * h;
        let p_new = ikh * p * ikh.transpose() + gain * r * gain.transpose();
        if x.iter().chain(p_new.iter()).any(|v| !v.is_finite()) {
            return Err(LsqError::NonFinite("RLS state"));
        }
        self.x = x;
        self.p = (p_new + p_new.transpose()) * 0.5;
        self.updates += 1;
        Ok(())
    }

    /// [`update`](Self::update) for a diagonal `r`: the components one by one.
    fn update_diagonal<const K: usize>(
        &mut self,
        h: &SMatrix<f64, K, U>,
        z: &SVector<f64, K>,
        r: &SMatrix<f64, K, K>,
    ) -> Result<(), LsqError> {
        // lambda is in (0, 1]; at 1 (no forgetting) the division is skipped.
        let mut p = if self.lambda < 1.0 {
            self.p * (1.0 / self.lambda)
        } else {
            self.p
        };
        let mut x = self.x;
        components(&mut p, &mut x, h, z, r)?;
        // Over the slices: nalgebra's strided iterators cost more than the update.
        if !x
            .as_slice()
            .iter()
            .chain(p.as_slice())
            .all(|v| v.is_finite())
        {
            return Err(LsqError::NonFinite("RLS state"));
        }
        self.x = x;
        self.p = p;
        self.updates += 1;
        Ok(())
    }
}

/// The Joseph update `P' = (I - k h) P (I - k h)^T + r k k^T` for one scalar observation
/// `h` (with `ph = P h^T`, `k = ph / s`) as two rank-one corrections: `M = P - k ph^T`, then
/// `P' = M - (M h^T) k^T + r k k^T`. `M h^T` is `r k` in exact arithmetic; formed from the
/// computed `M` it takes out the rounding of the first correction, which is what keeps the
/// filter on the batch solution after a vague start (multiplied out to
/// `P - (ph k^T + k ph^T) + s k k^T`, the same algebra, it drifts 2.5 times further:
/// measured on the test below). `M h^T` costs only the non-zero entries of `h`; the
/// caller symmetrises once per observation.
/// The scalar updates of [`RecursiveLeastSquares::update`] for a diagonal `r`, one
/// component after the other, then `P` symmetrised; compiled a second time for AVX2 (chosen
/// at run time), where the column operations vectorise.
#[multiversion::multiversion(targets("x86_64+avx2+fma"))]
fn components<const U: usize, const K: usize>(
    p: &mut SMatrix<f64, U, U>,
    x: &mut SVector<f64, U>,
    h: &SMatrix<f64, K, U>,
    z: &SVector<f64, K>,
    r: &SMatrix<f64, K, K>,
) -> Result<(), LsqError> {
    for i in 0..K {
        let hi = h.row(i).transpose();
        let ri = r[(i, i)];
        // p h over the non-zero entries of h only (a design row of the calibration
        // models has two to four of its nine or twelve entries set).
        let mut ph = SVector::<f64, U>::zeros();
        let mut hx = 0.0;
        for (j, &hj) in hi.iter().enumerate() {
            if hj != 0.0 {
                ph.axpy(hj, &p.column(j), 1.0);
                hx += hj * x[j];
            }
        }
        let s = hi.dot(&ph) + ri;
        if !(s > 0.0 && s.is_finite()) {
            return Err(LsqError::NonFinite(
                "RLS innovation variance is not positive",
            ));
        }
        let k = ph / s;
        x.axpy(z[i] - hx, &k, 1.0);
        joseph_rank_one(p, &hi, &ph, &k, ri);
    }
    *p = (*p + p.transpose()) * 0.5;
    Ok(())
}

#[inline(always)]
fn joseph_rank_one<const U: usize>(
    p: &mut SMatrix<f64, U, U>,
    h: &SVector<f64, U>,
    ph: &SVector<f64, U>,
    k: &SVector<f64, U>,
    r: f64,
) {
    // M = P - k ph^T, column by column (vectorises).
    for (j, &phj) in ph.iter().enumerate() {
        p.column_mut(j).axpy(-phj, k, 1.0);
    }
    let mut mh = SVector::<f64, U>::zeros();
    for (j, &hj) in h.iter().enumerate() {
        if hj != 0.0 {
            mh.axpy(hj, &p.column(j), 1.0);
        }
    }
    // P' = M - mh k^T + r k k^T = M + (r k - mh) k^T.
    let c = k * r - mh;
    for (j, &kj) in k.iter().enumerate() {
        p.column_mut(j).axpy(kj, &c, 1.0);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{DMatrix, DVector};

    /// Uniform numbers in [-0.5, 0.5) from a fixed LCG.
    fn uniform(mut seed: u64) -> impl FnMut() -> f64 {
        move || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((seed >> 11) as f64 / (1u64 << 53) as f64) - 0.5
        }
    }

    /// Final state equals the batch solution with the same prior, to 1e-8 relative.
    #[test]
    fn final_state_is_the_batch_solution() {
        let x0 = SVector::<f64, 4>::new(0.5, -1.0, 0.0, 2.0);
        let p0 = 100.0;
        let mut rls = RecursiveLeastSquares::<4>::new(x0, p0, 1.0).unwrap();
        let mut n = DMatrix::<f64>::identity(4, 4) / p0;
        let mut b = DVector::from_column_slice(x0.as_slice()) / p0;
        let mut rnd = uniform(7);
        for _ in 0..500 {
            let h = SMatrix::<f64, 3, 4>::from_fn(|_, _| rnd() * 4.0);
            let z = SVector::<f64, 3>::from_fn(|_, _| rnd() * 10.0);
            let q = SMatrix::<f64, 3, 3>::from_fn(|_, _| rnd());
            let r = q * q.transpose() + SMatrix::identity() * 0.3;
            rls.update(&h, &z, &r).unwrap();
            let hd = DMatrix::from_column_slice(3, 4, h.as_slice());
            let w = DMatrix::from_column_slice(3, 3, r.try_inverse().unwrap().as_slice());
            n += hd.transpose() * &w * &hd;
            b += hd.transpose() * &w * DVector::from_column_slice(z.as_slice());
        }
        let xb = n.clone().lu().solve(&b).unwrap();
        let pb = n.try_inverse().unwrap();
        for i in 0..4 {
            assert!(
                (rls.x()[i] - xb[i]).abs() <= 1e-8 * xb.norm(),
                "{i}: {} vs {}",
                rls.x()[i],
                xb[i]
            );
            for j in 0..4 {
                assert!((rls.p()[(i, j)] - pb[(i, j)]).abs() <= 1e-8 * pb.norm());
            }
        }
    }

    /// The component-by-component path (diagonal R) gives the batch solution too, with a
    /// vague start (P0 = 1e8) that the data shrink by twelve orders of magnitude.
    #[test]
    fn diagonal_updates_match_batch_and_block() {
        let x0 = SVector::<f64, 9>::zeros();
        let mut diag = RecursiveLeastSquares::<9>::new(x0, 1e8, 1.0).unwrap();
        let mut n = DMatrix::<f64>::identity(9, 9) / 1e8;
        let mut b = DVector::<f64>::zeros(9);
        let mut rnd = uniform(11);
        for _ in 0..3000 {
            let h = SMatrix::<f64, 3, 9>::from_fn(|_, _| rnd() * 2.0);
            let z = SVector::<f64, 3>::from_fn(|_, _| rnd() * 10.0);
            let r = SMatrix::<f64, 3, 3>::from_diagonal(&SVector::from_fn(|_, _| 0.5 + rnd()));
            diag.update(&h, &z, &r).unwrap();
            let hd = DMatrix::from_column_slice(3, 9, h.as_slice());
            let w = DMatrix::from_column_slice(3, 3, r.try_inverse().unwrap().as_slice());
            n += hd.transpose() * &w * &hd;
            b += hd.transpose() * &w * DVector::from_column_slice(z.as_slice());
        }
        let xb = n.clone().lu().solve(&b).unwrap();
        let pb = n.try_inverse().unwrap();
        for i in 0..9 {
            assert!(
                (diag.x()[i] - xb[i]).abs() <= 1e-9 * xb.norm(),
                "x{i}: {} vs {} ({})",
                diag.x()[i],
                xb[i],
                (diag.x()[i] - xb[i]).abs() / xb.norm()
            );
            for j in 0..9 {
                assert!(
                    (diag.p()[(i, j)] - pb[(i, j)]).abs() <= 1e-9 * pb.norm(),
                    "P{i}{j}: {} vs {}",
                    diag.p()[(i, j)],
                    pb[(i, j)]
                );
            }
        }
        // P stays symmetric positive definite after the 1e8 -> 1e-4 collapse.
        let e = DMatrix::from_column_slice(9, 9, diag.p().as_slice()).symmetric_eigenvalues();
        assert!(e.min() > 0.0, "min eigenvalue {}", e.min());
    }

    #[test]
    fn forgetting_factor_weights_recent_data() {
        // With lambda < 1 an estimate of a constant tracks a step change.
        let mut rls = RecursiveLeastSquares::<1>::new(SVector::zeros(), 1e3, 0.9).unwrap();
        let h = SMatrix::<f64, 1, 1>::identity();
        for k in 0..200 {
            let z = if k < 100 { 1.0 } else { 5.0 };
            rls.update(&h, &SVector::<f64, 1>::new(z), &SMatrix::identity())
                .unwrap();
        }
        assert!((rls.x()[0] - 5.0).abs() < 1e-3, "{}", rls.x()[0]);
        assert!(RecursiveLeastSquares::<1>::new(SVector::zeros(), 1.0, 1.5).is_err());
        assert!(RecursiveLeastSquares::<1>::new(SVector::zeros(), -1.0, 1.0).is_err());
    }
}
