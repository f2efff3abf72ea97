//! Six-position static calibration (method.md 5.1, eq. 5-8).
//!
//! With the reference `a` of each pose known from table 2, `l = M a + B` is linear in the
//! unknowns: row `r` of `l` is `B_r + sum_c M_rc a_c`. Each observation gives three rows of
//! the design; the parameters follow from weighted linear least squares (eq. 8).

use imu_model::{Calibration, ErrorModel, StaticPose};
use nalgebra::{Matrix3, Vector3};

use super::{
    Finish, InputKind, Method, PoseWeighting, Setup, SixFaces, Warning, design_rows,
    mean_observations, six_faces,
};
use crate::gauss_markov::{LinearObservations, ObservationBlock, Weight, gauss_markov};
use crate::{CalibrationResult, LsqError, RankPolicy};

/// Options of the six-position method.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpsOptions {
    /// A pose matches a face when its mean lies within this angle of the face's direction.
    pub face_tolerance_deg: f64,
    /// A face whose mean points further than this from its direction is named in a warning
    /// (default 3 degrees: a tilt costs `1 - cos` of g, 1.4e-3 at 3 degrees; a phone's
    /// misalignment alone turns an axis by up to about 2 degrees, and six faces cannot tell
    /// the two apart).
    pub tilt_warning_deg: f64,
}

impl Default for SpsOptions {
    fn default() -> Self {
        Self {
            face_tolerance_deg: 15.0,
            tilt_warning_deg: 3.0,
        }
    }
}

/// One face's observation: its (weighted) mean and the weight of that mean.
enum FaceWeight {
    /// MD: the inverse covariance of the mean, row-major.
    Full([f64; 9]),
    /// RD/DD: the per-axis weights of the samples summed over the face.
    Diagonal([f64; 3]),
}

struct SpsObservations {
    model: ErrorModel,
    /// (reference, mean, weight) for each face.
    faces: Vec<(Vector3<f64>, Vector3<f64>, FaceWeight)>,
    /// Fixed entries of `M` not estimated (the identity for bias-only).
    fixed_m: Matrix3<f64>,
}

impl LinearObservations for SpsObservations {
    fn unknowns(&self) -> usize {
        self.model.param_count()
    }

