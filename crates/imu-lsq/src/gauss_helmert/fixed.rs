//! The Gauss-Helmert iteration of [`super::GaussHelmert::solve_named`] for a few observations
//! held in memory and a number of unknowns `U` known at compile time (the pose means of a
//! multi-position fit: a few dozen conditions, 3, 9 or 12 unknowns).
//!
//! The same iteration and formulas: the normal matrix and its factor live on the stack, the
//! conditions are called directly (no dynamic dispatch), each condition is linearised once
//! per iteration (the corrections reuse it and its `Q b`) and nothing is allocated per
//! iteration. The step is solved by the factor's inverse `L^-1`, whose column norms give the
//! diagonal of `N^-1` that the convergence test needs; `N^-1` itself is formed once, at the
//! solution. Where the Cholesky factor cannot prove full rank, the step goes
//! to the rank analysis of the general path ([`solve_normal_with`]), which finds the
//! unobservable directions and applies the rank policy.

use nalgebra::{DMatrix, DVector, SMatrix, SVector};

use super::{GaussHelmertOptions, GaussHelmertSolution, largest_scaled_correction};
use crate::LsqError;
use crate::gauss_markov::{Adjustment, variance_factor};
use crate::normal::{RANK_TOLERANCE, solve_normal_with};

/// One condition linearised: `df/dx`, the misclosure `w`, `m = b^T Q b` and `Q b`
/// (`b = df/dl`), which the correction `v = Q b k` reuses.
struct Linearised<const D: usize, const U: usize> {
    a: SVector<f64, U>,
    w: f64,
    m: f64,
    qb: SVector<f64, D>,
}

/// `N^-1`: from the Cholesky factor `S = L L^T` of the scaled matrix `S = D N D` when it
/// proved full rank (`N^-1 = D L^-T L^-1 D`, formed only for the solution), or as the rank
/// analysis gave it.
enum Cofactor<const U: usize> {
    Factor {
        l_inv: SMatrix<f64, U, U>,
        d: SVector<f64, U>,
    },
    Matrix(SMatrix<f64, U, U>),
}

impl<const U: usize> Cofactor<U> {
    /// The diagonal of `N^-1` (for `D L^-T L^-1 D`: `d_j^2` times the squared norm of
    /// column `j` of `L^-1`).
    fn diagonal(&self) -> SVector<f64, U> {
        match self {
            Cofactor::Factor { l_inv, d } => {
                SVector::from_fn(|j, _| d[j] * d[j] * l_inv.column(j).norm_squared())
            }
            Cofactor::Matrix(m) => m.diagonal(),
        }
    }

    fn matrix(&self) -> SMatrix<f64, U, U> {
        match self {
            Cofactor::Factor { l_inv, d } => {
                // S^-1 = L^-T L^-1; each entry below the diagonal is the one above it, so
                // that N^-1 is exactly symmetric ((d_i s) d_j and (d_j s) d_i may differ in
                // their last bit).
                let s_inv = l_inv.tr_mul(l_inv);
                SMatrix::from_fn(|i, j| {
                    let (r, c) = (i.min(j), i.max(j));
                    d[r] * s_inv[(r, c)] * d[c]
                })
            }
            Cofactor::Matrix(m) => *m,
        }
    }
}

/// The step of one iteration: `N^-1 n`, `N^-1`, and the unobservable directions (empty when
/// the factor proved full rank).
struct Step<const U: usize> {
    dx: SVector<f64, U>,
    cofactor: Cofactor<U>,
    condition_number: f64,
    unobservable: Vec<DVector<f64>>,
}

