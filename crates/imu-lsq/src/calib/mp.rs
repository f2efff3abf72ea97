//! Multi-position calibration (method.md 5.3, eq. 17-18): the Gauss-Helmert adjustment of
//! `f = |M^-1 (l - B)| - r = 0`, one condition per observation.
//!
//! With `y = l - B`, `a = Q y` (`Q = M^-1`), `s = |a|` and `g = Q^T a / s`:
//!
//! ```text
//! df/dl = g,   df/dB_r = -g_r,   df/dM_rc = -g_r a_c      (from dQ = -Q dM Q)
//! ```
//!
//! Start values come from a closed-form ellipsoid fit ([`super::ellipsoid_start`]), so the
//! iteration converges from raw ADC counts as from SI units.

use imu_model::{Calibration, ErrorModel, SensorKind, StaticPose};
use nalgebra::{Matrix3, SMatrix, SVector, Vector3};

use super::start::rough_center;
use super::{
    Finish, InputKind, Method, PoseWeighting, Robust, Setup, Warning, ellipsoid_start,
    mean_observation,
};
use crate::gauss_helmert::{
    Conditions, GaussHelmert, GaussHelmertOptions, GaussHelmertSolution, solve_fixed,
};
use crate::normal::{RankPolicy, describe_combination};
use crate::{CalibrationResult, LsqError};

/// Options of the multi-position method.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MpOptions {
    /// Iteration control. The rank policy defaults to a weak prior (sigma 1 in parameter
    /// units) so that the 12-parameter model's unobservable rotation is reported rather than
    /// fatal; use [`RankPolicy::Error`] to refuse it.
    pub iteration: GaussHelmertOptions,
    /// Accelerometer poses whose corrected mean directions are within this angle count as
    /// one attitude in the "as many distinct poses as unknowns" rule.
    pub distinct_tolerance_deg: f64,
}

impl Default for MpOptions {
    fn default() -> Self {
        Self {
            iteration: GaussHelmertOptions {
                rank_policy: RankPolicy::WeakPrior { sigma: 1.0 },
                ..GaussHelmertOptions::default()
            },
            distinct_tolerance_deg: 5.0,
        }
    }
}

enum Source<'a> {
    /// The poses, with their robust sample weights when robust.
    Samples(&'a [&'a StaticPose], Vec<Option<super::SampleWeights>>),
    Means(Vec<(Vector3<f64>, Matrix3<f64>)>),
}

struct Magnitude<'a> {
    model: ErrorModel,
    r: f64,
    source: Source<'a>,
    /// Robust weight of every pose (cofactors are divided by it).
    pose_weights: Vec<f64>,
    /// Cofactor of one raw sample.
    sample_cofactor: Matrix3<f64>,
    /// The places in `M` of the parameters after the three biases
    /// (`ErrorModel::m_position`), looked up once.
    m_positions: Vec<(usize, usize)>,
}

impl Conditions<3> for Magnitude<'_> {
    type Linearization = (Matrix3<f64>, Vector3<f64>);

    fn unknowns(&self) -> usize {
        self.model.param_count()
    }

    fn prepare(&self, x: &[f64]) -> Result<Self::Linearization, LsqError> {
        let cal = Calibration::from_params(self.model, x)?;
        let c = cal.corrector()?;
        Ok((*c.m_inverse(), cal.b))
    }

    fn for_each_observation(&self, f: &mut dyn FnMut(&SVector<f64, 3>, &SMatrix<f64, 3, 3>)) {
        for k in 0..self.blocks() {
            self.for_each_observation_in(k, f);
        }
    }

    /// Samples: one block per pose (the solver may take poses on several threads).
    fn blocks(&self) -> usize {
        match &self.source {
            Source::Samples(poses, _) => poses.len(),
            Source::Means(_) => 1,
        }
    }

    fn for_each_observation_in(
        &self,
        block: usize,
        f: &mut dyn FnMut(&SVector<f64, 3>, &SMatrix<f64, 3, 3>),
    ) {
        match &self.source {
            Source::Samples(poses, sample_weights) => {
                let (Some(p), Some(w), Some(sw)) = (
                    poses.get(block),
                    self.pose_weights.get(block),
                    sample_weights.get(block),
                ) else {
                    return;
                };
                if *w == 0.0 {
                    return;
                }
                let q = self.sample_cofactor / *w;
                match sw {
                    None => {
                        for s in &p.samples {
                            f(s, &q);
                        }
                    }
                    Some(sw) => {
                        for s in &p.samples {
                            let ws = sw.weight(s);
                            if ws > 0.0 {
                                f(s, &(q / ws));
                            }
                        }
                    }
                }
            }
            Source::Means(_) if block > 0 => {}
            Source::Means(m) => {
                for ((l, q), w) in m.iter().zip(&self.pose_weights) {
                    if *w > 0.0 {
                        f(l, &(q / *w));
                    }
                }
            }
        }
    }

    #[inline]
    fn evaluate(
        &self,
        lin: &Self::Linearization,
        l: &Vector3<f64>,
        dfdx: &mut [f64],
    ) -> (f64, Vector3<f64>) {
        let (f, g) = magnitude_condition(lin, l, &self.m_positions, dfdx);
        (f - self.r, g)
    }
}