    fn for_each_block(&self, f: &mut dyn FnMut(ObservationBlock<'_>)) {
        let u = self.unknowns();
        let mut design = vec![0.0; 3 * u];
        for (a, mean, weight) in &self.faces {
            design_rows(self.model, a, 1.0, &mut design);
            let l = mean - self.fixed_m * a;
            f(ObservationBlock {
                design: &design,
                values: l.as_slice(),
                weight: match weight {
                    FaceWeight::Full(w) => Weight::Full(w),
                    FaceWeight::Diagonal(w) => Weight::Diagonal(w),
                },
            });
        }
    }
}

/// RD/DD sufficient statistics of one face: every sample has the face's design rows, so
/// `sum_i A^T W_i A = A^T (sum_i W_i) A` and `sum_i A^T W_i l_i = A^T (sum_i W_i) l_w` with
/// `l_w` the weighted mean, and `v^T P v` splits exactly into the within-face scatter
/// `sum_i (l_i - l_w)^T W_i (l_i - l_w)` plus the face's term at `l_w`. Returns the weighted
/// mean, the summed weights, the within-face `v^T P v` and the samples used (weight > 0).
fn face_statistics(
    pose: &StaticPose,
    k: usize,
    weighting: &PoseWeighting,
    sample_weight: &[f64; 3],
) -> (Vector3<f64>, [f64; 3], f64, usize) {
    let (mut sum, mut wsum, mut used) = (Vector3::zeros(), 0.0, 0usize);
    for s in &pose.samples {
        let w = weighting.weight(k, s);
        if w > 0.0 {
            sum += s * w;
            wsum += w;
            used += 1;
        }
    }
    let mean = if wsum > 0.0 { sum / wsum } else { sum };
    let mut scatter = Vector3::zeros();
    for s in &pose.samples {
        let w = weighting.weight(k, s);
        if w > 0.0 {
            let d = s - mean;
            scatter += d.component_mul(&d) * w;
        }
    }
    let within = (0..3).map(|a| sample_weight[a] * scatter[a]).sum();
    (mean, sample_weight.map(|v| v * wsum), within, used)
}

/// Six-position static calibration of the poses that match table 2.
///
/// ```
/// use imu_lsq::{sps, InputKind, Setup, SpsOptions};
/// use imu_model::{Calibration, ErrorModel, SensorKind, SpsFace, StaticPose};
/// let g = 9.8;
/// let truth = Calibration::from_params(ErrorModel::NineParam,
///     &[0.06, 0.03, 0.01, 0.99, 0.98, 0.993, 0.011, 0.031, -0.022]).unwrap();
/// // Two noisy samples per face (+-1 mm/s^2 on x), levelled perfectly.
/// let poses: Vec<StaticPose> = SpsFace::ALL.iter().map(|f| {
///     let l = truth.forward(&f.reference(g));
///     let d = nalgebra::Vector3::new(1e-3, 0.0, 0.0);
///     StaticPose::new(f.to_string(), vec![l + d, l - d])
/// }).collect();
/// let mut setup = Setup::new(SensorKind::Accelerometer, g);
/// setup.input = InputKind::Raw;
/// let res = sps(&poses, &setup, &SpsOptions::default()).unwrap();
/// for (est, tru) in res.params.iter().zip(truth.params(ErrorModel::NineParam).unwrap()) {
///     assert!((est - tru).abs() < 1e-9);
/// }
/// ```
pub fn sps(
    poses: &[StaticPose],
    setup: &Setup<'_>,
    options: &SpsOptions,
) -> Result<CalibrationResult, LsqError> {
    let SixFaces {
        used,
        faces,
        refs,
        mut warnings,
    } = six_faces(poses, setup, options.face_tolerance_deg)?;
    let weighting = PoseWeighting::new(&used, setup.robust, &mut warnings)?;
    face_tilts(&used, &faces, options.tilt_warning_deg, &mut warnings);
    let fixed_m = if setup.model == ErrorModel::BiasOnly {
        Matrix3::identity()
    } else {
        Matrix3::zeros()
    };
    // RD/DD: the samples enter through exact per-face sums (see `face_statistics`); their
    // within-face scatter is added to v^T P v and every sample counts in the redundancy.
    let (mut within, mut samples) = (0.0, 0usize);
    // MD: each face's mean and its covariance, kept for the reliability figures.
    let mut md_faces: Vec<(Vector3<f64>, Vector3<f64>, Matrix3<f64>)> = Vec::new();
    let face_obs = match setup.input {
        InputKind::Mean => mean_observations(&used, &weighting.stats, &mut warnings)?
            .into_iter()
            .zip(&refs)
            .map(|(m, a)| {
                md_faces.push((*a, m.mean, m.cofactor));
                let w = m.cofactor.try_inverse().unwrap_or_else(Matrix3::zeros);
                let mut wa = [0.0; 9];
                for r in 0..3 {
                    for c in 0..3 {
                        wa[r * 3 + c] = 0.5 * (w[(r, c)] + w[(c, r)]);
                    }
                }
                (*a, m.mean, FaceWeight::Full(wa))
            })
            .collect(),
        InputKind::Raw | InputKind::Denoised => {
            let c = setup.sample_cofactor();
            let sample_weight = [1.0 / c[(0, 0)], 1.0 / c[(1, 1)], 1.0 / c[(2, 2)]];
            // DD: the within-face scatter of the samples before denoising (Setup::undenoised).
            let undenoised = setup.undenoised_of(poses, &used)?;
            used.iter()
                .zip(&refs)
                .enumerate()
                .map(|(k, (pose, a))| {
                    let (mean, w, v, n) = face_statistics(pose, k, &weighting, &sample_weight);
                    within += match &undenoised {
                        Some(raw) => (0..3)
                            .map(|i| sample_weight[i] * raw[k].scatter[(i, i)])
                            .sum(),
                        None => v,
                    };
                    samples += n;
                    (*a, mean, FaceWeight::Diagonal(w))
                })
                .collect()
        }
    };
    let obs = SpsObservations {
        model: setup.model,
        faces: face_obs,
        fixed_m,
    };
    let mut adj = gauss_markov(&obs, RankPolicy::Error, setup.model.param_names())?;
    if setup.input != InputKind::Mean {
        let rank = setup.model.param_count() - adj.unobservable.len();
        adj.vtpv += within;
        adj.observations = 3 * samples;
        adj.redundancy = adj.observations.saturating_sub(rank);
        adj.sigma0_squared = if adj.redundancy > 0 {
            adj.vtpv / adj.redundancy as f64
        } else {
            f64::NAN
        };
    }
    let calibration = Calibration::from_params(setup.model, adj.x.as_slice())?;
    let reliability = face_reliability(setup.model, &md_faces, &obs.fixed_m, &used, &adj);
    super::name_worst_pose(&reliability, &mut warnings);
    let sigma0 = adj.sigma0_squared.sqrt();
    if setup.sensor == imu_model::SensorKind::Gyroscope && setup.model != ErrorModel::BiasOnly {
        warnings.push(Warning::PoseLeftOut {
            label: "(all)".into(),
            reason: "gyroscope SPS needs known table rates; the reference magnitude is taken as the rate of each face".into(),
        });
    }
    let mut result = Finish {
        setup,
        method: Method::Sps,
        used,
    }
    .result(
        calibration,
        adj.cofactor.clone(),
        adj.sigma0_squared,
        sigma0,
        adj.redundancy,
        1,
        adj.condition_number,
        faces,
        warnings,
    )?;
    result.reliability = reliability;
    // A misfit of the 9-parameter model may be the upper misalignment it lacks: the
    // 12-parameter fit of the same faces says whether.
    let misfit = result
        .warnings
        .iter()
        .any(|w| matches!(w, Warning::ModelMisfit { .. }));
    if setup.model == ErrorModel::NineParam && misfit {
        let twelve = Setup {
            model: ErrorModel::TwelveParam,
            check_poses: &[],
            ..*setup
        };
        if let Ok(r12) = sps(poses, &twelve, options)
            && r12.sigma0 < 0.5 * result.sigma0
        {
            result.warnings.push(Warning::TwelveParamFitsBetter {
                sigma0_nine: result.sigma0,
                sigma0_twelve: r12.sigma0,
            });
        }
    }
    Ok(result)
}

/// Baarda's figures of each face on MD input ([`super::PoseReliability`]): the face's
/// redundancy `trace(Q_v P)` (its three components', `3 - trace(A Q_x A^T P)`), and the
/// w-test and minimal detectable bias of its worst component for a face mean whose
/// covariance `C` (weight `P = C^-1`) correlates the axes: an error along component `i`
/// gives `w_i = (P v)_i / sqrt((P Q_v P)_ii)` and `MDB_i = delta_0 / sqrt((P Q_v P)_ii)`,
/// with `Q_v = C - A Q_x A^T` (for a diagonal `C`, `v_i / sqrt(Q_v,ii)` and
/// `delta_0 sqrt(C_ii / r_i)`). `fixed_m a`, the part of the observation not estimated
/// (the reference itself for the bias-only model), is in the fitted mean.
fn face_reliability(
    model: ErrorModel,
    faces: &[(Vector3<f64>, Vector3<f64>, Matrix3<f64>)],
    fixed_m: &Matrix3<f64>,
    used: &[&StaticPose],
    adj: &crate::Adjustment,
) -> Vec<super::PoseReliability> {
    let u = model.param_count();
    let mut out = Vec::with_capacity(faces.len());
    for ((a, mean, c), pose) in faces.iter().zip(used) {
        let mut buf = [0.0; 36];
        super::design_rows(model, a, 1.0, &mut buf);
        let design = nalgebra::DMatrix::from_row_slice(3, u, &buf[..3 * u]);
        let estimated = &design * &adj.x;
        let fitted = fixed_m * a + Vector3::new(estimated[0], estimated[1], estimated[2]);
        let h = &design * &adj.cofactor * design.transpose();
        let h = Matrix3::from_fn(|i, j| h[(i, j)]);
        let Some(p) = c.try_inverse() else {
            continue;
        };
        let qv = c - h;
        let redundancy = (qv * p).trace().clamp(0.0, 3.0);
        let pv = p * (mean - fitted);
        let pqp = p * qv * p;
        let (mut worst_w, mut worst_mdb) = (0.0f64, f64::INFINITY);
        for i in 0..3 {
            // The component's own redundancy (Q_v P)_ii: none, no test.
            if (qv * p)[(i, i)] <= 1e-9 || pqp[(i, i)] <= 0.0 {
                continue;
            }
            let wi = pv[i] / pqp[(i, i)].sqrt();
            if wi.abs() >= worst_w.abs() {
                worst_w = wi;
                worst_mdb = super::MDB_DELTA_0 / pqp[(i, i)].sqrt();
            }
        }
        out.push(super::PoseReliability {
            label: pose.label.clone(),
            redundancy,
            w: worst_w,
            mdb: worst_mdb,
        });
    }
    out
}

/// Warns of faces whose mean points more than `limit_deg` from their table-2 direction
/// (about the centre of the six face means, the bias): a tilt that SPS and RLS cannot tell
/// from misalignment and scale error (`1 - cos(tilt)` of g on the face's axis).
pub(crate) fn face_tilts(
    used: &[&StaticPose],
    faces: &[(imu_model::SpsFace, String)],
    limit_deg: f64,
    warnings: &mut Vec<Warning>,
) {
    let means: Vec<Vector3<f64>> = used
        .iter()
        .map(|p| p.samples.iter().sum::<Vector3<f64>>() / p.len().max(1) as f64)
        .collect();
    // The first six are one pose per face: their references cancel, so their mean is the
    // bias.
    let centre = means.iter().take(6).sum::<Vector3<f64>>() / 6.0;
    for (m, (face, label)) in means.iter().zip(faces) {
        let d = m - centre;
        let cos = (d.dot(&face.direction()) / d.norm()).clamp(-1.0, 1.0);
        let tilt = cos.acos().to_degrees();
        if tilt > limit_deg {
            warnings.push(Warning::FaceOffLevel {
                face: *face,
                label: label.clone(),
                tilt_deg: tilt,
            });
        }
    }
}
