//! What an estimator tells its caller about a result that is still valid.

use std::fmt;

use imu_model::{ErrorModel, SpsFace};

use super::W_TEST_CRITICAL;

/// Something the caller should know about a result that is still valid.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum Warning {
    /// A pose was not used.
    PoseLeftOut {
        /// The pose's label.
        label: String,
        /// Why.
        reason: String,
    },
    /// Another pose matched a table-2 face already matched: a face recorded twice (before
    /// and after a turn, say). Both are used, as observations of the same face.
    DuplicateFace {
        /// The face.
        face: SpsFace,
        /// The pose that matched first.
        first: String,
        /// The pose that matched it again.
        again: String,
    },
    /// A parameter combination the data cannot determine (held by a weak prior).
    Unobservable {
        /// The combination, e.g. `0.707 mxy - 0.707 myx`.
        combination: String,
    },
    /// Scale and misalignment of a gyroscope asked for from Earth rate alone.
    GyroScaleUnobservable {
        /// The model asked for.
        model: ErrorModel,
    },
    /// A pose's mean covariance was singular (an axis read one value throughout): that
    /// direction was given one sample's variance of the pose's noisiest axis.
    CovarianceRegularised {
        /// The pose's label.
        label: String,
    },
    /// DD input whose variance factor comes from the denoised samples' own scatter (no
    /// [`crate::Setup::undenoised`], or robust weights): the standard deviations are several
    /// times too small.
    CorrelatedSamples,
    /// The chi-square test rejects sigma0 = 1: the model does not fit the data to the
    /// precision their weights claim.
    ModelMisfit {
        /// sigma0.
        sigma0: f64,
        /// The test's p-value.
        p_value: f64,
    },
    /// An SPS/RLS face whose mean points away from its table-2 direction: levelling error
    /// (with the misalignment, which six faces cannot tell from it).
    FaceOffLevel {
        /// The face.
        face: SpsFace,
        /// The pose.
        label: String,
        /// The angle between the pose's mean (about the bias) and the face's direction.
        tilt_deg: f64,
    },
    /// The 9-parameter SPS fit misfits and the 12-parameter one of the same faces fits
    /// markedly better: the sensor has an upper misalignment the 9-parameter model lacks.
    TwelveParamFitsBetter {
        /// sigma0 of the 9-parameter fit.
        sigma0_nine: f64,
        /// sigma0 of the 12-parameter fit.
        sigma0_twelve: f64,
    },
    /// The chi-square test finds sigma0 far below 1: the residuals are smaller than the
    /// weights claim (a `sample_noise` given too large, or correlated samples averaged as if
    /// independent).
    WeightsTooPessimistic {
        /// sigma0.
        sigma0: f64,
        /// `P(chi^2 <= statistic)`.
        p_value: f64,
    },
    /// The robust adjustment down-weighted samples within a pose enough to move its mean.
    OutlyingSamples {
        /// The pose's label.
        label: String,
        /// Samples with a weight below one half.
        downweighted: usize,
        /// How far the plain mean is from the robust one, in standard errors (widened by the
        /// samples' lag-1 correlation).
        shift_sigma: f64,
    },
    /// The gyroscope bias is the pose means less the known part of Earth rate, because the
    /// magnitude condition cannot resolve it ([`gyro_bias`](crate::gyro_bias)).
    GyroBiasFromPoseMeans {
        /// Why the magnitude condition was not used.
        reason: String,
        /// Whether Earth rate's vertical component was removed from every pose (a latitude
        /// and every pose's "up" were known).
        vertical_removed: bool,
        /// The part of Earth rate left unresolved, rad/s: `w_ie cos(latitude)`, or `w_ie`.
        unresolved_radps: f64,
        /// For readings in raw counts, the scale taken (counts per rad/s).
        counts_per_radps: Option<f64>,
        /// The readings are raw counts of an unknown scale: Earth rate in their units is
        /// unknown, neither removed nor allowed for in the std.
        scale_unknown: bool,
    },
    /// The gyroscope's pose means vary with attitude as a g-sensitivity would, and the
    /// bias-only model was fitted: `G a` stays in the residuals (and in sigma0).
    GSensitivitySignificant {
        /// The F-test.
        test: crate::GSensitivityTest,
    },
    /// The g-sensitivity was fitted but is not significant: the bias-only model suffices,
    /// and `G`'s nine unknowns widen the bias's std.
    GSensitivityNotSignificant {
        /// The F-test.
        test: crate::GSensitivityTest,
    },
    /// A motion between still poses that is not a whole turn about one device axis: the
    /// turn method leaves it out.
    NotAWholeTurn {
        /// The motion (`motion 2`).
        label: String,
        /// Its turns, `|integral| / (2 pi scale)`.
        turns: f64,
        /// The share of it off its main axis.
        off_axis: f64,
    },
    /// A motion between still poses that cannot be integrated (a gap, saturation).
    MotionLeftOut {
        /// The motion (`motion 2`).
        label: String,
        /// Why.
        reason: String,
    },
    /// A pose's w-test exceeds its critical value: its mean does not fit the others.
    PoseFailsWTest {
        /// The pose.
        label: String,
        /// The w-test statistic.
        w: f64,
        /// Its minimal detectable bias.
        mdb: f64,
    },
    /// The robust adjustment down-weighted a pose to below half its weight.
    OutlyingPose {
        /// The pose's label.
        label: String,
        /// Its final weight (1 = full).
        weight: f64,
    },
}

