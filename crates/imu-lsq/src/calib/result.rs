//! One calibration with everything needed to judge it: the result, its reliability and
//! variance test, and the quality figures every method fills in alike.

use imu_model::{Calibration, ErrorModel, G_SENSITIVITY_NAMES, SensorKind, SpsFace, StaticPose};
use nalgebra::{DMatrix, Matrix3};

use super::{
    InputKind, Method, Robust, Setup, Warning, ensure_finite, magnitude_residuals, magnitude_rms,
    rms, validate_poses,
};
use crate::{GSensitivityTest, LsqError};

/// One calibration with everything needed to judge it.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct CalibrationResult {
    /// The method.
    pub method: Method,
    /// The input kind.
    pub input: InputKind,
    /// The sensor.
    pub sensor: SensorKind,
    /// The model.
    pub model: ErrorModel,
    /// The reference magnitude `r` used.
    pub reference_magnitude: f64,
    /// The estimated calibration.
    pub calibration: Calibration,
    /// Parameters in the model's layout ([`ErrorModel::param_names`]), then a gyroscope's
    /// g-sensitivity in [`G_SENSITIVITY_NAMES`] order when it was estimated
    /// ([`CalibrationResult::param_names`]).
    pub params: Vec<f64>,
    /// Their standard deviations.
    pub std: Vec<f64>,
    /// Their covariance.
    pub covariance: DMatrix<f64>,
    /// Their correlation matrix (eq. 19).
    pub correlation: DMatrix<f64>,
    /// A posteriori standard deviation of unit weight.
    pub sigma0: f64,
    /// Redundancy (observations minus determined unknowns).
    pub redundancy: usize,
    /// Iterations (1 for the linear methods, the number of samples for RLS updates).
    pub iterations: usize,
    /// Whether the estimate converged.
    pub converged: bool,
    /// Condition number of the scaled normal matrix.
    pub condition_number: f64,
    /// Poses used in the estimate.
    pub poses_used: usize,
    /// Samples behind the observations (for MD, the samples behind the means).
    pub samples_used: usize,
    /// RMS of `|corrected| - r` over every sample of the poses used.
    pub rmse_fit: f64,
    /// RMS of `|corrected| - r` over every check sample, when check poses were given.
    pub rmse_check: Option<f64>,
    /// `|corrected| - r` of every check sample (for histograms).
    pub check_residuals: Vec<f64>,
    /// Which pose matched which face (SPS and RLS).
    pub faces: Vec<(SpsFace, String)>,
    /// The chi-square test of `sigma0^2 = 1`, where the weights are absolute (MD: inverse
    /// covariances of the means); `None` for unit weights.
    pub variance_test: Option<VarianceTest>,
    /// The robust weighting the estimate was made with.
    pub robust: Robust,
    /// Reliability of each pose (MP and SPS on pose means): redundancy number, Baarda's w-test and
    /// the minimal detectable bias; empty where not computed.
    pub reliability: Vec<PoseReliability>,
    /// A gyroscope's g-sensitivity `G` (its units per m/s^2: `l = M w + G a + B`), where
    /// estimated; its entries close [`CalibrationResult::params`].
    pub g_sensitivity: Option<Matrix3<f64>>,
    /// The F-test of the g-sensitivity on pose means, where it could run (a gyroscope's
    /// bias from five or more pose means with known specific forces), whichever model
    /// was fitted.
    pub g_test: Option<GSensitivityTest>,
    /// A gyroscope's bias from pose means: per parameter, the std that holds whatever the
    /// poses' headings (the worst RMS error over headings; the covariance assumes headings
    /// that differ between poses, and is too small when they share one); empty elsewhere.
    pub heading_free_std: Vec<f64>,
    /// Warnings.
    pub warnings: Vec<Warning>,
}

/// Baarda's reliability figures of one pose's condition, as geodetic adjustment reports
/// give them.
///
/// With the condition's linearised misclosure `f`, its variance `m = b^T Q_l b` (`b` its
/// derivative by the observation) and `a` its derivative by the unknowns, whose cofactor is
/// `Q_x`: the redundancy number `r = 1 - a^T Q_x a / m` (the share of an error in this pose
/// that shows in its own residual; 0 to 1, their sum is the redundancy), the w-test
/// `w = f / sqrt(m r)` (standard normal when the pose is good; beyond
/// [`W_TEST_CRITICAL`] it is named), and the minimal detectable bias
/// `MDB = delta_0 sqrt(m / r)` ([`MDB_DELTA_0`]): the smallest error of the pose's magnitude
/// the test finds with 80 % power.
#[derive(Clone, Debug, PartialEq)]
pub struct PoseReliability {
    /// The pose.
    pub label: String,
    /// Redundancy number.
    pub redundancy: f64,
    /// Standardised residual (w-test statistic).
    pub w: f64,
    /// Minimal detectable bias of the pose's magnitude, in the reference's units.
    pub mdb: f64,
}