/// `(|a|, df/dl)` of `a = Q (l - B)`, with `df/dx` written into `dfdx` (see the module's
/// formulas): the three biases first, then the parameters at `m_positions` in `M`
/// ([`ErrorModel::m_position`]).
#[inline]
fn magnitude_condition(
    (q, b): &(Matrix3<f64>, Vector3<f64>),
    l: &Vector3<f64>,
    m_positions: &[(usize, usize)],
    dfdx: &mut [f64],
) -> (f64, Vector3<f64>) {
    let a = q * (l - b);
    let s = a.norm();
    let g = q.transpose() * a / s;
    let (bias, m) = dfdx.split_at_mut(dfdx.len().min(3));
    for (d, gi) in bias.iter_mut().zip(g.iter()) {
        *d = -gi;
    }
    for (d, &(r, c)) in m.iter_mut().zip(m_positions) {
        *d = -g[r] * a[c];
    }
    (s, g)
}

impl Magnitude<'_> {
    /// The adjustment from `x0`. Pose means take the fixed-size path (a few dozen
    /// conditions: the per-iteration cost is what counts); samples the general one, which
    /// streams them in blocks.
    fn solve(
        &self,
        options: &GaussHelmertOptions,
        x0: &[f64],
        corrections: &mut Vec<Vector3<f64>>,
    ) -> Result<GaussHelmertSolution, LsqError> {
        match (&self.source, self.model) {
            (Source::Means(m), ErrorModel::BiasOnly) => self.solve_means::<3>(m, options, x0),
            (Source::Means(m), ErrorModel::NineParam) => self.solve_means::<9>(m, options, x0),
            (Source::Means(m), ErrorModel::TwelveParam) => self.solve_means::<12>(m, options, x0),
            (Source::Samples(..), _) => GaussHelmert::new(*options).solve_named_reusing(
                self,
                x0,
                self.model.param_names(),
                corrections,
            ),
        }
    }

    fn solve_means<const U: usize>(
        &self,
        means: &[(Vector3<f64>, Matrix3<f64>)],
        options: &GaussHelmertOptions,
        x0: &[f64],
    ) -> Result<GaussHelmertSolution, LsqError> {
        if x0.len() != U || 3 + self.m_positions.len() != U {
            return Err(LsqError::InvalidOption(format!(
                "{} start values for {U} unknowns",
                x0.len()
            )));
        }
        // The same observations, in the same order, as `for_each_observation_in`.
        let observations: Vec<(Vector3<f64>, Matrix3<f64>)> = means
            .iter()
            .zip(&self.pose_weights)
            .filter(|(_, w)| **w > 0.0)
            .map(|((l, q), w)| (*l, q / *w))
            .collect();
        solve_fixed::<3, U, _>(
            options,
            &observations,
            &SVector::from_column_slice(x0),
            self.model.param_names(),
            |x| self.prepare(x.as_slice()),
            |lin, l| {
                let mut a = SVector::<f64, U>::zeros();
                let (f, g) = magnitude_condition(lin, l, &self.m_positions, a.as_mut_slice());
                (f - self.r, a, g)
            },
        )
    }
}