impl fmt::Display for Warning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::PoseLeftOut { label, reason } => write!(f, "pose `{label}` left out: {reason}"),
            Self::DuplicateFace { face, first, again } => write!(
                f,
                "poses `{first}` and `{again}` both match {face}: both are used, as two observations of that face"
            ),
            Self::Unobservable { combination } => write!(
                f,
                "unobservable from magnitudes: {combination} (held at its start value by a weak prior; its std is sigma0 times the prior's)"
            ),
            Self::GyroScaleUnobservable { model } => write!(
                f,
                "the {model} gyroscope model from Earth rate: scale and misalignment are not observable under MEMS noise (method.md 5.3); use the bias-only model or a rate table"
            ),
            Self::CovarianceRegularised { label } => write!(
                f,
                "pose `{label}`: the covariance of its mean was singular (a stuck or coarsely quantised axis); that axis is weighted as one reading of the noisiest axis, since averaging does not make it more precise"
            ),
            Self::ModelMisfit { sigma0, p_value } => write!(
                f,
                "sigma0 = {sigma0:.3} (chi-square p = {p_value:.1e}): the residuals are larger than the pose means' own scatter allows; a levelling error (SPS/RLS), a moved pose, or errors the model lacks (temperature, non-linearity); the stds are scaled by sigma0"
            ),
            Self::GyroBiasFromPoseMeans {
                reason,
                vertical_removed,
                unresolved_radps,
                counts_per_radps,
                scale_unknown,
            } => {
                if *scale_unknown {
                    return write!(
                        f,
                        "gyroscope bias from the plain pose means, because {reason}. The readings are raw counts of an unknown scale, so Earth rate ({unresolved_radps:.3e} rad/s) in counts is unknown: it is neither removed nor allowed for in the std, which is too small by up to Earth rate in counts; give the gyroscope's nominal scale (counts per rad/s)"
                    );
                }
                if *vertical_removed {
                    f.write_str("gyroscope bias from the pose means with Earth rate's vertical component (w_ie sin(latitude), along the accelerometer's up) removed")?;
                } else {
                    f.write_str("gyroscope bias from the plain pose means (Earth rate not removed: no latitude, or no accelerometer in some pose; give the site's latitude)")?;
                }
                let amount = match counts_per_radps {
                    Some(k) => format!(
                        "{:.2e} counts ({unresolved_radps:.2e} rad/s at {k} counts per rad/s)",
                        unresolved_radps * k
                    ),
                    None => format!("{unresolved_radps:.2e} rad/s"),
                };
                write!(
                    f,
                    ", because {reason}. Up to {amount} of Earth rate ({}) is not resolved: the std assumes the poses' headings differ; if every pose faced the same way it is too small, and the heading-free std (the worst case over headings) holds",
                    if *vertical_removed {
                        "its horizontal part"
                    } else {
                        "all of it"
                    }
                )
            }
            Self::GSensitivitySignificant { test } => write!(
                f,
                "the gyroscope's pose means vary with attitude as a g-sensitivity would (F = {:.1} on {} and {} degrees of freedom, p = {:.1e}; sigma0 {:.2} without G, {:.2} with it; an entry of G {:.0} heading-free stds from 0): the bias-only model leaves G a in the residuals; estimate the g-sensitivity",
                test.f, test.dof.0, test.dof.1, test.p_value, test.sigma0_bias, test.sigma0_bias_g, test.heading_free_z
            ),
            Self::GSensitivityNotSignificant { test } => write!(
                f,
                "the g-sensitivity is not significant (F = {:.2} on {} and {} degrees of freedom, p = {:.1e}; its largest entry {:.1} heading-free stds, where the unresolved Earth rate of poses of one heading can look like G): the bias-only model suffices, and G's nine unknowns widen the bias's std",
                test.f, test.dof.0, test.dof.1, test.p_value, test.heading_free_z
            ),
            Self::NotAWholeTurn {
                label,
                turns,
                off_axis,
            } => write!(
                f,
                "{label} left out: {turns:.2} turns with {:.0} % of it off its main axis, not a whole turn about one device axis",
                off_axis * 100.0
            ),
            Self::MotionLeftOut { label, reason } => write!(f, "{label} left out: {reason}"),
            Self::FaceOffLevel {
                face,
                label,
                tilt_deg,
            } => write!(
                f,
                "{face} (`{label}`) points {tilt_deg:.2} deg from its direction: a levelling error (with the misalignment, which six faces cannot tell apart) that SPS and RLS take as scale and misalignment ({:.1e} of g on that axis); level the face better, or use MP",
                1.0 - tilt_deg.to_radians().cos()
            ),
            Self::TwelveParamFitsBetter {
                sigma0_nine,
                sigma0_twelve,
            } => write!(
                f,
                "the 12-parameter model fits these faces markedly better (sigma0 {sigma0_nine:.3} with 9 parameters, {sigma0_twelve:.3} with 12): the sensor has an upper misalignment the 9-parameter model lacks; use the 12-parameter model"
            ),
            Self::WeightsTooPessimistic { sigma0, p_value } => write!(
                f,
                "sigma0 = {sigma0:.3} (chi-square lower tail p = {p_value:.1e}): the residuals are smaller than the weights claim; the given sample noise is too large (or the samples are not independent); the stds are the a-priori ones, which are then pessimistic"
            ),
            Self::PoseFailsWTest { label, w, mdb } => write!(
                f,
                "pose `{label}` fails Baarda's w-test (|w| = {:.2} > {W_TEST_CRITICAL}): its mean does not fit the other poses (the smallest error the test finds there is {mdb:.2e}; for SPS/RLS a levelling error shows here too); check it or record it again",
                w.abs()
            ),
            Self::OutlyingPose { label, weight } => write!(
                f,
                "pose `{label}` is an outlier (robust weight {weight:.3}): bumped, moving or noisy; check it or record it again"
            ),
            Self::OutlyingSamples {
                label,
                downweighted,
                shift_sigma,
            } => write!(
                f,
                "pose `{label}`: {downweighted} samples down-weighted (a tap or burst inside the pose?); the plain mean would be {shift_sigma:.1} standard errors away"
            ),
            Self::CorrelatedSamples => f.write_str(
                "DD input: these standard deviations take the noise from the denoised samples' own scatter, which the denoising took out but the estimate keeps (no scatter from before the denoising was given, or robust weights reweigh the denoised samples), so they are several times too small; judge DD by its RMSE on check data"
            ),
        }
    }
}
