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
}

impl Default for SpsOptions {
    fn default() -> Self {
        Self {
            face_tolerance_deg: 15.0,
        }
    }
}

struct SpsObservations<'a> {
    model: ErrorModel,
    /// (reference, pose) for each face.
    poses: Vec<(Vector3<f64>, &'a StaticPose)>,
    /// For MD: (mean, weight = inverse covariance of the mean, row-major).
    means: Option<Vec<(Vector3<f64>, [f64; 9])>>,
    /// Fixed entries of `M` not estimated (the identity for bias-only).
    fixed_m: Matrix3<f64>,
    /// RD weights per axis (`1 / sigma^2`), unit without a sample noise.
    sample_weight: [f64; 3],
    /// Robust sample weights within each pose, when robust.
    weighting: PoseWeighting,
}

impl LinearObservations for SpsObservations<'_> {
    fn unknowns(&self) -> usize {
        self.model.param_count()
    }

    fn for_each_block(&self, f: &mut dyn FnMut(ObservationBlock<'_>)) {
        let u = self.unknowns();
        let mut design = vec![0.0; 3 * u];
        for (k, (a, pose)) in self.poses.iter().enumerate() {
            design_rows(self.model, a, 1.0, &mut design);
            let fixed = self.fixed_m * a;
            match &self.means {
                Some(means) => {
                    let (m, w) = &means[k];
                    let l = m - fixed;
                    f(ObservationBlock {
                        design: &design,
                        values: l.as_slice(),
                        weight: Weight::Full(w),
                    });
                }
                None => {
                    for s in &pose.samples {
                        let l = s - fixed;
                        let w = self.weighting.weight(k, s);
                        if w == 0.0 {
                            // Tukey's weights drop the sample.
                            continue;
                        }
                        let sw = self.sample_weight.map(|v| v * w);
                        f(ObservationBlock {
                            design: &design,
                            values: l.as_slice(),
                            weight: Weight::Diagonal(&sw),
                        });
                    }
                }
            }
        }
    }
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
    let means = match setup.input {
        InputKind::Mean => Some(
            mean_observations(&used, &weighting.stats, &mut warnings)?
                .into_iter()
                .map(|m| {
                    let w = m.cofactor.try_inverse().unwrap_or_else(Matrix3::zeros);
                    let mut wa = [0.0; 9];
                    for r in 0..3 {
                        for c in 0..3 {
                            wa[r * 3 + c] = 0.5 * (w[(r, c)] + w[(c, r)]);
                        }
                    }
                    (m.mean, wa)
                })
                .collect(),
        ),
        InputKind::Raw | InputKind::Denoised => None,
    };
    let fixed_m = if setup.model == ErrorModel::BiasOnly {
        Matrix3::identity()
    } else {
        Matrix3::zeros()
    };
    let obs = SpsObservations {
        model: setup.model,
        poses: refs.iter().copied().zip(used.iter().copied()).collect(),
        means,
        fixed_m,
        sample_weight: {
            let c = setup.sample_cofactor();
            [1.0 / c[(0, 0)], 1.0 / c[(1, 1)], 1.0 / c[(2, 2)]]
        },
        weighting,
    };
    let adj = gauss_markov(&obs, RankPolicy::Error, setup.model.param_names())?;
    let calibration = Calibration::from_params(setup.model, adj.x.as_slice())?;
    let sigma0 = adj.sigma0_squared.sqrt();
    let covariance = adj.covariance();
    if setup.sensor == imu_model::SensorKind::Gyroscope && setup.model != ErrorModel::BiasOnly {
        warnings.push(Warning::PoseLeftOut {
            label: "(all)".into(),
            reason: "gyroscope SPS needs known table rates; the reference magnitude is taken as the rate of each face".into(),
        });
    }
    Finish {
        setup,
        method: Method::Sps,
        used,
    }
    .result(
        calibration,
        covariance,
        sigma0,
        adj.redundancy,
        1,
        adj.condition_number,
        faces,
        warnings,
    )
}