/// Multi-position calibration from poses in many attitudes.
///
/// ```
/// use imu_lsq::{mp, MpOptions, Setup};
/// use imu_model::{Calibration, ErrorModel, SensorKind, StaticPose};
/// use nalgebra::Vector3;
/// let g = 9.8;
/// let truth = Calibration::from_params(ErrorModel::NineParam,
///     &[0.07, 0.03, 0.008, 0.982, 0.979, 0.992, 0.0014, 0.015, -0.024]).unwrap();
/// // Twelve attitudes, three samples each with +-2 mm/s^2 of noise along one axis.
/// let dirs = [[1.,0.,0.],[-1.,0.,0.],[0.,1.,0.],[0.,-1.,0.],[0.,0.,1.],[0.,0.,-1.],
///             [1.,1.,0.],[1.,0.,1.],[0.,1.,1.],[-1.,-1.,1.],[1.,-1.,-1.],[-1.,1.,-1.]];
/// let poses: Vec<StaticPose> = dirs.iter().enumerate().map(|(i, d)| {
///     let l = truth.forward(&(Vector3::from(*d).normalize() * g));
///     let e = Vector3::new(0.0, 0.0, 2e-3);
///     StaticPose::new(format!("pose {i}"), vec![l + e, l, l - e])
/// }).collect();
/// let res = mp(&poses, &Setup::new(SensorKind::Accelerometer, g), &MpOptions::default()).unwrap();
/// assert!(res.converged);
/// assert!((res.calibration.b - truth.b).norm() < 1e-3);
/// ```
pub fn mp(
    poses: &[StaticPose],
    setup: &Setup<'_>,
    options: &MpOptions,
) -> Result<CalibrationResult, LsqError> {
    setup.validate()?;
    // The readings are checked in the pass that takes the poses' moments (PoseWeighting).
    let model = setup.model;
    let u = model.param_count();
    let r = setup.reference_magnitude;
    if poses.len() < u {
        return Err(LsqError::TooFewPoses {
            needed: u,
            got: poses.len(),
            distinct: false,
        });
    }
    let used: Vec<&StaticPose> = poses.iter().collect();
    let mut warnings = Vec::new();
    // One pass over the samples: means (start values), covariances (noise check, MD weights);
    // robust ones (Huber within each pose) when asked for.
    let PoseWeighting {
        weights: sample_weights,
        stats,
    } = PoseWeighting::new(&used, setup.robust, &mut warnings)?;
    let mean_vectors: Vec<Vector3<f64>> = stats.iter().map(|s| s.mean).collect();
    let is_gyro = setup.sensor == SensorKind::Gyroscope;
    if !is_gyro {
        let distinct = count_distinct(&mean_vectors, options.distinct_tolerance_deg);
        if distinct < u {
            return Err(LsqError::TooFewPoses {
                needed: u,
                got: distinct,
                distinct: true,
            });
        }
    } else if model != ErrorModel::BiasOnly {
        warnings.push(Warning::GyroScaleUnobservable { model });
    }
    let start = ellipsoid_start(model, &mean_vectors, r, !is_gyro)?;
    if setup.input != InputKind::Mean {
        // RMS per-axis noise of the samples in the reference's units: the pooled sample
        // covariance carried through the start's inverse scale, Q C Q^T (raw counts: the
        // noise in counts over the counts per unit).
        let (mut pooled, mut dof) = (Matrix3::zeros(), 0usize);
        for st in &stats {
            pooled += st.covariance * (st.count.saturating_sub(1)) as f64;
            dof += st.count.saturating_sub(1);
        }
        let q = *start.corrector()?.m_inverse();
        let noise = ((q * pooled * q.transpose()).trace() / (3 * dof.max(1)) as f64).sqrt();
        if noise > 0.5 * r {
            return Err(LsqError::NoiseAboveReference {
                noise,
                reference: r,
            });
        }
    }
    let source = match setup.input {
        InputKind::Mean => Source::Means(
            used.iter()
                .zip(&stats)
                .map(|(p, st)| {
                    mean_observation(&p.label, st, &mut warnings).map(|m| (m.mean, m.cofactor))
                })
                .collect::<Result<_, _>>()?,
        ),
        InputKind::Raw | InputKind::Denoised => Source::Samples(&used, sample_weights),
    };
    let m_positions = (3..u).filter_map(ErrorModel::m_position).collect();
    let mut conditions = Magnitude {
        model,
        r,
        source,
        m_positions,
        pose_weights: vec![1.0; used.len()],
        sample_cofactor: setup.sample_cofactor(),
    };
    let x0 = start.params(model)?;
    // On samples, one set of per-sample corrections for every round of the reweighting.
    let mut corrections = Vec::new();
    let mut sol = conditions.solve(&options.iteration, &x0, &mut corrections)?;
    // Pose-level IRLS, always with Huber's weights (Tukey's `c` applies within poses): with
    // a few dozen poses a redescending weight loses too much (measured: Tukey at pose level
    // moved a clean 23-pose MD fit by 1.3 std).
    let pose_weighting = (setup.robust != Robust::None).then(|| setup.robust.start());
    // With absolute weights (MD; RD with a sample noise) the sizes are in units of the
    // poses' own standard errors, and least-squares residuals of n poses with u unknowns
    // scatter by about sqrt((n - u) / n) of them: the robust scale is not taken below that,
    // so that a small median on clean data does not make an ordinary pose an outlier
    // (measured: a clean 23-pose MD fit had median-based scale 0.46 and a pose at 2.7).
    let scale_floor = if setup.absolute_weights() {
        ((used.len().saturating_sub(u)) as f64 / used.len() as f64).sqrt()
    } else {
        0.0
    };
    if let Some(stage) = pose_weighting {
        for _ in 0..30 {
            let sizes = pose_residual_sizes(&conditions, sol.adjustment.x.as_slice())?;
            let mut sorted = sizes.clone();
            sorted.sort_by(f64::total_cmp);
            let scale = (1.4826 * sorted[sorted.len() / 2]).max(scale_floor);
            let weights: Vec<f64> = sizes
                .iter()
                .map(|r| {
                    if scale > 0.0 {
                        stage.weight(r / scale)
                    } else {
                        1.0
                    }
                })
                .collect();
            let change = weights
                .iter()
                .zip(&conditions.pose_weights)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
            conditions.pose_weights = weights;
            sol = conditions.solve(
                &options.iteration,
                sol.adjustment.x.as_slice(),
                &mut corrections,
            )?;
            if change < 1e-3 {
                break;
            }
        }
    }
    drop(corrections);
    if setup.robust != Robust::None {
        // Named when down-weighted below one half (beyond 2k robust sigma with Huber's
        // weights): a weight just under 1 is the ordinary tail of clean poses (measured: one
        // clean synthetic session in five had a pose at 0.97), not something to re-record.
        for (p, w) in used.iter().zip(&conditions.pose_weights) {
            if *w < 0.5 {
                warnings.push(Warning::OutlyingPose {
                    label: p.label.clone(),
                    weight: *w,
                });
            }
        }
    }
    let adj = &sol.adjustment;
    if adj.redundancy == 0 && matches!(conditions.source, Source::Means(_)) {
        return Err(LsqError::NoRedundancy {
            poses: used.len(),
            unknowns: u,
        });
    }
    for c in &adj.unobservable {
        warnings.push(Warning::Unobservable {
            combination: describe_combination(c, model.param_names()),
        });
    }
    // DD: the within-pose scatter of v^T P v from the samples before denoising (Setup::
    // undenoised). Each sample's misclosure is, to first order, its pose mean's plus
    // b^T (l - mean) with b = df/dl at the mean, so the samples' share of v^T P v is
    // b^T S b / (b^T Q b) for the pose's scatter S.
    let mut sigma0_squared = adj.sigma0_squared;
    if let Some(raw) = setup.undenoised_of(poses, &used)? {
        let lin = conditions.prepare(adj.x.as_slice())?;
        let q = setup.sample_cofactor();
        let mut a = vec![0.0; u];
        let mut vtpv = adj.vtpv;
        for (st, raw) in stats.iter().zip(raw) {
            let (_, b) = conditions.evaluate(&lin, &st.mean, &mut a);
            let m = (b.transpose() * q * b)[(0, 0)];
            let denoised = st.covariance * st.count.saturating_sub(1) as f64;
            vtpv += (b.transpose() * (raw.scatter - denoised) * b)[(0, 0)] / m;
        }
        sigma0_squared = vtpv / adj.redundancy as f64;
    }
    let calibration = Calibration::from_params(model, adj.x.as_slice())?;
    let reliability = match &conditions.source {
        Source::Means(m) => pose_reliability(&conditions, adj, m, &used)?,
        Source::Samples(..) => Vec::new(),
    };
    super::name_worst_pose(&reliability, &mut warnings);
    let mut result = Finish {
        setup,
        method: Method::Mp,
        used,
    }
    .result(
        calibration,
        adj.cofactor.clone(),
        sigma0_squared,
        sigma0_squared.sqrt(),
        adj.redundancy,
        sol.iterations,
        adj.condition_number,
        Vec::new(),
        warnings,
    )?;
    result.reliability = reliability;
    Ok(result)
}

