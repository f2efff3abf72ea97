//! Gauss-Markov (linear parametric) weighted least squares, method.md eq. 6-8.
//!
//! ```text
//! l + v = A x,    x = (A^T P A)^-1 A^T P l,
//! sigma0^2 = v^T P v / (n - u),    C_xx = sigma0^2 (A^T P A)^-1
//! ```

use nalgebra::{DMatrix, DVector};

use crate::LsqError;
use crate::normal::{NormalEquations, RankPolicy, correlation, solve_normal};

/// A block of `k` observations: `k` rows of the design (row-major `k x u`), their values,
/// and their weight.
#[derive(Clone, Copy, Debug)]
pub struct ObservationBlock<'a> {
    /// Design rows, row-major `k x u`.
    pub design: &'a [f64],
    /// Observed values, `k`.
    pub values: &'a [f64],
    /// Their weight.
    pub weight: Weight<'a>,
}

/// The weight of an observation block.
#[derive(Clone, Copy, Debug)]
pub enum Weight<'a> {
    /// Unit weight, uncorrelated.
    Unit,
    /// Uncorrelated with these weights (`k`).
    Diagonal(&'a [f64]),
    /// A full symmetric `k x k` weight matrix, row-major.
    Full(&'a [f64]),
}

/// A source of linear observations that can be visited more than once (the adjustment makes
/// one pass to build the normal equations and one for the residuals, so that `v^T P v` is
/// computed from residuals, not by cancellation from `l^T P l`, which loses the digits of
/// raw-count data).
pub trait LinearObservations {
    /// Number of unknowns `u`.
    fn unknowns(&self) -> usize;
    /// Calls `f` with every observation block.
    fn for_each_block(&self, f: &mut dyn FnMut(ObservationBlock<'_>));
}

/// The result of a least-squares adjustment.
#[derive(Clone, Debug, PartialEq)]
pub struct Adjustment {
    /// The estimated unknowns.
    pub x: DVector<f64>,
    /// Cofactor matrix `Q_xx = N^-1`.
    pub cofactor: DMatrix<f64>,
    /// A posteriori variance factor `sigma0^2 = v^T P v / r`.
    pub sigma0_squared: f64,
    /// `v^T P v`.
    pub vtpv: f64,
    /// Redundancy `r = n - u` (unobservable directions, if a weak prior removed them, count
    /// as determined by that prior).
    pub redundancy: usize,
    /// Number of scalar observations (or conditions).
    pub observations: usize,
    /// Condition number of the unit-diagonal-scaled normal matrix.
    pub condition_number: f64,
    /// Unit vectors of unobservable directions (empty when the data determine everything).
    pub unobservable: Vec<DVector<f64>>,
}

impl Adjustment {
    /// Covariance `sigma0^2 Q_xx`.
    pub fn covariance(&self) -> DMatrix<f64> {
        &self.cofactor * self.sigma0_squared
    }

    /// Standard deviations of the unknowns.
    pub fn std(&self) -> DVector<f64> {
        let c = self.covariance();
        DVector::from_fn(c.nrows(), |i, _| c[(i, i)].max(0.0).sqrt())
    }

    /// Correlation matrix (eq. 19).
    pub fn correlation(&self) -> DMatrix<f64> {
        correlation(&self.cofactor)
    }
}

/// Solves a linear least-squares problem `l + v = A x` by accumulating the normal equations
/// block by block (Cholesky of `A^T P A` with faer), then a second pass for the residuals.
///
/// ```
/// use imu_lsq::{gauss_markov, LinearObservations, ObservationBlock, RankPolicy, Weight};
/// // y = 2 + 0.5 t, observed with residuals +-0.1.
/// struct Line(Vec<(f64, f64)>);
/// impl LinearObservations for Line {
///     fn unknowns(&self) -> usize { 2 }
///     fn for_each_block(&self, f: &mut dyn FnMut(ObservationBlock<'_>)) {
///         for &(t, y) in &self.0 {
///             f(ObservationBlock { design: &[1.0, t], values: &[y], weight: Weight::Unit });
///         }
///     }
/// }
/// let data = Line(vec![(0.0, 2.1), (1.0, 2.4), (2.0, 3.1), (3.0, 3.4)]);
/// let adj = gauss_markov(&data, RankPolicy::Error, &["x0", "x1"]).unwrap();
/// assert!((adj.x[0] - 2.0).abs() < 0.2 && (adj.x[1] - 0.5).abs() < 0.1);
/// assert_eq!(adj.redundancy, 2);
/// assert!((adj.sigma0_squared - adj.vtpv / 2.0).abs() < 1e-15);
/// ```
pub fn gauss_markov(
    obs: &dyn LinearObservations,
    policy: RankPolicy,
    names: &[&str],
) -> Result<Adjustment, LsqError> {
    let u = obs.unknowns();
    let mut ne = NormalEquations::new(u);
    obs.for_each_block(&mut |b| add_block(&mut ne, &b));
    let n = ne.observations();
    if n < u {
        return Err(LsqError::TooFewObservations {
            observations: n,
            unknowns: u,
        });
    }
    let sol = solve_normal(&ne.matrix(), &ne.rhs(), policy, names)?;
    let x = sol.x;
    let mut vtpv = 0.0;
    let mut v = Vec::new();
    obs.for_each_block(&mut |b| {
        let k = b.values.len();
        v.clear();
        v.extend((0..k).map(|r| {
            let row = &b.design[r * u..(r + 1) * u];
            row.iter().zip(x.iter()).map(|(a, x)| a * x).sum::<f64>() - b.values[r]
        }));
        vtpv += quadratic_form(&v, &b.weight);
    });
    let effective_rank = u - sol.unobservable.len();
    let redundancy = n.saturating_sub(effective_rank);
    let sigma0_squared = variance_factor(vtpv, redundancy);
    Ok(Adjustment {
        x,
        cofactor: sol.cofactor,
        sigma0_squared,
        vtpv,
        redundancy,
        observations: n,
        condition_number: sol.condition_number,
        unobservable: sol.unobservable,
    })
}

pub(crate) fn add_block(ne: &mut NormalEquations, b: &ObservationBlock<'_>) {
    let u = ne.unknowns();
    match b.weight {
        Weight::Unit => {
            for (r, &l) in b.values.iter().enumerate() {
                ne.add(&b.design[r * u..(r + 1) * u], l, 1.0);
            }
        }
        Weight::Diagonal(p) => {
            for (r, &l) in b.values.iter().enumerate() {
                ne.add(&b.design[r * u..(r + 1) * u], l, p[r]);
            }
        }
        Weight::Full(p) => ne.add_correlated(b.design, b.values, p),
    }
}

pub(crate) fn quadratic_form(v: &[f64], w: &Weight<'_>) -> f64 {
    match w {
        Weight::Unit => v.iter().map(|x| x * x).sum(),
        Weight::Diagonal(p) => v.iter().zip(p.iter()).map(|(x, p)| p * x * x).sum(),
        Weight::Full(p) => {
            let k = v.len();
            let mut s = 0.0;
            for r in 0..k {
                for c in 0..k {
                    s += v[r] * p[r * k + c] * v[c];
                }
            }
            s
        }
    }
}

/// The a-posteriori variance factor `sigma0^2 = v^T P v / r`; NaN without redundancy.
pub(crate) fn variance_factor(vtpv: f64, redundancy: usize) -> f64 {
    if redundancy > 0 {
        vtpv / redundancy as f64
    } else {
        f64::NAN
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Dense {
        a: DMatrix<f64>,
        l: DVector<f64>,
        p: DVector<f64>,
    }

    impl LinearObservations for Dense {
        fn unknowns(&self) -> usize {
            self.a.ncols()
        }
        fn for_each_block(&self, f: &mut dyn FnMut(ObservationBlock<'_>)) {
            for i in 0..self.a.nrows() {
                let row: Vec<f64> = self.a.row(i).iter().copied().collect();
                f(ObservationBlock {
                    design: &row,
                    values: &[self.l[i]],
                    weight: Weight::Diagonal(&[self.p[i]]),
                });
            }
        }
    }

    /// Against the textbook dense formula computed independently with nalgebra's SVD-based
    /// pseudo-inverse of the whitened design.
    #[test]
    fn matches_whitened_pseudo_inverse() {
        let n = 40;
        let a = DMatrix::from_fn(n, 4, |i, j| {
            ((i * 7 + j * 3) % 11) as f64 / 3.0 + (j == 0) as u8 as f64
        });
        let l = DVector::from_fn(n, |i, _| ((i * 13) % 17) as f64 / 5.0);
        let p = DVector::from_fn(n, |i, _| 0.5 + (i % 3) as f64);
        let w = DMatrix::from_diagonal(&p.map(f64::sqrt));
        let aw = &w * &a;
        let lw = &w * &l;
        let x_ref = aw.clone().pseudo_inverse(1e-14).unwrap() * &lw;
        let adj = gauss_markov(
            &Dense {
                a: a.clone(),
                l: l.clone(),
                p: p.clone(),
            },
            RankPolicy::Error,
            &[],
        )
        .unwrap();
        assert!(
            (&adj.x - &x_ref).norm() < 1e-10 * x_ref.norm(),
            "{} vs {}",
            adj.x,
            x_ref
        );
        let v = &aw * &x_ref - &lw;
        let s0 = v.dot(&v) / (n - 4) as f64;
        assert!((adj.sigma0_squared - s0).abs() < 1e-10 * s0);
        let q_ref = (aw.transpose() * &aw).try_inverse().unwrap();
        assert!((&adj.cofactor - &q_ref).norm() < 1e-10 * q_ref.norm());
    }

    #[test]
    fn too_few_observations() {
        let d = Dense {
            a: DMatrix::identity(2, 3),
            l: DVector::zeros(2),
            p: DVector::repeat(2, 1.0),
        };
        assert!(matches!(
            gauss_markov(&d, RankPolicy::Error, &[]),
            Err(LsqError::TooFewObservations {
                observations: 2,
                unknowns: 3
            })
        ));
    }
}
