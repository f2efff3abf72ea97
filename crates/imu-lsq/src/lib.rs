//! # imu-lsq
//!
//! The estimators of imu-calib and the calibration methods built on them
//! (the repository's `docs/method.md`).
//!
//! General estimators, each documented with its equations:
//! - [`gauss_markov`]: linear parametric weighted least squares `x = (A^T P A)^-1 A^T P l`,
//!   with `sigma0^2 = v^T P v / (n - u)` and `C_xx = sigma0^2 (A^T P A)^-1`;
//! - [`RecursiveLeastSquares`]: eq. 14-16, with a forgetting factor;
//! - [`GaussHelmert`]: the iterated combined adjustment of conditions `f(x, l) = 0`.
//!
//! All of them accumulate [`NormalEquations`] observation by observation: nothing the size of
//! the number of samples squared is ever built, so raw-data inputs scale to millions of
//! samples. Rank deficiency is found by an eigen-decomposition of the scaled normal matrix
//! and named ([`LsqError::RankDeficient`], or a weak prior with [`RankPolicy::WeakPrior`]).
//!
//! Calibration methods: [`sps`], [`rls`] and [`mp`], for every [`imu_model::ErrorModel`] and
//! [`InputKind`], each returning a [`CalibrationResult`].
//!
//! ```
//! use imu_lsq::{mp, MpOptions, Setup, InputKind};
//! use imu_model::{Calibration, ErrorModel, SensorKind, StaticPose};
//! use nalgebra::Vector3;
//!
//! // A phone-sized truth and 14 noise-free attitudes.
//! let truth = Calibration::from_params(ErrorModel::NineParam,
//!     &[0.0695, 0.0338, 0.0078, 0.9816, 0.9793, 0.9917, 0.0014, 0.0150, -0.0239])?;
//! let g = 9.7943;
//! let dirs = [[1.,0.,0.],[-1.,0.,0.],[0.,1.,0.],[0.,-1.,0.],[0.,0.,1.],[0.,0.,-1.],
//!     [1.,1.,1.],[1.,-1.,1.],[-1.,1.,1.],[-1.,-1.,1.],[1.,1.,-1.],[1.,-1.,-1.],[-1.,1.,-1.],[-1.,-1.,-1.]];
//! let poses: Vec<StaticPose> = dirs.iter().enumerate().map(|(i, d)| {
//!     let l = truth.forward(&(Vector3::from(*d).normalize() * g));
//!     let e = Vector3::new(1e-3, -1e-3, 5e-4);
//!     StaticPose::new(format!("pose {i}"), vec![l + e, l - e])
//! }).collect();
//! let mut setup = Setup::new(SensorKind::Accelerometer, g);
//! setup.input = InputKind::Raw;
//! let res = mp(&poses, &setup, &MpOptions::default())?;
//! assert!((res.calibration.m - truth.m).norm() < 1e-3);
//! assert!(res.rmse_fit < 1e-3);
//! # Ok::<(), imu_lsq::LsqError>(())
//! ```

mod calib;
mod dense;
mod error;
mod gauss_helmert;
mod gauss_markov;
mod normal;
mod rls;

pub use calib::{
    CalibrationResult, DesignCriterion, DesignStep, EarthRateKnowledge, FaceMatch,
    G_HEADING_FREE_Z, G_TEST_ALPHA, GSensitivityTest, GyroBiasOptions, InputKind, MDB_DELTA_0,
    Method, MpOptions, PoseReliability, RlsOptions, Robust, RotationOptions, RotationPair,
    SampleWeights, Setup, SpsOptions, Turn, TurnNoise, TurnStep, TurnsOptions, VarianceTest,
    W_TEST_CRITICAL, Warning, ellipsoid_start, greedy_design, greedy_turns, gyro_bias,
    gyro_rotations, gyro_turns, integrate, match_faces, mp, pose_information, predicted_std, rls,
    sps, turn_information,
};
pub use error::LsqError;
pub use gauss_helmert::{
    Conditions, GaussHelmert, GaussHelmertOptions, GaussHelmertSolution, PARALLEL_MIN_OBSERVATIONS,
};
pub use gauss_markov::{Adjustment, LinearObservations, ObservationBlock, Weight, gauss_markov};
pub use normal::{
    NormalEquations, NormalSolution, RANK_TOLERANCE, RankPolicy, correlation, describe_combination,
};
pub use rls::RecursiveLeastSquares;

/// The README's example, compiled and run as a doctest.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;