/// Redundancy numbers, w-tests and minimal detectable biases of the pose means at the
/// solution ([`super::PoseReliability`]). The w-test takes the a-priori variance factor 1:
/// the weights of pose means are absolute.
fn pose_reliability(
    c: &Magnitude<'_>,
    adj: &crate::Adjustment,
    means: &[(Vector3<f64>, Matrix3<f64>)],
    used: &[&StaticPose],
) -> Result<Vec<super::PoseReliability>, LsqError> {
    let lin = c.prepare(adj.x.as_slice())?;
    let u = c.unknowns();
    let mut a = vec![0.0; u];
    let mut out = Vec::with_capacity(means.len());
    for (((l, q), w), p) in means.iter().zip(&c.pose_weights).zip(used) {
        if *w <= 0.0 {
            continue;
        }
        let (f, b) = c.evaluate(&lin, l, &mut a);
        let m = (b.transpose() * (q / *w) * b)[(0, 0)];
        // h = a^T Q_xx a.
        let h: f64 = a
            .iter()
            .zip(adj.cofactor.as_slice().chunks_exact(u))
            .map(|(ai, column)| ai * column.iter().zip(&a).map(|(c, aj)| c * aj).sum::<f64>())
            .sum();
        let r = (1.0 - h / m).clamp(0.0, 1.0);
        let (wt, mdb) = if r > 1e-9 {
            (f / (m * r).sqrt(), super::MDB_DELTA_0 * (m / r).sqrt())
        } else {
            (0.0, f64::INFINITY)
        };
        out.push(super::PoseReliability {
            label: p.label.clone(),
            redundancy: r,
            w: wt,
            mdb,
        });
    }
    Ok(out)
}

