//! The error type of `imu-model`.

use crate::ErrorModel;

/// What can go wrong when building, packing or applying a calibration.
///
/// ```
/// use imu_model::{Calibration, ErrorModel, ModelError};
/// let err = Calibration::from_params(ErrorModel::NineParam, &[0.0; 3]).unwrap_err();
/// assert!(matches!(err, ModelError::ParameterCount { expected: 9, got: 3, .. }));
/// ```
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ModelError {
    /// The matrix `M` cannot be inverted, so `a = M^-1 (l - B)` has no meaning.
    #[error(
        "the calibration matrix M is singular (reciprocal condition number {rcond:.3e}); \
         a usable calibration has scale factors near 1: check the parameters or re-run the estimate"
    )]
    SingularMatrix {
        /// Reciprocal 1-norm condition number of `M` (0 for exactly singular).
        rcond: f64,
    },
    /// A parameter slice has the wrong length for the model.
    #[error("the {model} model has {expected} parameters, but {got} were given")]
    ParameterCount {
        /// The model that was asked for.
        model: ErrorModel,
        /// How many it needs.
        expected: usize,
        /// How many were given.
        got: usize,
    },
    /// A parameter is NaN or infinite.
    #[error("parameter `{name}` is {value}, not a finite number")]
    NonFinite {
        /// Stable parameter name (`bx`, `sx`, `myx`, ...).
        name: &'static str,
        /// The offending value.
        value: f64,
    },
    /// The calibration has a non-zero entry that the requested model does not contain.
    #[error(
        "the calibration has `{name}` = {value:e}, which the {model} model does not contain; \
         pack it with a model that has this parameter (12 holds every entry of M)"
    )]
    NotInModel {
        /// The entry's stable name.
        name: &'static str,
        /// Its value.
        value: f64,
        /// The model that cannot hold it.
        model: ErrorModel,
    },
    /// A named parameter set has a name no model knows.
    #[error("unknown parameter `{0}`; known names are bx by bz sx sy sz myx mzx mzy mxy mxz myz")]
    UnknownParameter(String),
    /// A named parameter set lacks a parameter its model needs.
    #[error("parameter `{name}` is missing; the {model} model needs it")]
    MissingParameter {
        /// The missing name.
        name: &'static str,
        /// The model that needs it.
        model: ErrorModel,
    },
    /// A text could not be read as an error model.
    #[error("unknown error model `{0}`; use `bias`, `9` or `12`")]
    UnknownModel(String),
    /// A text could not be read as a gyroscope model.
    #[error("unknown gyroscope model `{0}`; use `bias` or `bias+g`")]
    UnknownGyroModel(String),
    /// Some of the g-sensitivity's nine entries are named, not all.
    #[error("g-sensitivity entry `{name}` is missing; give all nine (gxx .. gzz) or none")]
    MissingGSensitivity {
        /// The missing name.
        name: &'static str,
    },
    /// A g-sensitivity given for a sensor that has none (an accelerometer).
    #[error("only a gyroscope has a g-sensitivity (gxx .. gzz)")]
    GSensitivityOfAccelerometer,
    /// A text could not be read as a sensor kind.
    #[error("unknown sensor `{0}`; use `accel` or `gyro`")]
    UnknownSensor(String),
    /// A unit that is not known, or not one of this sensor's.
    #[error("unit {0}")]
    UnknownUnit(String),
    /// A latitude outside -90..=90 degrees, or a non-finite height.
    #[error(
        "position latitude {latitude_deg} deg, height {height_m} m is not on Earth; latitude must be within -90..=90 deg and both finite"
    )]
    InvalidPosition {
        /// Geodetic latitude, degrees.
        latitude_deg: f64,
        /// Ellipsoidal height, metres.
        height_m: f64,
    },
    /// A pose with no samples.
    #[error("pose `{0}` has no samples")]
    EmptyPose(String),
}