/// Names the pose with the largest w-test beyond [`W_TEST_CRITICAL`], if any.
pub(crate) fn name_worst_pose(reliability: &[PoseReliability], warnings: &mut Vec<Warning>) {
    if let Some(worst) = reliability
        .iter()
        .filter(|r| r.w.abs() > W_TEST_CRITICAL)
        .max_by(|a, b| a.w.abs().total_cmp(&b.w.abs()))
    {
        warnings.push(Warning::PoseFailsWTest {
            label: worst.label.clone(),
            w: worst.w,
            mdb: worst.mdb,
        });
    }
}

/// Critical value of the w-test: two-sided, alpha = 0.001.
pub const W_TEST_CRITICAL: f64 = 3.29;
/// Non-centrality of the minimal detectable bias: alpha = 0.001, power 0.80.
pub const MDB_DELTA_0: f64 = 4.13;

/// The global test of the adjustment: `r sigma0^2 ~ chi^2(r)` when the weights are right.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VarianceTest {
    /// `r sigma0^2`.
    pub statistic: f64,
    /// Degrees of freedom `r`.
    pub dof: usize,
    /// `P(chi^2(r) >= statistic)`: small means the residuals are too large.
    pub p_value: f64,
    /// `P(chi^2(r) <= statistic)`: small means the residuals are too small for the weights
    /// (a sample noise given too large).
    pub p_value_lower: f64,
}

impl VarianceTest {
    /// The test for a variance factor from `dof` redundant observations.
    ///
    /// ```
    /// use imu_lsq::VarianceTest;
    /// let t = VarianceTest::new(1.0, 14).unwrap();
    /// assert!((t.p_value - 0.4497).abs() < 1e-3); // chi^2(14) upper tail at 14
    /// ```
    pub fn new(sigma0_squared: f64, dof: usize) -> Option<Self> {
        use statrs::distribution::{ChiSquared, ContinuousCDF};
        if dof == 0 || !sigma0_squared.is_finite() {
            return None;
        }
        let statistic = sigma0_squared * dof as f64;
        let chi = ChiSquared::new(dof as f64).ok()?;
        Some(Self {
            statistic,
            dof,
            p_value: chi.sf(statistic),
            p_value_lower: chi.cdf(statistic),
        })
    }
}

impl CalibrationResult {
    /// The names of [`CalibrationResult::params`], in order: the model's, then `G`'s.
    pub fn param_names(&self) -> Vec<&'static str> {
        let mut names = self.model.param_names().to_vec();
        if self.g_sensitivity.is_some() {
            names.extend(G_SENSITIVITY_NAMES);
        }
        names
    }

    /// The same result with a g-sensitivity estimated elsewhere (from the pose means, for
    /// the rotation method) appended to its parameters, with `G`'s covariance (9 x 9,
    /// [`G_SENSITIVITY_NAMES`] order) taken as uncorrelated with this fit's parameters.
    /// Refused where the result has a `G` already or the covariance is not 9 x 9.
    pub fn with_g_sensitivity(
        mut self,
        g: Matrix3<f64>,
        g_covariance: &DMatrix<f64>,
    ) -> Result<Self, LsqError> {
        if self.g_sensitivity.is_some() || g_covariance.shape() != (9, 9) {
            return Err(LsqError::InvalidOption(
                "a g-sensitivity is appended once, with its 9 x 9 covariance".into(),
            ));
        }
        let u = self.params.len();
        let mut cov = DMatrix::zeros(u + 9, u + 9);
        cov.view_mut((0, 0), (u, u)).copy_from(&self.covariance);
        cov.view_mut((u, u), (9, 9)).copy_from(g_covariance);
        self.params.extend(imu_model::g_sensitivity_values(&g));
        // sigma0 is NaN where the fit has no redundancy: not computed, not broken.
        let sigma0 = if self.sigma0.is_nan() {
            1.0
        } else {
            self.sigma0
        };
        ensure_finite(&self.params, &cov, sigma0)?;
        self.std = (0..u + 9).map(|i| cov[(i, i)].max(0.0).sqrt()).collect();
        self.correlation = crate::correlation(&cov);
        self.covariance = cov;
        self.g_sensitivity = Some(g);
        Ok(self)
    }

    /// `(name, value, std)` for every parameter.
    pub fn named(&self) -> Vec<(&'static str, f64, f64)> {
        self.param_names()
            .into_iter()
            .zip(self.params.iter().zip(&self.std))
            .map(|(n, (v, s))| (n, *v, *s))
            .collect()
    }
}