/// `r_p` of every pose at `x` (see [`super::Robust`]), without its current weight.
fn pose_residual_sizes(c: &Magnitude<'_>, x: &[f64]) -> Result<Vec<f64>, LsqError> {
    let lin = c.prepare(x)?;
    let mut a = vec![0.0; c.unknowns()];
    // f / sqrt(m): the condition's misclosure over its standard error (signed).
    let mut eval = |l: &Vector3<f64>, q: &Matrix3<f64>| {
        let (f, b) = c.evaluate(&lin, l, &mut a);
        let m = (b.transpose() * q * b)[(0, 0)];
        f / m.sqrt()
    };
    Ok(match &c.source {
        // For samples, the pose's mean misclosure standardised by the sample scatter: a bump
        // is systematic over the pose, and its pull grows with the pose's sample count.
        // With robust sample weights w_i: |sum w_i f_i / sigma_i| / sqrt(sum w_i^2).
        Source::Samples(poses, weights) => poses
            .iter()
            .zip(weights)
            .map(|(p, sw)| {
                let (mut sum, mut w2) = (0.0, 0.0);
                for s in &p.samples {
                    let w = sw.as_ref().map_or(1.0, |sw| sw.weight(s));
                    sum += w * eval(s, &c.sample_cofactor);
                    w2 += w * w;
                }
                (sum / w2.sqrt()).abs()
            })
            .collect(),
        Source::Means(m) => m.iter().map(|(l, q)| eval(l, q).abs()).collect(),
    })
}