/// Runs the iteration from `x0` over `observations` (each `l_i` with its cofactor `Q_i`).
///
/// `prepare(x)` turns the unknowns into what each evaluation needs;
/// `evaluate(lin, l)` returns `(f(x, l), df/dx, df/dl)`.
pub(crate) fn solve_fixed<const D: usize, const U: usize, L>(
    options: &GaussHelmertOptions,
    observations: &[(SVector<f64, D>, SMatrix<f64, D, D>)],
    x0: &SVector<f64, U>,
    names: &[&str],
    prepare: impl Fn(&SVector<f64, U>) -> Result<L, LsqError>,
    evaluate: impl Fn(&L, &SVector<f64, D>) -> (f64, SVector<f64, U>, SVector<f64, D>),
) -> Result<GaussHelmertSolution, LsqError> {
    let n_obs = observations.len();
    if n_obs < U {
        return Err(LsqError::TooFewObservations {
            observations: n_obs,
            unknowns: U,
        });
    }
    let mut x = *x0;
    let mut v = vec![SVector::<f64, D>::zeros(); n_obs];
    let mut lins: Vec<Linearised<D, U>> = Vec::with_capacity(n_obs);
    let mut corrections = Vec::new();
    for iteration in 1..=options.max_iterations {
        let lin = prepare(&x)?;
        // Pass 1: the normal equations at the current point (the upper triangle kept and
        // mirrored, as `NormalEquations::add` keeps it).
        lins.clear();
        let mut n = SMatrix::<f64, U, U>::zeros();
        let mut rhs = SVector::<f64, U>::zeros();
        for ((l, q), vi) in observations.iter().zip(&v) {
            let (f, a, b) = evaluate(&lin, &(l + vi));
            let w = f - b.dot(vi);
            let qb = q * b;
            let m = b.dot(&qb);
            if !(m > 0.0 && m.is_finite() && w.is_finite()) {
                return Err(LsqError::NonFinite(
                    "condition weight b^T Q b (zero or non-finite)",
                ));
            }
            // N += p a a^T (the whole product, which vectorises; its upper triangle is
            // what is kept), n -= p a w.
            let pa = a * (1.0 / m);
            rhs -= pa * w;
            n += pa * a.transpose();
            lins.push(Linearised { a, w, m, qb });
        }
        n.fill_lower_triangle_with_upper_triangle();
        let step = step(&n, &rhs, options, names)?;
        let dx = step.dx;
        // Pass 2: corrections to the observations, and v^T P v.
        let mut vtpv = 0.0;
        for (lz, vi) in lins.iter().zip(v.iter_mut()) {
            let adx: f64 = lz.a.iter().zip(dx.iter()).map(|(a, d)| a * d).sum();
            let k = -(adx + lz.w) / lz.m;
            *vi = lz.qb * k;
            vtpv += k * k * lz.m;
        }
        if !vtpv.is_finite() || dx.iter().any(|d| !d.is_finite()) {
            return Err(LsqError::NonFinite("Gauss-Helmert correction"));
        }
        let rank = U - step.unobservable.len();
        let redundancy = n_obs.saturating_sub(rank);
        let s0sq = variance_factor(vtpv, redundancy);
        let diagonal = step.cofactor.diagonal();
        let scaled = largest_scaled_correction(dx.as_slice(), x.as_slice(), |j| diagonal[j], s0sq);
        x += dx;
        corrections.push(scaled);
        if scaled <= options.tolerance {
            // The condition number is reported once, of the last normal matrix.
            let condition_number = if step.condition_number.is_nan() {
                crate::dense::scaled_condition(&DMatrix::from_column_slice(U, U, n.as_slice()))
            } else {
                step.condition_number
            };
            let cofactor = step.cofactor.matrix();
            return Ok(GaussHelmertSolution {
                adjustment: Adjustment {
                    x: DVector::from_column_slice(x.as_slice()),
                    cofactor: DMatrix::from_column_slice(U, U, cofactor.as_slice()),
                    sigma0_squared: s0sq,
                    vtpv,
                    redundancy,
                    observations: n_obs,
                    condition_number,
                    unobservable: step.unobservable,
                },
                iterations: iteration,
                corrections,
            });
        }
    }
    Err(LsqError::NotConverged {
        iterations: options.max_iterations,
        last_correction: corrections.last().copied().unwrap_or(f64::NAN),
    })
}

/// `N^-1 n` on the stack when the Cholesky factor of the scaled matrix proves full rank
/// (the test of [`crate::normal::solve_normal_with`]); otherwise the general rank analysis.
fn step<const U: usize>(
    n: &SMatrix<f64, U, U>,
    rhs: &SVector<f64, U>,
    options: &GaussHelmertOptions,
    names: &[&str],
) -> Result<Step<U>, LsqError> {
    if let Some((dx, l_inv, d)) = full_rank_step(n, rhs) {
        return Ok(Step {
            dx,
            cofactor: Cofactor::Factor { l_inv, d },
            condition_number: f64::NAN,
            unobservable: Vec::new(),
        });
    }
    let general = solve_normal_with(
        &DMatrix::from_column_slice(U, U, n.as_slice()),
        &DVector::from_column_slice(rhs.as_slice()),
        options.rank_policy,
        names,
        false,
    )?;
    Ok(Step {
        dx: SVector::from_column_slice(general.x.as_slice()),
        cofactor: Cofactor::Matrix(SMatrix::from_column_slice(general.cofactor.as_slice())),
        condition_number: general.condition_number,
        unobservable: general.unobservable,
    })
}

/// `N^-1 n` by the Cholesky factor of `S = D N D`, `D = diag(N)^-1/2`, with `L^-1` and `D`
/// for `N^-1`; `None` where the factor cannot prove full rank (the test of
/// [`crate::normal::solve_normal_with`] on `tr S^-1 = |L^-1|_F^2`).
fn full_rank_step<const U: usize>(
    n: &SMatrix<f64, U, U>,
    rhs: &SVector<f64, U>,
) -> Option<(SVector<f64, U>, SMatrix<f64, U, U>, SVector<f64, U>)> {
    let f = crate::dense::scaled_cholesky_solve(n, rhs)?;
    let trace = f.l_inv.norm_squared();
    if !(trace.is_finite() && U as f64 * trace * RANK_TOLERANCE < 1.0) {
        return None;
    }
    if f.x.iter().any(|v| !v.is_finite()) {
        return None;
    }
    Some((f.x, f.l_inv, f.d))
}
