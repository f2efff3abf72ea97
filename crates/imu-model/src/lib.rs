//! # imu-model
//!
//! The vocabulary of imu-calib: the sensor error models of the repository's `docs/method.md`,
//! the calibration they describe, the reference magnitudes (WGS84 normal gravity, Earth
//! rate), static poses and the six reference faces of the six-position test. No I/O, no
//! estimation: the other crates build on these types.
//!
//! The model: the sensor outputs `l = M a + B` for a true specific force or rate `a`, and a
//! calibration corrects an output with `a = M^-1 (l - B)`. [`ErrorModel`] says which entries
//! of `M` are estimated (none, the lower triangle, all of it); its parameter vector is always
//! `bx by bz sx sy sz myx mzx mzy mxy mxz myz`, cut to the model's length.
//!
//! ```
//! use imu_model::{normal_gravity_mps2, Calibration, ErrorModel, SpsFace};
//!
//! // A phone-sized accelerometer error: biases of 0.01-0.07 m/s^2, scale 0.98-0.99, and
//! // lower-triangular misalignment.
//! let truth = Calibration::from_params(
//!     ErrorModel::NineParam,
//!     &[0.0657, 0.0280, 0.0122, 0.9901, 0.9784, 0.9933, 0.0115, 0.0315, -0.0220],
//! )?;
//! let g = normal_gravity_mps2(35.7, 1190.0)?;
//! // What the phone reads lying on its back (table 2, pose 5: Z up) ...
//! let reading = truth.forward(&SpsFace::ZUp.reference(g));
//! // ... and what the calibration turns it back into.
//! let corrected = truth.corrector()?.correct(&reading);
//! assert!((corrected.norm() - g).abs() < 1e-12);
//! # Ok::<(), imu_model::ModelError>(())
//! ```

mod error;
mod gravity;
mod gsens;
mod model;
mod pose;
mod record;
mod sensor;

pub use error::ModelError;
pub use gravity::{
    EARTH_RATE_RADPS, ReferenceSource, STANDARD_GRAVITY_MPS2, normal_gravity_mps2, wgs84,
};
pub use gsens::{G_SENSITIVITY_NAMES, GyroModel, g_sensitivity_from_named, g_sensitivity_values};
pub use model::{Calibration, Corrector, ErrorModel, PARAMETER_NAMES};
pub use pose::{Moments, PoseStatistics, SpsFace, StaticPose, moments};
pub use record::{SensorCalibration, calibration_from_named};
pub use sensor::{InputUnit, MAX_ABS_READING, SensorKind, Units};

/// Re-export of the nalgebra version this crate's types use.
pub use nalgebra;

/// The README's example, compiled and run as a doctest.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;