/// Fills in the quality figures common to every method.
pub(crate) struct Finish<'a> {
    pub setup: &'a Setup<'a>,
    pub method: Method,
    pub used: Vec<&'a StaticPose>,
}

impl Finish<'_> {
    /// The result of a fit whose parameters have the a-priori covariance (or, with relative
    /// weights, the cofactor) `apriori` and the a-posteriori variance factor
    /// `variance_factor` (`sigma0^2`; `sigma0` as reported).
    ///
    /// The covariance is `variance_factor * apriori` with relative weights. With absolute
    /// weights sigma0 is a test statistic, not an estimate to rescale by: the covariance is
    /// `max(1, sigma0^2) * apriori`, the a-priori one unless the residuals are larger than
    /// the weights allow. Scaling by a sigma0 below 1 would shrink every std by chance
    /// (with 3 degrees of freedom, 14 % of sessions by half or more).
    #[allow(clippy::too_many_arguments)]
    pub fn result(
        self,
        calibration: Calibration,
        apriori: DMatrix<f64>,
        variance_factor: f64,
        sigma0: f64,
        redundancy: usize,
        iterations: usize,
        condition_number: f64,
        faces: Vec<(SpsFace, String)>,
        warnings: Vec<Warning>,
    ) -> Result<CalibrationResult, LsqError> {
        let setup = self.setup;
        // NaN (no redundancy) stays NaN: `NaN < 1` is false.
        let factor = if setup.absolute_weights() && variance_factor < 1.0 {
            1.0
        } else {
            variance_factor
        };
        let covariance = apriori * factor;
        let params = calibration.params(setup.model)?;
        ensure_finite(&params, &covariance, sigma0)?;
        let corrector = calibration.corrector()?;
        let r = setup.reference_magnitude;
        let rmse_fit = magnitude_rms(&corrector, &self.used, r);
        let check_refs: Vec<&StaticPose> = setup.check_poses.iter().collect();
        validate_poses(setup.check_poses)?;
        let check_residuals = magnitude_residuals(&corrector, &check_refs, r);
        let std = (0..params.len())
            .map(|i| covariance[(i, i)].max(0.0).sqrt())
            .collect();
        let mut warnings = warnings;
        if setup.input == InputKind::Denoised && !setup.corrects_denoised() {
            warnings.push(Warning::CorrelatedSamples);
        }
        let variance_test = if setup.absolute_weights() {
            VarianceTest::new(sigma0 * sigma0, redundancy)
        } else {
            None
        };
        if let Some(t) = variance_test {
            if t.p_value < 1e-3 {
                warnings.push(Warning::ModelMisfit {
                    sigma0,
                    p_value: t.p_value,
                });
            } else if t.p_value_lower < 1e-3 {
                warnings.push(Warning::WeightsTooPessimistic {
                    sigma0,
                    p_value: t.p_value_lower,
                });
            }
        }
        Ok(CalibrationResult {
            method: self.method,
            input: setup.input,
            sensor: setup.sensor,
            model: setup.model,
            reference_magnitude: r,
            calibration,
            params,
            std,
            correlation: crate::correlation(&covariance),
            covariance,
            sigma0,
            redundancy,
            iterations,
            converged: true,
            condition_number,
            poses_used: self.used.len(),
            samples_used: self.used.iter().map(|p| p.len()).sum(),
            rmse_fit,
            rmse_check: (!check_residuals.is_empty()).then(|| rms(&check_residuals)),
            check_residuals,
            faces,
            variance_test,
            robust: setup.robust,
            reliability: Vec::new(),
            g_sensitivity: None,
            g_test: None,
            heading_free_std: Vec::new(),
            warnings,
        })
    }
}
