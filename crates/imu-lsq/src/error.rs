//! The error type of `imu-lsq`.

use imu_model::{ModelError, SpsFace};

/// What can go wrong in an adjustment or a calibration.
///
/// ```
/// use imu_lsq::LsqError;
/// let e = LsqError::TooFewPoses { needed: 9, got: 8, distinct: true };
/// assert_eq!(e.to_string(), "8 distinct poses given, but 9 are needed for this model: record more attitudes (a cube has 26: faces, edges and corners)");
/// ```
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum LsqError {
    /// The normal matrix is singular: some parameter combinations are not determined by the data.
    #[error(
        "the data do not determine every parameter: normal matrix rank {rank} of {unknowns}; \
         unobservable: {}. Use more distinct poses or a smaller model", combinations.join("; ")
    )]
    RankDeficient {
        /// Numerical rank.
        rank: usize,
        /// Number of unknowns.
        unknowns: usize,
        /// The unobservable parameter combinations, described.
        combinations: Vec<String>,
    },
    /// Not enough observations for the unknowns.
    #[error(
        "{observations} observations for {unknowns} unknowns: at least {unknowns} are needed, and more to estimate precision"
    )]
    TooFewObservations {
        /// Number of scalar observations (or conditions).
        observations: usize,
        /// Number of unknowns.
        unknowns: usize,
    },
    /// As many pose means as unknowns: the fit would have no redundancy, so no sigma0 to
    /// scale its covariance and no test that could catch a bad pose.
    #[error(
        "{poses} pose means for {unknowns} unknowns: the fit has no redundancy (no sigma0, no test of any pose); record at least one more attitude, or fit the samples (raw input)"
    )]
    NoRedundancy {
        /// Poses used.
        poses: usize,
        /// Unknowns of the model.
        unknowns: usize,
    },
    /// Too few (distinct) poses for the model.
    #[error("{got} {} poses given, but {needed} are needed for this model: record more attitudes (a cube has 26: faces, edges and corners)", if *distinct { "distinct" } else { "static" })]
    TooFewPoses {
        /// How many the model needs.
        needed: usize,
        /// How many there were.
        got: usize,
        /// Whether the count is of distinct attitudes.
        distinct: bool,
    },
    /// The six-position test lacks one or more table-2 faces.
    #[error("the six-position test needs all six faces of table 2, but no pose matches {}: record the missing faces or use the multi-position method", missing.iter().map(|f| f.to_string()).collect::<Vec<_>>().join(", "))]
    MissingFaces {
        /// The faces no pose matched.
        missing: Vec<SpsFace>,
    },
    /// The known-angle turn method lacks a whole turn about some device axis.
    #[error(
        "no whole turn about the device's {axes} axis: the turn method needs one full turn (360 degrees) about each of x, y and z between still poses"
    )]
    MissingTurns {
        /// The axes without a turn (`x, z`).
        axes: String,
    },
    /// The iteration did not converge.
    #[error(
        "the adjustment did not converge in {iterations} iterations (last correction {last_correction:.3e} of its standard deviation); check that the poses are static and the reference magnitude is right"
    )]
    NotConverged {
        /// Iterations run.
        iterations: usize,
        /// Largest correction relative to its standard error at the last iteration.
        last_correction: f64,
    },
    /// Per-sample noise above the reference magnitude: single samples carry no magnitude
    /// information (a MEMS gyroscope against Earth rate).
    #[error(
        "the samples' noise ({noise:.3e} per axis) is above half the reference magnitude ({reference:.3e}): a single sample's magnitude says nothing about the calibration; use mean-data (MD) input, which averages the noise down"
    )]
    NoiseAboveReference {
        /// RMS per-axis sample noise.
        noise: f64,
        /// The reference magnitude.
        reference: f64,
    },
    /// A number became NaN or infinite during the computation.
    #[error(
        "the adjustment produced a non-finite value ({0}); the input holds NaN/inf samples or the start values are far off"
    )]
    NonFinite(&'static str),
    /// A pose whose mean has no usable covariance (MD input).
    #[error(
        "pose `{label}` has constant samples (a stuck sensor or a single sample): its mean has no covariance to weigh it by; drop the pose or use raw-data (RD) input"
    )]
    DegeneratePose {
        /// The pose's label.
        label: String,
    },
    /// A pose holds a non-finite sample, or one beyond any sensor's range
    /// ([`imu_model::MAX_ABS_READING`]).
    #[error(
        "pose `{label}` sample {index} is not a reading ({value:?}: not finite or beyond any sensor's range); clean the log before calibrating"
    )]
    NonFiniteSample {
        /// The pose's label.
        label: String,
        /// Sample index within the pose.
        index: usize,
        /// The sample.
        value: [f64; 3],
    },
    /// The closed-form start (ellipsoid fit) failed.
    #[error(
        "no start values: the poses do not outline an ellipsoid ({0}); use poses spread over all attitudes"
    )]
    NoStartValues(String),
    /// An invalid option.
    #[error("invalid option: {0}")]
    InvalidOption(String),
    /// An error from the model crate (a singular calibration, a bad parameter vector).
    #[error(transparent)]
    Model(#[from] ModelError),
}