/// Number of distinct attitudes: mean directions, seen from a rough centre (a sphere fit),
/// more than `tol_deg` apart. Scale errors of a few percent move directions by well under a
/// degree, so the count does not depend on the calibration.
fn count_distinct(means: &[Vector3<f64>], tol_deg: f64) -> usize {
    let center = rough_center(means);
    let cos_tol = tol_deg.to_radians().cos();
    let mut reps: Vec<Vector3<f64>> = Vec::new();
    for m in means {
        let d = (m - center).normalize();
        if !reps.iter().any(|r| r.dot(&d) >= cos_tol) {
            reps.push(d);
        }
    }
    reps.len()
}

#[cfg(test)]
mod tests {
    use super::*;

    type Means = Vec<(Vector3<f64>, Matrix3<f64>)>;

    /// Pose means of `n` attitudes from a known calibration, with a little noise.
    fn means(model: ErrorModel, n: usize, seed: u64) -> (Means, Vec<f64>) {
        let mut state = seed;
        let mut next = move || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let truth = Calibration::from_params(
            ErrorModel::TwelveParam,
            &[
                0.07, 0.03, 0.008, 0.982, 0.979, 0.992, 0.0014, 0.015, -0.024, 0.004, -0.007, 0.006,
            ],
        )
        .unwrap();
        let m: Vec<_> = (0..n)
            .map(|_| {
                let d = Vector3::new(next(), next(), next()).normalize();
                let e = Vector3::new(next(), next(), next()) * 2e-3;
                let q = Matrix3::new(4.0, 1.0, 0.5, 1.0, 3.0, 0.2, 0.5, 0.2, 2.0) * 1e-6;
                (truth.forward(&(d * 9.8)) + e, q)
            })
            .collect();
        let x0 = Calibration::identity().params(model).unwrap();
        (m, x0)
    }

    /// The fixed-size path of pose means against the general, streaming one: the same
    /// iteration, so the same answer to rounding, for every model (the 12-parameter one
    /// through the rank analysis and its weak prior), with and without pose weights.
    #[test]
    fn fixed_size_means_path_matches_the_general_one() {
        for model in ErrorModel::ALL {
            for weighted in [false, true] {
                let (m, x0) = means(model, 23, 5 + model.param_count() as u64);
                let mut pose_weights = vec![1.0; m.len()];
                if weighted {
                    pose_weights[3] = 0.0;
                    pose_weights[7] = 0.4;
                }
                let c = Magnitude {
                    model,
                    r: 9.8,
                    source: Source::Means(m),
                    pose_weights,
                    sample_cofactor: Matrix3::identity(),
                    m_positions: (3..model.param_count())
                        .filter_map(ErrorModel::m_position)
                        .collect(),
                };
                let options = MpOptions::default().iteration;
                let fixed = c.solve(&options, &x0, &mut Vec::new()).unwrap();
                let general = GaussHelmert::new(options)
                    .solve_named(&c, &x0, model.param_names())
                    .unwrap();
                let (f, g) = (&fixed.adjustment, &general.adjustment);
                let close = |a: f64, b: f64| {
                    a.to_bits() == b.to_bits() || (a - b).abs() <= 1e-12 * (1.0 + b.abs())
                };
                assert_eq!(fixed.iterations, general.iterations, "{model} {weighted}");
                assert!(f.x.iter().zip(&g.x).all(|(a, b)| close(*a, *b)), "{model}");
                assert!(
                    f.cofactor == f.cofactor.transpose(),
                    "{model}: N^-1 symmetric"
                );
                let scale = g.cofactor.amax();
                assert!(
                    (&f.cofactor - &g.cofactor).amax() <= 1e-12 * scale,
                    "{model}"
                );
                assert!(close(f.sigma0_squared, g.sigma0_squared), "{model}");
                assert_eq!(
                    (f.redundancy, f.observations),
                    (g.redundancy, g.observations)
                );
                assert!(close(f.condition_number, g.condition_number), "{model}");
                assert_eq!(f.unobservable.len(), g.unobservable.len(), "{model}");
                // A rotation of the whole triad (three angles) leaves every magnitude alone.
                let rotation = if model == ErrorModel::TwelveParam {
                    3
                } else {
                    0
                };
                assert_eq!(f.unobservable.len(), rotation, "{model}");
            }
        }
    }
}
